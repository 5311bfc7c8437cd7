test_that("a heartbeat that can't reach the memory leaves the evaluation good", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  admin <- local_memory(url)
  outage <- local_postgres_outage(memory, admin)
  withr::local_options(dcf.heartbeat_every = 0, dcf.memory.reconnect = 1L, dcf.verbose = FALSE)
  n <- 0
  beats <- logical()
  slow <- function(x) {
    n <<- n + 1
    if (n == 3) {
      # The server goes away during a long evaluation, and is back before it ends.
      outage$cut()
      beats <<- c(beats, dcf_heartbeat())
      outage$restore()
    }
    beats <<- c(beats, dcf_heartbeat())
    sum(x)
  }
  run <- dcf_optimize(slow, space = dcf_space(a = c(0, 1), b = c(0, 1)), task = "beat",
                      budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 1,
                      memory = memory)
  expect_false(beats[[3]])
  expect_true(all(beats[-3]))
  ev <- dcf_iterations(admin, run_id = run$run_id)
  expect_identical(ev$iteration, 1:6)
  expect_true(all(is.na(ev$error)))
  expect_identical(dcf_runs(admin)$status, "finished")
})

test_that("the end of a run is held while the memory is locked, and written once it is free", {
  withr::local_options(dcf.memory.busy_timeout = 200L)
  path <- file.path(withr::local_tempdir(), "memory.sqlite")
  memory <- local_memory(paste0("sqlite://", path))
  run <- memory_run_start(memory, test_run_info())
  memory_record_evaluation(memory, run, test_evaluation(1))
  best <- test_evaluation(2)
  ctx <- list(memory = memory, run_id = run, plan = list(notes = "noted"))
  locker <- local_sqlite_lock(path, 3)
  expect_message(expect_message(
    record_run_finish(ctx, list(unit = best$unit, real = best$real, predicted = 1,
                                final_mean = 2)),
    "the end of run 1 is held"), "memory is back")
  info <- memory_run_info(memory, run)
  expect_identical(info$status, "finished")
  expect_identical(info$result$final_mean, 2)
  expect_identical(info$notes, "noted")
})

test_that("a SQLite memory deleted under a run stops it, its evaluations saved beside the path", {
  skip_if_not(dir.exists("/proc/self/fd"), "no /proc here")
  withr::local_options(dcf.verbose = FALSE)
  dir <- withr::local_tempdir()
  path <- file.path(dir, "memory.sqlite")
  memory <- local_memory(paste0("sqlite://", path))
  calls <- 0
  f <- function(x) {
    calls <<- calls + 1
    if (calls == 3) unlink(path)
    sum(x)
  }
  expect_error(dcf_optimize(f, space = dcf_space(a = c(0, 1), b = c(0, 1)), task = "t",
                            memory = memory, seed = 1,
                            budget = dcf_budget(init = 4, infill = 1, final = 1)),
               "deleted or replaced", class = "dcf_error_memory_moved")
  expect_identical(calls, 3)
  saved <- list.files(dir, pattern = "^memory[.]saved-.*[.]sqlite$", full.names = TRUE)
  expect_length(saved, 1L)
  copy <- local_memory(paste0("sqlite://", saved))
  expect_identical(dcf_runs(copy)$n_evaluations, 3L)
  run <- dcf_resume(1, f, memory = copy, force = TRUE)
  expect_identical(dcf_runs(copy)$n_evaluations, 6L)
  expect_identical(dcf_runs(copy)$status, "finished")
  # A memory whose file stays is not touched.
  kept <- local_memory(paste0("sqlite://", file.path(dir, "kept.sqlite")))
  expect_true(memory_check_file_attached(kept))
})

test_that("a run whose task another process forgets while it runs stops saying so, once", {
  withr::local_options(dcf.verbose = FALSE)
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite://", path)
  memory <- local_memory(url)
  other <- local_memory(url)
  objective <- function(x, stream) {
    if (stream[["iteration"]] == 3L) dcf_forget(other, "forgotten", force = TRUE)
    sum(x)
  }
  warnings <- character()
  err <- withCallingHandlers(
    expect_error(dcf_optimize(objective, space = dcf_space(a = c(0, 1), b = c(0, 1)),
                              task = "forgotten", seed = 1, memory = memory, progress = FALSE,
                              budget = dcf_budget(init = 4, infill = 1, final = 1)),
                 class = "dcf_error_memory"),
    warning = function(w) {
      warnings <<- c(warnings, conditionMessage(w))
      invokeRestart("muffleWarning")
    })
  expect_match(conditionMessage(err), "no longer in the memory: another process forgot its task")
  expect_match(conditionMessage(err), "nothing to resume")
  expect_false(any(grepl("Could not mark run", warnings)))
  expect_identical(nrow(dcf_runs(memory)), 0L)
})

test_that("a memory failure no wait mends is raised at once, held for by nothing", {
  setup <- function() {
    dcf_abort("password authentication failed", class = "memory_setup", call = NULL)
  }
  tries <- 0
  err <- expect_error(with_memory_hold(function() { tries <<- tries + 1; setup() },
                                       done = function() FALSE, what = "evaluation 3 of run 1",
                                       then = "resume it.", hold = 60),
                      "refuses it, and waiting won't change that", class = "dcf_error_memory_setup")
  expect_identical(tries, 1)
  expect_s3_class(err$parent, "dcf_error_memory_setup")
  expect_identical(cli_exit_status(err), 2L)
  # An idempotent read is not tried again on it either, and is on a failure that may pass.
  withr::local_options(dcf.memory.retries = 2L)
  tries <- 0
  expect_error(with_memory_retry(function() { tries <<- tries + 1; setup() }),
               class = "dcf_error_memory_setup")
  expect_identical(tries, 1)
  tries <- 0
  lost <- function() dcf_abort("server closed the connection", class = "memory_connect", call = NULL)
  expect_error(with_memory_retry(function() { tries <<- tries + 1; lost() }),
               class = "dcf_error_memory_connect")
  expect_identical(tries, 3)
})
