# The memory's contract suite runs every test_memory() test once per backend: an in-memory
# SQLite database, a SQLite file, and PostgreSQL whenever DCF_TEST_POSTGRES_URL is set (then
# an unreachable server fails those tests; it never skips them).

memory_contract_backends <- function(shared = FALSE) {
  backends <- list(
    list(name = "sqlite-memory", kind = "sqlite-memory", shared = FALSE),
    list(name = "sqlite-file", kind = "sqlite-file", shared = TRUE)
  )
  if (nzchar(Sys.getenv("DCF_TEST_POSTGRES_URL"))) {
    backends <- c(backends, list(list(name = "postgresql", kind = "postgres", shared = TRUE)))
  }
  if (shared) backends <- Filter(function(b) b$shared, backends)
  backends
}

# Defines one test per backend; `code` sees `memory` (a fresh, empty memory), `url` (the URL
# that reopens it, NULL for in-memory SQLite) and `backend`. `shared = TRUE` keeps the
# backends that other processes can open.
test_memory <- function(desc, code, shared = FALSE) {
  code <- substitute(code)
  env <- parent.frame()
  for (backend in memory_contract_backends(shared)) {
    eval(bquote(testthat::test_that(.(paste0(desc, " [", backend$name, "]")), {
      backend <- .(backend)
      url <- local_memory_url(backend)
      memory <- local_memory(url)
      .(code)
    })), env)
  }
}

local_memory <- function(url = "sqlite::memory:", env = parent.frame()) {
  memory <- dcf_memory(url)
  withr::defer(dcf_memory_close(memory), envir = env)
  memory
}

# A URL to a new, empty memory on the backend, deleted when `env` ends.
local_memory_url <- function(backend, env = parent.frame()) {
  switch(backend$kind,
    "sqlite-memory" = "sqlite::memory:",
    "sqlite-file" = {
      dir <- withr::local_tempdir(.local_envir = env)
      paste0("sqlite://", file.path(dir, "memory.sqlite"))
    },
    "postgres" = local_postgres_schema(env)
  )
}

# Each PostgreSQL test gets its own schema in the test database, through libpq's
# search_path option, so tests never see each other's rows.
local_postgres_schema <- function(env = parent.frame()) {
  url <- Sys.getenv("DCF_TEST_POSTGRES_URL")
  admin <- memory_connect(memory_parse_url(url))
  schema <- paste0("dcf_test_", Sys.getpid(), "_", sample.int(1e8, 1L))
  DBI::dbExecute(admin, "SET client_min_messages TO warning")
  quoted <- DBI::dbQuoteIdentifier(admin, schema)
  DBI::dbExecute(admin, paste("CREATE SCHEMA", quoted))
  withr::defer(envir = env, {
    DBI::dbExecute(admin, paste("DROP SCHEMA", quoted, "CASCADE"))
    DBI::dbDisconnect(admin)
  })
  sep <- if (grepl("?", url, fixed = TRUE)) "&" else "?"
  paste0(url, sep, "options=-csearch_path%3D", schema)
}

# The run a test records into.
test_run_info <- function(task = "grasp A", space = grasp_space(), ...) {
  info <- list(
    task = task, space = space, object = NULL, strategy = "raw", reference = NULL,
    seed = 42L, budget = dcf_budget(), bounds = NULL, transfer = NULL,
    settings = list(eqi.beta = 0.65), trials = 15L
  )
  changes <- list(...)
  info[names(changes)] <- changes
  info
}

# Evaluation `i` of a run on `space`: a random point, its score `score`.
test_evaluation <- function(i, space = grasp_space(), score = stats::runif(1, 0, 100),
                            phase = "init") {
  unit <- stats::setNames(stats::runif(length(space$lower)), names(space$lower))
  list(iteration = i, phase = phase, unit = unit, real = space_to_real(space, unit),
       score = score, raw = score, error = NA, duration = 0.1, time = Sys.time(),
       details = list(trials = c(1L, 0L, 1L)))
}

# A finished run of `task` whose evaluations score `scores`, the last one in the final phase.
record_scored_run <- function(memory, task, scores, space = grasp_space()) {
  run <- memory_run_start(memory, test_run_info(task = task, space = space))
  n <- length(scores)
  for (i in seq_len(n)) {
    phase <- if (i == n) "final" else "init"
    memory_record_evaluation(memory, run, test_evaluation(i, space, scores[[i]], phase))
  }
  last <- test_evaluation(n, space)
  memory_run_finish(memory, run, list(unit = last$unit, real = last$real,
                                      predicted = scores[[n]], final_mean = scores[[n]]))
  run
}

# A memory with two tasks: "grasp A" (three runs, two finished) and "push" (its own space).
fill_test_memory <- function(memory) {
  runs <- integer()
  for (r in 1:3) {
    run <- memory_run_start(memory, test_run_info(object = "A", strategy = "raw"))
    for (i in 1:12) {
      phase <- if (i <= 10) "init" else "infill"
      memory_record_evaluation(memory, run, test_evaluation(i, score = 10 * r + i, phase = phase))
    }
    memory_record_evaluation(memory, run, test_evaluation(13, score = 1000, phase = "final"))
    runs <- c(runs, run)
  }
  push <- dcf_space(speed = c(0.1, 2), force = c(5, 40))
  other <- memory_run_start(memory, test_run_info(task = "push", space = push))
  memory_record_evaluation(memory, other, test_evaluation(1, space = push, score = 5000))
  c(runs, other)
}

# Where a worker process finds dcf: the source tree under load_all(), else the library.
dcf_source_path <- function() {
  if (!pkgload::is_dev_package("dcf")) return("")
  pkgload::pkg_path(testthat::test_path())
}

# The line of R that loads dcf in a fresh R process as the tests load it (the source tree, or
# the installed package); `attach = FALSE` leaves it loaded, not attached, as inst/bin/dcf.
dcf_load_code <- function(attach = TRUE) {
  pkg <- dcf_source_path()
  if (!nzchar(pkg)) return(if (attach) "library(dcf)" else "loadNamespace('dcf')")
  sprintf(paste0("suppressMessages(pkgload::load_all(%s, quiet = TRUE, helpers = FALSE, ",
                 "attach = %s, attach_testthat = FALSE))"), deparse(pkg), attach)
}

# The PostgreSQL backend, for the tests that only it can run (a server's connection loss).
postgres_backend <- function() {
  testthat::skip_if_not(nzchar(Sys.getenv("DCF_TEST_POSTGRES_URL")),
                        "DCF_TEST_POSTGRES_URL is not set")
  list(name = "postgresql", kind = "postgres", shared = TRUE)
}

# A PostgreSQL server out of reach for `memory`, as seen from this process: its database
# takes no new connection (`admin`'s existing one goes on) and `memory`'s connection is
# cut. `cut()` starts the outage, `restore()` ends it (also when `env` ends).
local_postgres_outage <- function(memory, admin, env = parent.frame()) {
  database <- DBI::dbQuoteIdentifier(
    admin$con, DBI::dbGetQuery(admin$con, "SELECT current_database() AS d")$d
  )
  limit <- function(n) {
    DBI::dbExecute(admin$con, paste("ALTER DATABASE", database, "CONNECTION LIMIT", n))
  }
  withr::defer(limit(-1), envir = env)
  list(
    cut = function() {
      limit(0)
      pid <- DBI::dbGetQuery(memory$con, "SELECT pg_backend_pid() AS pid")$pid
      DBI::dbGetQuery(admin$con, "SELECT pg_terminate_backend($1)", params = list(pid))
    },
    restore = function() limit(-1)
  )
}

# Another process holds the write lock of the SQLite file at `path` for `seconds`: returns
# once it holds it. The process is killed when `env` ends.
local_sqlite_lock <- function(path, seconds, env = parent.frame()) {
  ready <- withr::local_tempfile(.local_envir = env)
  locker <- callr::r_bg(function(path, seconds, ready) {
    con <- DBI::dbConnect(RSQLite::SQLite(), path)
    DBI::dbExecute(con, "BEGIN IMMEDIATE")
    writeLines("locked", ready)
    Sys.sleep(seconds)
    DBI::dbExecute(con, "ROLLBACK")
    DBI::dbDisconnect(con)
  }, list(path = path, seconds = seconds, ready = ready))
  withr::defer(if (locker$is_alive()) locker$kill(), envir = env)
  deadline <- Sys.time() + 30
  while (!file.exists(ready) && locker$is_alive() && Sys.time() < deadline) Sys.sleep(0.05)
  if (!file.exists(ready)) stop("The locking process did not start: ", locker$read_all_error())
  locker
}

# A SQLite file memory out of reach, as from this process: its connection is closed and its
# folder moved away, so every reconnection fails. `restore()` moves the folder back (also when
# `env` ends).
local_sqlite_outage <- function(memory, env = parent.frame()) {
  dir <- dirname(memory$path)
  away <- paste0(dir, "-away")
  restore <- function() if (dir.exists(away)) file.rename(away, dir)
  withr::defer(restore(), envir = env)
  DBI::dbDisconnect(memory$con)
  file.rename(dir, away)
  list(restore = restore)
}

# Another PostgreSQL session holds `table` of the memory at `url` locked in SHARE mode (no
# writes) for `seconds`, as an admin's forgotten `BEGIN; LOCK ...` would: returns once it
# holds the lock. The process is killed when `env` ends.
local_postgres_lock <- function(url, table, seconds, env = parent.frame()) {
  ready <- withr::local_tempfile(.local_envir = env)
  locker <- callr::r_bg(function(args, table, seconds, ready) {
    con <- do.call(DBI::dbConnect, c(list(RPostgres::Postgres()), args))
    DBI::dbExecute(con, "BEGIN")
    DBI::dbExecute(con, paste("LOCK TABLE", table, "IN SHARE MODE"))
    writeLines("locked", ready)
    Sys.sleep(seconds)
    DBI::dbExecute(con, "ROLLBACK")
    DBI::dbDisconnect(con)
  }, list(args = memory_parse_url(url)$args, table = table, seconds = seconds, ready = ready))
  withr::defer(if (locker$is_alive()) locker$kill(), envir = env)
  deadline <- Sys.time() + 30
  while (!file.exists(ready) && locker$is_alive() && Sys.time() < deadline) Sys.sleep(0.05)
  if (!file.exists(ready)) stop("The locking process did not start: ", locker$read_all_error())
  locker
}

# Worker processes (callr::r_bg) get only their arguments: they load dcf the way the tests
# did and open the memory from its URL.

# Four processes open a new memory at once (the migration race), each records a run on
# one shared new task (the task race), then all try every iteration of one run with its
# owner's token (the iteration race: workers of one owner): each iteration must be won
# exactly once.
race_worker <- function(pkg, fresh_url, url, race_run, token, dir, k, n) {
  if (file.exists(file.path(pkg, "DESCRIPTION")) && dir.exists(file.path(pkg, "R"))) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  ns <- asNamespace("dcf")
  barrier <- function(name) {
    file.create(file.path(dir, paste0(name, "-", k)))
    while (length(list.files(dir, paste0("^", name, "-"))) < 4L) Sys.sleep(0.01)
  }
  space <- ns$grasp_space()
  ev <- function(i, score) {
    unit <- stats::setNames(stats::runif(9), names(space$lower))
    list(iteration = i, phase = "init", unit = unit, real = ns$space_to_real(space, unit),
         score = score)
  }
  barrier("open")
  fresh <- ns$dcf_memory(fresh_url)
  info <- list(task = "grasp new", space = space, object = "new", strategy = "raw",
               budget = ns$dcf_budget(), settings = list(worker = k))
  run <- ns$memory_run_start(fresh, info)
  for (i in seq_len(n)) ns$memory_record_evaluation(fresh, run, ev(i, 100 * k + i))
  last <- ev(n + 1L, 0)
  ns$memory_run_finish(fresh, run, list(unit = last$unit, real = last$real, predicted = k,
                                        final_mean = k))
  main <- ns$dcf_memory(url)
  barrier("race")
  wins <- 0L
  for (i in sample(n)) {
    won <- tryCatch({
      ns$memory_record_evaluation(main, race_run, ev(i, k), token = token)
      TRUE
    }, dcf_error_memory = function(e) FALSE)
    wins <- wins + won
  }
  list(run = run, wins = wins)
}

# Records evaluations one by one until it is killed.
slow_worker <- function(pkg, url, run) {
  if (file.exists(file.path(pkg, "DESCRIPTION")) && dir.exists(file.path(pkg, "R"))) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  ns <- asNamespace("dcf")
  memory <- ns$dcf_memory(url)
  ns$memory_run_claim(memory, run)
  space <- ns$grasp_space()
  for (i in 1:10000) {
    unit <- stats::setNames(stats::runif(9), names(space$lower))
    ns$memory_record_evaluation(memory, run, list(
      iteration = i, phase = "init", unit = unit, real = ns$space_to_real(space, unit),
      score = i
    ))
    Sys.sleep(0.05)
  }
}

# Replaces one of dcf's own functions or values until `env` ends, to put a fault or another
# process's step at an exact place (testthat 3.1.6 has no local_mocked_bindings()).
local_package_binding <- function(name, value, env = parent.frame()) {
  ns <- environment(memory_run_start)
  original <- get(name, envir = ns)
  rlang::env_binding_unlock(ns, name)
  assign(name, value, envir = ns)
  withr::defer({
    assign(name, original, envir = ns)
    rlang::env_binding_lock(ns, name)
  }, envir = env)
}

# Forgets a task once, by `forget(memory, task, task_id)`, between a run start's ensure of it
# and the run's insert: another process's dcf_forget() committing in between. The returned
# environment's `forgotten` says whether it did.
local_forget_at_start <- function(forget, env = parent.frame()) {
  ensure <- memory_task_ensure
  state <- new.env(parent = emptyenv())
  state$forgotten <- FALSE
  local_package_binding("memory_task_ensure", function(memory, task, ...) {
    id <- ensure(memory, task, ...)
    if (!state$forgotten) {
      state$forgotten <- TRUE
      forget(memory, task, id)
    }
    id
  }, env = env)
  state
}

# Sets LC_NUMERIC to a decimal-comma locale (German, built with localedef into a temporary
# folder when the system has none) until the end of the calling test; skips where no locale
# can be had.
local_decimal_comma <- function(env = parent.frame()) {
  old <- Sys.getlocale("LC_NUMERIC")
  if (!nzchar(Sys.which("localedef"))) testthat::skip("no localedef to build a decimal-comma locale")
  dir <- withr::local_tempdir(.local_envir = env)
  built <- system2("localedef", c("-i", "de_DE", "-f", "UTF-8", file.path(dir, "de_DE.UTF-8")),
                   stdout = FALSE, stderr = FALSE)
  if (built != 0L) testthat::skip("localedef could not build de_DE.UTF-8")
  withr::local_envvar(LOCPATH = dir, .local_envir = env)
  if (!nzchar(suppressWarnings(Sys.setlocale("LC_NUMERIC", "de_DE.UTF-8")))) {
    testthat::skip("the built de_DE.UTF-8 locale can't be set")
  }
  withr::defer(suppressWarnings(Sys.setlocale("LC_NUMERIC", old)), envir = env)
  invisible(dir)
}

# A SQLite memory file changed by `versions_sql` (as another dcf left it), closed and in the
# rollback journal, so that a WAL switch would show; deleted when `env` ends.
local_refused_memory_file <- function(versions_sql, env = parent.frame()) {
  path <- file.path(withr::local_tempdir(.local_envir = env), "memory.sqlite")
  dcf_memory_close(dcf_memory(paste0("sqlite://", path)))
  con <- DBI::dbConnect(RSQLite::SQLite(), path)
  DBI::dbExecute(con, versions_sql)
  DBI::dbGetQuery(con, "PRAGMA journal_mode = DELETE")
  DBI::dbDisconnect(con)
  path
}

# `fun(ns, ...)` (ns: dcf's namespace, loaded as the tests load it) run by a user who may
# read but not write `paths`, which this user made; its value, a character vector. Root
# writes anywhere: it runs as `nobody`, to whom root's files (0644) and folders (0755) are
# read-only, and `writable` folders are opened to (0777). Another user takes its own write
# permission off `paths` while `fun` runs here.
run_without_write <- function(paths, fun, ..., writable = character()) {
  skip_on_os("windows")
  args <- list(...)
  if (!identical(unname(Sys.info()[["effective_user"]]), "root")) {
    modes <- file.info(paths)$mode
    Sys.chmod(paths, as.octmode(bitwAnd(as.integer(modes), bitwNot(146L))), use_umask = FALSE)
    withr::defer(Sys.chmod(paths, modes, use_umask = FALSE))
    return(do.call(fun, c(list(asNamespace("dcf")), args)))
  }
  skip_if(!nzchar(Sys.which("runuser")), "no runuser to run as another user")
  dirs <- paths[dir.exists(paths)]
  Sys.chmod(dirs, "0755")
  Sys.chmod(setdiff(paths, dirs), "0644")
  Sys.chmod(writable, "0777", use_umask = FALSE)
  script <- withr::local_tempfile(tmpdir = "/tmp", fileext = ".R")
  writeLines(c(dcf_load_code(), paste("fun <-", paste(deparse(fun), collapse = "\n")),
               sprintf("writeLines(do.call(fun, c(list(asNamespace(\"dcf\")), %s)))",
                       paste(deparse(args), collapse = ""))),
             script)
  Sys.chmod(script, "0644")
  suppressWarnings(system2("runuser", c("-u", "nobody", "--", "env", "HOME=/tmp",
                                        file.path(R.home("bin"), "Rscript"), "--vanilla",
                                        script),
                           stdout = TRUE, stderr = TRUE))
}

# A SQLite memory as a dcf of schema `version` left it (its migrations up to that one, WAL),
# closed, in a new folder under /tmp (which other users may enter); its path.
local_old_memory_file <- function(version, env = parent.frame()) {
  path <- file.path(withr::local_tempdir(tmpdir = "/tmp", .local_envir = env), "m.sqlite")
  con <- DBI::dbConnect(RSQLite::SQLite(), path)
  on.exit(DBI::dbDisconnect(con))
  DBI::dbGetQuery(con, "PRAGMA journal_mode = WAL")
  DBI::dbExecute(con, paste("CREATE TABLE schema_version (version INTEGER PRIMARY KEY,",
                            "name TEXT NOT NULL, applied_at DOUBLE PRECISION NOT NULL)"))
  migrations <- memory_migrations()
  for (i in which(migrations$version <= version)) {
    for (statement in memory_sql_statements(migrations$path[[i]], "sqlite")) {
      DBI::dbExecute(con, statement)
    }
    DBI::dbExecute(con, "INSERT INTO schema_version VALUES ($1, $2, 0)",
                   params = list(migrations$version[[i]], migrations$name[[i]]))
  }
  path
}

# The runs dcf_resume() would take over without `force`, as memory_run_claim() decides: every
# run not finished (interrupted, failed) nor driven by ask/tell, a running one only once its
# owner is provably gone (memory_runs_owner_gone()).
resumable_runs <- function(memory, stale_after = 600) {
  runs <- dcf_runs(memory)
  runs <- runs[runs$status != "finished", , drop = FALSE]
  runs <- runs[!runs$run_id %in% memory_proposal_runs(memory, runs$run_id), , drop = FALSE]
  owners <- memory_do(memory, function() {
    owners <- db_get(memory, paste("SELECT run_id, status,", owner_columns(memory),
                                   "FROM runs WHERE status = 'running'"))
    owners$owner_gone <- memory_runs_owner_gone(memory, owners, stale_after)
    owners
  })
  free <- runs$status != "running" | !is.na(owners$owner_gone[match(runs$run_id, owners$run_id)])
  runs[free, , drop = FALSE]
}
