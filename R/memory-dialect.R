# Everything that differs between the memory's two SQL dialects, in one place (in the
# spirit of dbplyr's backend files): the connection class, connecting, per-connection
# settings, how a write transaction begins, ends and is undone, the lock that serialises
# migrations, the schema's generated key and how a memory describes itself. The rest of the
# memory asks memory_dialect() and never tests the dialect itself.

# Top-level, so that R CMD check sees the drivers the memory uses.
memory_connect_sqlite <- function(path, read_only = FALSE) {
  if (path != ":memory:") check_sqlite_path_length(path)
  if (path != ":memory:" && !dir.exists(dirname(path))) {
    dcf_abort("Can't open the memory at {.file {path}}: the folder {.file {dirname(path)}} does not exist.",
              class = "memory_setup", call = NULL)
  }
  if (path != ":memory:" && dir.exists(path)) {
    dcf_abort(c("Can't open the memory at {.file {path}}: it is a folder.",
                i = "Name a file in it, such as {.file {file.path(path, 'memory.sqlite')}}."),
              class = "memory_setup", call = NULL)
  }
  if (read_only && !file.exists(path)) {
    dcf_abort("There is no memory at {.file {path}}.", class = "memory_missing", call = NULL)
  }
  # No statement yet: the busy timeout must come first (see check_sqlite_file(), configure).
  # synchronous = NULL: RSQLite would set it, a write that a read-only file refuses with a
  # warning; configure sets it per connection.
  if (read_only) return(memory_connect_sqlite_read_only(path))
  check_sqlite_files_writable(path)
  con <- DBI::dbConnect(RSQLite::SQLite(), sqlite_open_name(path), bigint = "integer",
                        synchronous = NULL)
  if (path != ":memory:") check_sqlite_file(con, path)
  con
}

# SQLite names a file's -journal and -wal files in a buffer of 512 bytes (SQLITE_MAX_PATHNAME,
# "-journal" included); a longer path fails as "unable to open database file", which no wait
# mends (Linux allows paths of 4096).
sqlite_max_path_bytes <- 512L - nchar("-journal")

check_sqlite_path_length <- function(path) {
  bytes <- nchar(path, type = "bytes")
  if (bytes <= sqlite_max_path_bytes) return(invisible(path))
  dcf_abort(c("Can't open the memory at {.file {path}}: its path is {bytes} bytes long, and SQLite takes at most {sqlite_max_path_bytes}.",
              i = "SQLite's limit is 512 bytes with its {.file -journal} suffix (SQLITE_MAX_PATHNAME).",
              i = "Keep the memory in a folder with a shorter path, or reach it through a shorter symbolic link."),
            class = "memory_setup", call = NULL)
}

# A memory whose file (or -wal, -shm file) this user can't write is not opened to record:
# SQLite would open it read-only, fail at the first write, and leave -wal and -shm files of
# this user's beside it, which the memory's owner can't write (its next write fails) nor,
# in a sticky folder such as /tmp, remove. abort_memory_open() makes it a setup error.
check_sqlite_files_writable <- function(path) {
  # Its folder is not asked: SQLite writes in it only to make a -wal or -shm file, and then
  # says so itself.
  if (length(setdiff(sqlite_unwritable(path), dirname(path)))) {
    rlang::abort("SQLite would open it read-only, and leave files of this user's beside it.",
                 class = "dcf_sqlite_unwritable")
  }
  invisible(path)
}

# A reader opens the file read-only. Under WAL, SQLite reads only beside its -shm file: one
# that a writer has open has it; one closed cleanly has none, and a user who may read the
# file but not write in its folder (a lab's memory owned by the robot's account) can't make
# it. Such a file, with no -wal either, holds everything committed, and is read as it is
# (SQLite's immutable mode): what a writer adds once this reader has opened it shows only
# after the reader opens it again.
memory_connect_sqlite_read_only <- function(path) {
  open <- function(name) {
    DBI::dbConnect(RSQLite::SQLite(), name, bigint = "integer", flags = RSQLite::SQLITE_RO,
                   synchronous = NULL)
  }
  # A file this user can't write, with no writer's -wal or -shm beside it: read as it is,
  # without making a -shm file (SQLite would, in a folder this user may write, and the
  # owner's next write would fail on it).
  if (file.access(path, 2L) != 0L && !any(file.exists(paste0(path, c("-wal", "-shm"))))) {
    return(check_sqlite_file(open(paste0(sqlite_file_uri(path), "?immutable=1")), path))
  }
  con <- open(sqlite_open_name(path))
  readable <- tryCatch({
    check_sqlite_file(con, path, close = FALSE)
    TRUE
  }, error = function(e) {
    if (!grepl("attempt to write a readonly database", conditionMessage(e), fixed = TRUE) ||
        file.exists(paste0(path, "-wal"))) {
      DBI::dbDisconnect(con)
      stop(e)
    }
    FALSE
  })
  if (readable) return(con)
  DBI::dbDisconnect(con)
  con <- open(paste0(sqlite_file_uri(path), "?immutable=1"))
  check_sqlite_file(con, path)
}

# The name RSQLite opens a file by. It converts a path to UTF-8 from the session's encoding,
# and under LANG=C (cron, containers) a path with "é" comes out as "<c3><a9>", a file that
# does not exist: there, the file's URI, ASCII, names the same bytes.
sqlite_open_name <- function(path) {
  if (path == ":memory:" || l10n_info()[["UTF-8"]] || !grepl("[^ -~]", path, useBytes = TRUE)) {
    return(path)
  }
  sqlite_file_uri(path)
}

# A file's SQLite "file:" URI: its own bytes percent-encoded (enc2utf8() is what goes wrong
# under LANG=C; "%", "?" and "#" would be read as escapes, the query and the fragment),
# its slashes kept.
sqlite_file_uri <- function(path) paste0("file://", percent_encode(charToRaw(path), keep = "/"))

# SQLite itself reads the file's header, so a file that is not a database is refused
# before the memory writes anything. The file is never opened outside SQLite (readBin()
# and the like): closing any descriptor of it drops every POSIX lock this process holds on
# it, those of its other connections included (SQLite's "How To Corrupt An SQLite Database
# File", section 2.2), and their next read fails with "disk I/O error", or worse.
check_sqlite_file <- function(con, path, close = TRUE) {
  DBI::dbExecute(con, paste0("PRAGMA busy_timeout = ", memory_busy_timeout()))
  tryCatch(DBI::dbGetQuery(con, "PRAGMA schema_version"), error = function(e) {
    if (close) DBI::dbDisconnect(con)
    if (grepl("not a database", conditionMessage(e), fixed = TRUE)) {
      dcf_abort(c("Can't open the memory at {.val {path}}.",
                  x = "The file is not a SQLite database."),
                class = "memory_foreign", call = NULL)
    }
    stop(e)
  })
  invisible(con)
}

# A SQLite database that holds tables but no dcf schema is another program's: refused
# before anything changes in it (WAL mode stays in the file; a migration would add dcf's
# tables to it). A dcf memory's tables are committed with its schema_version, in one
# transaction, so another dcf process's new memory never looks half-made here.
check_sqlite_dcf <- function(con, path) {
  tables <- DBI::dbGetQuery(con, paste(
    "SELECT name FROM sqlite_master WHERE type IN ('table', 'view')",
    "AND name NOT LIKE 'sqlite^_%' ESCAPE '^' ORDER BY name"
  ))$name
  if (length(tables) && !"schema_version" %in% tables) {
    abort_memory_not_dcf(memory_sqlite_url(path), tables, call = NULL)
  }
  invisible(con)
}

# The file, its -wal and -shm files (where they exist) and the folder that holds them that
# this user can't write (access(2), which knows groups and ACLs; root may write anything).
sqlite_unwritable <- function(path) {
  if (is.null(path) || path %in% c("", ":memory:")) return(character())
  files <- c(path, paste0(path, c("-wal", "-shm")))
  files <- files[file.exists(files)]
  candidates <- c(files, dirname(path))
  candidates[file.access(candidates, 2L) != 0L]
}

memory_busy_timeout <- function() as.integer(getOption("dcf.memory.busy_timeout", 30000L))

memory_dialects <- list(
  sqlite = list(
    connection_class = "SQLiteConnection",
    connect = function(spec) memory_connect_sqlite(spec$path, isTRUE(spec$read_only)),
    # Per-connection settings (set again after a reconnection): the busy timeout makes a
    # writer wait for another instead of failing at once.
    configure = function(memory) {
      con <- memory$con
      # First, so that every statement after it waits for a lock instead of failing at
      # once: another process's connection may be recovering or checkpointing the WAL.
      DBI::dbExecute(con, paste0("PRAGMA busy_timeout = ", memory_busy_timeout()))
      # An evaluation is on disk once committed, even after a power cut.
      DBI::dbExecute(con, "PRAGMA synchronous = FULL")
      DBI::dbExecute(con, "PRAGMA foreign_keys = ON")
    },
    # What a writer stores in the file itself, once the memory is known to be one it may
    # write (memory_connect_and_migrate()). WAL lets readers work while one process writes;
    # it stays in the file for good, so a database dcf refuses (another program's, a newer
    # dcf's) is refused before it.
    prepare_writer = function(memory) {
      if (!memory$path %in% c("", ":memory:") && !isTRUE(memory$read_only)) {
        check_sqlite_dcf(memory$con, memory$path)
        DBI::dbGetQuery(memory$con, "PRAGMA journal_mode = WAL")
      }
      invisible(memory)
    },
    # BEGIN IMMEDIATE takes the write lock at once, so the busy timeout applies. A deferred
    # transaction that reads first and writes later can fail with "database is locked"
    # without waiting at all.
    begin = function(con) DBI::dbExecute(con, "BEGIN IMMEDIATE"),
    commit = function(con) DBI::dbExecute(con, "COMMIT"),
    rollback = function(con) DBI::dbExecute(con, "ROLLBACK"),
    # Whether the driver believes a transaction is open (see memory_alive()): RSQLite keeps
    # no such state for a BEGIN that dcf writes itself.
    in_transaction = function(con) FALSE,
    # Which server session the connection is (see memory_session_reset()): RSQLite never
    # opens another behind dcf's back.
    session = function(con) NULL,
    # A write lock another process held past the busy timeout (see memory_abort_query()).
    locked = list(
      pattern = "database is locked|database table is locked|SQLITE_BUSY",
      why = "another process held its write lock for longer than the busy timeout",
      hint = paste("Raise {.code options(dcf.memory.busy_timeout)} (ms); PostgreSQL suits",
                   "many writers better than SQLite.")
    ),
    # A disk with no room for the file to grow: "database or disk is full" (SQLITE_FULL), or
    # "disk I/O error" where a size limit (a quota, ulimit -f) fails the write itself.
    full = list(pattern = "database or disk is full|disk I/O error"),
    # A file that opened read-only: SQLite says so only at the first write.
    read_only = list(
      pattern = "attempt to write a readonly database",
      why = "its file, or the folder that holds it, can't be written by this user",
      hint = paste("SQLite writes beside the file (its -wal and -shm files): give this user",
                   "write permission on both, or copy the memory where it can write.")
    ),
    # What of a memory this user can't write, as far as the system tells (see
    # sqlite_unwritable()).
    unwritable = function(spec) sqlite_unwritable(spec$path),
    # BEGIN IMMEDIATE already serialises the processes that migrate a new memory.
    lock_migrations = function(memory) invisible(),
    lock_rows = "", # (SQLite locks the whole memory for a write transaction)
    # A list of ids bound as one parameter (see sql_in()): a JSON array, read by json_each().
    in_ids = function(column, placeholder) {
      sprintf("%s IN (SELECT value FROM json_each(%s))", column, placeholder)
    },
    ids_value = function(ids) json_array(ids),
    # The memory's clock, in seconds since 1970 (see db_now()): the host's, which every
    # process that opens the file shares.
    now_sql = "(julianday('now') - 2440587.5) * 86400.0",
    id_column = "INTEGER PRIMARY KEY AUTOINCREMENT",
    describe = function(memory) {
      if (identical(memory$path, ":memory:")) "SQLite in memory" else paste("SQLite", memory$path)
    }
  ),
  postgres = list(
    connection_class = "PqConnection",
    connect = function(spec) {
      if (!without_timezone_probe(requireNamespace("RPostgres", quietly = TRUE))) {
        dcf_abort(c("A PostgreSQL memory needs the package {.pkg RPostgres}.",
                    i = "Install it with {.code install.packages(\"RPostgres\")}."),
                  class = "memory_connect")
      }
      # Fixed time zones: RPostgres would otherwise ask the system for one at every
      # connection.
      con <- without_timezone_probe(
        do.call(DBI::dbConnect, c(list(RPostgres::Postgres(), bigint = "integer",
                                       timezone = "UTC", timezone_out = "UTC"), spec$args))
      )
      # A reader (the dashboard) can't write, whatever it runs.
      if (isTRUE(spec$read_only)) {
        DBI::dbExecute(con, "SET SESSION CHARACTERISTICS AS TRANSACTION READ ONLY")
      }
      con
    },
    # Quiet: "relation already exists, skipping" is no news. A statement waits for another
    # session's lock as long as a SQLite writer waits for the file's (0 would be no limit at
    # all), then fails as locked, and a run holds its evaluation (see memory_abort_query()).
    # Messages in English, which `locked` reads (see postgres_messages_in_english()).
    configure = function(memory) {
      DBI::dbExecute(memory$con, "SET client_min_messages TO warning")
      DBI::dbExecute(memory$con, paste0("SET lock_timeout = ", max(memory_busy_timeout(), 1L)))
      postgres_messages_in_english(memory)
    },
    # A PostgreSQL database keeps no setting of dcf's.
    prepare_writer = function(memory) invisible(memory),
    begin = function(con) DBI::dbBegin(con),
    commit = function(con) DBI::dbCommit(con),
    rollback = function(con) DBI::dbRollback(con),
    in_transaction = function(con) DBI::dbIsValid(con) && RPostgres::postgresIsTransacting(con),
    # The server process of the session: RPostgres reconnects a broken connection at its
    # next use without a word, and only a new process tells (see memory_session_reset()).
    session = function(con) DBI::dbGetQuery(con, "SELECT pg_backend_pid() AS pid")$pid,
    # SQLSTATE 55P03 and 57014: a lock waited for past lock_timeout, a statement that ran past
    # the role's or the database's statement_timeout (waiting for a lock, most likely).
    # RPostgres gives no SQLSTATE, only the message, in the session's lc_messages.
    locked = list(
      pattern = "canceling statement due to (lock|statement) timeout",
      why = paste("a query waited for another session's lock past {.code lock_timeout}, or ran",
                  "past {.code statement_timeout}"),
      hint = paste("{.code options(dcf.memory.busy_timeout)} (ms) sets the session's",
                   "{.code lock_timeout}; a {.code statement_timeout} is set for the role or",
                   "the database.")
    ),
    # SQLSTATE 53100 and 53400: the server's disk is full (a table or its WAL can't grow),
    # or a quota or temp_file_limit stopped the write. Freeing room lets it through.
    full = list(pattern = paste("could not extend file|no space left on device|disk is full",
                                "|temporary file size exceeds temp_file_limit", sep = "")),
    # SQLSTATE 25006: a standby, or a role or database whose transactions are read-only.
    read_only = list(
      pattern = "cannot execute [A-Z ]+ in a read-only transaction",
      why = "its session is read-only (a standby server, or default_transaction_read_only)",
      hint = paste("Connect to the primary server, or ask its administrator for a role whose",
                   "transactions may write.")
    ),
    # A server's permissions are its own: nothing to tell from here.
    unwritable = function(spec) character(),
    lock_migrations = function(memory) db_get(memory, "SELECT pg_advisory_xact_lock(7320151)"),
    # Appended to a SELECT in a transaction: the rows it reads stay as read until the commit.
    lock_rows = " FOR UPDATE",
    # A list of ids bound as one parameter (see sql_in()): an array literal.
    in_ids = function(column, placeholder) {
      sprintf("%s = ANY(CAST(%s AS INTEGER[]))", column, placeholder)
    },
    ids_value = function(ids) paste0("{", paste(ids, collapse = ","), "}"),
    # The server's clock: processes on several hosts judge each other's heartbeats by one
    # clock, whatever their own say.
    now_sql = "EXTRACT(EPOCH FROM clock_timestamp())::float8",
    id_column = "INTEGER GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY",
    describe = function(memory) paste("PostgreSQL", memory_describe_postgres(memory))
  )
)

# The dialect of a memory, a connection spec, or by name.
memory_dialect <- function(x) {
  memory_dialects[[if (is.character(x)) x else x$dialect]]
}

# The dialect whose driver made a DBI connection, or NULL.
memory_dialect_of_connection <- function(con) {
  for (name in names(memory_dialects)) {
    if (inherits(con, memory_dialects[[name]]$connection_class)) return(name)
  }
  NULL
}

# user@host:port/dbname of a connection the caller opened, whose URL dcf never saw.
memory_describe_postgres <- function(memory) {
  if (!is.null(memory$url)) return(memory_redact_url(memory$url))
  info <- tryCatch(DBI::dbGetInfo(memory$con), error = function(e) list())
  paste0(info$username, "@", info$host, ":", info$port, "/", info$dbname)
}

# dcf knows a lock or statement timeout by PostgreSQL's English words (`locked`: RPostgres
# gives no SQLSTATE), so a session in another language is made English where its role may
# set lc_messages (a superuser, or a role granted SET on it, PostgreSQL >= 15). A session
# already English is left alone: a SET the role may not make would log an error on the
# server at every connection. A session that stays in another language is warned of once
# per memory: a run would take a lock held too long for a failed query, and stop instead of
# holding its evaluation.
postgres_messages_in_english <- function(memory) {
  session <- postgres_session_messages(memory$con)
  if (messages_in_english(session$lc_messages)) return(invisible(TRUE))
  if (postgres_set_messages_english(memory$con)) return(invisible(TRUE))
  warn_messages_not_english(memory, session$lc_messages, session$role)
  invisible(FALSE)
}

# FALSE when the role may not set lc_messages (or the connection failed meanwhile: then
# the next statement fails, which configure lets through).
postgres_set_messages_english <- function(con) {
  tryCatch({
    DBI::dbExecute(con, "SET lc_messages TO 'C'")
    TRUE
  }, error = function(e) FALSE)
}

postgres_session_messages <- function(con) {
  as.list(DBI::dbGetQuery(con, paste("SELECT current_setting('lc_messages') AS lc_messages,",
                                     "current_user AS role")))
}

# C, POSIX and English locales speak PostgreSQL's own words; "" (the server's environment)
# may speak anything.
messages_in_english <- function(lc) grepl("^(C|POSIX|en(_[A-Za-z]+)?)([.@].*)?$", lc)

warn_messages_not_english <- function(memory, lc_messages, role) {
  where <- memory_dialect(memory)$describe(memory)
  if (where %in% the$messages_warned) return(invisible())
  the$messages_warned <- c(the$messages_warned, where)
  role <- as.character(DBI::dbQuoteIdentifier(memory$con, role))
  alter <- paste0("ALTER ROLE ", role, " SET lc_messages = 'C'")
  grant <- paste0("GRANT SET ON PARAMETER lc_messages TO ", role)
  dcf_warn(c("The memory's PostgreSQL session gives its messages in {.val {lc_messages}}, which dcf can't read.",
             i = paste("dcf knows a lock or statement timeout by PostgreSQL's English message:",
                       "in another language, a run takes one for a failed query and stops",
                       "instead of holding its evaluation."),
             i = paste("An administrator makes them English with {.code {alter}} (as a",
                       "superuser), or lets dcf do so with {.code {grant}} (PostgreSQL 15",
                       "or later).")),
           class = "memory_locale")
}
