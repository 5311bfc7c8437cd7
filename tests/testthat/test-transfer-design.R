test_that("the best sets become normalised design points, best first", {
  space <- dcf_space(a = c(0, 10), b = c(-1, 1))
  best <- data.frame(a = c(5, 2, 8, 9), b = c(0, 1, -1, 0.5), run_id = 1:4)
  out <- transfer_design_points(best, space, unit_box(space), 3)
  expect_equal(unname(out$points), unname(rbind(c(0.5, 0.5), c(0.2, 1), c(0.8, 0))))
  expect_equal(colnames(out$points), c("a", "b"))
  expect_length(out$notes, 0)
})

test_that("fewer available sets leave room for the Latin hypercube, and say so", {
  space <- dcf_space(a = c(0, 10), b = c(-1, 1))
  out <- transfer_design_points(data.frame(a = 5, b = 0), space, unit_box(space), 3)
  expect_equal(nrow(out$points), 1L)
  expect_match(out$notes, "1 of 3")
  none <- transfer_design_points(NULL, space, unit_box(space), 3)
  expect_equal(dim(none$points), c(0L, 2L))
  expect_match(none$notes, "0 of 3")
})

test_that("points outside a reduced box are clamped into it", {
  space <- dcf_space(a = c(0, 10), b = c(-1, 1))
  box <- list(lower = c(a = 0.3, b = 0), upper = c(a = 0.6, b = 1))
  out <- transfer_design_points(data.frame(a = c(1, 5), b = c(0, 0)), space, box, 2)
  expect_equal(unname(out$points[1, ]), c(0.3, 0.5))
  expect_equal(unname(out$points[2, ]), c(0.5, 0.5))
  expect_match(out$notes, "point 1 clamped")
})

test_that("points that clamp onto one spot are evaluated once, the hypercube filling the rest", {
  space <- dcf_space(a = c(0, 10), b = c(-1, 1))
  box <- list(lower = c(a = 0.3, b = 0.5), upper = c(a = 0.6, b = 1))
  # The first two land on the box's corner (0.3, 0.5); the third within 1e-12 of the fourth.
  best <- data.frame(a = c(1, 2, 4, 4 + 1e-11), b = c(-1, -0.5, 0.5, 0.5), run_id = 1:4)
  out <- transfer_design_points(best, space, box, 4)
  expect_equal(unname(out$points), unname(rbind(c(0.3, 0.5), c(0.4, 0.75))))
  expect_identical(out$rows, c(1L, 3L))
  expect_match(out$notes, "transfer points 2, 4 repeat earlier ones: evaluated once", all = FALSE)
  one <- transfer_design_points(best[c(1, 3, 4), ], space, unit_box(space), 3)
  expect_match(one$notes, "^transfer point 3 repeats an earlier one: evaluated once")
  # The design's Latin hypercube fills the freed slots.
  ctx <- list(plan = new_plan(space, box = box, transfer_unit = out$points),
              budget = dcf_budget(init = 5))
  design <- initial_design(ctx)
  expect_identical(design$phase, rep(c("init", "transfer"), c(3, 2)))
  expect_identical(nrow(unique(round(design[c("a", "b")], 9))), 5L)
})

test_that("sets missing a parameter are refused", {
  space <- dcf_space(a = c(0, 10), b = c(-1, 1))
  expect_error(transfer_design_points(data.frame(a = 1), space, unit_box(space), 1),
               class = "dcf_error_reference")
})
