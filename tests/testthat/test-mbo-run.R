# The result of a run as people read it: print(), plot() and their words.

test_that("a run with no evaluation yet is plotted as such, without warnings", {
  ev <- data.frame(iteration = integer(), phase = character(), score = numeric(),
                   raw = numeric(), error = character())
  expect_no_warning(built <- ggplot2::ggplot_build(plot_evaluations(ev, NA_real_, "t")))
  expect_identical(built$plot$labels$subtitle, "Nothing evaluated yet")
  expect_identical(evaluations_plot_legend(FALSE, FALSE, 0L, 0L), "Nothing evaluated yet")
  # Every evaluation failed is still said when it is so.
  expect_match(evaluations_plot_legend(FALSE, FALSE, 2L, 2L), "Every evaluation failed")
})

test_that("a run whose every search evaluation failed says so in print() and summary(), not NA", {
  withr::local_options(dcf.verbose = FALSE)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 1, final = 1)
  run <- suppressWarnings(dcf_optimize(function(x) stop("camera lost"), space = space,
                                       budget = budget, seed = 1, memory = NULL))
  for (shown in list(utils::capture.output(print(run)), utils::capture.output(print(summary(run))))) {
    shown <- paste(shown, collapse = "\n")
    expect_match(shown, "best observed before the final phase: none: every evaluation before the final phase failed",
                 fixed = TRUE)
    expect_no_match(shown, "phase: NA", fixed = TRUE)
    expect_no_match(shown, "predicted NA", fixed = TRUE)
    expect_no_match(shown, "evaluated NA", fixed = TRUE)
  }
  expect_match(paste(utils::capture.output(print(summary(run))), collapse = "\n"),
               "final point no prediction: see the notes, no final evaluation scored", fixed = TRUE)
  expect_identical(best_searched_words(NA_real_, 0L, 0L, 3L), "none: nothing evaluated yet")
  expect_identical(best_searched_words(NA_real_, 2L, 0L, 3L),
                   "none: no evaluation before the final phase")
  expect_identical(best_searched_words(71.25, 2L, 2L, 3L), fmt_num(71.25, 3L))
})

test_that("a run's final performance counts the scored final evaluations, and says none", {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 1, final = 2)
  calls <- 0
  last_fails <- function(x) { calls <<- calls + 1; if (calls == 6) stop("gripper fault") else sum(x) }
  run <- dcf_optimize(last_fails, space = space, budget = budget, seed = 1, memory = NULL)
  out <- paste(utils::capture.output(print(run)), collapse = "\n")
  expect_match(out, "final performance: [0-9.]+ \\(mean of 1 scored evaluation; 1 failed\\)")
  calls <- 0
  finals_fail <- function(x) { calls <<- calls + 1; if (calls > 4) stop("gripper fault") else sum(x) }
  run <- dcf_optimize(finals_fail, space = space, budget = budget, seed = 1, memory = NULL)
  out <- paste(utils::capture.output(print(run)), collapse = "\n")
  expect_match(out, "final performance: none: all 2 of its final evaluations failed", fixed = TRUE)
  expect_no_match(out, "NA (mean", fixed = TRUE)
  ev <- data.frame(phase = c("init", "final"), raw = c(1, NA))
  expect_identical(final_performance_words(ev, NA_real_, 3L), "none: its final evaluation failed")
  ev$raw[2] <- 2
  expect_identical(final_performance_words(ev, 2, 3L), "2 (mean of 1 evaluation)")
})

test_that("a run shows its task's name escaped, and cut in a plot's title", {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 0, final = 1)
  run <- dcf_optimize(function(x) sum(x), space = space, budget = budget, seed = 1,
                      memory = NULL, task = "cell 7\nshift B\033[2J")
  out <- utils::capture.output(print(run), print(summary(run)))
  expect_match(out[[1]], "task \"cell 7\\nshift B\\033[2J\"", fixed = TRUE)
  expect_false(any(grepl("\033", out, fixed = TRUE)))
  expect_match(grep("^Run on task", out, value = TRUE), "\"cell 7\\nshift B\\033[2J\"",
               fixed = TRUE)
  expect_identical(plot(run)$labels$title, "cell 7\\nshift B\\033[2J (raw)")
  # A long name ran off the plot's right edge.
  title <- plot_title_name(strrep("long name ", 30))
  expect_identical(nchar(title), 50L)
  expect_match(title, "\u2026$")
  expect_identical(plot_title_name("short"), "short")
})
