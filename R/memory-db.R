# Talking to the memory's database: queries, transactions, and what
# happens when a query fails or the connection is lost (a classed error, or a bounded
# reconnection for memories opened from a URL).

# Numbers cross to and from the drivers as text on some backends: with C's decimal point
# whatever the session's LC_NUMERIC is (with_c_numeric()).
db_get <- function(memory, sql, params = NULL) {
  if (length(params) == 0L) return(with_c_numeric(DBI::dbGetQuery(memory$con, sql)))
  with_c_numeric(DBI::dbGetQuery(memory$con, sql, params = unname(params)))
}

db_exec <- function(memory, sql, params = NULL) {
  if (length(params) == 0L) return(with_c_numeric(DBI::dbExecute(memory$con, sql)))
  with_c_numeric(DBI::dbExecute(memory$con, sql, params = unname(params)))
}

# Inserts a row and returns its generated key; RETURNING works in SQLite >= 3.35 too.
db_insert_id <- function(memory, sql, params, key) {
  as.integer(db_get(memory, paste(sql, "RETURNING", key), params)[[1]])
}

# A write transaction as the dialect begins and ends one (see R/memory-dialect.R).
memory_transaction <- function(memory, f) {
  dialect <- memory_dialect(memory)
  committed <- FALSE
  # A statement that failed may leave its result set open (RPostgres, when binding fails):
  # the rollback closes it, and that is no news worth a warning. Armed, and the flag set,
  # before BEGIN: a Ctrl-C as BEGIN returns would otherwise leave the transaction open, and
  # a SQLite file's write lock held by this session for good.
  on.exit({
    if (!committed) try(suppressWarnings(dialect$rollback(memory$con)), silent = TRUE)
    memory$transaction <- FALSE
  }, add = TRUE)
  memory$transaction <- TRUE
  dialect$begin(memory$con)
  out <- f()
  dialect$commit(memory$con)
  committed <- TRUE
  out
}

# Rolls back the transaction in flight, if any. A calling handler (a Ctrl-C's, which runs
# before the stack unwinds) that writes to the memory calls it first: the statement it
# interrupted would otherwise hold its transaction open, and the handler's own would nest.
memory_abandon_transaction <- function(memory) {
  if (!isTRUE(memory$transaction)) return(invisible(FALSE))
  try(suppressWarnings(memory_dialect(memory)$rollback(memory$con)), silent = TRUE)
  memory$transaction <- FALSE
  invisible(TRUE)
}

# Runs `f()` (in a transaction when asked) and turns database failures into classed errors.
# When the connection was lost and the memory knows its URL, it reconnects (a bounded number
# of tries) and runs `f()` again. A lost COMMIT may have succeeded: `done()`, when given,
# tells whether the work is already in the memory, so it is not done twice.
memory_do <- function(memory, f, transaction = FALSE, done = NULL,
                      call = rlang::caller_env()) {
  for (attempt in 1:3) {
    result <- tryCatch(
      list(value = if (transaction) memory_transaction(memory, f) else f()),
      error = function(e) list(error = e)
    )
    e <- result$error
    if (is.null(e)) return(result$value)
    if (inherits(e, "dcf_error")) stop(e)
    if (!memory_lost(memory, e)) memory_abort_query(memory, e, call)
    memory_reconnect(memory, e, call)
    if (!is.null(done) && isTRUE(tryCatch(done(), error = function(e) FALSE))) {
      return(invisible(NULL))
    }
  }
  dcf_abort("The connection to the memory keeps failing.", class = "memory_connect",
            parent = e, call = call)
}

# RPostgres resets a broken connection by itself at its next use, so a connection that
# works again may still have lost the transaction in flight: the message tells, or, in a
# language dcf can't read, the new server session (memory_session_reset()).
memory_lost <- function(memory, e) {
  lost <- paste(
    "server closed the connection", "terminating connection", "no connection to the server",
    "could not connect", "connection to server", "lost connection", "could not receive data",
    "could not send data", "broken pipe", "connection reset", "ssl syscall",
    sep = "|"
  )
  grepl(lost, conditionMessage(e), ignore.case = TRUE) || !memory_alive(memory) ||
    memory_session_reset(memory)
}

# Whether the connection is another server session than the one memory_configure() set up:
# the driver reconnected under dcf, so the transaction in flight and the session's settings
# are gone (memory_reconnect() sets them again).
memory_session_reset <- function(memory) {
  now <- tryCatch(memory_dialect(memory)$session(memory$con), error = function(e) NA)
  !identical(now, memory$session)
}

# A connection whose driver still holds a transaction that dcf no longer runs lost it: its
# ROLLBACK could not reach the server (RPostgres then keeps its flag, and every later BEGIN
# fails with "Nested transactions not supported"). Only a new connection is usable again.
memory_alive <- function(memory) {
  stale <- !isTRUE(memory$transaction) && memory_dialect(memory)$in_transaction(memory$con)
  DBI::dbIsValid(memory$con) && !stale &&
    tryCatch(is.data.frame(DBI::dbGetQuery(memory$con, "SELECT 1")), error = function(e) FALSE)
}

# A lock held past the time a query may wait for it, or a full disk, is no failed query but
# a memory out of reach for a while: classes of their own, under dcf_error_memory_connect,
# so that a run holds its evaluation until the lock is free or there is room, as it does
# through a server's outage. The dialect says how its driver words such a failure (see
# memory_dialects).
memory_abort_query <- function(memory, e, call) {
  dialect <- memory_dialect(memory)
  if (memory_failed_as(dialect$locked$pattern, e)) {
    # Pasted, not interpolated: cli reads the markup the dialect's words hold.
    dcf_abort(c(paste0("The memory is locked: ", dialect$locked$why, "."), i = dialect$locked$hint),
              class = "memory_locked", parent = e, call = call)
  }
  # A full disk is a memory out of reach too: freeing space lets the same write through.
  if (memory_failed_as(dialect$full$pattern, e)) {
    dcf_abort(c("The memory can't write: its disk is full (or failing).",
                i = "Free space on the disk that holds it."),
              class = "memory_full", parent = e, call = call)
  }
  if (memory_failed_as(dialect$read_only$pattern, e)) {
    where <- dialect$describe(memory)
    dcf_abort(c(paste0("Can't write to the memory ({where}): ", dialect$read_only$why, "."),
                i = dialect$read_only$hint),
              class = "memory_query", parent = e, call = call)
  }
  dcf_abort("The memory couldn't carry out a query.", class = "memory_query", parent = e,
            call = call)
}

# Whether a driver's error message matches `pattern` (NULL: a failure the dialect never has).
memory_failed_as <- function(pattern, e) {
  !is.null(pattern) && grepl(pattern, conditionMessage(e), ignore.case = TRUE)
}

# TRUE once the session's settings are set; FALSE when the connection failed meanwhile.
memory_try_configure <- function(memory) {
  tryCatch({
    memory_configure(memory)
    TRUE
  }, error = function(e) FALSE)
}

# Reconnects with exponential back-off, `getOption("dcf.memory.reconnect", 3)` tries. How
# to go on is the caller's to say (a run's hold names dcf_resume(), a tell says to tell
# again, a read needs nothing).
memory_reconnect <- function(memory, e, call) {
  where <- memory_redact_url(memory$url)
  tries <- as.integer(getOption("dcf.memory.reconnect", 3L))
  # The driver reconnected: the session's settings are gone, set them again. The connection
  # may drop again before they are set: then a new one is opened, as for any lost one.
  if (tries > 0L && memory_alive(memory) && memory_try_configure(memory)) {
    return(invisible(memory))
  }
  if (!memory$owned || is.null(memory_url(memory))) {
    dcf_abort(c("Lost the connection to the memory ({where}).",
                i = "A memory opened on a DBI connection or in memory can't reconnect."),
              class = "memory_connect", parent = e, call = call)
  }
  spec <- list(dialect = memory$dialect, path = memory$path, args = memory$args,
               url = memory$url, read_only = memory$read_only)
  for (k in seq_len(tries)) {
    Sys.sleep(0.5 * 2^(k - 1))
    con <- tryCatch(memory_connect(spec, call = call), dcf_error = function(e) NULL)
    if (!is.null(con)) {
      # The lost connection may be closed already: its driver's word on that is no news.
      try(suppressWarnings(DBI::dbDisconnect(memory$con)), silent = TRUE)
      memory$con <- con
      # A server still starting (or dropping connections) may refuse the session's settings.
      if (memory_try_configure(memory)) return(invisible(memory))
    }
  }
  dcf_abort(c("Lost the connection to the memory at {.val {where}}.",
              x = "Couldn't reconnect after {tries} tr{?y/ies}.",
              i = "Nothing half-written was kept."),
            class = "memory_connect", parent = e, call = call)
}
