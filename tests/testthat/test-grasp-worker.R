# The simulation's worker process, driven with the test suite's stand-in for pybullet
# (fixtures/standin/dcf_standin.py): everything of grasp_objective() but the physics.

test_that("evaluations run in a worker process that is reused", {
  local_standin_worker()
  f <- grasp_objective(local_box_obj(), trials = 5, seed = 3)
  expect_equal(attr(f, "part")$faces, 12L)
  pid <- the$grasp_worker$pid
  expect_false(identical(pid, Sys.getpid()))
  score <- f(good_grasp_params())
  details <- attr(score, "details")
  expect_equal(nrow(details$trials), 5L)
  expect_equal(as.numeric(score), 100 * mean(details$trials$score))
  expect_named(details$trials, c("trial", "score", "stage", "reason", "x", "y", "z", "angle",
                                 "opening"))
  expect_equal(details$stream, c(seed = 3L, index = 1L))
  expect_equal(details$seed, grasp_heap_seed(3L, 1L))
  f(good_grasp_params())
  expect_equal(the$grasp_worker$pid, pid)
  expect_no_error(jsonlite::toJSON(details, auto_unbox = TRUE, na = "null"))
})

test_that("by default every evaluation is a new heap from the objective's stream", {
  local_standin_worker()
  f <- grasp_objective(local_box_obj(), trials = 15, seed = 11)
  x <- good_grasp_params()
  seeds <- vapply(1:4, function(i) attr(f(x), "details")$seed, integer(1))
  expect_equal(anyDuplicated(seeds), 0L)
  expect_equal(seeds, vapply(1:4, grasp_heap_seed, integer(1), seed = 11L))
  # Fixing the heap: the same seed, the same score.
  a <- f(x, seed = seeds[[2]])
  expect_equal(attr(a, "details")$seed, seeds[[2]])
  g <- grasp_objective(local_box_obj(), trials = 15, seed = 11)
  expect_equal(as.numeric(g(x)), as.numeric(f(x, seed = seeds[[1]])))
})

test_that("common random numbers are an option: new points see the same heaps", {
  local_standin_worker()
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 7, crn = TRUE)
  x <- good_grasp_params()
  other <- replace(x, "p3", 70)
  seeds <- c(attr(f(x), "details")$seed, attr(f(other), "details")$seed,
             attr(f(x), "details")$seed)
  expect_equal(seeds, vapply(c(1L, 1L, 2L), grasp_heap_seed, integer(1), seed = 7L))
  expect_true(attr(f(x), "details")$crn)
})

test_that("heap seeds come from the stream's seed and number only", {
  expect_equal(grasp_heap_seed(5L, 3L), grasp_heap_seed(5L, 3L))
  set.seed(1, kind = "L'Ecuyer-CMRG")
  on.exit(RNGkind("default", "default", "default"), add = TRUE)
  expect_equal(withr::with_seed(99, grasp_heap_seed(5L, 3L)), grasp_heap_seed(5L, 3L))
  heaps <- function(s) vapply(1:50, grasp_heap_seed, integer(1), seed = s)
  expect_length(intersect(heaps(1L), heaps(2L)), 0L)
  expect_length(unique(heaps(1L)), 50L)
})

test_that("a run's heaps follow its seed: rerun the same, another seed new heaps", {
  local_standin_worker()
  f <- grasp_objective(local_box_obj(), trials = 15, seed = 1)
  budget <- dcf_budget(init = 10, infill = 2, final = 2)
  run <- function(seed) {
    memory <- local_memory()
    r <- dcf_optimize(f, space = grasp_space(), task = "grasp box", budget = budget,
                      seed = seed, memory = memory)
    ev <- memory_run_evaluations(memory, r$run_id)
    list(scores = ev$raw,
         heaps = vapply(ev$details, function(d) d$objective$seed, numeric(1)),
         iterations = vapply(ev$details, function(d) d$objective$stream[["index"]], numeric(1)))
  }
  a <- run(21)
  b <- run(21)
  c <- run(22)
  expect_equal(b$scores, a$scores)
  expect_equal(b$heaps, a$heaps)
  expect_equal(a$iterations, 1:14)
  expect_equal(a$heaps, vapply(1:14, grasp_heap_seed, integer(1), seed = 21L))
  expect_length(intersect(a$heaps, c$heaps), 0L)
  expect_false(identical(a$scores, c$scores))
})

test_that("common random numbers in a run: the run counts a point's evaluations", {
  # The k-th evaluation of a point sees heap k of the run's stream: a second run on the same
  # objective, and a run resumed with a new one, see the heaps of an uninterrupted run.
  script <- local_standin_worker()
  obj <- local_box_obj()
  make <- function() grasp_objective(obj, trials = 3, seed = 1, crn = TRUE)
  f <- make()
  budget <- dcf_budget(init = 10, infill = 1, final = 3)
  heaps <- function(memory, run_id) {
    ev <- memory_run_evaluations(memory, run_id)
    list(heaps = vapply(ev$details, function(d) d$objective$seed, numeric(1)),
         index = vapply(ev$details, function(d) d$objective$stream[["index"]], numeric(1)),
         phase = ev$phase)
  }
  first <- local_memory()
  a <- heaps(first, dcf_optimize(f, task = "crn", budget = budget, seed = 11,
                                 memory = first)$run_id)
  # Final evaluations repeat one point: heaps 1 to 3 at least, one more per earlier visit.
  expect_equal(diff(a$index[a$phase == "final"]), c(1, 1))
  expect_true(all(a$index[a$phase == "init"] == 1))
  second <- local_memory()
  b <- heaps(second, dcf_optimize(f, task = "crn", budget = budget, seed = 11,
                                  memory = second)$run_id)
  expect_equal(b, a)
  # Stopped by a failure at its 13th evaluation, then resumed in a new objective.
  writeLines(c(rep("ok", 12), "raise"), script)
  unlink(paste0(script, ".count"))
  third <- local_memory()
  expect_error(dcf_optimize(make(), task = "crn", budget = budget, seed = 11, memory = third,
                            on_error = "stop"),
               class = "dcf_error_evaluation")
  run_id <- dcf_runs(third)$run_id
  suppressMessages(dcf_resume(run_id, make(), memory = third))
  expect_equal(heaps(third, run_id), a)
})

test_that("a crash, a timeout and a Python error are recorded failures; the run goes on", {
  script <- local_standin_worker(c("ok", "ok", "abort", "ok", "raise", "sleep 30", "ok"))
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2, timeout = 3)
  memory <- local_memory()
  run <- dcf_optimize(f, space = grasp_space(), task = "grasp box", seed = 5,
                      budget = dcf_budget(init = 10, infill = 2, final = 2), memory = memory)
  ev <- memory_run_evaluations(memory, run$run_id)
  expect_equal(nrow(ev), 14L)
  expect_equal(dcf_runs(memory)$status, "finished")
  expect_equal(standin_evaluations(script), 14L)
  failure <- vapply(ev$details, function(d) d$objective$failure %||% NA_character_, "")
  expect_equal(failure[3:6], c("crash", NA, "error", "timeout"))
  expect_true(all(is.na(failure[-c(3, 5, 6)])))
  expect_true(all(is.na(ev$raw[c(3, 5, 6)])))
  expect_match(ev$error[[3]], "died \\(signal 6\\)")
  expect_match(ev$error[[5]], "scripted failure")
  expect_match(ev$error[[6]], "longer than 3 s")
  # The failed evaluations are imputed, the others scored.
  expect_true(all(is.finite(ev$score)))
  expect_true(all(is.finite(ev$raw[-c(3, 5, 6)])))
  # The session lives on, with a new worker after the timeout.
  expect_true(the$grasp_worker$session$is_alive())
})

test_that("a failed evaluation called directly is a classed error with details", {
  local_standin_worker("abort")
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2)
  pid <- the$grasp_worker$pid
  err <- expect_error(f(good_grasp_params()), class = "dcf_error_evaluation")
  expect_equal(err$details$failure, "crash")
  expect_equal(err$details$seed, grasp_heap_seed(2L, 1L))
  expect_equal(err$details$stream, c(seed = 2L, index = 1L))
  # The next evaluation starts a new worker.
  expect_true(is.finite(f(good_grasp_params())))
  expect_false(identical(the$grasp_worker$pid, pid))
})

test_that("a worker that dies as the call reaches it is a crash, every time", {
  # callr writes a call in two pieces; a simulation that aborts at once can close the pipe
  # between them (seen on a loaded machine), which must still read as a crash.
  script <- local_standin_worker(rep("abort", 8))
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 3)
  failures <- vapply(1:8, function(i) {
    err <- tryCatch(f(good_grasp_params()), dcf_error_evaluation = function(e) e)
    if (inherits(err, "dcf_error_evaluation")) err$details$failure else "no error"
  }, character(1))
  expect_equal(failures, rep("crash", 8))
  expect_equal(standin_evaluations(script), 8L)
  expect_true(is.finite(f(good_grasp_params())))
})

test_that("meshes are checked in the worker before any evaluation", {
  script <- local_standin_worker()
  bad <- withr::local_tempfile(fileext = ".obj")
  writeLines(c("v 0 0 0", "v 1 0 0", "v 0 1 0"), bad)
  expect_error(grasp_objective(bad), class = "dcf_error_mesh", regexp = "no faces")
  open <- withr::local_tempfile(fileext = ".obj")
  writeLines(c(readLines(local_box_obj())[1:8], "f 1 2 3", "f 1 3 4"), open)
  expect_error(grasp_objective(open), class = "dcf_error_mesh", regexp = "not a closed")
  odd <- withr::local_tempfile(fileext = ".step")
  writeLines("ISO-10303-21;", odd)
  expect_error(grasp_objective(odd), class = "dcf_error_mesh", regexp = "Unknown mesh format")
  expect_equal(standin_evaluations(script), 0L)
})

test_that("a mesh error names the file once, in its header", {
  local_standin_worker()
  open <- withr::local_tempfile(fileext = ".obj")
  writeLines(c(readLines(local_box_obj())[1:8], "f 1 2 3", "f 1 3 4"), open)
  err <- expect_error(grasp_objective(open), class = "dcf_error_mesh")
  message <- cli::ansi_strip(conditionMessage(err))
  expect_equal(lengths(regmatches(message, gregexpr(basename(open), message, fixed = TRUE))),
               1L)
  expect_match(message, "It is not a closed surface: 4 of its 5 edges", fixed = TRUE)
})

test_that("a mesh that crashes the decomposition is a mesh error, and the session lives", {
  local_standin_worker()
  crash <- withr::local_tempfile(fileext = ".obj")
  writeLines(c("# crash-decomposition", readLines(local_box_obj())), crash)
  err <- expect_error(grasp_objective(crash), class = "dcf_error_mesh")
  expect_equal(err$failure, "crash")
  expect_match(conditionMessage(err), "crashed")
  # A good part works right after, in a new worker.
  f <- grasp_objective(local_box_obj(), trials = 2, seed = 1)
  expect_true(is.finite(f(good_grasp_params())))
})

test_that("the worker does not outlive the R process that started it", {
  skip_on_cran()
  local_standin_worker()
  skip_if_not_installed("callr")
  pid <- in_child_with_standin(function(ns) ns$grasp_worker()$pid)
  Sys.sleep(1)
  expect_false(pid %in% ps::ps_pids())
})

test_that("an objective's id names its part's content and scale, not only its file name", {
  local_standin_worker()
  dir <- withr::local_tempdir()
  a <- file.path(dir, "lab-a", "part.obj")
  b <- file.path(dir, "lab-b", "part.obj")
  dir.create(dirname(a))
  dir.create(dirname(b))
  file.copy(local_box_obj(), a)
  file.copy(local_box_obj(sx = 0.05), b)
  id_a <- grasp_objective(a, trials = 3, seed = 1)$id
  expect_match(id_a, "^grasp:part@[0-9a-f]{8}$")
  expect_false(identical(grasp_objective(b, trials = 3, seed = 1)$id, id_a))
  expect_false(identical(grasp_objective(a, trials = 3, seed = 1, scale = 0.9)$id, id_a))
  # The same content under another folder is the same part.
  c <- file.path(dir, "part.obj")
  file.copy(a, c)
  expect_identical(grasp_objective(c, trials = 3, seed = 1)$id, id_a)
})

test_that("a mesh file changed under its objective stops the run, its evaluations kept", {
  script <- local_standin_worker()
  path <- file.path(withr::local_tempdir(), "part.obj")
  file.copy(local_box_obj(), path)
  f <- grasp_objective(path, trials = 3, seed = 2)
  x <- good_grasp_params()
  expect_no_error(f(x))
  # Touched, not changed: the same part.
  Sys.setFileTime(path, Sys.time() + 60)
  expect_no_error(f(x))
  memory <- local_memory()
  budget <- dcf_budget(init = 10, infill = 0, final = 0)
  calls <- 0L
  replace_part <- function(x) {
    calls <<- calls + 1L
    if (calls == 4L) file.copy(local_box_obj(sx = 0.3), path, overwrite = TRUE)
    f(x)
  }
  objective <- dcf_objective(replace_part, grasp_space(), id = f$id)
  expect_error(dcf_optimize(objective, task = "changed part", seed = 5, budget = budget,
                            memory = memory),
               "changed since", class = "dcf_error_objective_changed")
  expect_identical(dcf_runs(memory)$n_evaluations, 3L)
  expect_identical(dcf_runs(memory)$status, "failed")
  expect_identical(standin_evaluations(script), 5L)
  # A new objective on the new part is another task's.
  expect_false(identical(grasp_objective(path, trials = 3, seed = 2)$id, f$id))
  unlink(path)
  expect_error(f(x), "is gone", class = "dcf_error_objective_changed")
})

test_that("a segmentation fault is a crash at once, not a timeout", {
  # R's handler in the worker writes a long traceback to its standard error: a pipe that no
  # one read blocked the worker in write() until the timeout.
  local_standin_worker("segfault")
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2, timeout = 30)
  clock <- proc.time()[["elapsed"]]
  err <- expect_error(f(good_grasp_params()), class = "dcf_error_evaluation")
  expect_lt(proc.time()[["elapsed"]] - clock, 15)
  expect_equal(err$details$failure, "crash")
  expect_match(err$details$message, "died (signal 11)", fixed = TRUE)
})

test_that("what the worker writes to its standard error never blocks it, and is bounded", {
  # A pipe holds some 64 KB: 300 KB in six evaluations blocked the worker.
  script <- local_standin_worker(c(rep("stderr 50000", 6), "stderr 3000000"))
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2, timeout = 10)
  pid <- the$grasp_worker$pid
  scores <- vapply(1:7, function(i) as.numeric(f(good_grasp_params())), numeric(1))
  expect_true(all(is.finite(scores)))
  expect_equal(the$grasp_worker$pid, pid)
  expect_lte(file.size(the$grasp_worker$log), grasp_worker_log_limit)
})

test_that("a crash's message quotes the last lines the worker wrote", {
  local_standin_worker("assert")
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2, timeout = 30)
  err <- expect_error(f(good_grasp_params()), class = "dcf_error_evaluation")
  expect_match(err$details$message,
               "died (signal 6): Assertion `hull.size() > 0' failed in VHACD", fixed = TRUE)
})

# Whether process `pid` runs (a zombie, dead but not yet reaped, does not).
process_running <- function(pid) {
  tryCatch(ps::ps_status(ps::ps_handle(as.integer(pid))) != "zombie", error = function(e) FALSE)
}

# The processes this R process started that are still running.
live_children <- function() {
  pids <- vapply(ps::ps_children(ps::ps_handle()), ps::ps_pid, integer(1))
  pids[vapply(pids, process_running, logical(1))]
}

test_that("a worker that hangs or crashes while it starts is stopped, not waited for", {
  local_standin_worker()
  withr::local_options(dcf.grasp_worker_start_timeout = 2)
  before <- live_children()
  withr::local_envvar(DCF_STANDIN_START = "hang")
  clock <- proc.time()[["elapsed"]]
  err <- expect_error(grasp_objective(local_box_obj()), class = "dcf_error_worker")
  expect_lt(proc.time()[["elapsed"]] - clock, 10)
  expect_match(conditionMessage(err), "did not start within 2 s")
  expect_false(inherits(err, "dcf_error_mesh"))
  Sys.sleep(0.2)
  expect_length(setdiff(live_children(), before), 0L)
  withr::local_envvar(DCF_STANDIN_START = "segfault")
  withr::local_options(dcf.grasp_worker_start_timeout = 30)
  err <- expect_error(grasp_objective(local_box_obj()), class = "dcf_error_worker")
  expect_match(conditionMessage(err), "died (signal 11) while starting", fixed = TRUE)
  expect_length(setdiff(live_children(), before), 0L)
})

# Kills the worker with SIGKILL after `after` seconds, as another process would.
kill_worker_later <- function(after = 1) {
  pid <- grasp_worker()$pid
  processx::process$new("sh", c("-c", sprintf("sleep %s; kill -9 %d", after, pid)))
}

test_that("a worker killed from outside says so, and is not the mesh's fault", {
  local_standin_worker("sleep 30")
  slow <- withr::local_tempfile(fileext = ".obj")
  writeLines(c("# slow-decomposition", readLines(local_box_obj())), slow)
  killer <- kill_worker_later()
  err <- expect_error(grasp_objective(slow), class = "dcf_error_worker")
  expect_false(inherits(err, "dcf_error_mesh"))
  expect_match(conditionMessage(err), "killed (signal 9)", fixed = TRUE)
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2, timeout = 30)
  killer <- kill_worker_later()
  err <- expect_error(f(good_grasp_params()), class = "dcf_error_evaluation")
  expect_equal(err$details$failure, "crash")
  expect_match(err$details$message, "killed (signal 9)", fixed = TRUE)
})

test_that("a busy worker dies with the R process that started it, killed or not", {
  skip_on_cran()
  script <- local_standin_worker("sleep 60")
  pid_file <- withr::local_tempfile()
  r <- in_child_with_standin(function(ns, pid_file) {
    writeLines(as.character(ns$grasp_worker()$pid), pid_file)
    ns$grasp_worker_call("evaluate", list("part.obj", list(p3 = 60)))
  }, list(pid_file = pid_file), background = TRUE)
  on.exit(r$kill(), add = TRUE)
  # Busy: the worker has started its evaluation.
  deadline <- Sys.time() + 60
  while (standin_evaluations(script) < 1L && Sys.time() < deadline && r$is_alive()) {
    Sys.sleep(0.1)
  }
  expect_equal(standin_evaluations(script), 1L)
  pid <- as.integer(readLines(pid_file))
  r$kill()  # SIGKILL: no finaliser, no exit hook runs
  deadline <- Sys.time() + 5
  while (process_running(pid) && Sys.time() < deadline) Sys.sleep(0.1)
  expect_false(process_running(pid))
})

test_that("a failed evaluation of a run's stream says which stream and heap failed", {
  local_standin_worker("raise")
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 2)
  err <- expect_error(f(good_grasp_params(), stream = c(seed = 7, iteration = 3)),
                      class = "dcf_error_evaluation")
  expect_equal(err$details$failure, "error")
  expect_equal(err$details$stream, c(seed = 7L, index = 3L))
  expect_equal(err$details$seed, grasp_heap_seed(7L, 3L))
  expect_false(err$details$crn)
})

test_that("the check of a part is not held to the evaluations' timeout", {
  # The first decomposition of a part can take far longer than an evaluation; a part that
  # is fine must not be refused for it.
  local_standin_worker()
  slow <- withr::local_tempfile(fileext = ".obj")
  writeLines(c("# slow-decomposition 3", readLines(local_box_obj())), slow)
  f <- expect_no_error(grasp_objective(slow, trials = 3, seed = 2, timeout = 1))
  expect_s3_class(f, "dcf_objective")
  expect_equal(grasp_check_timeout(1), 600)
  expect_equal(grasp_check_timeout(NULL), 600)
  expect_equal(grasp_check_timeout(3600), 3600)
})

test_that("a worker that can't import its module says why, braces and all", {
  skip_if_no_python_numpy()
  dir <- withr::local_tempdir()
  writeLines("raise ImportError('needs {libfoo} {stop(1)}')", file.path(dir, "dcf_broken.py"))
  withr::local_options(dcf.grasp_worker_module = c(module = "dcf_broken", path = dir))
  grasp_worker_stop()
  withr::defer(grasp_worker_stop())
  err <- expect_error(grasp_worker_call("evaluate", list()), class = "dcf_error_python")
  expect_match(conditionMessage(err), "needs {libfoo} {stop(1)}", fixed = TRUE)
})
