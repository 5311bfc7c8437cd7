test_that("a run driven by ask/tell is the run dcf_optimize() makes with the same seed", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  run <- dcf_optimize(ask_cell, space = ask_space(), task = "by optimize",
                      budget = ask_budget(), seed = 11, memory = memory)
  status <- ask_tell_loop("by ask", memory, seed = 11)
  expect_equal(status$status, "finished")
  expect_equal(status$evaluations, 9L)
  a <- run_rows(memory, run$run_id)
  b <- run_rows(memory, status$run_id)
  expect_identical(a[c("iteration", "phase", "a", "b", "c", "score", "raw")],
                   b[c("iteration", "phase", "a", "b", "c", "score", "raw")])
  runs <- dcf_runs(memory)
  same <- c("strategy", "status", "seed", "budget_init", "budget_infill", "budget_final",
            "n_evaluations", "predicted", "final_mean")
  expect_identical(runs[1, same], runs[2, same], ignore_attr = TRUE)
  expect_identical(memory_run_info(memory, 2)$result, memory_run_info(memory, 1)$result)
  expect_identical(memory_run_info(memory, 2)$settings, memory_run_info(memory, 1)$settings)
  # The proposal details (how each infill point came) are recorded alike.
  ev_a <- memory_run_evaluations(memory, 1)$details
  ev_b <- memory_run_evaluations(memory, 2)$details
  keys <- c("proposal", "criterion", "predicted", "predicted_se")
  expect_identical(lapply(ev_a, `[`, keys), lapply(ev_b, `[`, keys))
})

test_that("an ask/tell run records its objective and trials as dcf_optimize() does", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  cell <- dcf_objective(ask_cell, ask_space(), trials = 15, id = "cell v1")
  dcf_optimize(cell, task = "by optimize", budget = ask_budget(), seed = 3, memory = memory)
  ask_tell_loop("by ask", memory, seed = 3, objective_id = "cell v1", trials = 15)
  runs <- dcf_runs(memory)
  expect_identical(runs$objective, c("cell v1", "cell v1"))
  expect_identical(runs$trials, c(15L, 15L))
  # Unknown when not told: NA, as for a bare function under dcf_optimize().
  p <- dcf_ask("untold", space = ask_space(), budget = ask_budget(), seed = 3, memory = memory)
  expect_identical(memory_run_info(memory, p$run_id)$trials, NA_integer_)
  expect_null(memory_run_info(memory, p$run_id)$objective)
  expect_error(dcf_ask("untold", objective_id = "cell v1", memory = memory),
               class = "dcf_error_argument")
  expect_error(dcf_ask("untold", trials = 15, memory = memory), class = "dcf_error_argument")
  expect_error(dcf_ask("new", trials = 0, memory = memory), class = "dcf_error_argument")
  expect_error(dcf_ask("new", trials = NaN, memory = memory), "`trials`", class = "dcf_error_argument")
  expect_error(dcf_ask("new", objective_id = 1, memory = memory), class = "dcf_error_argument")
  expect_equal(nrow(dcf_runs(memory)), 3L)
})

test_that("asking again before telling gives the same pending point", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  p1 <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 2, memory = memory)
  p2 <- dcf_ask("cell", memory = memory)
  expect_s3_class(p1, "dcf_proposal")
  expect_identical(p2[c("run_id", "iteration", "phase", "parameters")],
                   p1[c("run_id", "iteration", "phase", "parameters")])
  expect_equal(nrow(dcf_runs(memory)), 1L)
  expect_equal(p1$phase, "init")
  expect_true(is.na(p1$predicted))
  expect_output(print(p1), "iteration 1")
})

test_that("telling an unknown, told or wrong-phase iteration is classed and changes nothing", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 3, memory = memory)
  snapshot <- function() {
    list(DBI::dbReadTable(memory$con, "evaluations"), DBI::dbReadTable(memory$con, "proposals"),
         DBI::dbReadTable(memory$con, "runs")[c("status", "error")])
  }
  before <- snapshot()
  expect_error(dcf_tell(p$run_id, iteration = 5, score = 1, memory = memory),
               class = "dcf_error_proposal_unknown")
  expect_error(dcf_tell(p$run_id, iteration = 1, score = 1, phase = "infill", memory = memory),
               "a point of phase \"init\", not \"infill\"", class = "dcf_error_proposal_phase")
  # A phase that no point has is a typo, not a disagreement with the memory.
  expect_error(dcf_tell(p$run_id, iteration = 1, score = 1, phase = "bogus", memory = memory),
               "must be one of", class = "dcf_error_argument")
  expect_error(dcf_tell(99, iteration = 1, score = 1, memory = memory), class = "dcf_error_memory")
  expect_error(dcf_tell(p, score = NA, memory = memory), class = "dcf_error_argument")
  expect_error(dcf_tell(p, score = "73", memory = memory), class = "dcf_error_argument")
  expect_error(dcf_tell(p, iteration = 2, score = 1, memory = memory),
               class = "dcf_error_argument")
  # With a proposal too, an iteration is a whole number: TRUE or 1.9 is no iteration 1,
  # and a function or a string is refused as the argument it is, with no coercion warning.
  for (iteration in list(TRUE, 1.9, factor("1"), "1", function() 1, Inf)) {
    expect_no_warning(expect_error(dcf_tell(p, iteration = iteration, score = 1, memory = memory),
                                   "iteration", class = "dcf_error_argument"))
    expect_error(dcf_abandon(p, iteration = iteration, reason = "jam", memory = memory),
                 "iteration", class = "dcf_error_argument")
  }
  stale <- p
  stale$parameters[] <- 0.5
  stale$unit[] <- 0.5
  expect_error(dcf_tell(stale, score = 1, memory = memory), class = "dcf_error_proposal_unknown")
  expect_identical(snapshot(), before)

  dcf_tell(p, score = 40, details = list(note = "fine"), memory = memory)
  after_tell <- snapshot()
  expect_error(dcf_tell(p, score = 41, memory = memory), class = "dcf_error_proposal_told")
  expect_error(dcf_abandon(p, reason = "late", memory = memory), class = "dcf_error_proposal_told")
  expect_identical(snapshot(), after_tell)
  ev <- memory_run_evaluations(memory, p$run_id)
  expect_equal(ev$raw, 40)
  expect_equal(ev$details[[1]]$objective, list(note = "fine"))
})

test_that("an abandoned point is a failed evaluation, scored as dcf_optimize() scores one", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  ask <- function() dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 4,
                            memory = memory)
  dcf_tell(ask(), score = 30, memory = memory)
  dcf_tell(ask(), score = 20, memory = memory)
  p <- ask()
  status <- dcf_abandon(p, reason = "gripper jammed", memory = memory)
  ev <- dcf_iterations(memory)
  expect_equal(ev$error[3], "gripper jammed")
  expect_true(is.na(ev$raw[3]))
  expect_equal(ev$score[3], 20) # the worst score so far
  expect_equal(status$failed, 1L)
  expect_equal(ask()$iteration, 4L)
})

test_that("an open run is continued only with the arguments it was started with", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 5, memory = memory)
  expect_error(dcf_ask("cell", seed = 6, memory = memory), class = "dcf_error_argument")
  expect_error(dcf_ask("cell", strategy = "tl", memory = memory), class = "dcf_error_argument")
  expect_error(dcf_ask("cell", space = ask_space(), budget = dcf_budget(init = 5), memory = memory),
               class = "dcf_error_argument")
  expect_equal(dcf_ask("cell", space = ask_space(), seed = 5, memory = memory)$run_id, p$run_id)
  # The run's own budget is its budget, without the space: it is checked against the run's
  # 3 parameters, not the default grasp space's 9.
  expect_equal(dcf_ask("cell", budget = ask_budget(), memory = memory)$run_id, p$run_id)
  # The run's settings continue it, other settings do not.
  expect_equal(dcf_ask("cell", settings = dcf_settings(), memory = memory)$run_id, p$run_id)
  expect_error(dcf_ask("cell", settings = dcf_settings(eqi_beta = 0.9), memory = memory),
               "another .*settings", class = "dcf_error_argument")
  # A slip, not a failure of the memory: a handler retrying dcf_error_memory must not loop.
  no_memory <- expect_error(dcf_ask("cell", memory = NULL), "keeps its state there",
                            class = "dcf_error_argument")
  expect_false(inherits(no_memory, "dcf_error_memory"))
  expect_error(dcf_status(p$run_id, memory = NULL), class = "dcf_error_argument")
})

test_that("an open run started with settings is continued with them or without them", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  settings <- dcf_settings(eqi_beta = 0.8, guard_checkpoints = NULL)
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 5,
               settings = settings, memory = memory)
  expect_equal(dcf_ask("cell", settings = settings, memory = memory)$run_id, p$run_id)
  expect_equal(dcf_ask("cell", memory = memory)$run_id, p$run_id)
  expect_error(dcf_ask("cell", settings = dcf_settings(), memory = memory),
               class = "dcf_error_argument")
})

test_that("a new run's budget is checked against the default grasp space before it starts", {
  memory <- local_memory()
  expect_error(dcf_ask("cell", budget = ask_budget(), memory = memory),
               "at least 10 initial points", class = "dcf_error_budget")
  expect_equal(nrow(dcf_runs(memory)), 0L)
})

test_that("a finished run takes no more tells and the next ask starts a new run", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  status <- ask_tell_loop("cell", memory, seed = 8, budget = budget)
  expect_equal(status$status, "finished")
  expect_equal(status$evaluations, 6L)
  expect_null(status$pending)
  expect_output(print(status), "finished")
  expect_error(dcf_tell(status$run_id, iteration = 6, score = 1, memory = memory),
               class = "dcf_error_proposal_told")
  p <- dcf_ask("cell", space = ask_space(), budget = budget, memory = memory)
  expect_equal(p$run_id, status$run_id + 1L)
  expect_equal(p$iteration, 1L)
  # A run of ask/tell has no process to lose while it waits: it is never resumable.
  expect_equal(nrow(resumable_runs(memory, stale_after = 0)), 0L)
})

test_that("ask and tell in separate R processes, with a restart, make the dcf_optimize() run", {
  skip_on_cran()
  withr::local_options(dcf.verbose = FALSE)
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "cell.sqlite"))
  asker <- function(pkg, url) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    options(dcf.verbose = FALSE)
    ask <<- function(url, space, budget) {
      memory <- dcf::dcf_memory(url)
      on.exit(dcf::dcf_memory_close(memory))
      p <- dcf::dcf_ask("cell", space = space, budget = budget, seed = 21, memory = memory)
      unclass(p)
    }
    invisible()
  }
  memory <- local_memory(url)
  session <- NULL
  start <- function() {
    s <- callr::r_session$new()
    s$run(asker, list(pkg = dcf_source_path(), url = url))
    s
  }
  session <- start()
  withr::defer(session$close())
  for (k in 1:9) {
    if (k == 6) { # R restarted in the middle of the infill phase
      session$close()
      session <- start()
    }
    p <- session$run(function(url, space, budget) ask(url, space, budget),
                     list(url = url, space = ask_space(), budget = ask_budget()))
    status <- dcf_tell(p$run_id, p$iteration, score = ask_cell(p$parameters), memory = memory)
  }
  expect_equal(status$status, "finished")
  run <- dcf_optimize(ask_cell, space = ask_space(), task = "reference", budget = ask_budget(),
                      seed = 21, memory = NULL)
  ev <- run_rows(memory, status$run_id)
  expect_identical(ev[c("a", "b", "c", "score")], as.data.frame(run)[c("a", "b", "c", "score")],
                   ignore_attr = TRUE)
  expect_identical(status$result$real, run$final$real)
  expect_identical(status$result$final_mean, run$final$final_mean)
})

test_that("an ask that loads mlr leaves mlr's options as mlr set them", {
  # dcf_ask() as a session's first call loaded mlr under dcf's quieting options, which then
  # restored mlr's own options to unset: every later tell or optimisation failed in mlr.
  # Emulated in a fresh process: mlr unloaded, and its options gone as before it was loaded.
  out <- callr::r(function(pkg) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    for (ns in c("mlrMBO", "mlr")) unloadNamespace(ns)
    mlr_options <- grep("^mlr", names(options()), value = TRUE)
    options(stats::setNames(vector("list", length(mlr_options)), mlr_options))
    memory <- dcf_memory("sqlite::memory:")
    space <- dcf_space(a = c(0, 1), b = c(0, 1))
    p <- dcf_ask("cell", space = space, budget = dcf_budget(3, 1, 1, 0), seed = 1, memory = memory)
    told <- dcf_tell(p, score = 1, memory = memory)
    run <- dcf_optimize(function(x) sum(x), space = space, budget = dcf_budget(3, 1, 1, 0),
                        seed = 1, memory = NULL)
    c(loaded_after = "mlr" %in% loadedNamespaces(), option = getOption("mlr.show.learner.output"),
      told = inherits(told, "dcf_status"), ran = inherits(run, "dcf_run"))
  }, args = list(pkg = dcf_source_path()))
  expect_true(all(out))
})

test_that("processes asking at once for a task without an open run share one new run", {
  skip_on_cran()
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "cell.sqlite"))
  memory <- local_memory(url)
  # Both processes load dcf first, then ask at the same instant.
  at <- as.numeric(Sys.time()) + 15
  asker <- function(pkg, url, at, space, budget) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    options(dcf.verbose = FALSE)
    memory <- dcf_memory(url)
    loadNamespace("mlrMBO")
    while (as.numeric(Sys.time()) < at) Sys.sleep(0.001)
    p <- dcf_ask("cell", space = space, budget = budget, seed = 3, memory = memory)
    c(run_id = p$run_id, iteration = p$iteration)
  }
  args <- list(pkg = dcf_source_path(), url = url, at = at, space = ask_space(),
               budget = ask_budget())
  workers <- lapply(1:2, function(i) callr::r_bg(asker, args))
  for (w in workers) w$wait(120000)
  asked <- lapply(workers, function(w) w$get_result())
  expect_identical(asked[[1]], asked[[2]])
  runs <- dcf_runs(memory)
  expect_identical(nrow(runs), 1L)
  expect_identical(dcf_status(runs$run_id, memory)$pending$iteration, 1L)
})

test_that("a tell or an abandon without its score or reason, or with bad details, is an argument error", {
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 4, memory = memory)
  expect_error(dcf_tell(p, memory = memory), "is needed", class = "dcf_error_argument")
  expect_error(dcf_abandon(p, memory = memory), "is needed", class = "dcf_error_argument")
  expect_error(dcf_tell(p, score = Inf, memory = memory), "not Inf", class = "dcf_error_argument")
  expect_error(dcf_tell(p$run_id, iteration = 0, score = 1, memory = memory), "not 0",
               class = "dcf_error_argument")
  # Details the memory can't store are recorded as their type, as an objective's are.
  expect_warning(status <- dcf_tell(p, score = 1, details = list(f = function(x) x),
                                    memory = memory), class = "dcf_warning_details")
  expect_identical(status$evaluations, 1L)
  expect_identical(memory_run_evaluations(memory, p$run_id)$details[[1]]$objective, list(f = "<closure>"))
})

test_that("an ask that planned from records read before another process's tell asks again", {
  memory <- local_memory()
  first <- dcf_ask("race", space = ask_space(), budget = ask_budget(), seed = 6, memory = memory)
  # Another process tells the pending point just after this ask read the run's records.
  raced <- FALSE
  tell_once <- function() {
    if (raced) return()
    raced <<- TRUE
    dcf_tell(first, score = ask_cell(first$parameters), memory = memory)
  }
  ns <- asNamespace("dcf")
  suppressMessages(trace("asktell_context", exit = bquote(.(tell_once)()), where = ns,
                         print = FALSE))
  withr::defer(suppressMessages(untrace("asktell_context", where = ns)))
  second <- dcf_ask("race", memory = memory)
  expect_true(raced)
  expect_identical(second$iteration, 2L)
  expect_identical(dcf_status(second$run_id, memory)$pending$iteration, 2L)
})

test_that("an open transfer run is continued with its strategy left out", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 2)
  ask_tell_loop("cell ref", memory, seed = 1, budget = budget)
  p <- dcf_ask("cell tl", strategy = "tl", reference = "cell ref", space = ask_space(),
               budget = budget, seed = 2, memory = memory)
  expect_identical(dcf_ask("cell tl", memory = memory)$run_id, p$run_id)
  expect_error(dcf_ask("cell tl", strategy = "raw", memory = memory),
               "another .*strategy", class = "dcf_error_argument")
})

test_that("the next run of a known task takes the task's space when none is given", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  status <- ask_tell_loop("cell", memory, seed = 8, budget = budget)
  p <- dcf_ask("cell", budget = budget, memory = memory)
  expect_identical(p$run_id, status$run_id + 1L)
  expect_identical(names(p$parameters), c("a", "b", "c"))
})

test_memory("a run whose last teller stopped before finishing it is finished by the next ask", {
  withr::local_options(dcf.verbose = FALSE)
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  repeat {
    p <- dcf_ask("cell", space = ask_space(), budget = budget, seed = 3, memory = memory)
    if (p$iteration == 6L) break
    dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
  }
  # The teller of the last point records it, then stops before it finishes the run.
  tell_and_stop <- function() {
    local_package_binding("asktell_finish", function(ctx) invisible())
    dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
  }
  tell_and_stop()
  expect_identical(dcf_runs(memory)$status, "running")
  # Another process (a memory of its own, which never held the run's token) asks next.
  other <- local_memory(url)
  nxt <- dcf_ask("cell", space = ask_space(), budget = budget, seed = 4, memory = other)
  expect_identical(nxt$run_id, p$run_id + 1L)
  expect_identical(nxt$iteration, 1L)
  runs <- dcf_runs(other)
  expect_identical(runs$status[runs$run_id == p$run_id], "finished")
  expect_identical(nrow(dcf_best_params(other, "cell")), 1L)
}, shared = TRUE)

test_that("a tell whose run another process finished meanwhile is a success", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  repeat {
    p <- dcf_ask("cell", space = ask_space(), budget = budget, seed = 3, memory = memory)
    if (p$iteration == 6L) break
    dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
  }
  # An ask crosses the last tell: it finishes the run between the tell's record and its
  # own finish.
  finish <- asktell_finish
  local_package_binding("asktell_finish", function(ctx) {
    finish(ctx)
    finish(ctx)
  })
  status <- dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
  expect_identical(status$status, "finished")
})

test_that("what a cell tells or abandons with its point is read back with the evaluations", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  dcf_tell(p, score = 10, details = list(cycle_time = 12.5, operator = "ana"), memory = memory)
  p <- dcf_ask("cell", memory = memory)
  dcf_abandon(p, reason = "gripper jammed", details = list(fault = "E42"), memory = memory)
  ev <- dcf_iterations(memory, details = TRUE)
  expect_identical(ev$details[[1]]$objective, list(cycle_time = 12.5, operator = "ana"))
  expect_identical(ev$details[[2]]$objective, list(fault = "E42"))
  expect_identical(ev$error[[2]], "gripper jammed")
  expect_false("details" %in% names(dcf_iterations(memory)))
  expect_error(dcf_abandon(p$run_id, iteration = 3, reason = "x", details = "E42",
                           memory = memory), class = "dcf_error_argument")
  expect_error(dcf_iterations(memory, details = NA), class = "dcf_error_argument")
})

test_that("an ask/tell evaluation's time and duration are by the memory's clock", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  # The controller that asks runs a day ahead of the memory's clock.
  ask_ahead <- function() {
    local_package_binding("now_seconds", function() as.numeric(Sys.time()) + 86400)
    dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  }
  p <- ask_ahead()
  expect_lt(abs(as.numeric(p$asked_at) - as.numeric(Sys.time())), 60)
  dcf_tell(p, score = 1, memory = memory)
  ev <- dcf_iterations(memory)
  expect_gte(ev$duration, 0)
  expect_lt(ev$duration, 60)
  expect_lt(abs(as.numeric(ev$time) - as.numeric(Sys.time())), 60)
})

test_that("a run's start left by a process that died on another host is taken over", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  # A controller elsewhere claimed the start 200 s ago and was never heard of again.
  db_exec(memory, paste(
    "INSERT INTO claims (unit_key, experiment, status, owner_token, host, pid, owner_started,",
    "claimed_at, heartbeat_at) VALUES ('ask-start:cell', 'dcf_ask', 'claimed', 'gone',",
    "'elsewhere', 1, NULL, $1, $1)"
  ), list(as.numeric(Sys.time()) - 200))
  started <- Sys.time()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  expect_identical(p$iteration, 1L)
  expect_lt(as.numeric(difftime(Sys.time(), started, units = "secs")), 60)
})

test_that("a tell records the point the cell executed, and refuses an edited proposal", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  # The controller rounds b to its resolution; editing the proposal instead is refused.
  edited <- p
  edited$parameters[["b"]] <- round(p$parameters[["b"]])
  expect_error(dcf_tell(edited, score = 1, memory = memory), "executed",
               class = "dcf_error_argument")
  outside <- replace(p$parameters, "b", 11)
  expect_error(dcf_tell(p, score = 1, executed = outside, memory = memory), "executed",
               class = "dcf_error_argument")
  expect_identical(nrow(dcf_iterations(memory)), 0L)
  ran <- replace(p$parameters, "b", round(p$parameters[["b"]]))
  dcf_tell(p, score = 1, executed = ran[c("c", "a", "b")], memory = memory)
  ev <- dcf_iterations(memory, details = TRUE)
  expect_equal(unlist(ev[1, c("a", "b", "c")]), ran)
  expect_equal(ev$b_unit, ran[["b"]] / 10)
  expect_equal(unlist(ev$details[[1]]$asked), p$parameters)
  # The next point is planned from what was measured.
  expect_identical(dcf_ask("cell", memory = memory)$iteration, 2L)
})

test_that("a finished run's status gives the result dcf_optimize() gives", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  run <- dcf_optimize(ask_cell, space = ask_space(), budget = ask_budget(), seed = 2,
                      task = "cell", memory = memory, progress = FALSE)
  status <- dcf_status(run$run_id, memory)
  expect_identical(names(status$result), names(run$final))
  expect_equal(status$result, run$final)
})

test_that("dcf_status() shows scores as print() of the run does, and a gone owner", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  scales <- list(offset = function(x) -1004 - x[[1]], huge = function(x) 7.8e10 + 1.23456e9 * x[[1]])
  for (task in names(scales)) {
    run <- dcf_optimize(scales[[task]], space = space, task = task, budget = budget, seed = 1,
                        memory = memory)
    shown <- format(dcf_status(run$run_id, memory))
    printed <- utils::capture.output(print(run))
    best <- sub(".*best observed before the final phase: ", "",
                grep("best observed", printed, value = TRUE))
    expect_true(paste("* best score before the final phase:", best) %in% shown, label = task)
  }
  run <- memory_run_start(memory, test_run_info(task = "killed"))
  memory_record_evaluation(memory, run, test_evaluation(1))
  p <- processx::process$new("true")
  p$wait()
  DBI::dbExecute(memory$con, "UPDATE runs SET pid = $1 WHERE run_id = $2",
                 params = list(p$get_pid(), run))
  status <- dcf_status(run, memory)
  expect_identical(status$status, "running")
  expect_identical(status$owner_gone, "its process is gone")
  shown <- format(status)
  expect_match(shown[[1]], ": running, owner gone$")
  expect_match(shown, sprintf("dcf_resume(%d, objective)", run), fixed = TRUE, all = FALSE)
  # A run whose every final evaluation failed says so, not "scored NA on average".
  calls <- 0
  failing <- function(x) {
    calls <<- calls + 1
    if (calls > 5) stop("camera lost")
    sum(x)
  }
  lost <- suppressWarnings(dcf_optimize(failing, space = space, task = "lost", budget = budget,
                                        seed = 1, memory = memory))
  shown <- format(dcf_status(lost$run_id, memory))
  expect_match(shown, "no final evaluation scored (every one failed)", fixed = TRUE, all = FALSE)
  expect_no_match(shown, "NA on average", fixed = TRUE)
  # Nothing ever scored: no prediction either, and the status says so, not "predicted NA".
  blind <- suppressWarnings(dcf_optimize(function(x) stop("camera lost"), space = space,
                                         task = "blind", budget = budget, seed = 1,
                                         memory = memory))
  shown <- format(dcf_status(blind$run_id, memory))
  expect_match(shown, "no prediction: see the notes, no final evaluation scored", fixed = TRUE,
               all = FALSE)
  expect_no_match(shown, "predicted NA", fixed = TRUE)
})

test_that("a status with no best score yet says why, as plot() of the run does, not NA", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  budget <- dcf_budget(init = 4, infill = 3, final = 2, transfer = 0)
  p <- dcf_ask("T", space = ask_space(), budget = budget, seed = 1, memory = memory)
  shown <- format(dcf_status(p$run_id, memory))
  expect_true("* best score before the final phase: none: nothing evaluated yet" %in% shown)
  expect_no_match(shown, "NA", fixed = TRUE)
  run <- memory_run_start(memory, test_run_info(task = "blind"))
  failed <- test_evaluation(1)
  failed[c("raw", "error")] <- list(NA_real_, "camera lost")
  memory_record_evaluation(memory, run, failed)
  shown <- format(dcf_status(run, memory))
  expect_true(paste("* best score before the final phase:",
                    "none: every evaluation before the final phase failed") %in% shown)
})

test_that("a tell that can't reach the memory says to tell again, not to resume", {
  withr::local_options(dcf.verbose = FALSE, dcf.memory.reconnect = 1L)
  memory <- local_memory(paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite")))
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 2, memory = memory)
  outage <- local_sqlite_outage(memory)
  err <- expect_error(dcf_tell(p, score = ask_cell(p$parameters), memory = memory),
                      "score was not recorded", class = "dcf_error_memory_connect")
  expect_match(conditionMessage(err), "dcf_tell\\(\\)` again")
  expect_no_match(conditionMessage(err), "dcf_resume")
  outage$restore()
  status <- dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
  expect_identical(status$evaluations, 1L)
})

test_that("a run left empty by an ask that died before its first point is marked interrupted", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  orphan <- memory_run_start(memory, test_run_info(task = "cell", space = ask_space(),
                                                   budget = ask_budget()))
  dead <- processx::process$new("true")
  dead$wait()
  DBI::dbExecute(memory$con, "UPDATE runs SET pid = $1 WHERE run_id = $2",
                 params = list(dead$get_pid(), orphan))
  # A live process's run, not yet evaluated (a dcf_optimize() planning), is left alone.
  live <- memory_run_start(memory, test_run_info(task = "cell", space = ask_space(),
                                                 budget = ask_budget()))
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  runs <- dcf_runs(memory)
  expect_identical(runs$status[runs$run_id == orphan], "interrupted")
  expect_match(runs$error[runs$run_id == orphan], "stopped before its first point")
  expect_true(is.na(runs$owner_gone[runs$run_id == orphan]))
  expect_identical(runs$status[runs$run_id == live], "running")
  expect_false(p$run_id %in% c(orphan, live))
})

test_that("a run whose first ask is interrupted while it plans is marked interrupted at once", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  local({
    local_package_binding("next_step", function(ctx) rlang::interrupt())
    expect_identical(
      tryCatch(dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1,
                       memory = memory), interrupt = function(e) "interrupted"),
      "interrupted")
  })
  # This session is alive: it must not keep the empty run running as its own.
  expect_identical(dcf_runs(memory)$status, "interrupted")
  p <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1, memory = memory)
  expect_identical(p$run_id, 2L)
  expect_identical(dcf_runs(memory)$status, c("interrupted", "running"))
})

test_memory("two cells telling a run's last point at once: the later one hears it was told", {
  withr::local_options(dcf.verbose = FALSE)
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  other <- local_memory(url)
  ns <- asNamespace("dcf")
  for (where in c("asktell_context", "memory_proposal_close")) {
    repeat {
      p <- dcf_ask(paste("cell", where), space = ask_space(), budget = budget, seed = 3,
                   memory = memory)
      if (p$iteration == 6L) break
      dcf_tell(p, score = ask_cell(p$parameters), memory = memory)
    }
    # The other cell's tell lands after this tell's checks, before its write.
    state <- new.env()
    state$raced <- FALSE
    tell_once <- function() {
      if (state$raced) return()
      state$raced <- TRUE
      dcf_tell(p, score = 61, memory = other)
    }
    suppressMessages(trace(where, tracer = bquote(.(tell_once)()), where = ns, print = FALSE))
    err <- tryCatch(dcf_tell(p, score = 60, memory = memory), error = identity)
    suppressMessages(untrace(where, where = ns))
    expect_true(state$raced)
    expect_s3_class(err, "dcf_error_proposal_told")
    expect_match(conditionMessage(err), "was told meanwhile, by another cell")
    expect_identical(cli_exit_status(err), 4L)
    expect_identical(dcf_status(p$run_id, memory)$status, "finished")
    evals <- dcf_iterations(memory, run_id = p$run_id)
    expect_identical(evals$raw[evals$iteration == 6L], 61)
  }
}, shared = TRUE)

test_that("a status and a proposal show names from the memory escaped, as print() of a run", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  # A writer of a shared memory names a task to clear the reader's screen and forge a line.
  task <- "cell 2\033[2J\033[H\nRun 7 of \"cell 1\" (raw, seed 1): finished"
  shown_task <- "\"cell 2\\033[2J\\033[H\\nRun 7 of \\\"cell 1\\\" (raw, seed 1): finished\""
  run <- memory_run_start(memory, test_run_info(task = task, strategy = "tl",
                                                reference = "ref\tB"))
  memory_record_evaluation(memory, run, test_evaluation(1))
  # Its owner on another host, silent for a day.
  DBI::dbExecute(memory$con,
                 "UPDATE runs SET host = $1, heartbeat_at = heartbeat_at - 86400 WHERE run_id = $2",
                 params = list("host\033]0;owned\a", run))
  shown <- format(dcf_status(run, memory))
  expect_false(any(grepl("[[:cntrl:]]", shown)))
  expect_identical(sub(" \\(.*", "", substring(shown[[1]], nchar("<dcf_status> run 1 of ") + 1L)),
                   sub(" \\(.*", "", shown_task))
  expect_match(shown[[1]], "(tl from ref\\tB, seed 42)", fixed = TRUE)
  expect_match(shown, "on host host\\033]0;owned\\a)", fixed = TRUE, all = FALSE)
  # The same one way for a proposal of that task.
  p <- new_dcf_proposal(list(run_id = 1L, task = task),
                        list(iteration = 1L, phase = "init", real = c(a = 1), predicted = NA))
  expect_match(format(p)[[1]], paste("run 1 of", shown_task), fixed = TRUE)
})

test_that("a proposal shows its prediction to the digits of the run's status, or says none", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(speed = c(0.1, 1), force = c(5, 40))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  cell <- function(x) 1000 + 0.37 * x[["speed"]] - (x[["force"]] - 20)^2 / 4000
  repeat {
    p <- dcf_ask("offset cell", space = space, seed = 2, memory = memory, budget = budget)
    if (p$phase == "init") {
      expect_identical(format(p)[[3]],
                       "* predicted score: none yet: the design's points come before the model")
    } else {
      status <- dcf_status(p$run_id, memory)
      expect_identical(format(status$pending), format(p))
      # 1000.336, where four digits read 1000 for every proposal.
      expect_gt(p$digits, 4L)
      expect_identical(p$digits, status$digits)
      expect_match(format(p)[[3]], paste0("predicted score: ", fmt_num(p$predicted, p$digits - 1L)),
                   fixed = TRUE)
      expect_no_match(format(p)[[3]], "predicted score: 1000 ", fixed = TRUE)
    }
    if (dcf_tell(p, score = cell(p$parameters), memory = memory)$status == "finished") break
  }
})
