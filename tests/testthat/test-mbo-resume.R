test_that("a run killed with SIGKILL is resumed without losing or repeating evaluations", {
  skip_on_cran()
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite:///", path)
  worker <- callr::r_bg(slow_run_worker, list(pkg = dcf_source_path(), url = url, seed = 3))
  withr::defer(if (worker$is_alive()) worker$kill())
  recorded <- wait_for_evaluations(url, 8)
  worker$kill() # SIGKILL: no handler runs, the run stays "running"
  worker$wait()

  memory <- dcf_memory(url)
  withr::defer(dcf_memory_close(memory))
  before <- dcf_iterations(memory)
  expect_gte(nrow(before), recorded)
  expect_equal(dcf_runs(memory)$status, "running")
  expect_equal(nrow(resumable_runs(memory)), 1L)

  calls <- 0
  objective <- function(x) {
    calls <<- calls + 1
    sum(x)
  }
  expect_message(run <- dcf_resume(dcf_runs(memory)$run_id, objective, memory = memory),
                 "Resuming run 1")
  after <- dcf_iterations(memory)
  expect_equal(after$iteration, 1:14)
  expect_equal(as.list(table(after$phase))[c("init", "infill", "final")],
               list(init = 6L, infill = 6L, final = 2L))
  # Recorded evaluations are kept as they were, and none was evaluated again.
  expect_equal(after[seq_len(nrow(before)), c("iteration", "a", "b", "c", "score")],
               before[c("iteration", "a", "b", "c", "score")])
  expect_equal(calls, 14 - nrow(before))
  expect_equal(dcf_runs(memory)$status, "finished")
  expect_equal(nrow(as.data.frame(run)), 14L)
})

test_that("a run stopped by an error is resumed from its recorded evaluations", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  n <- 0
  breaks <- function(x) {
    n <<- n + 1
    if (n == 8) stop("power cut") else sum(x)
  }
  space <- dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1))
  budget <- dcf_budget(init = 5, infill = 4, final = 2)
  expect_error(dcf_optimize(breaks, space = space, task = "cut", budget = budget, seed = 2,
                            memory = memory, on_error = "stop"),
               class = "dcf_error_evaluation")
  runs <- dcf_runs(memory)
  expect_equal(runs$status, "failed")
  expect_equal(nrow(dcf_iterations(memory)), 8L)
  run <- dcf_resume(runs$run_id, function(x) sum(x), memory = memory)
  it <- dcf_iterations(memory)
  expect_equal(it$iteration, 1:11)
  expect_equal(it$error[8], "power cut")
  expect_equal(dcf_runs(memory)$status, "finished")
  expect_equal(run$final$final_mean, mean(it$raw[it$phase == "final"]))
  expect_error(dcf_resume(runs$run_id, function(x) sum(x), memory = memory),
               class = "dcf_error_resume")
})

test_that("an interrupted initial design resumes with the same design points", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1))
  budget <- dcf_budget(init = 6, infill = 1, final = 1)
  reference <- dcf_optimize(function(x) sum(x), space = space, task = "ref", budget = budget,
                            seed = 9, memory = NULL)
  n <- 0
  breaks <- function(x) {
    n <<- n + 1
    if (n == 3) stop("stop") else sum(x)
  }
  try(dcf_optimize(breaks, space = space, task = "cut", budget = budget, seed = 9,
                   memory = memory, on_error = "stop"), silent = TRUE)
  run <- dcf_resume(dcf_runs(memory)$run_id, function(x) sum(x), memory = memory)
  init <- as.data.frame(run)[1:6, c("a", "b", "c")]
  expect_equal(init, as.data.frame(reference)[1:6, c("a", "b", "c")])
})

test_that("a run interrupted during its first evaluation is resumed as itself", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  stops <- function(x) rlang::interrupt()
  tryCatch(dcf_optimize(stops, space = space, task = "first", budget = budget, seed = 4,
                        memory = memory),
           interrupt = function(e) NULL)
  expect_identical(dcf_runs(memory)$status, "interrupted")
  expect_identical(nrow(dcf_iterations(memory)), 0L)
  run <- dcf_resume(1, function(x) sum(x), memory = memory)
  expect_identical(run$run_id, 1L)
  runs <- dcf_runs(memory)
  expect_identical(runs$run_id, 1L)
  expect_identical(runs$status, "finished")
  expect_identical(dcf_iterations(memory)$iteration, 1:6)
})

test_that("a run of a live process is refused; with force, its owner stops and keeps away", {
  withr::local_options(dcf.verbose = FALSE)
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  memory <- local_memory(url)
  other <- local_memory(url) # another process's view of the memory
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  n <- 0
  seized <- NULL
  taken <- function(x) {
    n <<- n + 1
    if (n == 3) {
      # While this run is alive, a resume elsewhere is refused, naming the owner...
      seized <<- tryCatch(dcf_resume(1, function(x) 0, memory = other),
                          dcf_error_run_busy = function(e) e)
      # ... unless forced: this process has lost the run.
      memory_run_claim(other, 1, force = TRUE)
    }
    sum(x)
  }
  err <- expect_error(dcf_optimize(taken, space = space, task = "seized",
                                   budget = dcf_budget(init = 5, infill = 1, final = 1),
                                   seed = 1, memory = memory),
                      class = "dcf_error_run_busy")
  # The loser's error names the function the user called, not the loop's own closures.
  expect_identical(rlang::call_name(err$call), "dcf_optimize")
  expect_s3_class(seized, "dcf_error_run_busy")
  expect_match(conditionMessage(seized), paste("pid", Sys.getpid()))
  expect_match(conditionMessage(seized), "stale_after = 600 s, it can be resumed in about 600 s")
  expect_identical(seized$owner$pid, Sys.getpid())
  # The loser wrote nothing more and left the status to the new owner.
  expect_identical(dcf_runs(memory)$status, "running")
  expect_identical(dcf_iterations(memory)$iteration, 1:2)
  run <- dcf_resume(1, function(x) sum(x), memory = other, force = TRUE)
  expect_identical(dcf_runs(memory)$status, "finished")
  expect_identical(dcf_iterations(memory)$iteration, 1:7)
})

test_that("a process writing to a run without checking its owner makes its new owner stop", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  n <- 0
  # A dcf of before run ownership, whose run this one took over, records iteration 3 first.
  old_writer <- function(x) {
    n <<- n + 1
    if (n == 3) {
      ev <- list(iteration = 3L, phase = "init", unit = c(a = 0.5, b = 0.5),
                 real = c(a = 0.5, b = 0.5), score = 1, raw = 1, time = Sys.time())
      row <- memory_evaluation_row(ev, space, NULL)
      memory_insert_evaluation(memory, 1L, row)
    }
    sum(x)
  }
  err <- expect_error(dcf_optimize(old_writer, space = space, task = "shared", seed = 1,
                                   budget = dcf_budget(init = 4, infill = 1, final = 1),
                                   memory = memory),
                      "Another process wrote iteration 3", class = "dcf_error_run_busy")
  # The status is the other writer's to set; the evaluations are both processes' own.
  expect_identical(dcf_runs(memory)$status, "running")
  expect_identical(dcf_iterations(memory)$iteration, 1:3)
})

test_that("a run recorded with one objective is not resumed with another", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  n <- 0
  breaks <- function(x) {
    n <<- n + 1
    if (n == 2) stop("cut") else sum(x)
  }
  try(dcf_optimize(breaks, space = space, task = "id", budget = budget, seed = 1,
                   memory = memory, on_error = "stop", objective_id = "robot arm v2"),
      silent = TRUE)
  expect_identical(memory_run_info(memory, 1)$objective, "robot arm v2")
  other <- dcf_objective(function(x) 0, space, id = "toy")
  expect_error(dcf_resume(1, other, memory = memory), class = "dcf_error_objective_mismatch")
  expect_error(dcf_resume(1, function(x) 0, memory = memory, objective_id = "toy"),
               class = "dcf_error_objective")
  expect_identical(dcf_runs(memory)$status, "failed")
  # The same id, or an objective that says nothing, continues it.
  run <- dcf_resume(1, function(x) sum(x), memory = memory, objective_id = "robot arm v2")
  expect_identical(dcf_runs(memory)$status, "finished")
  expect_identical(memory_run_info(memory, 1)$objective, "robot arm v2")
  # By default a run records the objective's expression.
  dcf_optimize(function(x) sum(x), space = space, task = "id2", budget = budget, seed = 1,
               memory = memory)
  expect_identical(memory_run_info(memory, 2)$objective, "function(x) sum(x)")
})

test_that("a grasp run of dcf 0.1.0, whose id had no digest, resumes on its part with a warning", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  cut <- function(x) stop("cut")
  try(dcf_optimize(cut, space = space, task = "grasp:part", budget = budget, seed = 1,
                   memory = memory, on_error = "stop", objective_id = "grasp:part"),
      silent = TRUE)
  upgraded <- dcf_objective(function(x) sum(x), space, id = "grasp:part@1a2b3c4d")
  expect_warning(dcf_resume(1, upgraded, memory = memory), "grasp:part@1a2b3c4d",
                 class = "dcf_warning_objective_unchecked")
  expect_identical(dcf_runs(memory)$status, "finished")
  # Another part, or a digested id against another digested one, is still another objective.
  try(dcf_optimize(cut, space = space, task = "grasp:part", budget = budget, seed = 1,
                   memory = memory, on_error = "stop", objective_id = "grasp:part@1a2b3c4d"),
      silent = TRUE)
  try(dcf_optimize(cut, space = space, task = "grasp:part", budget = budget, seed = 1,
                   memory = memory, on_error = "stop", objective_id = "grasp:part"),
      silent = TRUE)
  changed <- dcf_objective(function(x) sum(x), space, id = "grasp:part@99999999")
  expect_error(dcf_resume(2, changed, memory = memory), class = "dcf_error_objective_mismatch")
  other <- dcf_objective(function(x) sum(x), space, id = "grasp:gear@1a2b3c4d")
  expect_error(dcf_resume(3, other, memory = memory), class = "dcf_error_objective_mismatch")
  # Only grasp ids gained a digest: a user's own id with a suffix is another objective.
  try(dcf_optimize(cut, space = space, task = "cell", budget = budget, seed = 1,
                   memory = memory, on_error = "stop", objective_id = "controller"),
      silent = TRUE)
  versioned <- dcf_objective(function(x) sum(x), space, id = "controller@1a2b3c4d")
  expect_error(dcf_resume(4, versioned, memory = memory), class = "dcf_error_objective_mismatch")
})

test_that("two processes resuming one live run: one finishes it, the other is refused", {
  skip_on_cran()
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite://", path)
  start <- withr::local_tempfile()
  ready <- withr::local_tempfile()
  # A second process that will want the run, loaded before the run starts so that the
  # owner cannot finish while it loads.
  rival <- callr::r_bg(resume_worker, list(pkg = dcf_source_path(), url = url, run_id = 1L,
                                           start_file = start, ready_file = ready))
  withr::defer(if (rival$is_alive()) rival$kill())
  wait_for_files(ready)
  owner <- callr::r_bg(slow_run_worker, list(pkg = dcf_source_path(), url = url, seed = 3))
  withr::defer(if (owner$is_alive()) owner$kill())
  wait_for_evaluations(url, 3)
  # The run is live: its owner is evaluating. The rival asks for it now.
  file.create(start)
  rival$wait(120000)
  owner$wait(120000)
  expect_identical(rival$get_result(), "dcf_error_run_busy")
  expect_identical(owner$get_result(), "done")
  memory <- local_memory(url)
  expect_identical(dcf_runs(memory)$status, "finished")
  it <- dcf_iterations(memory)
  expect_identical(it$iteration, 1:14)
  expect_equal(it$score, it$a + it$b + it$c)

  # Once its owner is gone (SIGKILL), two resuming processes race: exactly one takes it.
  again <- callr::r_bg(slow_run_worker, list(pkg = dcf_source_path(), url = url, seed = 4))
  withr::defer(if (again$is_alive()) again$kill())
  wait_for_evaluations(url, 14 + 4)
  again$kill()
  again$wait()
  start2 <- withr::local_tempfile()
  ready2 <- c(withr::local_tempfile(), withr::local_tempfile())
  rivals <- lapply(1:2, function(k) {
    callr::r_bg(resume_worker, list(pkg = dcf_source_path(), url = url, run_id = 2L,
                                    start_file = start2, ready_file = ready2[[k]]))
  })
  withr::defer(for (r in rivals) if (r$is_alive()) r$kill())
  wait_for_files(ready2)
  file.create(start2)
  for (r in rivals) r$wait(120000)
  ends <- vapply(rivals, function(r) r$get_result(), character(1))
  expect_setequal(ends, c("finished", "dcf_error_run_busy"))
  expect_identical(dcf_runs(memory)$status, c("finished", "finished"))
  it2 <- dcf_iterations(memory, run_id = 2)
  expect_identical(it2$iteration, 1:14)
  expect_equal(it2$score, it2$a + it2$b + it2$c)
})

test_that("an ask/tell run is not resumed: its pending point waits for the cell's tell", {
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 2, memory = memory)
  # As after the asking process ended: no owner is alive, so only the proposals keep it.
  expect_error(dcf_resume(p$run_id, ask_cell, memory = memory, stale_after = 0, force = TRUE),
               "driven by ask/tell", class = "dcf_error_resume")
  expect_identical(dcf_tell(p, score = ask_cell(p$parameters), memory = memory)$evaluations, 1L)
})

# A Ctrl-C reaches R between any two of its steps; these put one at the steps that write to
# the memory. The run must be marked interrupted, and the session's own resume take it at once.
interrupt_at <- function(name, when) {
  original <- get(name, envir = environment(memory_run_start))
  function(...) {
    if (when(...)) rlang::interrupt()
    original(...)
  }
}

run_interrupted <- function(memory, task) {
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  tryCatch(dcf_optimize(function(x) sum(x), space = space, task = task, seed = 3,
                        budget = dcf_budget(init = 4, infill = 1, final = 1), memory = memory),
           interrupt = function(e) "interrupted")
}

expect_resumes_at_once <- function(memory, task, evaluations = NULL) {
  run <- dcf_runs(memory, task = task)
  expect_identical(run$status, "interrupted")
  if (!is.null(evaluations)) expect_identical(run$n_evaluations, evaluations)
  resumed <- dcf_resume(run$run_id, function(x) sum(x), memory = memory)
  expect_identical(dcf_runs(memory, task = task)$status, "finished")
  expect_identical(dcf_iterations(memory, run_id = run$run_id)$iteration, 1:6)
}

test_memory("a Ctrl-C while an evaluation is written leaves the run interrupted, resumable at once", {
  withr::local_options(dcf.verbose = FALSE)
  local({
    local_package_binding("memory_insert_evaluation", interrupt_at(
      "memory_insert_evaluation", function(memory, run_id, row) row$iteration == 3L))
    expect_identical(run_interrupted(memory, "write"), "interrupted")
  })
  expect_resumes_at_once(memory, "write", 2L)
})

test_memory("a Ctrl-C as a transaction begins leaves neither it nor the run open", {
  withr::local_options(dcf.verbose = FALSE)
  dialect <- memory_dialect(memory)
  begins <- 0
  interrupted <- dialect
  interrupted$begin <- function(con) {
    dialect$begin(con)
    begins <<- begins + 1
    if (begins == 4) rlang::interrupt()
  }
  local({
    local_package_binding("memory_dialect", function(x) interrupted)
    expect_identical(run_interrupted(memory, "begin"), "interrupted")
  })
  expect_false(isTRUE(memory$transaction))
  expect_resumes_at_once(memory, "begin")
})

test_memory("a Ctrl-C while the run's end is written leaves it interrupted, resumable at once", {
  withr::local_options(dcf.verbose = FALSE)
  local({
    local_package_binding("memory_run_finish", interrupt_at("memory_run_finish",
                                                            function(...) TRUE))
    expect_identical(run_interrupted(memory, "end"), "interrupted")
  })
  expect_resumes_at_once(memory, "end", 6L)
})

test_that("a resumed run continues as if it had not stopped, on a space of real units", {
  # The stored points come back on the normalised scale: a resume that took the real values
  # for it would fit its surrogate on points outside [0, 1] and propose others.
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(10, 20), b = c(-5, 5), c = c(100, 400))
  bowl <- function(x) -((x[["a"]] - 13)^2 + (x[["b"]] - 1)^2 + ((x[["c"]] - 250) / 30)^2)
  failing_at <- function(k) {
    n <- 0
    function(x) {
      n <<- n + 1
      if (n == k) stop("power cut") else bowl(x)
    }
  }
  budget <- dcf_budget(init = 5, infill = 4, final = 2)
  # The same failure, once stopping the run and once imputed: the evaluations after it
  # must be the same.
  expect_error(dcf_optimize(failing_at(7), space = space, task = "cut", budget = budget,
                            seed = 2, memory = memory, on_error = "stop"),
               class = "dcf_error_evaluation")
  stopped <- dcf_runs(memory, task = "cut")$run_id
  resumed <- dcf_resume(stopped, bowl, memory = memory)
  straight <- dcf_optimize(failing_at(7), space = space, task = "straight", budget = budget,
                           seed = 2, memory = memory, on_error = "impute")
  units <- paste0(c("a", "b", "c"), "_unit")
  expect_equal(as.data.frame(resumed)[units], as.data.frame(straight)[units], tolerance = 1e-10)
  expect_true(all(as.matrix(as.data.frame(resumed)[units]) >= 0 &
                    as.matrix(as.data.frame(resumed)[units]) <= 1))
})
