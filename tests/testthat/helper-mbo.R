# Shared fixtures for the optimisation tests. Runs are cached per session:
# a full 10 + 20 + 10 run costs about a minute, so the tests that look at one
# share it.

quick_budget <- function() dcf_budget(init = 10, infill = 2, final = 2)

full_toy_run <- local({
  cached <- NULL
  function() {
    if (is.null(cached)) {
      cached <<- dcf_optimize(toy_objective(), seed = 42, memory = NULL, progress = FALSE)
    }
    cached
  }
})

# An objective that counts its calls, to check that bad input costs none.
counting_objective <- function() {
  calls <- 0
  f <- function(x) {
    calls <<- calls + 1
    sum(x)
  }
  list(f = f, calls = function() calls)
}

# A worker process (callr::r_bg) that runs a slow optimisation recorded in the
# memory at `url`, loading dcf as the tests did (see dcf_source_path()).
slow_run_worker <- function(pkg, url, seed) {
  if (nzchar(pkg)) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  slow <- function(x) {
    Sys.sleep(0.2)
    sum(x)
  }
  dcf::dcf_optimize(slow, space = dcf::dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1)),
                    task = "slow", budget = dcf::dcf_budget(init = 6, infill = 6, final = 2),
                    seed = seed, memory = dcf::dcf_memory(url), progress = FALSE)
  "done"
}

wait_for_evaluations <- function(url, n, timeout = 120) {
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  deadline <- Sys.time() + timeout
  repeat {
    it <- tryCatch(dcf_iterations(memory), error = function(e) NULL)
    if (!is.null(it) && nrow(it) >= n) return(nrow(it))
    if (Sys.time() > deadline) stop("the worker recorded no evaluations in time")
    Sys.sleep(0.1)
  }
}


# Resumes run `run_id` of the SQLite file or server at `url` with a slow objective, and
# tells how it ended: "finished", or the class of its dcf error.
resume_worker <- function(pkg, url, run_id, start_file, ready_file = NULL) {
  if (nzchar(pkg)) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  # Loading takes seconds on a busy machine: the test waits for this before its run can end.
  if (!is.null(ready_file)) file.create(ready_file)
  while (!file.exists(start_file)) Sys.sleep(0.01)
  slow <- function(x) {
    Sys.sleep(0.2)
    sum(x)
  }
  memory <- dcf::dcf_memory(url)
  tryCatch({
    run <- dcf::dcf_resume(run_id, slow, memory = memory, progress = FALSE)
    "finished"
  }, dcf_error = function(e) class(e)[[1]])
}

# The tiny protocol of test-experiment-run.R, run by a worker process on a shared memory;
# returns the runs table it ends with.
experiment_worker <- function(pkg, url, start_file) {
  if (nzchar(pkg)) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  options(dcf.verbose = FALSE, dcf.experiment.poll = 0.5)
  memory <- dcf::dcf_memory(url)
  while (!file.exists(start_file)) Sys.sleep(0.01)
  ex <- dcf::dcf_experiment(
    targets = "hammer_slim", references = c(hammer_slim = "hammer_claw"),
    conditions = c("raw", "ml+tl"), runs = 1, reference_runs = 2,
    budget = dcf::dcf_budget(init = 10, infill = 1, final = 1), memory = memory, seed = 1,
    name = "tiny"
  )
  ex$runs
}

# Waits until every file exists (worker processes signal with files), at most `timeout` s.
wait_for_files <- function(files, timeout = 120) {
  deadline <- Sys.time() + timeout
  while (!all(file.exists(files))) {
    if (Sys.time() > deadline) stop("the worker processes did not get ready in time")
    Sys.sleep(0.05)
  }
}
