# Fault figures for the shared memory: what survives SIGKILL, a PostgreSQL restart,
# concurrent writers, two experiment processes on one memory, and malformed calls. Prints
# one table; every row should show 0 lost, 0 duplicated, 0 changed, 0 unclassed.
#
#   . /tmp/dcf-postgres/url.env            # DCF_TEST_POSTGRES_URL, from tools/start-postgres.sh
#   DCF_PG_DIR=/tmp/dcf-postgres Rscript bench/faults.R           # the full figures
#   Rscript bench/faults.R --quick                                 # the CI subset (fewer trials)
#   Rscript bench/faults.R --only=kill,writers                     # some scenarios
#
# The PostgreSQL rows need DCF_TEST_POSTGRES_URL; the restart row also needs DCF_PG_DIR, the
# directory of a server this script may restart (tools/start-postgres.sh's, never a shared
# one). Worker processes load dcf from DCF_FAULTS_LIB (a library dcf is installed in) when it
# is set, else from this source tree with pkgload (slower to start).

faults_pkg <- function() {
  root <- Sys.getenv("DCF_FAULTS_ROOT", ".")
  if (nzchar(Sys.getenv("DCF_FAULTS_LIB"))) "" else normalizePath(root)
}

# What a worker process runs first: dcf from the library or the source tree.
faults_load <- function(pkg, lib) {
  if (nzchar(pkg)) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf, lib.loc = lib)
  }
  options(dcf.verbose = FALSE)
}

faults_bg <- function(f, args) {
  # A worker gets only its arguments (callr drops the script's globals): the loader too.
  callr::r_bg(f, c(list(pkg = faults_pkg(), lib = Sys.getenv("DCF_FAULTS_LIB"),
                        faults_load = faults_load), args),
              supervise = TRUE)
}

faults_space <- function() dcf::dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1))
faults_budget <- function() dcf::dcf_budget(init = 6, infill = 4, final = 2, transfer = 0)
faults_objective <- function(x) {
  Sys.sleep(0.05)
  sum(x)
}

# ---- SIGKILL at random moments, then resume ------------------------------------------------

kill_worker <- function(pkg, lib, faults_load, url, task, ready) {
  faults_load(pkg, lib)
  memory <- dcf::dcf_memory(url)
  file.create(ready)
  objective <- function(x) {
    Sys.sleep(0.2)
    sum(x)
  }
  dcf::dcf_optimize(objective, space = dcf::dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1)),
                    task = task, budget = dcf::dcf_budget(init = 6, infill = 4, final = 2,
                                                          transfer = 0),
                    seed = 1, memory = memory, progress = FALSE)
  "done"
}

# One kill: a run starts in a worker, which is killed after a random delay; the run (if it
# started) is resumed here. Counts what the kill cost: evaluations recorded before the kill
# and missing (lost) or different (changed) after the resume, iterations recorded twice,
# and a run that does not end finished with exactly its budget.
fault_kill_once <- function(url, k, delay) {
  task <- sprintf("kill %03d", k)
  ready <- tempfile()
  worker <- faults_bg(kill_worker, list(url = url, task = task, ready = ready))
  on.exit(if (worker$is_alive()) worker$kill(), add = TRUE)
  deadline <- Sys.time() + 120
  while (!file.exists(ready) && worker$is_alive() && Sys.time() < deadline) Sys.sleep(0.02)
  memory <- dcf::dcf_memory(url)
  on.exit(dcf::dcf_memory_close(memory), add = TRUE)
  # The clock starts when the run does (a fresh process takes seconds to load mlrMBO): the
  # kill lands anywhere in the run, its first evaluation included, or just after its end.
  while (!task %in% dcf::dcf_runs(memory)$task && worker$is_alive() && Sys.time() < deadline) {
    Sys.sleep(0.02)
  }
  Sys.sleep(delay)
  worker$signal(tools::SIGKILL)
  worker$wait()
  runs <- dcf::dcf_runs(memory)
  run <- runs[runs$task == task, , drop = FALSE]
  out <- c(trials = 1, lost = 0, duplicated = 0, changed = 0, unclassed = 0, wrong_budget = 0,
           mid_run = 0, evaluations_kept = 0)
  if (nrow(run) == 0L) return(out) # killed before the run began: nothing to lose
  before <- dcf::dcf_iterations(memory, run_id = run$run_id)
  if (!identical(run$status, "finished")) {
    out[["mid_run"]] <- 1
    out[["evaluations_kept"]] <- nrow(before)
    resumed <- tryCatch({
      dcf::dcf_resume(run$run_id, faults_objective, memory = memory, progress = FALSE)
      TRUE
    }, dcf_error = function(e) FALSE, error = function(e) NA)
    if (is.na(resumed)) out[["unclassed"]] <- 1
  }
  after <- dcf::dcf_iterations(memory, run_id = run$run_id)
  cols <- c("iteration", "phase", "a", "b", "c", "score")
  if (nrow(before) > 0L) {
    kept <- merge(before[cols], after[cols], by = "iteration", suffixes = c("", ".after"))
    out[["lost"]] <- nrow(before) - nrow(kept)
    out[["changed"]] <- sum(vapply(cols[-1], function(cl) {
      !identical(kept[[cl]], kept[[paste0(cl, ".after")]])
    }, logical(1)))
  }
  out[["duplicated"]] <- sum(duplicated(after$iteration))
  status <- dcf::dcf_runs(memory)$status[dcf::dcf_runs(memory)$task == task]
  out[["wrong_budget"]] <- as.numeric(!identical(status, "finished") || nrow(after) != 12L)
  out
}

fault_kills <- function(url, n, seed) {
  set.seed(seed)
  delays <- stats::runif(n, 0, 3.5)
  rows <- lapply(seq_len(n), function(k) fault_kill_once(url, k, delays[[k]]))
  colSums(do.call(rbind, rows))
}

# ---- PostgreSQL restarted in the middle of a run -------------------------------------------

restart_worker <- function(pkg, lib, faults_load, url) {
  faults_load(pkg, lib)
  options(dcf.memory.reconnect = 6L)
  objective <- function(x) {
    Sys.sleep(0.2)
    sum(x)
  }
  run <- dcf::dcf_optimize(objective, space = dcf::dcf_space(a = c(0, 1), b = c(0, 1)),
                           task = "restart", seed = 2, progress = FALSE,
                           budget = dcf::dcf_budget(init = 8, infill = 4, final = 2,
                                                    transfer = 0),
                           memory = dcf::dcf_memory(url))
  run$run_id
}

# Restarts the server of tools/start-postgres.sh (as its owner, postgres, when run as root).
pg_restart <- function(dir) {
  bindir <- sort(Sys.glob("/usr/lib/postgresql/*/bin"), decreasing = TRUE)[[1]]
  pg_ctl <- c(file.path(bindir, "pg_ctl"), "-D", file.path(dir, "data"), "-m", "fast", "-w",
              "-l", file.path(dir, "restart.log"), "restart")
  if (identical(unname(Sys.info()[["effective_user"]]), "root")) {
    system2("runuser", c("-u", "postgres", "--", pg_ctl), stdout = FALSE, stderr = FALSE)
  } else {
    system2(pg_ctl[[1]], pg_ctl[-1], stdout = FALSE, stderr = FALSE)
  }
}

fault_pg_restart <- function(url, dir) {
  worker <- faults_bg(restart_worker, list(url = url))
  on.exit(if (worker$is_alive()) worker$kill(), add = TRUE)
  count <- function() {
    m <- tryCatch(dcf::dcf_memory(url), error = function(e) NULL)
    if (is.null(m)) return(0L)
    on.exit(dcf::dcf_memory_close(m))
    runs <- dcf::dcf_runs(m)
    sum(runs$n_evaluations[runs$task == "restart"])
  }
  deadline <- Sys.time() + 180
  while (count() < 5L && worker$is_alive() && Sys.time() < deadline) Sys.sleep(0.1)
  status <- pg_restart(dir)
  worker$wait(180000)
  result <- tryCatch(worker$get_result(), error = function(e) e)
  memory <- dcf::dcf_memory(url)
  on.exit(dcf::dcf_memory_close(memory), add = TRUE)
  runs <- dcf::dcf_runs(memory)
  run <- runs[runs$task == "restart", , drop = FALSE]
  it <- dcf::dcf_iterations(memory, run_id = run$run_id)
  failed <- inherits(result, "error")
  c(trials = 1, lost = max(0, 14 - length(unique(it$iteration))),
    duplicated = sum(duplicated(it$iteration)), changed = 0,
    unclassed = as.numeric(failed && !inherits(result$parent, "dcf_error")),
    wrong_budget = as.numeric(failed || !identical(run$status, "finished") || nrow(it) != 14L),
    restart_status = status)
}

# ---- Concurrent writers -----------------------------------------------------------------------

writer_worker <- function(pkg, lib, faults_load, url, seconds, start) {
  faults_load(pkg, lib)
  ns <- asNamespace("dcf")
  memory <- dcf::dcf_memory(url)
  space <- ns$grasp_space()
  run <- ns$memory_run_start(memory, list(task = "writers", space = space, strategy = "raw",
                                          budget = dcf::dcf_budget(), seed = 1L))
  while (!file.exists(start)) Sys.sleep(0.01)
  end <- Sys.time() + seconds
  ok <- 0L
  locked <- 0L
  unclassed <- 0L
  i <- 0L
  while (Sys.time() < end) {
    i <- i + 1L
    unit <- stats::setNames(stats::runif(9), names(space$lower))
    ev <- list(iteration = i, phase = "init", unit = unit, real = ns$space_to_real(space, unit),
               score = i)
    res <- tryCatch({
      ns$memory_record_evaluation(memory, run, ev)
      "ok"
    }, dcf_error = function(e) "locked", error = function(e) "unclassed")
    if (res == "ok") ok <- ok + 1L else i <- i - 1L
    locked <- locked + (res == "locked")
    unclassed <- unclassed + (res == "unclassed")
  }
  list(run = run, ok = ok, locked = locked, unclassed = unclassed)
}

fault_writers <- function(url, n, seconds) {
  start <- tempfile()
  workers <- lapply(seq_len(n), function(k) {
    faults_bg(writer_worker, list(url = url, seconds = seconds, start = start))
  })
  on.exit(for (w in workers) if (w$is_alive()) w$kill(), add = TRUE)
  memory <- dcf::dcf_memory(url)
  on.exit(dcf::dcf_memory_close(memory), add = TRUE)
  # Start together once every worker has its run.
  deadline <- Sys.time() + 180
  while (sum(dcf::dcf_runs(memory)$task == "writers") < n && Sys.time() < deadline) {
    Sys.sleep(0.1)
  }
  file.create(start)
  for (w in workers) w$wait(seconds * 1000 + 120000)
  res <- lapply(workers, function(w) w$get_result())
  stored <- lapply(res, function(r) dcf::dcf_iterations(memory, run_id = r$run))
  acked <- sum(vapply(res, `[[`, 1L, "ok"))
  rows <- sum(vapply(stored, nrow, 1L))
  c(trials = n, lost = max(0, acked - rows),
    duplicated = sum(vapply(stored, function(s) sum(duplicated(s$iteration)), 1L)) +
      max(0, rows - acked),
    changed = sum(vapply(stored, function(s) sum(s$score != s$iteration), 1L)),
    unclassed = sum(vapply(res, `[[`, 1L, "unclassed")),
    lock_failures = sum(vapply(res, `[[`, 1L, "locked")), rows = rows)
}

# ---- Two experiment processes on one memory -------------------------------------------------

experiment_proc <- function(pkg, lib, faults_load, url, start) {
  faults_load(pkg, lib)
  options(dcf.experiment.poll = 0.5)
  memory <- dcf::dcf_memory(url)
  while (!file.exists(start)) Sys.sleep(0.01)
  ex <- dcf::dcf_experiment(
    targets = "hammer_slim", references = c(hammer_slim = "hammer_claw"),
    conditions = c("raw", "tl", "ml+tl"), runs = 2, reference_runs = 2,
    budget = dcf::dcf_budget(init = 10, infill = 1, final = 1), memory = memory, seed = 1,
    name = "faults"
  )
  nrow(ex$runs)
}

fault_experiments <- function(url) {
  start <- tempfile()
  workers <- lapply(1:2, function(k) faults_bg(experiment_proc, list(url = url, start = start)))
  on.exit(for (w in workers) if (w$is_alive()) w$kill(), add = TRUE)
  Sys.sleep(1)
  file.create(start)
  for (w in workers) w$wait(600000)
  ends <- lapply(workers, function(w) tryCatch(w$get_result(), error = function(e) e))
  memory <- dcf::dcf_memory(url)
  on.exit(dcf::dcf_memory_close(memory), add = TRUE)
  runs <- dcf::dcf_runs(memory)
  units <- 2 + 3 * 2
  c(trials = 2, lost = max(0, units - nrow(unique(runs[c("task", "strategy", "seed")]))),
    duplicated = sum(duplicated(runs[c("task", "strategy", "seed")])) +
      max(0, nrow(asNamespace("dcf")$memory_bounds_list(memory)) - 1),
    changed = sum(runs$status != "finished"),
    unclassed = sum(vapply(ends, function(e) inherits(e, "error"), logical(1))))
}

# ---- Malformed calls ----------------------------------------------------------------------------

# `n` calls drawn from generators across the exported functions and the command line. Each
# must end as a classed error before any evaluation, a run whose failed evaluations are
# recorded as failures, or a clean run (an odd but valid name, stored as given).
fault_malformed <- function(url, n, seed) {
  set.seed(seed)
  memory <- dcf::dcf_memory(url)
  on.exit(dcf::dcf_memory_close(memory), add = TRUE)
  calls <- 0L
  counted <- function(value) {
    force(value)
    function(x) {
      calls <<- calls + 1L
      if (is.function(value)) value(x) else value
    }
  }
  space <- faults_space()
  small <- dcf::dcf_budget(init = 4, infill = 0, final = 1, transfer = 0)
  odd_text <- c("x'; DROP TABLE runs; --", "\u65e5\u672c\u8a9e", "robot \U0001F916",
                "a\nb", "", "   ", "%s%n", "NULL", "\\", "\"quoted\"", strrep("z", 5000), NA)
  bad_numbers <- list(NaN, Inf, -Inf, NA, -1, 0.5, "10", TRUE, c(1, 2), NULL, 1e12, list(1))
  bad_values <- list(NaN, Inf, -Inf, NA, NA_real_, TRUE, FALSE, c(1, 2), "0.5", NULL,
                     list(1), 1i, numeric(), function(x) stop("gripper jammed"),
                     function(x) stop(structure(class = c("odd", "error", "condition"),
                                                list(message = "odd", call = NULL))),
                     function(x) warning("only a warning"))
  bad_urls <- c("sqlite://relative/m.sqlite", "mysql://u:p@h/db", "postgresql://u:p@/",
                "postgresql://h:notaport/db", "", "memory.sqlite", "sqlite:///no/such/dir/m.sqlite",
                "postgresql://u:top/secret@127.0.0.1:1/db", "postgres://127.0.0.1:1/db")
  text_file <- tempfile(fileext = ".sqlite")
  writeLines("not a database", text_file)
  binary_file <- tempfile(fileext = ".sqlite")
  writeBin(as.raw(sample(0:255, 4096, replace = TRUE)), binary_file)
  bad_files <- c(text_file, binary_file, tempdir())
  r_file <- tempfile(fileext = ".R")
  writeLines("objective <- function(x) {", r_file)
  finished <- dcf::dcf_optimize(function(x) sum(x), space = space, task = "malformed base",
                                budget = small, seed = 1, memory = memory, progress = FALSE)
  pick <- function(x) x[[sample.int(length(x), 1L)]]
  generators <- list(
    bounds = function() {
      b <- pick(list(c(1, 0), c(NaN, 1), c(-Inf, Inf), c("a", "b"), c(0, 0), 1, c(0, 1, 2),
                     c(NA, 1)))
      list(expr = function(f) dcf::dcf_optimize(f, space = dcf::dcf_space(a = b), budget = small,
                                                memory = memory, progress = FALSE),
           value = 1)
    },
    budget = function() {
      v <- pick(bad_numbers)
      list(expr = function(f) dcf::dcf_optimize(f, space = space, memory = memory,
                                                budget = dcf::dcf_budget(init = v),
                                                progress = FALSE),
           value = 1)
    },
    seed = function() {
      v <- pick(c(bad_numbers[-c(4, 10)], list("seed", 2^40)))
      list(expr = function(f) dcf::dcf_optimize(f, space = space, memory = memory, seed = v,
                                                budget = small, progress = FALSE), value = 1)
    },
    score = function() {
      v <- pick(bad_values)
      list(expr = function(f) dcf::dcf_optimize(f, space = space, memory = memory, seed = 1,
                                                task = "malformed scores", budget = small,
                                                progress = FALSE),
           value = v, recorded = TRUE)
    },
    names = function() {
      nm <- pick(c(odd_text, "score", "phase", "a_unit", "run_id"))
      list(expr = function(f) {
        sp <- do.call(dcf::dcf_space, stats::setNames(list(c(0, 1), c(0, 1)), c(nm, "a")))
        dcf::dcf_optimize(f, space = sp, memory = memory, task = paste("names", nm),
                          budget = small, seed = 1, progress = FALSE)
      }, value = 1)
    },
    task = function() {
      nm <- pick(odd_text)
      list(expr = function(f) dcf::dcf_optimize(f, space = space, memory = memory, task = nm,
                                                budget = small, seed = 1, progress = FALSE),
           value = 1, task = nm)
    },
    url = function() {
      u <- pick(c(bad_urls, bad_files))
      u <- if (u %in% bad_files) paste0("sqlite://", u) else u
      list(expr = function(f) dcf::dcf_optimize(f, space = space, memory = dcf::dcf_memory(u),
                                                budget = small, progress = FALSE), value = 1)
    },
    resume = function() {
      id <- pick(list(0, -1, 1.5, NA, "1", 99999, finished$run_id, c(1, 2)))
      list(expr = function(f) dcf::dcf_resume(id, f, memory = memory, progress = FALSE),
           value = 1)
    },
    reduce = function() {
      args <- pick(list(list(task = "no such task"), list(task = "malformed base", top = 2),
                        list(task = "malformed base", probs = c(0.9, 0.1)),
                        list(task = character()), list(task = NA_character_),
                        list(task = "malformed base", nrepl = -5)))
      list(expr = function(f) do.call(dcf::dcf_reduce_bounds, c(args, list(memory = memory))),
           value = 1)
    },
    experiment = function() {
      args <- pick(list(list(targets = 1, references = "a"),
                        list(targets = "a", references = "b", conditions = "magic"),
                        list(targets = "a", references = "b", runs = 0),
                        list(targets = "a", references = c(b = "c")),
                        list(targets = "a", references = "b", seed = -1)))
      list(expr = function(f) do.call(dcf::dcf_experiment, c(args, list(memory = memory))),
           value = 1)
    },
    cli = function() {
      args <- pick(list(
        c("launch"), c("optimize", "--init", "-5"), c("optimize", "--init", "abc"),
        c("optimize", "--strategy", "magic"), c("optimize", "--memory", pick(bad_urls)),
        c("optimize", "--objective", "nowhere.R"), c("optimize", "--objective", r_file),
        c("resume"), c("resume", "--run", "abc"), c("resume", "--run", "99999"),
        c("reduce-bounds"), c("compare", "--experiment", text_file),
        c("optimize", "--memory", paste0("sqlite://", pick(bad_files))),
        c("experiment", "--targets", "nonesuch")
      ))
      if (!any(args == "--memory")) args <- c(args, "--memory", url)
      list(cli = args)
    }
  )
  out <- c(trials = 0, lost = 0, duplicated = 0, changed = 0, unclassed = 0, classed = 0,
           recorded = 0, accepted = 0)
  kinds <- rep_len(sample(names(generators)), n)
  for (kind in kinds) {
    case <- generators[[kind]]()
    out[["trials"]] <- out[["trials"]] + 1
    if (!is.null(case$cli)) {
      status <- suppressWarnings(suppressMessages(utils::capture.output(
        s <- dcf::dcf_cli(case$cli)
      )))
      if (s == 2L) {
        out[["classed"]] <- out[["classed"]] + 1
      } else {
        out[["unclassed"]] <- out[["unclassed"]] + 1
        message("unclassed: dcf ", paste(case$cli, collapse = " "), " exited ", s)
      }
      next
    }
    calls <- 0L
    n_before <- nrow(dcf::dcf_iterations(memory))
    res <- tryCatch(suppressWarnings(suppressMessages(case$expr(counted(case$value)))),
                    dcf_error = function(e) e, error = function(e) structure(e, unclassed = TRUE))
    n_new <- nrow(dcf::dcf_iterations(memory)) - n_before
    if (inherits(res, "error")) {
      late <- calls > 0L || n_new > 0L
      if (isTRUE(attr(res, "unclassed")) || late) {
        out[["unclassed"]] <- out[["unclassed"]] + 1
        message("unclassed: ", kind, ": ", conditionMessage(res), if (late) " (late)")
      } else {
        out[["classed"]] <- out[["classed"]] + 1
      }
    } else if (isTRUE(case$recorded)) {
      it <- as.data.frame(res)
      failed <- !is.na(it$error)
      # A bad value is a recorded failure, never a score.
      if (!all(failed)) out[["changed"]] <- out[["changed"]] + 1
      out[["recorded"]] <- out[["recorded"]] + 1
    } else {
      # A valid odd name: stored exactly as given.
      if (!is.null(case$task) && !identical(dcf::dcf_runs(memory)$task[
        dcf::dcf_runs(memory)$run_id == res$run_id], case$task)) {
        out[["changed"]] <- out[["changed"]] + 1
      }
      out[["accepted"]] <- out[["accepted"]] + 1
    }
  }
  # The injection never reached the schema.
  tables <- DBI::dbListTables(memory$con)
  if (!all(c("runs", "evaluations", "tasks") %in% tables)) out[["lost"]] <- out[["lost"]] + 1
  out
}

# ---- The table ----------------------------------------------------------------------------------

faults_row <- function(scenario, backend, x) {
  data.frame(scenario = scenario, backend = backend, trials = x[["trials"]],
             lost = x[["lost"]], duplicated = x[["duplicated"]], changed = x[["changed"]],
             unclassed = x[["unclassed"]],
             other = paste(names(x)[!names(x) %in% c("trials", "lost", "duplicated", "changed",
                                                     "unclassed")],
                           x[!names(x) %in% c("trials", "lost", "duplicated", "changed",
                                              "unclassed")], sep = " ", collapse = ", "))
}

faults_sqlite_url <- function() paste0("sqlite://", tempfile("faults-", fileext = ".sqlite"))

# A fresh schema on the test server for each scenario.
faults_postgres_url <- function(name) {
  base <- Sys.getenv("DCF_TEST_POSTGRES_URL")
  if (!nzchar(base)) return(NULL)
  admin <- dcf::dcf_memory(base)
  on.exit(dcf::dcf_memory_close(admin))
  schema <- sprintf("dcf_faults_%s_%d", name, Sys.getpid())
  DBI::dbExecute(admin$con, paste("DROP SCHEMA IF EXISTS", schema, "CASCADE"))
  DBI::dbExecute(admin$con, paste("CREATE SCHEMA", schema))
  sep <- if (grepl("?", base, fixed = TRUE)) "&" else "?"
  paste0(base, sep, "options=-csearch_path%3D", schema)
}

# `only`: the scenarios to run, among "kill", "restart", "writers", "experiments",
# "malformed" (all by default).
run_faults <- function(quick = FALSE, seed = 1, only = NULL) {
  n_kills <- if (quick) 2L else 20L
  seconds <- if (quick) 5 else 60
  n_malformed <- if (quick) 60L else 200L
  want <- function(what) is.null(only) || what %in% only
  rows <- list()
  add <- function(...) {
    rows[[length(rows) + 1L]] <<- faults_row(...)
    message(paste(utils::capture.output(print(rows[[length(rows)]])), collapse = "\n"))
  }
  pg <- function(name) faults_postgres_url(name)
  if (want("kill")) {
    add("SIGKILL at a random moment, resumed", "SQLite",
        fault_kills(faults_sqlite_url(), n_kills, seed))
    if (!is.null(u <- pg("kill"))) {
      add("SIGKILL at a random moment, resumed", "PostgreSQL",
          fault_kills(u, n_kills, seed + 1))
    }
  }
  dir <- Sys.getenv("DCF_PG_DIR")
  if (want("restart") && nzchar(dir) && !is.null(u <- pg("restart"))) {
    add("pg_ctl restart -m fast mid-run", "PostgreSQL", fault_pg_restart(u, dir))
  }
  if (want("writers")) {
    # The quick subset starts fewer processes: each loads dcf, which costs most of its time.
    n_sqlite <- if (quick) 2L else 4L
    n_pg <- if (quick) 3L else 8L
    add(sprintf("%d writers for %g s", n_sqlite, seconds), "SQLite",
        fault_writers(faults_sqlite_url(), n_sqlite, seconds))
    if (!is.null(u <- pg("writers"))) {
      add(sprintf("%d writers for %g s", n_pg, seconds), "PostgreSQL",
          fault_writers(u, n_pg, seconds))
    }
  }
  # The quick subset leaves these to test-experiment-run.R, which runs the PostgreSQL one.
  if (want("experiments") && !quick) {
    add("two dcf_experiment() processes", "SQLite", fault_experiments(faults_sqlite_url()))
    if (!is.null(u <- pg("experiment"))) {
      add("two dcf_experiment() processes", "PostgreSQL", fault_experiments(u))
    }
  }
  if (want("malformed")) {
    add(sprintf("%d malformed calls", n_malformed), "SQLite",
        fault_malformed(faults_sqlite_url(), n_malformed, seed))
  }
  do.call(rbind, rows)
}

if (sys.nframe() == 0L) {
  args <- commandArgs(trailingOnly = TRUE)
  quick <- "--quick" %in% args
  only <- sub("^--only=", "", grep("^--only=", args, value = TRUE))
  only <- if (length(only)) strsplit(only, ",")[[1]] else NULL
  if (!nzchar(Sys.getenv("DCF_FAULTS_LIB"))) {
    pkgload::load_all(Sys.getenv("DCF_FAULTS_ROOT", "."), quiet = TRUE)
  } else {
    library(dcf, lib.loc = Sys.getenv("DCF_FAULTS_LIB"))
  }
  options(dcf.verbose = FALSE)
  started <- Sys.time()
  table <- run_faults(quick = quick, only = only)
  print(knitr::kable(table, format = "pipe", row.names = FALSE))
  cat(sprintf("\n%s, %.0f s\n", format(Sys.time(), "%Y-%m-%d %H:%M UTC", tz = "UTC"),
              as.numeric(difftime(Sys.time(), started, units = "secs"))))
}
