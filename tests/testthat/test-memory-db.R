test_that("a write lock held past the busy timeout is dcf_error_memory_locked, held by a run", {
  withr::local_options(dcf.memory.busy_timeout = 200L)
  path <- file.path(withr::local_tempdir(), "memory.sqlite")
  memory <- local_memory(paste0("sqlite://", path))
  run <- memory_run_start(memory, test_run_info())
  locker <- local_sqlite_lock(path, 3)
  err <- expect_error(memory_record_evaluation(memory, run, test_evaluation(1)),
                      class = "dcf_error_memory_locked")
  expect_s3_class(err, "dcf_error_memory_connect")
  expect_match(conditionMessage(err), "busy timeout")
  # The loop's write holds the evaluation until the lock is free, then writes it once.
  expect_message(expect_message(record_held_evaluation(memory, run, test_evaluation(1)),
                                "is held"), "memory is back")
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1L)
})

test_that("a lock that outlasts the hold stops the run clearly, and it can be resumed", {
  withr::local_options(dcf.memory.busy_timeout = 100L, dcf.memory.hold = 1, dcf.verbose = FALSE)
  path <- file.path(withr::local_tempdir(), "memory.sqlite")
  url <- paste0("sqlite://", path)
  memory <- local_memory(url)
  other <- local_memory(url)
  locker <- DBI::dbConnect(RSQLite::SQLite(), path)
  withr::defer(DBI::dbDisconnect(locker))
  n <- 0
  f <- function(x) {
    n <<- n + 1
    if (n == 3) DBI::dbExecute(locker, "BEGIN IMMEDIATE")
    sum(x)
  }
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  err <- expect_warning(
    expect_error(dcf_optimize(f, space = space, task = "locked", budget = budget, seed = 1,
                              memory = memory),
                 "memory was locked for 1 s", class = "dcf_error_memory_locked"),
    class = "dcf_warning_memory"
  )
  DBI::dbExecute(locker, "ROLLBACK")
  expect_identical(dcf_iterations(other)$iteration, 1:2)
  run <- dcf_runs(other)$run_id
  expect_true(run %in% resumable_runs(other, stale_after = 0)$run_id)
  resumed <- dcf_resume(run, function(x) sum(x), memory = other, stale_after = 0)
  expect_identical(dcf_iterations(other)$iteration, 1:6)
  expect_identical(dcf_runs(other)$status, "finished")
})

test_that("a connection that drops again while its settings are restored is replaced", {
  withr::local_options(dcf.memory.reconnect = 1L)
  memory <- local_memory(paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite")))
  configure <- memory_configure
  drops <- 1L
  local_package_binding("memory_configure", function(memory) {
    if (drops > 0L) {
      drops <<- drops - 1L
      stop("server closed the connection unexpectedly")
    }
    configure(memory)
  })
  lost <- TRUE
  answer <- memory_do(memory, function() {
    if (lost) {
      lost <<- FALSE
      stop("server closed the connection unexpectedly")
    }
    42
  })
  expect_identical(answer, 42)
  # A connection that keeps dropping fails classed, never with the driver's bare error.
  drops <- 10L
  lost <- TRUE
  expect_error(memory_do(memory, function() stop("server closed the connection unexpectedly")),
               class = "dcf_error_memory_connect")
})

test_that("a transaction lost with its connection is not taken for a nested one", {
  memory <- local_memory(local_memory_url(postgres_backend()))
  run <- memory_run_start(memory, test_run_info())
  # The connection drops in a transaction, and its ROLLBACK can't reach the server either:
  # RPostgres still believes the transaction open.
  dialects <- memory_dialects
  rollback <- dialects$postgres$rollback
  unreachable <- TRUE
  dialects$postgres$rollback <- function(con) {
    if (unreachable) {
      unreachable <<- FALSE
      stop("server closed the connection unexpectedly")
    }
    rollback(con)
  }
  local_package_binding("memory_dialects", dialects)
  lost <- TRUE
  memory_do(memory, transaction = TRUE, function() {
    if (lost) {
      lost <<- FALSE
      stop("server closed the connection unexpectedly")
    }
    db_exec(memory, "UPDATE runs SET notes = $1 WHERE run_id = $2", list("kept", run))
  })
  memory_record_evaluation(memory, run, test_evaluation(1))
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1L)
})

test_that("a PostgreSQL write blocked by another session's lock is bounded, held, then written", {
  withr::local_options(dcf.memory.busy_timeout = 300L)
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  run <- memory_run_start(memory, test_run_info())
  locker <- local_postgres_lock(url, "evaluations", 4)
  err <- expect_error(memory_record_evaluation(memory, run, test_evaluation(1)),
                      class = "dcf_error_memory_locked")
  expect_match(conditionMessage(err), "lock_timeout")
  # The loop's write holds the evaluation until the lock is free, then writes it once.
  expect_message(expect_message(record_held_evaluation(memory, run, test_evaluation(1)),
                                "is held"), "memory is back")
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1L)
})

test_that("a PostgreSQL statement_timeout is a memory locked for a while, not a failed query", {
  memory <- local_memory(local_memory_url(postgres_backend()))
  DBI::dbExecute(memory$con, "SET statement_timeout = 50")
  err <- expect_error(memory_do(memory, function() db_get(memory, "SELECT pg_sleep(1)")),
                      class = "dcf_error_memory_locked")
  expect_match(conditionMessage(err), "statement_timeout")
})

test_that("a full disk holds the evaluation, then stops saying to free space and resume", {
  withr::local_options(dcf.memory.hold = 1, dcf.verbose = FALSE)
  memory <- local_memory(paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite")))
  run <- memory_run_start(memory, test_run_info())
  # A file that may not grow (SQLite's max_page_count) fails a write as a full disk does.
  pages <- DBI::dbGetQuery(memory$con, "PRAGMA page_count")[[1]]
  DBI::dbGetQuery(memory$con, paste("PRAGMA max_page_count =", pages))
  ev <- test_evaluation(1)
  ev$details <- list(log = strrep("x", 2e5))
  err <- expect_error(memory_record_evaluation(memory, run, ev), class = "dcf_error_memory_full")
  expect_s3_class(err, "dcf_error_memory_connect")
  expect_match(conditionMessage(err), "disk is full")
  err <- expect_error(record_held_evaluation(memory, run, ev), "disk was full for 1 s",
                      class = "dcf_error_memory_full")
  expect_match(conditionMessage(err), "Free space.*dcf_resume")
  # With room again, the same connection writes it.
  DBI::dbGetQuery(memory$con, "PRAGMA max_page_count = 1073741823")
  record_held_evaluation(memory, run, ev)
  expect_identical(memory_run_evaluations(memory, run)$iteration, 1L)
})

test_that("a read that can't reconnect fails classed, with no word of dcf_resume()", {
  withr::local_options(dcf.memory.reconnect = 1L)
  memory <- local_memory(paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite")))
  outage <- local_sqlite_outage(memory)
  err <- expect_error(dcf_runs(memory), "Couldn't reconnect", class = "dcf_error_memory_connect")
  expect_no_match(conditionMessage(err), "dcf_resume")
  outage$restore()
  expect_identical(nrow(dcf_runs(memory)), 0L)
})

test_that("a memory that can't be written says that its file or folder is read-only", {
  path <- file.path(withr::local_tempdir(), "memory.sqlite")
  memory <- local_memory(paste0("sqlite://", path))
  # A connection that can't write stands for a file of mode 0444 or a read-only folder
  # (root ignores modes: chmod would not do).
  writable <- memory$con
  memory$con <- DBI::dbConnect(RSQLite::SQLite(), path, flags = RSQLite::SQLITE_RO)
  withr::defer(DBI::dbDisconnect(writable))
  err <- expect_error(memory_run_start(memory, test_run_info()), class = "dcf_error_memory_query")
  expect_match(conditionMessage(err), "folder that holds it, can't be written")
  expect_match(conditionMessage(err), path, fixed = TRUE)
})

test_that("a PostgreSQL session that can't write says so, and a full server disk holds the write", {
  memory <- local_memory(local_memory_url(postgres_backend()))
  # As on a standby, or for a role or database with default_transaction_read_only.
  DBI::dbExecute(memory$con, "SET SESSION CHARACTERISTICS AS TRANSACTION READ ONLY")
  err <- expect_error(memory_run_start(memory, test_run_info()), class = "dcf_error_memory_query")
  expect_match(conditionMessage(err), "its session is read-only")
  expect_match(conditionMessage(err), "primary server")
  DBI::dbExecute(memory$con, "SET SESSION CHARACTERISTICS AS TRANSACTION READ WRITE")
  # The server's words for a disk with no room (SQLSTATE 53100): a full disk, held like one.
  err <- expect_error(memory_do(memory, function() {
    stop('ERROR:  could not extend file "base/16384/16402": No space left on device')
  }), class = "dcf_error_memory_full")
  expect_s3_class(err, "dcf_error_memory_connect")
})

test_that("a connection the driver reset under dcf is lost, in any language, and set up again", {
  withr::local_options(dcf.memory.busy_timeout = 1234L)
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  admin <- local_memory(url)
  pid <- DBI::dbGetQuery(memory$con, "SELECT pg_backend_pid() AS pid")$pid
  DBI::dbGetQuery(admin$con, "SELECT pg_terminate_backend($1)", params = list(pid))
  # RPostgres reconnects at the next use without a word; the failure itself is worded in the
  # server's language, here not one dcf reads.
  failed <- FALSE
  answer <- memory_do(memory, function() {
    tryCatch(db_get(memory, "SELECT 42 AS answer")$answer, error = function(e) {
      failed <<- TRUE
      stop("FATAL:  Verbindung wird abgebrochen aufgrund von Anweisung des Administrators")
    })
  })
  expect_true(failed)
  expect_identical(answer, 42L)
  expect_false(identical(DBI::dbGetQuery(memory$con, "SELECT pg_backend_pid() AS pid")$pid, pid))
  # The new session has the memory's settings.
  expect_identical(DBI::dbGetQuery(memory$con, "SHOW lock_timeout")[[1]], "1234ms")
})

test_that("a PostgreSQL session speaks English to dcf where its role may be set so", {
  memory <- local_memory(local_memory_url(postgres_backend()))
  may <- DBI::dbGetQuery(memory$con, paste(
    "SELECT rolsuper OR has_parameter_privilege('lc_messages', 'SET') AS may",
    "FROM pg_roles WHERE rolname = current_user"
  ))$may
  skip_if_not(isTRUE(may), "the test role may not set lc_messages")
  expect_true(messages_in_english(DBI::dbGetQuery(memory$con, "SHOW lc_messages")[[1]]))
})

test_that("a PostgreSQL session in another language is warned of once per memory", {
  url <- local_memory_url(postgres_backend())
  local_package_binding("postgres_set_messages_english", function(con) FALSE)
  local_package_binding("postgres_session_messages", function(con) {
    list(lc_messages = "de_DE.UTF-8", role = "robot cell")
  })
  w <- expect_warning(first <- dcf_memory(url), class = "dcf_warning_memory_locale")
  withr::defer(dcf_memory_close(first))
  expect_match(conditionMessage(w), "de_DE.UTF-8", fixed = TRUE)
  expect_match(conditionMessage(w), "ALTER ROLE \"robot cell\" SET lc_messages = 'C'",
               fixed = TRUE)
  expect_match(conditionMessage(w), "GRANT SET ON PARAMETER lc_messages TO \"robot cell\"",
               fixed = TRUE)
  expect_no_warning(second <- dcf_memory(url))
  dcf_memory_close(second)
})

test_that("C, POSIX and English are the languages dcf reads PostgreSQL's messages in", {
  expect_identical(
    messages_in_english(c("C", "C.UTF-8", "POSIX", "en_US.UTF-8", "en_GB", "english",
                          "de_DE.UTF-8", "fr_FR", "")),
    c(TRUE, TRUE, TRUE, TRUE, TRUE, FALSE, FALSE, FALSE, FALSE)
  )
})
