test_memory("a run and its evaluations round-trip exactly", {
  transfer <- data.frame(p1 = c(1, 2, 3), p2 = 6:8, p3 = 20, p4 = 6, p5 = 7, p6 = 8, p7 = 50,
                         p8 = 9, p9 = 2)
  bounds <- list(lower = stats::setNames(rep(0.1, 9), paste0("p", 1:9)),
                 upper = stats::setNames(rep(0.9, 9), paste0("p", 1:9)))
  settings <- list(crit = "eqi", eqi.beta = 0.65, cmaes = list(maxit = 100L, sigma = 0.3))
  info <- test_run_info(object = "A", strategy = "ml+tl", reference = "grasp B", seed = 7L,
                        bounds = bounds, transfer = transfer, settings = settings,
                        budget = dcf_budget(init = 10, infill = 5, final = 2))
  run <- memory_run_start(memory, info)
  expect_type(run, "integer")
  evs <- lapply(1:6, function(i) test_evaluation(i, phase = c("init", "transfer")[1 + (i > 4)]))
  evs[[6]]$error <- "the planner timed out"
  evs[[6]]$raw <- NA
  for (ev in evs[c(3, 1, 2, 4, 6, 5)]) memory_record_evaluation(memory, run, ev)

  got <- memory_run_evaluations(memory, run)
  expect_identical(got$iteration, 1:6)
  expect_identical(got$phase, c(rep("init", 4), "transfer", "transfer"))
  nms <- paste0("p", 1:9)
  for (i in 1:6) {
    expect_identical(unlist(got[i, nms]), evs[[i]]$real)
    expect_identical(unlist(got[i, paste0(nms, "_unit")]), stats::setNames(evs[[i]]$unit,
                                                                           paste0(nms, "_unit")))
  }
  expect_identical(got$score, vapply(evs, `[[`, 1, "score"))
  expect_identical(got$error, c(rep(NA, 5), "the planner timed out"))
  expect_identical(got$raw[[6]], NA_real_)
  expect_identical(got$details[[1]], list(trials = c(1L, 0L, 1L)))
  expect_equal(as.numeric(got$time), vapply(evs, function(e) as.numeric(e$time), 1))

  back <- memory_run_info(memory, run)
  expect_identical(back[c("run_id", "task", "object", "strategy", "reference", "status", "seed",
                          "trials", "n_evaluations", "last_iteration")],
                   list(run_id = run, task = "grasp A", object = "A", strategy = "ml+tl",
                        reference = "grasp B", status = "running", seed = 7L, trials = 15L,
                        n_evaluations = 6L, last_iteration = 6L))
  expect_identical(unclass(back$budget), unclass(info$budget))
  expect_s3_class(back$budget, "dcf_budget")
  expect_identical(back$bounds, bounds)
  expect_identical(back$transfer, transfer)
  expect_identical(back$settings, settings)
  expect_equal(back$space, grasp_space())
  expect_identical(back$pid, Sys.getpid())
  expect_null(back$result)
})

test_memory("a run without a seed, trials, bounds or transfer points gets defaults", {
  run <- memory_run_start(memory, test_run_info(seed = NULL, trials = NA))
  info <- memory_run_info(memory, run)
  expect_identical(info$seed, NA_integer_)
  expect_identical(info$trials, NA_integer_)
  expect_identical(unname(info$bounds$lower), rep(0, 9))
  expect_identical(names(info$bounds$upper), paste0("p", 1:9))
  expect_identical(dim(info$transfer), c(0L, 9L))
  expect_null(info$reference)
  expect_identical(memory_run_info(memory, run)$last_iteration, 0L)
  expect_identical(nrow(memory_run_evaluations(memory, run)), 0L)
  expect_identical(names(memory_run_evaluations(memory, run))[5:6], c("p1", "p2"))
})

test_memory("an iteration is recorded once, and only while the run is running", {
  run <- memory_run_start(memory, test_run_info())
  memory_record_evaluation(memory, run, test_evaluation(1))
  expect_error(memory_record_evaluation(memory, run, test_evaluation(1)),
               class = "dcf_error_memory")
  expect_error(memory_record_evaluation(memory, 999L, test_evaluation(1)),
               class = "dcf_error_memory")
  memory_run_release(memory, run, "interrupted", error = "user interrupt")
  expect_error(memory_record_evaluation(memory, run, test_evaluation(2)),
               class = "dcf_error_memory")
  expect_identical(memory_run_info(memory, run)$error, "user interrupt")
  memory_run_claim(memory, run)
  memory_record_evaluation(memory, run, test_evaluation(2))
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1:2)
  expect_identical(memory_run_info(memory, run)$status, "running")
  expect_true(is.na(memory_run_info(memory, run)$error))
})

test_memory("malformed evaluations are refused before anything is written", {
  run <- memory_run_start(memory, test_run_info())
  ev <- test_evaluation(1)
  bad <- list(
    utils::modifyList(ev, list(phase = "warmup")),
    utils::modifyList(ev, list(iteration = 0)),
    utils::modifyList(ev, list(unit = ev$unit[-1])),
    utils::modifyList(ev, list(real = stats::setNames(ev$real, paste0("q", 1:9)))),
    utils::modifyList(ev, list(unit = replace(ev$unit, 2, NaN))),
    utils::modifyList(ev, list(score = "high")),
    utils::modifyList(ev, list(error = 42))
  )
  for (b in bad) {
    expect_error(memory_record_evaluation(memory, run, b), class = "dcf_error_argument")
  }
  expect_identical(nrow(memory_run_evaluations(memory, run)), 0L)
  expect_error(memory_run_start(memory, test_run_info(budget = list(init = 10))),
               class = "dcf_error_budget")
  expect_error(memory_run_start(memory, test_run_info(bounds = list(lower = 0, upper = 1))),
               class = "dcf_error_bounds")
})

test_memory("a finished run keeps its optimised point and its status", {
  run <- memory_run_start(memory, test_run_info())
  for (i in 1:3) memory_record_evaluation(memory, run, test_evaluation(i))
  best <- test_evaluation(4)
  memory_run_finish(memory, run, list(unit = best$unit, real = best$real, predicted = 81.5,
                                      final_mean = 79.25))
  info <- memory_run_info(memory, run)
  expect_identical(info$status, "finished")
  expect_identical(info$result, list(unit = best$unit, real = best$real, predicted = 81.5,
                                     final_mean = 79.25))
  expect_false(is.na(info$ended_at))
  expect_error(memory_run_release(memory, run, "failed"), class = "dcf_error_memory")
  expect_error(memory_run_release(memory, run, "finished"), class = "dcf_error_argument")
  expect_error(memory_run_claim(memory, run, force = TRUE), class = "dcf_error_memory")
  expect_error(memory_run_finish(memory, run, list(unit = best$unit, real = best$real)),
               class = "dcf_error_memory")
})

test_memory("interrupted and failed runs and runs of dead or silent processes can be resumed", {
  alive <- memory_run_start(memory, test_run_info())
  interrupted <- memory_run_start(memory, test_run_info())
  memory_run_release(memory, interrupted, "interrupted")
  failed <- memory_run_start(memory, test_run_info())
  memory_run_release(memory, failed, "failed", error = "objective failed")
  finished <- memory_run_start(memory, test_run_info())
  memory_run_finish(memory, finished, list(unit = test_evaluation(1)$unit,
                                           real = test_evaluation(1)$real))
  dead <- memory_run_start(memory, test_run_info())
  silent <- memory_run_start(memory, test_run_info())
  # A process of this host that no longer exists, and another host that stopped beating.
  p <- processx::process$new("true")
  p$wait()
  DBI::dbExecute(memory$con, "UPDATE runs SET pid = $1 WHERE run_id = $2",
                 params = list(p$get_pid(), dead))
  DBI::dbExecute(memory$con, "UPDATE runs SET host = $1, heartbeat_at = $2 WHERE run_id = $3",
                 params = list("other-robot", now_seconds() - 3600, silent))
  resumable <- resumable_runs(memory, stale_after = 600)
  expect_setequal(resumable$run_id, c(interrupted, failed, dead, silent))
  expect_setequal(resumable_runs(memory, stale_after = 7200)$run_id,
                  c(interrupted, failed, dead))
  expect_identical(memory_run_info(memory, alive)$status, "running")
  # What a resume does agrees: it takes each of them, and refuses the live one.
  for (run in resumable$run_id) expect_type(memory_run_claim(memory, run), "character")
  expect_error(memory_run_claim(memory, alive), class = "dcf_error_run_busy")
})

test_memory("the heartbeat moves with each evaluation", {
  run <- memory_run_start(memory, test_run_info())
  DBI::dbExecute(memory$con, "UPDATE runs SET heartbeat_at = 0 WHERE run_id = $1",
                 params = list(run))
  memory_record_evaluation(memory, run, test_evaluation(1))
  expect_gt(as.numeric(memory_run_info(memory, run)$heartbeat_at), now_seconds() - 60)
  DBI::dbExecute(memory$con, "UPDATE runs SET heartbeat_at = 0 WHERE run_id = $1",
                 params = list(run))
  memory_run_heartbeat(memory, run)
  expect_gt(as.numeric(memory_run_info(memory, run)$heartbeat_at), now_seconds() - 60)
})

test_memory("four processes write at once without losing or doubling rows", shared = TRUE, {
  n <- 25L
  race_run <- memory_run_start(memory, test_run_info(task = "race"))
  token <- memory_held_token(memory, race_run)
  fresh_url <- local_memory_url(backend)
  dir <- withr::local_tempdir()
  workers <- lapply(1:4, function(k) {
    callr::r_bg(race_worker, supervise = TRUE,
                args = list(pkg = dcf_source_path(), fresh_url = fresh_url, url = url,
                            race_run = race_run, token = token, dir = dir, k = k, n = n))
  })
  withr::defer(for (w in workers) w$kill())
  for (w in workers) w$wait(timeout = 180000)
  results <- lapply(workers, function(w) w$get_result())

  fresh <- local_memory(fresh_url)
  expect_identical(nrow(DBI::dbGetQuery(fresh$con, "SELECT * FROM schema_version")),
                   length(memory_migrations()$version))
  expect_identical(memory_tasks(fresh)$task, "grasp new")
  runs <- dcf_runs(fresh)
  expect_setequal(runs$run_id, vapply(results, `[[`, 1L, "run"))
  expect_identical(runs$status, rep("finished", 4))
  expect_identical(runs$n_evaluations, rep(n, 4))
  its <- dcf_iterations(fresh)
  expect_identical(nrow(its), 4L * n)
  expect_false(anyDuplicated(its[c("run_id", "iteration")]) > 0L)
  expect_setequal(its$score, as.vector(outer(1:n, 100 * (1:4), `+`)))

  race <- memory_run_evaluations(memory, race_run)
  expect_identical(race$iteration, seq_len(n))
  wins <- vapply(results, `[[`, 1L, "wins")
  expect_identical(sum(wins), n)
  expect_identical(as.vector(table(factor(race$score, levels = 1:4))), wins)
})

test_memory("a run whose process is killed keeps its evaluations and can be resumed",
            shared = TRUE, {
  run <- memory_run_start(memory, test_run_info())
  memory_run_release(memory, run, "interrupted") # the worker takes it over
  worker <- callr::r_bg(slow_worker, supervise = TRUE,
                        args = list(pkg = dcf_source_path(), url = url, run = run))
  withr::defer(worker$kill())
  deadline <- Sys.time() + 120
  while (memory_run_info(memory, run)$n_evaluations < 5L && Sys.time() < deadline &&
           worker$is_alive()) {
    Sys.sleep(0.1)
  }
  expect_true(worker$is_alive())
  worker$signal(tools::SIGKILL)
  worker$wait()

  done <- memory_run_evaluations(memory, run)
  k <- nrow(done)
  expect_gte(k, 5L)
  expect_identical(done$iteration, seq_len(k))
  expect_identical(done$score, as.double(seq_len(k)))
  info <- memory_run_info(memory, run)
  expect_identical(info$status, "running")
  expect_identical(info$pid, worker$get_pid())
  expect_true(run %in% resumable_runs(memory)$run_id)

  # What dcf_resume() does with the memory: take the run over, go on after the last
  # recorded iteration, finish with exactly the budget.
  total <- budget_total(info$budget)
  memory_run_claim(memory, run)
  for (i in seq(info$last_iteration + 1L, total)) {
    memory_record_evaluation(memory, run, test_evaluation(i, score = i))
  }
  best <- test_evaluation(total)
  memory_run_finish(memory, run, list(unit = best$unit, real = best$real))
  expect_identical(memory_run_evaluations(memory, run)$iteration, seq_len(total))
  expect_false(run %in% resumable_runs(memory)$run_id)
})

test_that("a lost PostgreSQL connection reconnects, or fails classed with no partial rows", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  admin <- local_memory(url)
  kill_connection <- function() {
    pid <- DBI::dbGetQuery(memory$con, "SELECT pg_backend_pid() AS pid")$pid
    DBI::dbGetQuery(admin$con, "SELECT pg_terminate_backend($1)", params = list(pid))
  }
  run <- memory_run_start(memory, test_run_info())
  memory_record_evaluation(memory, run, test_evaluation(1))

  kill_connection()
  withr::local_options(dcf.memory.reconnect = 2L)
  memory_record_evaluation(memory, run, test_evaluation(2))
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1:2)

  kill_connection()
  withr::local_options(dcf.memory.reconnect = 0L)
  expect_error(memory_record_evaluation(memory, run, test_evaluation(3)),
               class = "dcf_error_memory_connect")
  expect_identical(memory_run_evaluations(admin, run)$iteration, 1:2)
})

test_memory("a run's objective and notes are stored at its start, notes again at its end", {
  run <- memory_run_start(memory, test_run_info(objective = "landscape:mug",
                                                notes = "3 of 3 transfer points"))
  info <- memory_run_info(memory, run)
  expect_identical(info$objective, "landscape:mug")
  expect_identical(info$notes, "3 of 3 transfer points")
  expect_identical(dcf_runs(memory)$objective, "landscape:mug")
  memory_run_finish(memory, run, list(unit = info$bounds$lower, real = grasp_space()$lower,
                                      predicted = 1, final_mean = 2,
                                      notes = c("3 of 3 transfer points", "final model failed")))
  expect_identical(memory_run_info(memory, run)$notes,
                   c("3 of 3 transfer points", "final model failed"))
  plain <- memory_run_start(memory, test_run_info())
  expect_null(memory_run_info(memory, plain)$objective)
  expect_error(memory_run_start(memory, test_run_info(notes = 1)), class = "dcf_error_argument")
})

test_that("an evaluation that ends while the memory is out of reach is held, and written once it is back", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  admin <- local_memory(url)
  database <- DBI::dbQuoteIdentifier(admin$con,
                                     DBI::dbGetQuery(admin$con, "SELECT current_database() AS d")$d)
  # A database that takes no new connection (its owner's existing ones go on) stands for a
  # server that is down: the run's connection is cut and every reconnection refused.
  limit <- function(con, n) DBI::dbExecute(con, paste("ALTER DATABASE", database, "CONNECTION LIMIT", n))
  withr::defer(limit(admin$con, -1))
  cut_off <- function() {
    limit(admin$con, 0)
    pid <- DBI::dbGetQuery(memory$con, "SELECT pg_backend_pid() AS pid")$pid
    DBI::dbGetQuery(admin$con, "SELECT pg_terminate_backend($1)", params = list(pid))
  }
  run <- memory_run_start(memory, test_run_info())
  withr::local_options(dcf.memory.reconnect = 1L)

  # Out of reach for longer than the hold: the run stops, classed, and says how to go on.
  cut_off()
  withr::with_options(list(dcf.memory.hold = 2), {
    expect_message(err <- expect_error(record_held_evaluation(memory, run, test_evaluation(1)),
                                       "out of reach for 2 s", class = "dcf_error_memory_connect"),
                   "is held")
  })
  expect_match(conditionMessage(err), "dcf_resume")

  # Back within the hold: the evaluation is written, once. Another process, connected
  # before the cut, lifts the limit 4 s after it.
  limit(admin$con, -1)
  ready <- withr::local_tempfile()
  opener <- callr::r_bg(function(pkg, url, database, ready) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    con <- dcf:::memory_connect(dcf:::memory_parse_url(url))
    writeLines("connected", ready)
    cut <- function() {
      DBI::dbGetQuery(con, paste("SELECT datconnlimit AS n FROM pg_database",
                                 "WHERE datname = current_database()"))$n == 0
    }
    while (!cut()) Sys.sleep(0.1)
    Sys.sleep(4)
    DBI::dbExecute(con, paste("ALTER DATABASE", database, "CONNECTION LIMIT -1"))
  }, list(pkg = dcf_source_path(), url = url, database = as.character(database), ready = ready))
  withr::defer(opener$kill())
  dcf_runs(memory) # reconnects
  deadline <- Sys.time() + 60
  while (opener$is_alive() && !file.exists(ready) && Sys.time() < deadline) Sys.sleep(0.2)
  expect_true(file.exists(ready))
  cut_off()
  expect_message(expect_message(record_held_evaluation(memory, run, test_evaluation(1)), "is held"),
                 "memory is back")
  expect_identical(memory_run_evaluations(admin, run)$iteration, 1L)
})

# A COMMIT that reaches the database and whose answer is lost, as when the connection drops
# between the two: the memory's own dialect commits, then the call fails as a lost one does.
local_lost_commit_ack <- function(memory, env = parent.frame()) {
  dialects <- memory_dialects
  commit <- dialects[[memory$dialect]]$commit
  lose <- TRUE
  dialects[[memory$dialect]]$commit <- function(con) {
    commit(con)
    if (lose) {
      lose <<- FALSE
      stop("server closed the connection unexpectedly")
    }
  }
  local_package_binding("memory_dialects", dialects, env = env)
}

test_memory("a run start or claim whose COMMIT answer is lost is done once", {
  before <- memory_run_start(memory, test_run_info())
  local({
    local_lost_commit_ack(memory)
    run <- memory_run_start(memory, test_run_info())
    expect_identical(run, before + 1L)
  })
  expect_identical(dcf_runs(memory)$run_id, c(before, before + 1L))
  memory_run_release(memory, before, "failed", error = "unplugged")
  local({
    local_lost_commit_ack(memory)
    token <- memory_run_claim(memory, before)
    expect_identical(memory_run_owned_by(memory, token), before)
  })
  # The claim holds: this process owns the run and may write to it.
  memory_record_evaluation(memory, before, test_evaluation(1))
  expect_identical(memory_run_evaluations(memory, before)$iteration, 1L)
})

test_that("heartbeats are written and judged by the server's clock, whatever the hosts' clocks say", {
  url <- local_memory_url(postgres_backend())
  owner <- local_memory(url)
  other <- local_memory(url)
  # The owner's host clock runs 15 minutes behind: its heartbeats, by its own clock, would look
  # 900 s old to every other host, past a resume's default 600 s.
  local({
    local_package_binding("now_seconds", function() as.numeric(Sys.time()) - 900)
    run <- memory_run_start(owner, test_run_info())
    memory_run_heartbeat(owner, run)
  })
  run <- dcf_runs(other)$run_id
  expect_identical(nrow(resumable_runs(other)), 0L)
  err <- expect_error(memory_run_claim(other, run), "live process", class = "dcf_error_run_busy")
  expect_match(conditionMessage(err), "last heartbeat [0-9] s ago")
  expect_identical(resumable_runs(other, stale_after = 0)$run_id, run)
})

test_memory("a run's times are the memory's clock, whatever the writing host's says", {
  # This host's clock runs 10 minutes behind the memory's: a run it ends, by its own clock,
  # would end before it started.
  local_package_binding("now_seconds", function() as.numeric(Sys.time()) - 600)
  run <- memory_run_start(memory, test_run_info())
  ev <- test_evaluation(1)
  ev$time <- Sys.time() - 602 # started 2 s ago, by this host's clock
  memory_record_evaluation(memory, run, ev)
  memory_run_finish(memory, run, list(unit = ev$unit, real = ev$real, predicted = 1,
                                      final_mean = 1))
  info <- memory_run_info(memory, run)
  started <- as.numeric(info$started_at)
  expect_gte(as.numeric(info$ended_at), started)
  expect_lt(as.numeric(info$ended_at) - started, 60)
  # An evaluation's time is its start by the memory's clock: the memory's time at its write
  # less its age by this host's clock.
  time <- as.numeric(memory_run_evaluations(memory, run)$time)
  expect_lt(abs(time - (started - 2)), 30)
  expect_lt(abs(as.numeric(memory_tasks(memory)$created_at) - started), 30)
  failed <- memory_run_start(memory, test_run_info())
  memory_run_release(memory, failed, "failed", error = "unplugged")
  info <- memory_run_info(memory, failed)
  expect_gte(as.numeric(info$ended_at), as.numeric(info$started_at))
})

test_memory("a task forgotten between its ensure and its run's start is made again, in any language", {
  state <- local_forget_at_start(function(memory, task, id) {
    db_exec(memory, "DELETE FROM tasks WHERE task_id = $1", list(id))
  })
  # The foreign key violation as a server in another language words it.
  insert_id <- db_insert_id
  local_package_binding("db_insert_id", function(memory, sql, params, key) {
    tryCatch(insert_id(memory, sql, params, key), error = function(e) {
      stop("FEHLER:  Einfügen oder Aktualisieren in Tabelle »runs« verletzt Constraint")
    })
  })
  run <- memory_run_start(memory, test_run_info())
  expect_true(state$forgotten)
  runs <- dcf_runs(memory)
  expect_identical(runs$run_id, run)
  expect_identical(runs$task, "grasp A")
})

test_memory("only the run's owner token writes to it: a stranger's heartbeat, evaluation or finish is refused", {
  run <- memory_run_start(memory, test_run_info())
  ev <- test_evaluation(1)
  stranger <- "a token this memory never gave"
  expect_error(memory_run_heartbeat(memory, run, token = stranger), class = "dcf_error_run_busy")
  expect_error(memory_record_evaluation(memory, run, ev, token = stranger),
               class = "dcf_error_run_busy")
  expect_error(memory_run_finish(memory, run, list(unit = ev$unit, real = ev$real,
                                                   predicted = 1, final_mean = 1),
                                 token = stranger),
               class = "dcf_error_run_busy")
  expect_identical(nrow(memory_run_evaluations(memory, run)), 0L)
  expect_identical(memory_run_status_of(memory, run), "running")
  # The owner's own token (the default) writes.
  memory_record_evaluation(memory, run, ev)
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1L)
})
