test_memory("dcf_runs() lists runs with their outcome, for one task or all", {
  runs <- fill_test_memory(memory)
  all <- dcf_runs(memory)
  expect_identical(all$run_id, runs)
  expect_identical(all$task, c(rep("grasp A", 3), "push"))
  expect_identical(all$n_evaluations, c(13L, 13L, 13L, 1L))
  expect_true(all(c("strategy", "status", "seed", "started_at", "budget_init", "final_mean")
                  %in% names(all)))
  expect_s3_class(all$started_at, "POSIXct")
  expect_identical(dcf_runs(memory, task = "push")$run_id, runs[[4]])
  expect_error(dcf_runs(memory, task = "grasp Z"), class = "dcf_error_memory")
})

test_memory("dcf_runs() says which running runs' owners are gone, and keeps its columns", {
  withr::local_options(dcf.verbose = FALSE)
  alive <- memory_run_start(memory, test_run_info())
  dead <- memory_run_start(memory, test_run_info())
  silent <- memory_run_start(memory, test_run_info())
  interrupted <- memory_run_start(memory, test_run_info())
  memory_run_release(memory, interrupted, "interrupted")
  asked <- dcf_ask("cell", space = ask_space(), budget = ask_budget(), seed = 1,
                   memory = memory)$run_id
  # A process of this host that no longer exists, and another host that stopped beating.
  p <- processx::process$new("true")
  p$wait()
  DBI::dbExecute(memory$con, "UPDATE runs SET pid = $1 WHERE run_id IN ($2, $3)",
                 params = list(p$get_pid(), dead, asked))
  DBI::dbExecute(memory$con, "UPDATE runs SET host = $1, heartbeat_at = $2 WHERE run_id = $3",
                 params = list("other-robot", now_seconds() - 3600, silent))
  runs <- dcf_runs(memory)
  expect_identical(names(runs), c(
    "run_id", "task", "object", "strategy", "reference", "status", "error", "seed",
    "started_at", "ended_at", "heartbeat_at", "budget_init", "budget_infill", "budget_final",
    "budget_transfer", "trials", "objective", "n_evaluations", "predicted", "final_mean",
    "host", "pid", "dcf_version", "mlrmbo_version", "owner_gone"
  ))
  expect_identical(runs$status, c("running", "running", "running", "interrupted", "running"))
  gone <- runs$owner_gone[match(c(alive, dead, silent, interrupted, asked), runs$run_id)]
  expect_identical(gone[c(1, 4, 5)], rep(NA_character_, 3))
  expect_identical(gone[[2]], "its process is gone")
  expect_match(gone[[3]], "^it has been silent for 36[0-9]{2} s$")
  # The runs a resume picks up are those, and interrupted ones.
  expect_setequal(resumable_runs(memory)$run_id, c(dead, silent, interrupted))
  expect_identical(dcf_runs(memory, task = "cell")$owner_gone, NA_character_)
})

test_memory("dcf_iterations() gives both scales, by run or task", {
  runs <- fill_test_memory(memory)
  its <- dcf_iterations(memory, task = "grasp A")
  nms <- paste0("p", 1:9)
  expect_identical(names(its), c("run_id", "task", "iteration", "phase", nms,
                                 paste0(nms, "_unit"), "score", "raw", "error", "duration",
                                 "time"))
  expect_identical(nrow(its), 39L)
  unit <- stats::setNames(its[paste0(nms, "_unit")], nms)
  expect_equal(its[nms], space_to_real(grasp_space(), unit))
  one <- dcf_iterations(memory, run_id = runs[[2]])
  expect_identical(one$iteration, 1:13)
  expect_identical(unique(one$run_id), runs[[2]])
  two <- dcf_iterations(memory, run_id = runs[c(3, 1)], task = "grasp A")
  expect_identical(unique(two$run_id), runs[c(1, 3)])

  # Tasks with other parameters: NA where a task has no such parameter.
  everything <- dcf_iterations(memory)
  expect_identical(nrow(everything), 40L)
  expect_true(all(c("speed", "force_unit", "p9") %in% names(everything)))
  expect_true(all(is.na(everything$p1[everything$task == "push"])))
  expect_true(all(is.na(everything$speed[everything$task == "grasp A"])))
  expect_error(dcf_iterations(memory, run_id = 999), "Run 999 is not in the memory",
               class = "dcf_error_memory")
  expect_identical(unique(dcf_iterations(memory, run_id = c(999, runs[[2]]))$run_id), runs[[2]])
  expect_error(dcf_iterations(memory, run_id = "one"), class = "dcf_error_argument")
})

test_memory("dcf_best_params() ranks finished runs by final mean, then prediction", {
  space <- grasp_space()
  finish <- function(final_mean, predicted, status = "finished") {
    run <- memory_run_start(memory, test_run_info())
    best <- test_evaluation(1)
    memory_run_finish(memory, run, list(unit = best$unit, real = best$real,
                                        predicted = predicted, final_mean = final_mean))
    run
  }
  r1 <- finish(70, 90)
  r2 <- finish(80, 60)
  r3 <- finish(80, 75)
  r4 <- finish(NA, 99)
  r5 <- finish(75, 50)
  measured_nothing <- finish(NA, NA)
  unfinished <- memory_run_start(memory, test_run_info())
  best <- dcf_best_params(memory, "grasp A")
  expect_identical(best$run_id, c(r3, r2, r5))
  expect_identical(names(best), c("run_id", "task", paste0("p", 1:9),
                                  paste0("p", 1:9, "_unit"), "predicted", "final_mean"))
  expect_identical(dcf_best_params(memory, "grasp A", n = 10)$run_id, c(r3, r2, r5, r1, r4))
  info <- memory_run_info(memory, r3)$result
  expect_identical(unlist(best[1, paste0("p", 1:9)]), info$real)
  expect_error(dcf_best_params(memory, "nothing"), class = "dcf_error_memory")
  expect_error(dcf_best_params(memory, "grasp A", n = 0), class = "dcf_error_argument")
})

test_memory("dcf_top_iterations() keeps the best ceiling(top * n) optimisation iterations", {
  runs <- fill_test_memory(memory)
  # 3 runs x 12 init/infill iterations (the final ones don't count): 36, so 0.35 keeps 13,
  # and the iteration that ties with the 13th.
  top <- dcf_top_iterations(memory, "grasp A")
  expect_identical(nrow(top), 14L)
  expect_false("final" %in% top$phase)
  # Run r scores 10 r + i: 42 down to 33 from run 3, then ties at 32 and 31 (run 2 first).
  expect_identical(top$score, as.double(c(42:33, 32, 32, 31, 31)))
  expect_identical(top$run_id, runs[c(rep(3, 10), 2, 3, 2, 3)])
  # The iterations that dcf_reduce_bounds() keeps, as it counts them.
  reduced <- dcf_reduce_bounds("grasp A", memory, seed = 1)
  expect_identical(reduced$counts[["kept"]], nrow(top))
  expect_identical(names(top), names(dcf_iterations(memory, task = "grasp A")))
  expect_identical(nrow(dcf_top_iterations(memory, "grasp A", top = 1)), 36L)
  expect_identical(nrow(dcf_top_iterations(memory, "grasp A", top = 0.01)), 1L)
  # 0.35 * 20 is 7.000000000000001 in floating point: still 7 of 20.
  run <- memory_run_start(memory, test_run_info(task = "twenty"))
  for (i in 1:20) memory_record_evaluation(memory, run, test_evaluation(i, score = i))
  expect_identical(nrow(dcf_top_iterations(memory, "twenty")), 7L)
  expect_error(dcf_top_iterations(memory, "grasp A", top = 0), class = "dcf_error_argument")
  expect_error(dcf_top_iterations(memory, "grasp A", top = 1.5), class = "dcf_error_argument")
  empty <- memory_run_start(memory, test_run_info(task = "new"))
  expect_identical(dim(dcf_top_iterations(memory, "new")), c(0L, 27L))
})

test_memory("dcf_top_iterations() and Algorithm 1 leave failed evaluations out", {
  # A negated cost: every measured score is below 0, the failures' imputed 0 above them all.
  run <- memory_run_start(memory, test_run_info(task = "cost"))
  for (i in 1:20) {
    ev <- test_evaluation(i, score = -i)
    if (i %% 4 == 0) {
      ev$score <- 0
      ev$raw <- NA_real_
      ev$error <- "the cell timed out"
    }
    memory_record_evaluation(memory, run, ev)
  }
  top <- dcf_top_iterations(memory, "cost")
  # 15 measured evaluations, 35 % of them is 6: the best measured, no failure among them.
  expect_identical(top$iteration, c(1L, 2L, 3L, 5L, 6L, 7L))
  expect_false(anyNA(top$raw))
  history <- bounds_history(memory, "cost")$evaluations
  expect_identical(history$score[history$score %in% 0], numeric())
  expect_identical(sum(is.na(history$score)), 5L)
})

test_memory("dcf_forget() forgets a task and nothing else", {
  runs <- fill_test_memory(memory)
  best <- test_evaluation(1)
  memory_run_finish(memory, runs[[1]], list(unit = best$unit, real = best$real))
  memory_bounds_save(memory, "grasp A", list(lower = 0.1))
  memory_bounds_save(memory, "round things", list(lower = 0.2), tasks = c("grasp A", "push"))
  expect_message(counts <- dcf_forget(memory, "grasp A"), "Forgot task")
  expect_identical(counts, list(runs = 3L, evaluations = 39L))
  expect_identical(dcf_runs(memory)$task, "push")
  expect_identical(nrow(dcf_iterations(memory)), 1L)
  expect_null(memory_task_get(memory, "grasp A"))
  expect_null(memory_bounds_load(memory, "grasp A"))
  expect_identical(memory_bounds_load(memory, "round things"), list(lower = 0.2))
  expect_identical(memory_objects_list(memory)$name, "A")
  n_results <- DBI::dbGetQuery(memory$con, "SELECT COUNT(*) AS n FROM results")$n
  expect_identical(as.integer(n_results), 0L)
  expect_error(dcf_forget(memory, "grasp A"), class = "dcf_error_memory")
  # The task can start again from nothing, even with another space.
  memory_task_ensure(memory, "grasp A", dcf_space(a = c(0, 1)))
  expect_identical(memory_task_get(memory, "grasp A")$space, dcf_space(a = c(0, 1)))
})

test_memory("dcf_forget() takes an experiment's claims on the task's units with it", {
  runs <- fill_test_memory(memory)
  claim <- function(key, run_id = NA_integer_) {
    token <- memory_claim_unit(memory, "ex", key)
    memory_claim_done(memory, key, token, run_id = run_id)
  }
  claim("run|grasp A|raw|1", runs[[1]])
  claim(claim_bounds_key("grasp A"))
  claim("run|push|raw|1", runs[[length(runs)]])
  suppressMessages(dcf_forget(memory, "grasp A"))
  expect_identical(memory_claims(memory, "ex")$unit_key, "run|push|raw|1")
})

test_memory("malicious names are stored, read back and forgotten as data", {
  evil <- "x'); DROP TABLE runs; --"
  run <- memory_run_start(memory, test_run_info(task = evil, object = evil, reference = evil,
                                                strategy = evil))
  memory_record_evaluation(memory, run, test_evaluation(1))
  runs <- dcf_runs(memory, task = evil)
  expect_identical(unlist(runs[c("task", "object", "reference", "strategy")]),
                   c(task = evil, object = evil, reference = evil, strategy = evil))
  expect_identical(dcf_iterations(memory, task = evil)$task, evil)
  expect_true(DBI::dbExistsTable(memory$con, "runs"))
  expect_message(dcf_forget(memory, evil), "Forgot task")
  expect_identical(nrow(dcf_runs(memory)), 0L)
  expect_true(DBI::dbExistsTable(memory$con, "runs"))
})

test_memory("a run started as its task is forgotten gets the task made again", {
  other <- local_memory(url)
  if (backend$kind == "sqlite-memory") other <- memory # (one in-memory database per connection)
  state <- local_forget_at_start(function(memory, task, id) {
    suppressMessages(dcf_forget(other, task))
  })
  run <- memory_run_start(memory, test_run_info(task = "raced"))
  expect_true(state$forgotten)
  runs <- dcf_runs(memory)
  expect_identical(runs$run_id, run)
  expect_identical(runs$task, "raced")
})

test_that("a forget holds its task while it checks and deletes: a run started meanwhile waits", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  withr::local_options(dcf.memory.busy_timeout = 1000L) # the session's lock_timeout
  starter <- local_memory(url)
  memory_task_ensure(starter, "held", grasp_space())
  check <- check_task_runs_unowned
  started <- NULL
  # Another process starts a run of the task after the forget's check, before its deletes.
  local_package_binding("check_task_runs_unowned", function(...) {
    out <- check(...)
    started <<- tryCatch(memory_run_start(starter, test_run_info(task = "held")),
                         error = function(e) e)
    out
  })
  suppressMessages(dcf_forget(memory, "held"))
  # The start waited for the forget's lock (here, up to its lock timeout) instead of adding a
  # run that the forget then deleted; a run would hold its write while the memory is locked.
  expect_s3_class(started, "dcf_error_memory_locked")
  expect_match(conditionMessage(started$parent), "lock timeout")
  expect_identical(nrow(dcf_runs(memory)), 0L)
})

test_that("dcf_forget() leaves a task whose run a live process is carrying out, unless forced", {
  skip_on_cran()
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite:///", path)
  worker <- callr::r_bg(slow_run_worker, list(pkg = dcf_source_path(), url = url, seed = 3))
  withr::defer(if (worker$is_alive()) worker$kill())
  wait_for_evaluations(url, 2)
  memory <- local_memory(url)
  err <- expect_error(dcf_forget(memory, "slow"), "run in progress", class = "dcf_error_run_busy")
  expect_identical(err$owner$pid, worker$get_pid())
  expect_identical(dcf_runs(memory)$task, "slow")
  expect_message(dcf_forget(memory, "slow", force = TRUE), "Forgot task")
  worker$wait(60000)
  expect_identical(nrow(dcf_runs(memory)), 0L)
})

test_memory("dcf_iterations() reads any number of run ids", {
  runs <- fill_test_memory(memory)
  many <- c(rev(seq_len(40000L)), runs)
  ev <- dcf_iterations(memory, run_id = many)
  expect_identical(ev, dcf_iterations(memory))
  expect_identical(unique(ev$run_id), sort(runs))
  expect_error(dcf_iterations(memory, run_id = 5000:40000), "None of the runs 5000, 5001, 5002, 5003, 5004 and 34996 more",
               class = "dcf_error_memory")
})

# `n` copies of run `run_id`, finished and without evaluations, made in one statement.
# (SQLite numbers placeholders in the order they first appear: $1 comes first.)
copy_test_runs <- function(memory, run_id, n) {
  db_exec(memory, paste(
    "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < $1)",
    "INSERT INTO runs (task_id, strategy, status, started_at, heartbeat_at, budget_init,",
    "budget_infill, budget_final, budget_transfer, bounds, transfer, settings)",
    "SELECT task_id, strategy, 'finished', started_at, heartbeat_at, budget_init,",
    "budget_infill, budget_final, budget_transfer, bounds, transfer, settings",
    "FROM runs, n WHERE run_id = $2"
  ), list(n, run_id))
}

test_memory("a task's readers and dcf_forget() take any number of runs", {
  # Beyond the 32766 parameters SQLite binds in a statement (and 32767 for RPostgres).
  runs <- fill_test_memory(memory)
  best <- test_evaluation(1)
  memory_run_finish(memory, runs[2], list(unit = best$unit, real = best$real,
                                          predicted = 90, final_mean = 80))
  top <- dcf_top_iterations(memory, "grasp A")
  best <- dcf_best_params(memory, "grasp A")
  copy_test_runs(memory, runs[1], 33000L)
  expect_identical(dcf_top_iterations(memory, "grasp A"), top)
  expect_identical(dcf_best_params(memory, "grasp A"), best)
  expect_message(forgot <- dcf_forget(memory, "grasp A"), "33003 runs")
  expect_identical(forgot$runs, 33003L)
  expect_identical(unique(dcf_runs(memory)$task), "push")
})

test_that("a run id beyond the integers is an argument error, not a warning and no rows", {
  memory <- local_memory()
  expect_error(dcf_iterations(memory, run_id = 2^31), "at most 2147483647",
               class = "dcf_error_argument")
  expect_error(dcf_iterations(memory, run_id = c(1, -2^31)), class = "dcf_error_argument")
})

test_that("dcf_forget() keeps a task whose ask/tell point is out for evaluation", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 0, final = 1, transfer = 0)
  p <- dcf_ask("cell", space = space, budget = budget, seed = 1, memory = memory)
  # Asked from the command line, whose process is gone at once: the point is still out.
  gone <- "UPDATE runs SET pid = 999999, host = 'elsewhere', heartbeat_at = 0"
  db_exec(memory, gone)
  expect_error(dcf_forget(memory, "cell"), "point out for evaluation: iteration 1 of run 1",
               class = "dcf_error_run_busy")
  dcf_abandon(p, reason = "gripper jammed", memory = memory)
  p <- dcf_ask("cell", memory = memory)
  db_exec(memory, gone)
  expect_error(dcf_forget(memory, "cell"), "iteration 2 of run 1", class = "dcf_error_run_busy")
  expect_identical(dcf_forget(memory, "cell", force = TRUE)$runs, 1L)
  expect_error(dcf_tell(p, score = 1, memory = memory), class = "dcf_error_memory")
})
