test_that("dcf_bounds holds both scales, consistent with the task's space", {
  b <- local_bounds()
  expect_s3_class(b, "dcf_bounds")
  expect_identical(b$task, "m782")
  width <- b$space$upper - b$space$lower
  expect_equal(b$new_real$lower, b$space$lower + width * b$new$lower)
  expect_equal(b$new_real$upper, b$space$lower + width * b$new$upper)
  expect_equal(b$old_real, list(lower = b$space$lower, upper = b$space$upper))
  expect_identical(b$settings$seed, 1L)
  expect_identical(b$counts[["analysed"]], 60L)
})

test_that("as.data.frame() gives one row per parameter on both scales", {
  b <- local_bounds()
  df <- as.data.frame(b)
  expect_identical(nrow(df), 4L)
  expect_identical(df$parameter, c("p1", "p2", "p3", "p4"))
  expect_identical(df$decision, c("keep", "raise_lower", "reduce_upper", "both"))
  expect_identical(df$old_lower, c(-20, 5, 16, 30))
  expect_identical(df$old_upper, c(20, 15, 100, 300))
  expect_equal(df$new_lower[2], 5 + 10 * df$new_lower_unit[2])
  expect_identical(df$new_upper[2], 15)
  expect_identical(df$new_lower[3], 16)
  expect_lt(df$new_upper[3], 100)
  expect_true(all(c("H", "m", "p_dm", "p_w", "median", "n", "note") %in% names(df)))
  expect_true(is.na(df$p_w[1]))
  expect_true(all(df$n == 21L))
})

test_that("print() shows the decisions and the bounds on the real scale", {
  b <- local_bounds()
  expect_snapshot(print(b))
})

test_that("print() says which evaluations were left out", {
  withr::local_seed(42)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.5, 1)))
  values$phase[1:5] <- "final"
  values$score[6] <- NA
  b <- new_dcf_bounds(reduce_bounds_unit(values, seed = 1), dcf_space(p1 = c(0, 1)), "t")
  expect_snapshot(print(b))
})

test_that("print() gives the share actually kept when ties stretch the top share", {
  withr::local_options(dcf.verbose = FALSE)
  values <- data.frame(p1 = seq(0, 1, length.out = 26), score = 7)
  b <- new_dcf_bounds(reduce_bounds_unit(values, seed = 1), dcf_space(p1 = c(0, 1)), "flat")
  out <- paste(utils::capture.output(print(b)), collapse = "\n")
  expect_match(out, "the best 26 of 26 evaluations analysed (100 % kept: the top 35 %",
               fixed = TRUE)
  expect_match(out, "no_contrast", fixed = TRUE)
})

test_that("plot() draws the paper's Fig. 4: kept values and the new bounds", {
  b <- local_bounds()
  p <- plot(b)
  expect_s3_class(p, "ggplot")
  built <- ggplot2::ggplot_build(p)
  expect_identical(nlevels(built$layout$layout$parameter), 4L)
  # The histogram counts every kept value of every parameter.
  expect_identical(sum(built$data[[1]]$count), 4 * 21)
  red <- built$data[[3]]
  expect_setequal(round(red$xintercept, 10),
                  round(c(b$new$lower, b$new$upper), 10))
  expect_error(plot(b, bins = 0), class = "dcf_error_argument")
})

test_that("plot() counts evaluations in whole numbers, however few", {
  withr::local_seed(7)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.4, 0.6)), n = 6)
  b <- new_dcf_bounds(reduce_bounds_unit(values, seed = 1, nrepl = 200),
                      dcf_space(p1 = c(0, 1)), "t")
  built <- ggplot2::ggplot_build(plot(b))
  expect_lte(max(built$data[[1]]$count), 2)
  ticks <- stats::na.omit(built$layout$panel_params[[1]]$y$breaks)
  expect_gt(length(ticks), 1L)
  expect_true(all(ticks == round(ticks)))
})

test_that("plot() marks the old bounds when they are a sub-box", {
  withr::local_seed(43)
  box <- list(lower = c(p1 = 0.2), upper = c(p1 = 0.9))
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.5, 0.9)))
  values$p1 <- 0.2 + 0.7 * values$p1
  b <- new_dcf_bounds(reduce_bounds_unit(values, bounds = box, seed = 1),
                      dcf_space(p1 = c(0, 1)), "t")
  built <- ggplot2::ggplot_build(plot(b))
  expect_setequal(built$data[[2]]$xintercept, c(0.2, 0.9))
})

test_that("bounds_to_box() gives the reduced search space on the normalised scale", {
  b <- local_bounds()
  box <- bounds_to_box(b)
  expect_named(box, c("lower", "upper"))
  expect_named(box$lower, c("p1", "p2", "p3", "p4"))
  expect_equal(space_to_unit(b$space, b$new_real$lower), box$lower)
  expect_equal(space_to_unit(b$space, b$new_real$upper), box$upper)
  expect_true(all(box$lower < box$upper))
})

test_that("the space must match the bounds' parameters", {
  withr::local_seed(44)
  values <- synthetic_evaluations(list(p1 = stats::runif))
  unit <- reduce_bounds_unit(values, seed = 1)
  expect_error(new_dcf_bounds(unit, dcf_space(q = c(0, 1)), "t"), class = "dcf_error_names")
  expect_error(new_dcf_bounds(unit, list(), "t"), class = "dcf_error_space")
})
