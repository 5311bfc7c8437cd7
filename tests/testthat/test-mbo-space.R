test_that("grasp_space() has the paper's default bounds", {
  s <- grasp_space()
  expect_s3_class(s, "dcf_space")
  expect_equal(names(s$lower), paste0("p", 1:9))
  expect_equal(unname(s$lower), c(-20, 5, 16, 5, 5, 5, 30, 5, 1))
  expect_equal(unname(s$upper), c(20, 15, 100, 30, 30, 40, 300, 20, 10))
})

test_that("values map to the unit scale and back", {
  s <- dcf_space(a = c(-1, 3), b = c(10, 20))
  expect_equal(space_to_unit(s, c(a = 1, b = 15)), c(a = 0.5, b = 0.5))
  expect_equal(space_to_real(s, c(b = 1, a = 0)), c(a = -1, b = 20))
  m <- data.frame(a = c(0, 1), b = c(0.25, 0.75))
  expect_equal(space_to_unit(s, space_to_real(s, m)), m)
})

test_that("bad spaces give classed errors that name the problem", {
  expect_error(dcf_space(a = c(1, 1)), class = "dcf_error_bounds")
  expect_error(dcf_space(a = c(2, 1)), class = "dcf_error_bounds")
  expect_error(dcf_space(a = c(0, Inf)), class = "dcf_error_bounds")
  # Finite bounds whose width overflows would map every point to Inf.
  expect_error(dcf_space(a = c(-1.7e308, 1.7e308)), "too wide", class = "dcf_error_bounds")
  expect_error(dcf_space(a = c(NA, 1)), class = "dcf_error_bounds")
  expect_error(dcf_space(a = 1), class = "dcf_error_bounds")
  expect_error(dcf_space(c(0, 1)), class = "dcf_error_names")
  expect_error(dcf_space(a = c(0, 1), a = c(0, 2)), class = "dcf_error_names")
  expect_error(dcf_space(`1a` = c(0, 1)), class = "dcf_error_names")
  # R's reserved words: mlrMBO's data frames rename them (`TRUE` to `TRUE.`), so a run would
  # lose the column after its initial design. Refused with the space, before any run.
  for (word in c("TRUE", "NA", "Inf", "NaN", "NULL", "if", "function", "NA_real_")) {
    pairs <- stats::setNames(list(c(0, 1), c(0, 1)), c("a", word))
    expect_error(do.call(dcf_space, pairs), "reserved", class = "dcf_error_names")
  }
  expect_error(dcf_space(), class = "dcf_error_space")
  expect_snapshot(dcf_space(speed = c(3, 1)), error = TRUE)
})

test_that("a space prints its bounds", {
  expect_snapshot(print(dcf_space(speed = c(0.1, 2), force = c(5, 40))))
})

test_that("a space edited after dcf_space() built it is checked again before any evaluation", {
  calls <- 0
  f <- function(x) {
    calls <<- calls + 1
    -sum((x - 0.3)^2)
  }
  budget <- dcf_budget(init = 3, infill = 1, final = 1)
  lost <- dcf_space(a = c(0, 1), b = c(0, 1))
  lost$upper["b"] <- NA
  expect_error(dcf_optimize(f, space = lost, budget = budget, seed = 1, memory = NULL),
               "changed after", class = "dcf_error_bounds")
  inverted <- dcf_space(a = c(0, 1), b = c(0, 1))
  inverted$lower["a"] <- 2
  expect_error(dcf_optimize(f, space = inverted, budget = budget, seed = 1, memory = NULL),
               class = "dcf_error_bounds")
  renamed <- dcf_space(a = c(0, 1), b = c(0, 1))
  names(renamed$upper) <- c("a", "c")
  expect_error(dcf_optimize(f, space = renamed, budget = budget, seed = 1, memory = NULL),
               "same parameters", class = "dcf_error_space")
  memory <- local_memory()
  expect_error(dcf_ask("cell", space = lost, budget = budget, seed = 1, memory = memory),
               class = "dcf_error_bounds")
  expect_identical(calls, 0)
  expect_identical(nrow(dcf_runs(memory)), 0L)
  expect_no_error(check_space(dcf_space(a = c(0, 1), b = c(-5, 5))))
})

test_that("the name error says which letters a parameter name may hold: ASCII ones", {
  expect_error(dcf_space("vitesse_\u00e9t\u00e9" = c(0, 1)), "ASCII letter",
               class = "dcf_error_names")
})

test_that("names near R's reserved words run through the optimiser with their columns", {
  # The names a data frame keeps as they are, and only those, pass: these finish a run.
  space <- dcf_space(True = c(0, 1), NA_rate = c(0, 1), if_x = c(0, 1))
  f <- dcf_objective(function(x) -sum((x - 0.3)^2), space = space, id = "near-reserved")
  run <- dcf_optimize(f, budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 1,
                      memory = NULL, progress = FALSE)
  expect_identical(names(run$final$real), c("True", "NA_rate", "if_x"))
  expect_true(all(c("True", "NA_rate", "if_x") %in% names(as.data.frame(run))))
})
