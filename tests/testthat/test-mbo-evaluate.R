test_that("a good value is returned as is, with its details", {
  out <- call_objective(function(x) structure(42, details = list(n = 3)), c(a = 1))
  expect_equal(out$raw, 42)
  expect_true(is.na(out$error))
  expect_equal(out$details, list(n = 3))
  expect_gte(out$duration, 0)
})

test_that("details the memory can't store are kept as their type, with the evaluation", {
  failing <- function(x) {
    e <- simpleError("controller timeout")
    e$details <- list(handle = new.env(), code = 7L, log = list(sum))
    stop(e)
  }
  expect_warning(out <- call_objective(failing, c(a = 1)),
                 "details\\$handle.*details\\$log\\[\\[1\\]\\]", class = "dcf_warning_details")
  expect_equal(out$details, list(handle = "<environment>", code = 7L, log = list("<builtin>")))
  # Details that are storable are left alone, without a warning.
  expect_silent(out <- call_objective(function(x) structure(1, details = list(t = Sys.time())), c(a = 1)))
  expect_s3_class(out$details$t, "POSIXct")

  # The run goes on, and every evaluation reaches the memory.
  memory <- local_memory()
  run <- suppressWarnings(dcf_optimize(failing, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                                       task = "handles", budget = dcf_budget(3, 1, 1, 0), seed = 1,
                                       memory = memory))
  ev <- dcf_iterations(memory, run_id = run$run_id)
  expect_equal(nrow(ev), 5L)
  expect_identical(dcf_runs(memory)$status, "finished")
})

test_that("every kind of bad value becomes a recorded error", {
  cases <- list(
    function(x) stop("gripper jammed"),
    function(x) NA_real_,
    function(x) NaN,
    function(x) Inf,
    function(x) "high",
    function(x) c(1, 2),
    function(x) NULL
  )
  msgs <- vapply(cases, function(f) call_objective(f, c(a = 1))$error, character(1))
  expect_false(any(is.na(msgs)))
  expect_match(msgs[1], "gripper jammed")
  expect_match(msgs[2], "NA")
  expect_match(msgs[4], "Inf")
  expect_match(msgs[5], "not a number")
  expect_match(msgs[6], "2 values")
  expect_match(msgs[7], "NULL")
  expect_true(all(vapply(cases, function(f) is.na(call_objective(f, c(a = 1))$raw), logical(1))))
})

test_that("failures are imputed by the worst score so far, or a constant", {
  expect_equal(impute_score(dcf_settings(), c(10, NA, 3)), 3)
  expect_equal(impute_score(dcf_settings(), numeric()), 0)
  expect_equal(impute_score(dcf_settings(impute_empty = -5), c(NA_real_)), -5)
  expect_equal(impute_score(dcf_settings(impute = 1), c(10, 20)), 1)
})

test_that("an objective returning TRUE or FALSE fails: a logical is no score", {
  for (value in list(TRUE, FALSE, c(TRUE, FALSE))) {
    out <- call_objective(function(x) value, c(a = 1))
    expect_true(is.na(out$raw))
    expect_match(out$error, "not a number")
  }
  expect_match(call_objective(function(x) NA, c(a = 1))$error, "NA")
})

test_that("a failure before the first success counts as the worst score once a point has scored", {
  # A negated cost: the failure is recorded as impute_empty (0), above every real score.
  recs <- list(
    list(iteration = 1L, raw = NA_real_, score = 0),
    list(iteration = 2L, raw = -101, score = -101),
    list(iteration = 3L, raw = -120, score = -120),
    list(iteration = 4L, raw = NA_real_, score = -120)
  )
  expect_identical(surrogate_scores(recs, dcf_settings()), c(-120, -101, -120, -120))
  expect_identical(surrogate_scores(recs, dcf_settings(impute = -500)), c(0, -101, -120, -120))
  expect_identical(surrogate_scores(recs[1], dcf_settings()), 0)

  failed_first <- local({
    calls <- 0
    function(x) {
      calls <<- calls + 1
      if (calls == 1) stop("cell not ready")
      -100 - sum(x)
    }
  })
  run <- dcf_optimize(failed_first, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                      budget = dcf_budget(init = 3, infill = 2, final = 1, transfer = 0), seed = 1,
                      memory = NULL)
  ev <- as.data.frame(run)
  # The failed point is recorded as it was scored, and the search does not go back to it.
  expect_identical(ev$score[1], 0)
  infill <- unlist(ev[ev$phase == "infill", c("a", "b")][1, ])
  expect_gt(sqrt(sum((infill - unlist(ev[1, c("a", "b")]))^2)), 0.01)
})

test_that("an objective that lost its run or its part stops the run instead of failing", {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  for (class in c("run_busy", "objective_changed")) {
    calls <- 0L
    f <- function(x) {
      calls <<- calls + 1L
      if (calls == 3L) dcf_abort("stop here", class = class)
      sum(x)
    }
    memory <- local_memory()
    expect_error(dcf_optimize(f, space = space, task = class, seed = 1, memory = memory,
                              budget = dcf_budget(init = 4, infill = 1, final = 1)),
                 "stop here", class = paste0("dcf_error_", class))
    runs <- dcf_runs(memory)
    expect_identical(runs$n_evaluations, 2L)
    # A run another process took over is its to mark; a changed part's run stops as failed.
    expect_identical(runs$status, if (class == "run_busy") "running" else "failed")
  }
})
