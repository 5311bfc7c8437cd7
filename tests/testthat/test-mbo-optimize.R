test_that("a full run has 10 initial, 20 infill and 10 final evaluations", {
  run <- full_toy_run()
  ev <- as.data.frame(run)
  expect_s3_class(run, "dcf_run")
  expect_equal(ev$iteration, 1:40)
  expect_equal(ev$phase, rep(c("init", "infill", "final"), c(10, 20, 10)))
  expect_equal(unique(ev$proposal[ev$phase == "infill"]), "infill_eqi")
  expect_true(all(is.na(ev$error)))
  expect_equal(run$final$final_mean, mean(ev$raw[ev$phase == "final"]))
  expect_equal(run$seed, 42L)
})

test_that("the initial design is a Latin hypercube on the unit scale, scaled to real values", {
  ev <- as.data.frame(full_toy_run())
  init <- ev[ev$phase == "init", ]
  space <- grasp_space()
  for (id in space_names(space)) {
    u <- init[[paste0(id, "_unit")]]
    # One point in each of the ten strata of every parameter.
    expect_setequal(floor(u * 10), 0:9)
    expect_equal(init[[id]], space$lower[[id]] + u * (space$upper[[id]] - space$lower[[id]]))
  }
})

test_that("the final point is the model's best prediction over visited points", {
  run <- full_toy_run()
  ev <- as.data.frame(run)
  visited <- ev[ev$phase != "final", paste0(space_names(grasp_space()), "_unit")]
  names(visited) <- space_names(grasp_space())
  pred <- stats::predict(run$model, newdata = visited)$data$response
  best <- which.max(pred)
  expect_equal(unname(run$final$unit), unname(unlist(visited[best, ])))
  expect_equal(run$final$predicted, max(pred))
  final_rows <- ev[ev$phase == "final", paste0(space_names(grasp_space()), "_unit")]
  expect_equal(nrow(unique(final_rows)), 1L)
})

test_that("the same seed gives the same run, another seed another", {
  a <- dcf_optimize(toy_objective(), budget = quick_budget(), seed = 7, memory = NULL)
  b <- dcf_optimize(toy_objective(), budget = quick_budget(), seed = 7, memory = NULL)
  c <- dcf_optimize(toy_objective(), budget = quick_budget(), seed = 8, memory = NULL)
  cols <- setdiff(names(as.data.frame(a)), c("duration", "time"))
  expect_equal(as.data.frame(a)[cols], as.data.frame(b)[cols])
  expect_false(isTRUE(all.equal(as.data.frame(a)[cols], as.data.frame(c)[cols])))
  expect_equal(a$final, b$final)
})

test_that("an unseeded run records the seed that replays it", {
  withr::local_seed(11)
  a <- dcf_optimize(toy_objective(), budget = dcf_budget(init = 10, infill = 1, final = 1),
                    memory = NULL)
  expect_true(is.integer(a$seed))
  b <- dcf_optimize(toy_objective(), budget = dcf_budget(init = 10, infill = 1, final = 1),
                    seed = a$seed, memory = NULL)
  expect_equal(as.data.frame(a)$raw, as.data.frame(b)$raw)
})

test_that("a dcf_objective gives the run its space, task and trials, all recorded", {
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 2), c = c(-1, 1))
  f <- dcf_objective(function(x) sum(x), space, trials = 15, id = "plane")
  run <- dcf_optimize(f, budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 1,
                      memory = memory)
  expect_identical(run$space, space)
  expect_identical(run$task, "plane")
  runs <- dcf_runs(memory)
  expect_identical(runs$trials, 15L)
  expect_identical(runs$objective, "plane")
  expect_identical(memory_run_info(memory, run$run_id)$trials, 15L)
  land <- landscape_objective("hammer_claw")
  run <- dcf_optimize(land, budget = dcf_budget(init = 10, infill = 1, final = 1), seed = 1,
                      memory = memory)
  expect_identical(dcf_runs(memory, task = "landscape:hammer_claw")$trials, 15L)
  # A bare function still works, on the grasp space; it has no trials to record.
  dcf_optimize(function(x) sum(x), task = "bare", budget = quick_budget(), seed = 1,
               memory = memory)
  expect_true(is.na(dcf_runs(memory, task = "bare")$trials))
})

test_that("a grasp task named by default warns of the task dcf 0.1.0 named after its file", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  part <- dcf_objective(function(x) sum(x), space, id = "grasp:part@1a2b3c4d")
  # No old task: nothing to say.
  expect_no_warning(dcf_optimize(part, budget = budget, seed = 1, memory = memory))
  dcf_optimize(function(x) sum(x), space = space, task = "grasp:part", budget = budget,
               seed = 1, memory = memory)
  expect_warning(run <- dcf_optimize(part, budget = budget, seed = 2, memory = memory),
                 "task = \"grasp:part\"", class = "dcf_warning_task_undigested")
  expect_identical(run$task, "grasp:part@1a2b3c4d")
  # A task the user names is theirs to name.
  expect_no_warning(dcf_optimize(part, task = "grasp:part", budget = budget, seed = 3,
                                 memory = memory))
  expect_identical(nrow(dcf_runs(memory, task = "grasp:part")), 2L)
})

test_that("bad input fails with a classed error before any evaluation", {
  obj <- counting_objective()
  expect_error(dcf_optimize("sum"), class = "dcf_error_objective")
  expect_error(dcf_optimize(obj$f, space = list(a = c(0, 1))), class = "dcf_error_space")
  expect_error(dcf_optimize(obj$f, budget = dcf_budget(init = 5, transfer = 1)),
               class = "dcf_error_budget")
  expect_error(dcf_optimize(obj$f, strategy = "magic"), class = "dcf_error_strategy")
  expect_error(dcf_optimize(obj$f, seed = 1.5), class = "dcf_error_seed")
  expect_error(dcf_optimize(obj$f, strategy = "tl", memory = NULL), class = "dcf_error_reference")
  expect_error(dcf_optimize(obj$f, memory = "db.sqlite"), class = "dcf_error_argument")
  expect_equal(obj$calls(), 0)
  expect_snapshot(dcf_optimize(obj$f, strategy = "magic"), error = TRUE)
})

test_that("failed evaluations are recorded, imputed and the run goes on", {
  n <- 0
  flaky <- function(x) {
    n <<- n + 1
    switch(as.character(n), "2" = stop("camera timeout"), "4" = NA, "5" = "oops",
           "12" = c(1, 2), sum(x))
  }
  run <- dcf_optimize(flaky, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                      budget = dcf_budget(init = 6, infill = 6, final = 2), seed = 1,
                      memory = NULL)
  ev <- as.data.frame(run)
  expect_equal(nrow(ev), 14L)
  expect_equal(which(!is.na(ev$error)), c(2L, 4L, 5L, 12L))
  expect_match(ev$error[2], "camera timeout")
  expect_true(all(is.na(ev$raw[c(2, 4, 5, 12)])))
  # Worst score seen so far stands in for each failure.
  expect_equal(ev$score[2], ev$raw[1])
  expect_equal(ev$score[12], min(ev$raw[1:11], na.rm = TRUE))
})

test_that("on_error = 'stop' aborts and keeps the evaluations done", {
  n <- 0
  breaks <- function(x) {
    n <<- n + 1
    if (n == 3) stop("emergency stop") else sum(x)
  }
  err <- expect_error(
    dcf_optimize(breaks, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                 budget = dcf_budget(init = 5, infill = 2, final = 1), seed = 1,
                 memory = NULL, on_error = "stop"),
    class = "dcf_error_evaluation"
  )
  expect_equal(nrow(err$evaluations), 3L)
  expect_match(err$evaluations$error[3], "emergency stop")
  expect_equal(n, 3)
})

test_that("a surrogate that cannot be fitted falls back to recorded random proposals", {
  memory <- local_memory()
  run <- dcf_optimize(function(x) 0, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                      task = "flat", budget = dcf_budget(init = 4, infill = 2, final = 1),
                      seed = 1, memory = memory)
  ev <- as.data.frame(run)
  expect_equal(nrow(ev), 7L)
  expect_equal(ev$proposal[ev$phase == "infill"], c("random_error", "random_error"))
  expect_match(run$notes, "final model failed")
  # A note made at the end of the run reaches the memory too.
  expect_identical(memory_run_info(memory, run$run_id)$notes, run$notes)
  expect_true(is.na(run$final$predicted))
})

test_that("a run prints, summarises and plots", {
  run <- full_toy_run()
  expect_snapshot(print(summary(run)$by_phase[c("phase", "n", "failed")]))
  # Print methods write to stdout, headings included.
  out <- utils::capture.output(print(run), type = "output")
  expect_match(out[[1]], "<dcf_run> task \"toy\"", fixed = TRUE)
  expect_match(paste(out, collapse = " "), "40 evaluations")
  out <- utils::capture.output(print(summary(run)), type = "output")
  expect_match(out[[1]], "duration: the phase's total seconds", fixed = TRUE)
  expect_match(paste(out, collapse = " "), "final point: p1 = ")
  p <- plot(run)
  expect_s3_class(p, "ggplot")
  expect_silent(ggplot2::ggplot_build(p))
})

test_that("parameter names the run's table needs are refused, with or without a memory", {
  for (name in c("score", "phase", "iteration")) {
    space <- do.call(dcf_space, stats::setNames(list(c(0, 1), c(0, 1)), c(name, "b")))
    expect_error(dcf_optimize(function(x) sum(x), space = space, memory = NULL,
                              budget = dcf_budget(init = 3, infill = 0, final = 1, transfer = 0)),
                 class = "dcf_error_names")
  }
  clash <- dcf_space(a = c(0, 1), a_unit = c(0, 1))
  expect_error(dcf_optimize(function(x) sum(x), space = clash, memory = NULL,
                            budget = dcf_budget(init = 3, infill = 0, final = 1, transfer = 0)),
               "a_unit", class = "dcf_error_names")
  # The optimisation path's own columns, before any evaluation.
  calls <- 0
  counted <- function(x) { calls <<- calls + 1; sum(x) }
  for (name in c("dob", "eol", "error.message", "dcf_score")) {
    space <- do.call(dcf_space, stats::setNames(list(c(0, 1), c(0, 1)), c(name, "b")))
    expect_error(dcf_optimize(counted, space = space, memory = NULL,
                              budget = dcf_budget(init = 3, infill = 1, final = 1)),
                 "mlrMBO", class = "dcf_error_names")
  }
  expect_identical(calls, 0)
})

test_that("a parameter named y is optimised like any other", {
  space <- dcf_space(x = c(0, 1), y = c(0, 1))
  run <- dcf_optimize(function(p) -sum((p - 0.3)^2), space = space, memory = local_memory(),
                      budget = dcf_budget(init = 4, infill = 2, final = 1), seed = 1,
                      progress = FALSE)
  expect_identical(nrow(as.data.frame(run)), 7L)
  expect_identical(names(run$final$real), c("x", "y"))
  expect_true(is.finite(run$final$final_mean))
})

test_that("a one-parameter space is optimised and told like any other", {
  seen <- numeric()
  f <- dcf_objective(function(x) { seen <<- c(seen, x[["a"]]); 100 - 100 * (x[["a"]] - 0.3)^2 },
                     dcf_space(a = c(0, 1)))
  budget <- dcf_budget(init = 3, infill = 3, final = 1, transfer = 1)
  memory <- local_memory()
  run <- dcf_optimize(f, task = "one", budget = budget, seed = 1, memory = memory)
  expect_length(seen, 7L)
  expect_true(all(is.finite(seen)))
  expect_identical(as.data.frame(run)$proposal[4:6], rep("infill_eqi", 3))
  expect_lt(abs(run$final$real[["a"]] - 0.3), 0.2)
  for (strategy in c("tl", "auto")) {
    # Most of this space scores above 80: the guard rightly says its check is blind here.
    other <- suppressMessages(suppressWarnings(classes = "dcf_warning_guard_blind",
      dcf_optimize(f, task = paste("one", strategy), strategy = strategy, reference = "one",
                   budget = budget, seed = 2, memory = memory)))
    expect_identical(nrow(as.data.frame(other)), 7L)
  }
  told <- ask_tell_loop("one, told", memory, seed = 1, budget = budget, space = f$space,
                        cell = function(x) f(x))
  expect_identical(told$status, "finished")
})

test_that("runs without final evaluations, or without any score, print and summarise", {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  run <- dcf_optimize(function(x) sum(x), space = space, budget = dcf_budget(3, 1, 0, 0),
                      seed = 1, memory = NULL)
  out <- utils::capture.output(print(run), type = "output")
  expect_match(paste(out, collapse = " "),
               "final performance: none: the run has no final evaluations",
               fixed = TRUE)
  expect_warning(broken <- dcf_optimize(function(x) stop("sensor offline"), space = space,
                                        budget = dcf_budget(3, 1, 1, 0), seed = 1, memory = NULL),
                 "Every evaluation of the run failed", class = "dcf_warning_run_unscored")
  expect_no_warning(out <- utils::capture.output(print(broken), print(summary(broken))))
  expect_match(paste(out, collapse = " "),
               "best observed before the final phase: none: every evaluation before the final phase failed",
               fixed = TRUE)
  expect_true(all(is.na(summary(broken)$by_phase$max)))
})

test_that("a run that scored nothing predicts nothing, whatever failures were imputed as", {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  for (impute in list("worst", -5)) {
    broken <- suppressWarnings(classes = "dcf_warning_run_unscored",
      dcf_optimize(function(x) stop("sensor offline"), space = space, seed = 1, memory = NULL,
                   budget = dcf_budget(4, 2, 1, 0), settings = dcf_settings(impute = impute)))
    # A model of imputed scores alone predicts the imputed score everywhere.
    expect_identical(broken$final$predicted, NA_real_)
    expect_identical(broken$final$final_mean, NA_real_)
    first <- as.data.frame(broken)[1, c("a", "b")]
    expect_equal(broken$final$real, unlist(first))
    expect_match(broken$notes, "no evaluation scored", all = FALSE)
    out <- paste(utils::capture.output(print(broken), print(summary(broken))), collapse = " ")
    expect_match(out, "no prediction: see the notes", fixed = TRUE)
    expect_match(out, "note: no evaluation scored", fixed = TRUE)
  }
})

test_that("a run's best observed score is the search's, not a lucky final repetition", {
  calls <- 0
  # The final evaluation repeats a searched point and scores far above it.
  f <- function(x) { calls <<- calls + 1; if (calls == 4) 1000 else calls }
  run <- dcf_optimize(f, space = dcf_space(a = c(0, 1), b = c(0, 1)), seed = 1, memory = NULL,
                      budget = dcf_budget(3, 0, 1, 0))
  out <- paste(utils::capture.output(print(run)), collapse = " ")
  expect_match(out, "best observed before the final phase: 3", fixed = TRUE)
  expect_identical(summary(run)$best_observed, 3)
})

test_that("a run's plot draws failed evaluations as ticks, not at their imputed score", {
  calls <- 0
  f <- function(x) { calls <<- calls + 1; if (calls %in% c(1, 3)) stop("fault") else 40 + calls }
  run <- dcf_optimize(f, space = dcf_space(a = c(0, 1), b = c(0, 1)), seed = 1, memory = NULL,
                      budget = dcf_budget(5, 0, 1, 0))
  expect_identical(as.data.frame(run)$score[1], 0) # the imputed score of a first failure
  built <- ggplot2::ggplot_build(plot(run))
  points <- built$data[[2]]
  expect_identical(sort(points$x), c(2, 4, 5, 6))
  expect_identical(min(points$y), 42)
  expect_identical(sort(built$data[[3]]$x), c(1, 3))
  expect_match(built$plot$labels$subtitle, "2 failed evaluations, not scored")
  # One scored point has no best-so-far line to draw, and ggplot says nothing of it.
  calls <- 0
  once <- function(x) { calls <<- calls + 1; if (calls == 2) 40 else stop("fault") }
  run <- dcf_optimize(once, space = dcf_space(a = c(0, 1), b = c(0, 1)), seed = 1,
                      memory = NULL, budget = dcf_budget(4, 0, 1, 0))
  expect_silent(built <- ggplot2::ggplot_build(plot(run)))
  expect_identical(nrow(built$data[[1]]), 0L)
})

test_that("a run whose every evaluation failed says so, and transfer leaves it out", {
  memory <- local_memory()
  space <- dcf_space(p = c(0, 1), q = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  expect_warning(run <- dcf_optimize(function(x) stop("the gripper is offline"), space = space,
                                     task = "broken", seed = 1, memory = memory,
                                     budget = budget, progress = FALSE),
                 "gripper is offline", class = "dcf_warning_run_unscored")
  expect_identical(nrow(as.data.frame(run)), 6L)
  expect_identical(nrow(dcf_best_params(memory, "broken")), 0L)
  # A run that scored once is not warned about.
  calls <- 0
  once <- function(x) { calls <<- calls + 1; if (calls == 2) 1 else stop("offline") }
  expect_no_warning(dcf_optimize(once, space = space, task = "once", seed = 1, memory = memory,
                                 budget = budget, progress = FALSE),
                    class = "dcf_warning_run_unscored")
})

test_that("the final point is a measured one, and a flat model defers to the best observed", {
  ids <- c("a", "b")
  rec <- function(a, b, raw) {
    list(unit = c(a = a, b = b), raw = raw, score = if (is.na(raw)) -10 else raw,
         phase = "init")
  }
  search <- list(rec(0.1, 0.1, 1), rec(0.5, 0.5, 3), rec(0.9, 0.9, NA), rec(0.3, 0.7, 2))
  data <- data.frame(a = c(0.1, 0.5, 0.3), b = c(0.1, 0.5, 0.7), y = c(1, 3, 2))
  # A model that predicts every point alike: the best observed point, not a tie's first.
  flat <- mlr::train(mlr::makeLearner("regr.featureless"),
                     mlr::makeRegrTask(data = data, target = "y"))
  checked <- final_point_check(flat, c(a = 0.1, b = 0.1), search, ids)
  expect_identical(checked$proposal, "best_observed")
  expect_equal(checked$unit, c(a = 0.5, b = 0.5))
  # A model's choice that failed when evaluated: the best predicted scored point instead.
  linear <- mlr::train(mlr::makeLearner("regr.lm"), mlr::makeRegrTask(data = data, target = "y"))
  checked <- final_point_check(linear, c(a = 0.9, b = 0.9), search, ids)
  expect_identical(checked$proposal, "best_predicted")
  pred <- stats::predict(linear, newdata = data[ids])$data$response
  expect_equal(checked$unit, unlist(data[which.max(pred), ids]))
  # A measured choice of a model that ranks the points stands.
  expect_null(final_point_check(linear, c(a = 0.5, b = 0.5), search, ids))
  # The check leaves the random state as it was.
  set.seed(1)
  before <- .Random.seed
  final_point_check(linear, c(a = 0.9, b = 0.9), search, ids)
  expect_identical(.Random.seed, before)
})

test_that("the best predicted point stands whatever the scores' unit or offset", {
  space <- dcf_space(a = c(0, 1))
  budget <- dcf_budget(init = 12, infill = 0, final = 1, transfer = 0)
  g <- function(x) 1 - (x[["a"]] - 0.3)^2 + stats::rnorm(1, 0, 0.3)
  final_of <- function(f) {
    run <- dcf_optimize(f, space = space, task = "t", budget = budget, seed = 9, memory = NULL,
                        progress = FALSE)
    list(a = run$final$real[["a"]], proposal = utils::tail(as.data.frame(run)$proposal, 1),
         notes = run$notes)
  }
  plain <- final_of(g)
  expect_identical(plain$proposal, "best_predicted")
  # Scores in nano-units, or around a billion: the same model up to scale, so the same point
  # (it was the best observed, with a note that the model predicted every point alike).
  for (f in list(function(x) 1e-9 * g(x), function(x) 1e9 + g(x))) {
    scaled <- final_of(f)
    expect_identical(scaled$proposal, "best_predicted")
    expect_equal(scaled$a, plain$a, tolerance = 1e-6)
    expect_false(any(grepl("alike", scaled$notes)))
  }
})

test_that("a run prints its scores with the digits their differences need", {
  expect_identical(score_digits(c(30, 73.3, 80)), 4L)
  expect_identical(score_digits(c(1003.74, 1004.21, 1001.2)), 6L)
  # A hundredth of a spread of 111,900 is about 1,000: the hundreds need no digits.
  expect_identical(score_digits(c(-368247, -412000, -300100)), 4L)
  expect_identical(score_digits(c(-368247, -368900, -368100)), 6L)
  expect_identical(score_digits(c(1.2e10, 1.99999e10, 1.5e10)), 4L)
  expect_identical(score_digits(1e10 + c(1.5, 2.7)), 12L)
  expect_identical(score_digits(c(NA, 5)), 4L)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  run <- dcf_optimize(function(x) 1000 + sum(x), space = space, memory = NULL, seed = 1,
                      budget = dcf_budget(init = 3, infill = 1, final = 1))
  out <- paste(utils::capture.output(print(run), print(summary(run))), collapse = "\n")
  best <- max(as.data.frame(run)$raw)
  expect_match(out, format(signif(best, score_digits(as.data.frame(run)$raw))), fixed = TRUE)
})

test_that("an over-long task name is refused before any evaluation", {
  n <- 0
  f <- function(x) {
    n <<- n + 1
    sum(x)
  }
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  expect_error(dcf_optimize(f, space = space, task = strrep("t", 501), memory = NULL),
               class = "dcf_error_argument")
  expect_error(dcf_ask(strrep("t", 501), space = space, memory = local_memory()),
               "at most 500", class = "dcf_error_argument")
  expect_identical(n, 0)
})

test_that("a run's table gives its times in UTC, as the memory's readers do", {
  withr::local_timezone("Asia/Tokyo")
  space <- grasp_space()
  ev <- test_evaluation(1, space)
  frame <- records_frame(list(ev), space)
  expect_identical(attr(frame$time, "tzone"), "UTC")
  expect_identical(as.numeric(frame$time), as.numeric(ev$time))
  memory <- local_memory()
  run <- memory_run_start(memory, test_run_info(space = space))
  memory_record_evaluation(memory, run, ev)
  expect_identical(attr(frame$time, "tzone"), attr(dcf_iterations(memory)$time, "tzone"))
})

test_that("a point's visit counts its earlier evaluations in the run, this one included", {
  # An objective with common random numbers gives the k-th evaluation of a point its k-th
  # heap: a new point is visit 1, compared to 12 digits as values come back from the memory.
  u <- c(a = 0.25, b = 1 / 3)
  other <- list(unit = c(a = 0.5, b = 0.5))
  expect_identical(point_visit(list(), u), 1L)
  expect_identical(point_visit(list(other), u), 1L)
  again <- list(unit = c(a = 0.25, b = 0.3333333333333))
  expect_identical(point_visit(list(other, again, list(unit = u)), u), 3L)
})
