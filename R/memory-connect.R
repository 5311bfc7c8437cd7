# Opening and closing the long-term memory: URLs, DBI connections, and the dcf_memory
# object that the rest of the package passes around.

#' Open the long-term memory
#'
#' The memory keeps what the robot lived through (runs and evaluations: the episodic
#' memory), what it knows (objects and tasks: the semantic memory) and how to do things
#' (optimised parameter sets and reduced bounds: the procedural memory). It lives in a
#' database: an embedded SQLite file by default, or a PostgreSQL server shared by several
#' robots or workers. Opening a memory creates or upgrades its schema. A SQLite file that
#' holds other tables and no dcf schema is another program's: it is refused
#' (`dcf_error_schema`) and left as it was. So is a memory of a newer dcf, and one whose
#' schema skips versions (made by a development dcf before 0.1.0, whose migrations were
#' numbered otherwise): dcf names the migrations it lacks, and changes nothing in it.
#'
#' SQLite memories use write-ahead logging and wait up to `getOption("dcf.memory.busy_timeout",
#' 30000)` milliseconds for another process's write, so a few local processes can write at
#' once; use PostgreSQL for more. On PostgreSQL the same option is the session's
#' `lock_timeout`: a write blocked by another session's lock waits that long. A PostgreSQL
#' URL may leave out the password, which libpq then takes from `PGPASSWORD` or `~/.pgpass`;
#' extra `?key=value` pairs are passed to libpq (for instance `sslmode=require` or
#' `options=-csearch_path%3Ddcf`). Every part of a URL is percent-decoded: a `%` in a path or
#' password is written `%25`. dcf knows a PostgreSQL lock or statement timeout by the
#' server's English message, so it sets a session in another language to `lc_messages = 'C'`;
#' where the role may not (PostgreSQL lets a superuser, or a role granted `SET ON PARAMETER
#' lc_messages`, from version 15), it warns once
#' (`dcf_warning_memory_locale`): an administrator runs `ALTER ROLE <role> SET lc_messages =
#' 'C'`.
#'
#' A SQLite memory's path is resolved once, when it is opened (its folder's symbolic links
#' and a relative path of a DBI connection included), and must name a file: a URL ending in
#' `/` is refused. SQLite takes paths of at most 504 bytes. A SQLite file is made with the
#' permissions the process's umask gives (under the usual `022`, `0644`: every local user
#' may read it), and its `-wal` and `-shm` files take the file's. A memory holds a lab's
#' data, so the default memory's folder is made private (`0700`); for a memory elsewhere,
#' make its folder private yourself (`chmod 700`, or `750` for a group) or run under
#' `umask 077`. A reader that may read the file but not write it or its folder (a dashboard
#' under another account, `dcf status`) still opens it read-only, and leaves no file of its
#' own beside it: a memory that no writer has open is then read as it was when it was
#' opened. `dcf_memory()` records, so it can't
#' open a memory this user may not write (the file, its `-wal` or `-shm` files, or their
#' folder): that is a `dcf_error_memory_setup` naming what can't be written (the command
#' line exits 2).
#'
#' A lost connection (a server restarted, a network down) is reopened at once, with
#' `getOption("dcf.memory.reconnect", 3)` tries over a few seconds. An evaluation that ends
#' while the memory stays out of reach (or stays locked past the busy timeout, or past a
#' PostgreSQL `statement_timeout`: `dcf_error_memory_locked`; or a SQLite memory's disk is
#' full: `dcf_error_memory_full`) is held by the run, which writes it once the memory is
#' back, for up to `getOption("dcf.memory.hold", 300)` seconds, and only then stops (the run
#' can be continued with [dcf_resume()]).
#'
#' @param url Where the memory is:
#'   * `NULL` (default): the environment variable `DCF_MEMORY_URL` when it is set, otherwise
#'     the SQLite file `memory.sqlite` under `tools::R_user_dir("dcf", "data")`;
#'   * `"sqlite:///absolute/path/memory.sqlite"`, a SQLite file (created when missing);
#'   * `"sqlite::memory:"`, a memory that lives as long as the connection (for tests);
#'   * `"postgresql://user:password@host:port/dbname"` (also `postgres://`);
#'   * an open DBI connection to SQLite or PostgreSQL, which stays the caller's to close;
#'   * a `dcf_memory`, returned as it is.
#' @returns A `dcf_memory` object. A connection can't travel to parallel workers: give
#'   them the URL and let each open its own memory.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' memory
#' dcf_memory_close(memory)
#' @examplesIf nzchar(Sys.getenv("DCF_TEST_POSTGRES_URL"))
#' memory <- dcf_memory(Sys.getenv("DCF_TEST_POSTGRES_URL"))
#' dcf_runs(memory)
#' dcf_memory_close(memory)
dcf_memory <- function(url = NULL) {
  if (is_memory(url)) return(url)
  if (inherits(url, "DBIConnection")) {
    return(memory_open(memory_spec_connection(url)))
  }
  if (is.null(url)) return(memory_default())
  if (!(is.character(url) && length(url) == 1L && !is.na(url) && nzchar(url))) {
    dcf_abort(paste("{.arg url} must be a memory URL or a DBI connection,",
                    "not {.obj_type_friendly {url}}."),
              class = "memory_url")
  }
  memory_open(memory_parse_url(url))
}

# The default memory (`memory = dcf_memory()` in every signature) is opened once per URL and
# process and then shared: a loop of runs would otherwise open a connection per call, which
# only the garbage collector closes, and pile connections up on a PostgreSQL server.
memory_default <- function() {
  url <- memory_default_url()
  cached <- the$default_memories[[url]]
  usable <- !is.null(cached) && !isTRUE(cached$closed) && identical(cached$pid, Sys.getpid()) &&
    DBI::dbIsValid(cached$con)
  if (usable) return(cached)
  memory <- dcf_memory(url)
  if (is.null(the$default_memories)) the$default_memories <- list()
  the$default_memories[[url]] <- memory
  memory
}

# `create = FALSE` only names the file, for callers that must not create anything.
memory_default_url <- function(create = TRUE) {
  env <- Sys.getenv("DCF_MEMORY_URL", "")
  if (nzchar(env)) return(env)
  dir <- default_memory_folder()
  if (create) memory_create_default_folder(dir)
  memory_sqlite_url(memory_sqlite_path(file.path(dir, "memory.sqlite")))
}

# R's folder for dcf's data. A HOME that does not exist (a service account's `/nonexistent`)
# would be made, with R's warning, to hold it: the user hears where to put the memory instead.
default_memory_folder <- function(call = rlang::caller_env()) {
  from_home <- !nzchar(Sys.getenv("R_USER_DATA_DIR")) && !nzchar(Sys.getenv("XDG_DATA_HOME"))
  home <- Sys.getenv("HOME")
  if (.Platform$OS.type == "unix" && from_home && !dir.exists(path.expand("~"))) {
    dcf_abort(c("The default memory lives under your home folder, and {.envvar HOME} ({.file {home}}) does not exist.",
                i = "Set {.envvar R_USER_DATA_DIR} or {.envvar DCF_MEMORY_URL}, or give {.arg memory} a URL."),
              class = "memory_setup", call = call)
  }
  check_data_dir_absolute(call)
  # R_user_dir() normalises "~" even where R_USER_DATA_DIR makes it no part of the folder.
  suppressWarnings(tools::R_user_dir("dcf", "data"))
}

# A relative data folder would name another memory from every working folder (and a
# relative SQLite URL is refused): the variable that gives it is named before anything is made.
check_data_dir_absolute <- function(call) {
  for (var in c("R_USER_DATA_DIR", "XDG_DATA_HOME")) {
    value <- Sys.getenv(var)
    if (!nzchar(value)) next
    if (is_absolute_path(value)) return(invisible())
    dcf_abort(c("{.envvar {var}} must be an absolute path to hold the default memory, not {.file {value}}.",
                i = "Set it to an absolute folder, or set {.envvar DCF_MEMORY_URL}, or give {.arg memory} a URL."),
              class = "memory_setup", call = call)
  }
  invisible()
}

is_absolute_path <- function(path) grepl("^(/|~|[A-Za-z]:[/\\\\])", path)

# The default memory's folder, made if need be; when it can't be, the user hears why (a HOME
# that is a file, a read-only home) rather than only that it does not exist. A memory holds
# a lab's data: its own folder is private (0700), whatever the umask; the folders above it
# are made as any other.
memory_create_default_folder <- function(dir, call = rlang::caller_env()) {
  if (dir.exists(dir)) return(invisible(dir))
  why <- NULL
  withCallingHandlers({
    if (!dir.exists(dirname(dir))) dir.create(dirname(dir), recursive = TRUE)
    dir.create(dir, mode = "0700")
  }, warning = function(w) {
    why <<- c(why, conditionMessage(w))
    invokeRestart("muffleWarning")
  })
  if (!dir.exists(dir)) {
    dcf_abort(c("Can't make the default memory's folder {.file {dir}}.",
                x = if (length(why)) escape_braces(why[[length(why)]]),
                i = "Set {.envvar R_USER_DATA_DIR} or {.envvar DCF_MEMORY_URL}, or give {.arg memory} a URL."),
              class = "memory_setup", call = call)
  }
  invisible(dir)
}

# A URL to a connection spec: the dialect and what DBI::dbConnect() needs.
memory_parse_url <- function(url, arg = "url", call = rlang::caller_env()) {
  call <- memory_redacted_call(call)
  if (identical(url, "sqlite::memory:")) {
    return(list(dialect = "sqlite", path = ":memory:", url = url))
  }
  if (startsWith(url, "sqlite://")) {
    path <- memory_url_decode(substring(url, nchar("sqlite://") + 1L), url, "path", call)
    if (!is_absolute_path(path)) {
      dcf_abort(c("A SQLite memory URL must hold an absolute path.",
                  x = "{.val {url}} does not.",
                  i = paste("Write {.code sqlite:///absolute/path/memory.sqlite}",
                            "or {.code sqlite::memory:}.")),
                class = "memory_url", call = call)
    }
    path <- memory_sqlite_path(path, call = call)
    return(list(dialect = "sqlite", path = path, url = memory_sqlite_url(path)))
  }
  if (grepl("^postgres(ql)?://", url)) {
    return(memory_parse_postgres_url(url, call = call))
  }
  dcf_abort(c(paste("{.arg {arg}} must start with {.code sqlite://}, {.code sqlite::memory:},",
                    "{.code postgresql://} or {.code postgres://}."),
              x = "It is {.val {memory_redact_url(url)}}."),
            class = "memory_url", call = call)
}

# A password should be percent-encoded; one that is not, with "/", "@" or ":" in it, is still
# read whole (the last "@" ends it) rather than split into a host or port that error messages
# would show.
memory_parse_postgres_url <- function(url, call = rlang::caller_env()) {
  tail <- paste0(
    "(\\[[^]/@]*\\]|[^:/?@]*)",        # host, or [IPv6 address]
    "(?::([^/?@]*))?",               # port
    "/([^?@]*)",                     # database (may be empty: a service file names it)
    "(?:[?](.*))?$"                  # libpq parameters
  )
  strict <- paste0("^postgres(?:ql)?://(?:([^:@/]*)(?::([^@/]*))?@)?", tail)
  loose <- paste0("^postgres(?:ql)?://(?:([^:@/]*)(?::(.*))?@)?", tail)
  m <- regmatches(url, regexec(strict, url, perl = TRUE))[[1]]
  if (length(m) == 0L) m <- regmatches(url, regexec(loose, url, perl = TRUE))[[1]]
  if (length(m) == 0L) {
    dcf_abort(c(paste("A PostgreSQL memory URL must look like",
                      "{.code postgresql://user:password@host:port/dbname}."),
                x = "{.val {memory_redact_url(url)}} does not."),
              class = "memory_url", call = call)
  }
  port <- m[[5]]
  if (nzchar(port) && !grepl("^[0-9]{1,5}$", port)) {
    dcf_abort("The port of a PostgreSQL memory URL must be a number, not {.val {port}}.",
              class = "memory_url", call = call)
  }
  decode <- function(x, part) memory_url_decode(x, url, part, call)
  args <- list(
    dbname = decode(m[[6]], "database"),
    host = gsub("^\\[|\\]$", "", decode(m[[4]], "host")),
    port = port,
    user = decode(m[[2]], "user"),
    password = decode(m[[3]], "password")
  )
  args <- c(args[nzchar(args)], memory_parse_query(m[[7]], url, call))
  if (is.null(args$connect_timeout)) args$connect_timeout <- "10"
  list(dialect = "postgres", args = args, url = url)
}

memory_parse_query <- function(query, url, call) {
  if (!nzchar(query)) return(list())
  pairs <- strsplit(strsplit(query, "&", fixed = TRUE)[[1]], "=", fixed = TRUE)
  if (any(lengths(pairs) != 2L)) {
    dcf_abort("The parameters of {.val {memory_redact_url(url)}} must be {.code key=value} pairs.",
              class = "memory_url", call = call)
  }
  decode <- function(x) memory_url_decode(x, url, "parameters", call)
  stats::setNames(lapply(pairs, function(p) decode(p[[2]])),
                  vapply(pairs, function(p) decode(p[[1]]), character(1)))
}

# Percent-decodes one part of a memory URL. A "%" not followed by two hex digits, or an
# encoded NUL, is a malformed URL (utils::URLdecode() would fail unclassed, its message
# showing the text, a password included): the error names the part, never its text.
memory_url_decode <- function(x, url, part, call) {
  if (grepl("%(?![0-9A-Fa-f]{2})|%00", x, perl = TRUE)) {
    dcf_abort(c("The {part} of memory URL {.val {memory_redact_url(url)}} is malformed.",
                i = paste("In a URL, {.code %} starts an escape of two hex digits",
                          "(write {.code %25} for {.code %} itself), and can't encode a NUL.")),
              class = "memory_url", call = call)
  }
  utils::URLdecode(x)
}

# Percent-encodes every byte but the unreserved ones (RFC 3986), so that memory_url_decode()
# gives `x` back whatever it holds ("@", ":", "/", "%", spaces).
memory_url_encode <- function(x) percent_encode(charToRaw(enc2utf8(x)))

# `bytes` with every byte but RFC 3986's unreserved ones (and those in `keep`) as %HH.
percent_encode <- function(bytes, keep = character()) {
  code <- as.integer(bytes)
  plain <- (code >= 48L & code <= 57L) | (code >= 65L & code <= 90L) |
    (code >= 97L & code <= 122L) | code %in% c(45L, 46L, 95L, 126L) |
    code %in% as.integer(charToRaw(paste(keep, collapse = "")))
  out <- sprintf("%%%02X", code)
  out[plain] <- vapply(bytes[plain], rawToChar, "")
  paste(out, collapse = "")
}

# The URL of a SQLite file: only "%" needs an escape (the path runs to the URL's end).
memory_sqlite_url <- function(path) paste0("sqlite://", gsub("%", "%25", path, fixed = TRUE))

# A SQLite memory's file, named once, canonically: its folder resolved (a symlink, "//",
# "..", a relative path) even when the file does not exist yet, which normalizePath() alone
# leaves as given. Every later look at the path then names the same file: the deleted-file
# guard (memory_check_file_attached()) against /proc's canonical links, memory_url() for
# workers, a reconnection after a setwd(). A path ending in "/" names a folder, not a file.
memory_sqlite_path <- function(path, call = rlang::caller_env()) {
  if (path %in% c("", ":memory:")) return(path)
  if (endsWith(path, "/")) abort_memory_folder(sub("/+$", "", path), path, call)
  path <- path.expand(path)
  if (file.exists(path)) return(normalizePath(path))
  file.path(normalizePath(dirname(path), mustWork = FALSE), basename(path))
}

# A memory's path that names a folder (`given`, as the user wrote it): a lasting mistake.
abort_memory_folder <- function(folder, given = folder, call = rlang::caller_env()) {
  dcf_abort(c("Can't open the memory at {.file {given}}: it names a folder.",
              i = "Name a file in it, such as {.file {file.path(folder, 'memory.sqlite')}}."),
            class = "memory_setup", call = call)
}

# The URL that opens the PostgreSQL database of connection arguments `args` again, each
# part encoded, whatever its characters.
memory_postgres_url <- function(args) {
  enc <- function(x) if (is.null(x)) "" else memory_url_encode(x)
  password <- if (!is.null(args$password)) paste0(":", enc(args$password))
  user <- if (!is.null(args$user) || !is.null(password)) paste0(enc(args$user), password, "@")
  host <- args$host %||% ""
  host <- if (grepl(":", host, fixed = TRUE)) paste0("[", host, "]") else enc(host)
  port <- if (!is.null(args$port)) paste0(":", args$port)
  extra <- args[setdiff(names(args), c("dbname", "host", "port", "user", "password"))]
  query <- if (length(extra)) {
    paste0("?", paste0(vapply(names(extra), enc, ""), "=", vapply(extra, enc, ""),
                       collapse = "&"))
  }
  paste0("postgresql://", user, host, port, "/", enc(args$dbname), query)
}

# A connection the caller opened: dcf uses it and leaves it open.
memory_spec_connection <- function(con, call = rlang::caller_env()) {
  if (!DBI::dbIsValid(con)) {
    dcf_abort("{.arg url} is a closed DBI connection.", class = "memory_connect", call = call)
  }
  dialect <- memory_dialect_of_connection(con)
  if (identical(dialect, "sqlite")) {
    path <- memory_sqlite_path(memory_connection_file(con), call = call)
    url <- if (path %in% c("", ":memory:")) NULL else memory_sqlite_url(path)
    return(list(dialect = "sqlite", con = con, url = url, path = path))
  }
  if (identical(dialect, "postgres")) {
    return(list(dialect = "postgres", con = con, url = NULL))
  }
  dcf_abort(c("The memory works with SQLite and PostgreSQL connections only.",
              x = "{.arg url} is a {.cls {class(con)[[1]]}}."),
            class = "memory_url", call = call)
}

# The file a SQLite connection has open, as SQLite named it when it opened (absolute, from
# the working folder of that moment): `con@dbname` is the path as the caller wrote it, which
# a relative one makes another file after a setwd(). "" or ":memory:" for no file.
memory_connection_file <- function(con) {
  files <- tryCatch(DBI::dbGetQuery(con, "PRAGMA database_list"), error = function(e) NULL)
  file <- files$file[files$name == "main"]
  if (length(file) == 1L && !is.na(file) && nzchar(file)) file else con@dbname
}

# A failure while opening (connecting, configuring, migrating) is a classed error.
memory_open <- function(spec, call = rlang::caller_env()) {
  owned <- is.null(spec$con)
  tryCatch(memory_connect_and_migrate(spec, owned, call),
           error = function(e) abort_memory_open(e, spec, call))
}

# What a failure to open the memory at `spec` raises: dcf's own errors as they are, any
# other as dcf_error_memory_connect, with the URL's password redacted. One handler does
# both: with a second, for dcf's own errors, R would nest the two, and the outer one would
# catch what the inner one signals again.
# The driver's message is outside text, which may hold braces (a database named
# `lab{"a": 1}`, which PostgreSQL echoes): it is shown as it is, never read as cli markup.
abort_memory_open <- function(e, spec, call) {
  if (memory_open_refused_write(e, spec)) abort_memory_unwritable(e, spec, call)
  if (inherits(e, "dcf_error")) stop(e)
  setup <- memory_refused_setup(conditionMessage(e))
  dcf_abort(c("Can't open the memory at {.val {memory_redact_url(spec$url)}}.",
              x = escape_braces(memory_redact_message(conditionMessage(e), spec)),
              i = if (setup) "Check the URL's host name, user, password and database: trying again won't mend this."),
            class = if (setup) "memory_setup" else "memory_connect",
            call = memory_redacted_call(call))
}

# A memory this user may read but not write (a file or folder of another account's, a
# standby server): dcf_memory() writes from its first statements (the journal mode, a
# migration), so it can't open it. No wait mends that: a setup error (the command line
# exits 2, where "try again later" would make a cell's loop retry for ever), naming what
# can't be written and what to do; a reader opens it (memory_open_read_only()).
abort_memory_unwritable <- function(e, spec, call) {
  e <- memory_driver_error(e)
  dialect <- memory_dialect(spec)
  unwritable <- dialect$unwritable(spec)
  # Pasted, not interpolated: cli reads the markup the dialect's words hold.
  dcf_abort(c(paste0("Can't open the memory at {.val {memory_redact_url(spec$url)}} to record: ",
                     dialect$read_only$why, "."),
              x = if (length(unwritable)) "This user can't write {.file {unwritable}}.",
              x = escape_braces(memory_redact_message(conditionMessage(e), spec)),
              i = dialect$read_only$hint,
              i = "To read it only, {.code dcf status} and {.fn dcf_dashboard} open it read-only."),
            class = "memory_setup", call = memory_redacted_call(call))
}

# Whether opening failed on a write the memory refused: the driver's own error (connecting,
# the journal mode), or one a query of the migration ran into (memory_do() classes it).
memory_open_refused_write <- function(e, spec) {
  driver <- memory_driver_error(e)
  if (inherits(driver, "dcf_sqlite_unwritable")) return(TRUE)
  !inherits(driver, "dcf_error") && memory_failed_as(memory_dialect(spec)$read_only$pattern, driver)
}

memory_driver_error <- function(e) {
  if (inherits(e, "dcf_error_memory_query") && inherits(e$parent, "error")) e$parent else e
}

# The call an error from opening a memory names (`conditionCall()`, R's "Error in" header):
# the caller's, with any URL written into it literally redacted, as its message is.
memory_redacted_call <- function(call) {
  if (is.environment(call)) call <- rlang::frame_call(call)
  if (!is.call(call)) return(call)
  redact <- function(x) {
    if (is.character(x)) return(vapply(x, memory_redact_url, "", USE.NAMES = FALSE))
    if (is.call(x)) return(as.call(lapply(as.list(x), redact)))
    x
  }
  redact(call)
}

# A server that refused the connection's credentials or database: waiting won't mend it.
# (libpq's and the server's English words; in another language it stays "out of reach".)
# A host name no resolver knows is a wrong address too ("Name or service not known"; BSD's
# "nodename nor servname"); a resolver out of reach ("Temporary failure in name
# resolution") may come back.
memory_refused_setup <- function(message) {
  grepl(paste("password authentication failed", "no password supplied",
              "(database|role) \".*\" does not exist", "no pg_hba\\.conf entry",
              "(Peer|Ident) authentication failed",
              "could not translate host name .*(Name or service not known|No address associated with hostname|nodename nor servname)",
              sep = "|"), message)
}

memory_connect_and_migrate <- function(spec, owned, call) {
  con <- if (owned) memory_connect(spec, call = call) else spec$con
  memory <- new_memory(con, spec, owned)
  ok <- FALSE
  on.exit(if (!ok) dcf_memory_close(memory))
  memory_configure(memory)
  # A memory dcf refuses (a newer dcf's, a development dcf's) is left byte for byte as it
  # was: its schema is read before a writer's settings change the file (SQLite's WAL).
  memory_check_schema_of(memory, call)
  memory_dialect(memory)$prepare_writer(memory)
  memory_migrate(memory)
  ok <- TRUE
  memory
}

memory_connect <- function(spec, call = rlang::caller_env()) {
  tryCatch(memory_dialect(spec)$connect(spec),
           error = function(e) abort_memory_open(e, spec, call))
}

# RPostgres loads lubridate, and its connections ask Sys.timezone(); with TZ unset, on a
# machine without systemd (a container, a cluster node), R then runs timedatectl, which
# prints its failure, and warns, although R finds the zone anyway. dcf stores times as
# numbers and connects in UTC: while RPostgres loads and connects, TZ is set, so the system
# is not asked, and any such warning is muffled.
without_timezone_probe <- function(expr) {
  if (!nzchar(Sys.getenv("TZ"))) withr::local_envvar(TZ = "UTC")
  withCallingHandlers(expr, warning = function(w) {
    if (grepl("timedatectl", conditionMessage(w), fixed = TRUE)) {
      invokeRestart("muffleWarning")
    }
  })
}

# Per-connection settings, set again after a reconnection, and the server session they are
# set in (see memory_session_reset()).
memory_configure <- function(memory) {
  dialect <- memory_dialect(memory)
  dialect$configure(memory)
  memory$session <- dialect$session(memory$con)
  invisible(memory)
}

# A memory for readers that must never write or hold a write lock (the dashboard): the
# SQLite file is opened read-only (each query is a short read; under WAL it never blocks a
# writer), a PostgreSQL session is read-only. The schema is checked, never migrated.
memory_open_read_only <- function(url, arg = "url", call = rlang::caller_env()) {
  if (!(is.character(url) && length(url) == 1L && !is.na(url) && nzchar(url))) {
    dcf_abort("{.arg {arg}} must be a memory URL, not {.obj_type_friendly {url}}.",
              class = "memory_url", call = call)
  }
  spec <- memory_parse_url(url, arg = arg, call = call)
  if (identical(spec$path, ":memory:")) {
    dcf_abort("An in-memory SQLite memory can't be opened by another reader.",
              class = "memory_url", call = call)
  }
  spec$read_only <- TRUE
  memory <- new_memory(memory_connect(spec, call = call), spec, owned = TRUE)
  ok <- FALSE
  on.exit(if (!ok) dcf_memory_close(memory))
  memory_configure(memory)
  current <- memory_check_schema_of(memory, call)
  memory_check_schema_current(current, memory_schema_known(), call,
                              unwritable = memory_dialect(spec)$unwritable(spec))
  ok <- TRUE
  memory
}

# A reader can't upgrade an older memory (a new dcf's dashboard, first to open it after the
# upgrade): its queries would fail on columns the migrations add. A memory with no schema yet
# (0, a new file) has nothing to read, and the readers say so. A reader who can't write
# the memory's file or folder (`unwritable`) can't upgrade it either: the account that
# records to it must.
memory_check_schema_current <- function(current, known, call, unwritable = character()) {
  if (current == 0L || current >= known) return(invisible())
  who <- if (length(unwritable)) {
    "This user can't write {.file {unwritable}}: the account that records to the memory opens it once with {.fn dcf_memory} (or any dcf command that records), which upgrades it"
  } else {
    "Open it once with {.fn dcf_memory} (or any dcf command that records), which upgrades it"
  }
  dcf_abort(c("This memory's schema (version {current}) is older than this dcf's ({known}), and a reader can't upgrade it.",
              i = paste0(who, "; update every dcf that still writes to it first.")),
            class = "schema", call = call)
}

# The memory is an environment so that a reconnection replaces the connection for every
# holder of the object.
new_memory <- function(con, spec, owned) {
  memory <- new.env(parent = emptyenv())
  memory$con <- con
  memory$dialect <- spec$dialect
  memory$url <- spec$url
  memory$path <- spec$path
  memory$args <- spec$args
  memory$owned <- owned
  memory$pid <- Sys.getpid()
  memory$read_only <- isTRUE(spec$read_only)
  memory$spaces <- list()
  memory$tokens <- list()
  class(memory) <- "dcf_memory"
  if (owned) reg.finalizer(memory, memory_finalize, onexit = TRUE)
  memory
}

# A SQLite memory's file deleted, or replaced by another (a backup restored, a sync tool),
# while this process has it open: SQLite goes on writing to the file it opened, which no
# path names any more, and what it writes is lost when the connection closes (or, through
# its -wal file, laid over the new file). Linux names an open file that is gone
# "<path> (deleted)" in /proc/self/fd: then what the old file holds, the run's evaluations
# included, is saved beside the path, and the run stops (dcf_error_memory_moved), to be
# resumed on the saved copy. Elsewhere, and for PostgreSQL, nothing is checked.
memory_check_file_attached <- function(memory, call = rlang::caller_env()) {
  path <- memory$path
  if (is.null(path) || identical(path, ":memory:") || !dir.exists("/proc/self/fd")) {
    return(invisible(TRUE))
  }
  links <- suppressWarnings(Sys.readlink(list.files("/proc/self/fd", full.names = TRUE)))
  # `path` is canonical (memory_sqlite_path()), as the links are: once the file is gone,
  # normalizePath() could no longer resolve it.
  if (!paste(path, "(deleted)") %in% links) {
    return(invisible(TRUE))
  }
  saved <- memory_save_detached(memory, path)
  dcf_abort(c("The memory's file {.file {path}} was deleted or replaced while this process had it open: what it wrote there since is in no file the path names.",
              i = if (!is.null(saved)) "Its contents, this run's evaluations included, are saved in {.file {saved}}: resume the run there with {.fn dcf_resume} ({.code force = TRUE} from this session, which still owns it).",
              x = if (is.null(saved)) "They could not be saved beside it."),
            class = "memory_moved", call = call)
}

# The open (detached) database copied, through SQLite's backup, to a new file beside `path`;
# NULL when that fails.
memory_save_detached <- function(memory, path) {
  saved <- sprintf("%s.saved-%s.sqlite", sub("[.]sqlite$", "", path),
                   format(Sys.time(), "%Y%m%d-%H%M%S"))
  ok <- tryCatch({
    to <- DBI::dbConnect(RSQLite::SQLite(), saved)
    on.exit(DBI::dbDisconnect(to))
    RSQLite::sqliteCopyDatabase(memory$con, to)
    TRUE
  }, error = function(e) FALSE)
  if (ok) saved
}

memory_finalize <- function(memory) {
  if (isTRUE(memory$owned) && DBI::dbIsValid(memory$con)) {
    try(DBI::dbDisconnect(memory$con), silent = TRUE)
  }
}

is_memory <- function(x) inherits(x, "dcf_memory")

# A memory given to an exported function: open (a closed one is the caller's slip, which no
# retry mends, so an argument error like a wrong type), or NULL where `allow_null`.
check_memory <- function(x, allow_null = FALSE, arg = rlang::caller_arg(x),
                         call = rlang::caller_env()) {
  if (allow_null && is.null(x)) return(invisible(x))
  if (!is_memory(x)) {
    what <- if (allow_null) "{.code NULL} or a memory" else "a memory"
    dcf_abort(c(paste0("{.arg {arg}} must be ", what, ", not {.obj_type_friendly {x}}."),
                i = "Open one with {.fn dcf_memory}."),
              class = "argument", call = call)
  }
  if (isTRUE(x$closed)) {
    dcf_abort(c("{.arg {arg}} has been closed.", i = "Open it again with {.fn dcf_memory}."),
              class = "argument", call = call)
  }
  invisible(x)
}

# The URL a parallel worker opens to reach the same memory, with its password; NULL when
# it can't (an in-memory SQLite database, or a PostgreSQL connection the caller opened).
# Rebuilt from what was opened, each part encoded, so dcf_memory(memory_url(m)) opens the
# same database whatever characters its path, user or password hold.
memory_url <- function(memory) {
  if (identical(memory$path, ":memory:") || identical(memory$path, "")) return(NULL)
  if (is.null(memory$url)) return(NULL)
  if (identical(memory$dialect, "postgres")) return(memory_postgres_url(memory$args))
  memory_sqlite_url(memory$path)
}

# Both places a URL holds a password, "user:password@" and libpq's "password=" parameter,
# masked wherever they are: this text is also what the user wrote when it failed to parse
# (a scheme with one slash, "jdbc:postgresql://", a leading blank, a libpq keyword string).
# A SQLite URL holds a path, never a password.
memory_redact_url <- function(url) {
  if (is.null(url)) return("a DBI connection")
  if (startsWith(url, "sqlite:")) return(url)
  memory_redact_password_params(memory_redact_userinfo(url))
}

# "user:password@": the user follows a "/" (or starts the text, or a blank), the password
# runs from the ":" after it to the last "@", whatever it holds. A ":" followed by "/" or by
# another scheme ("jdbc:postgresql://") ends a scheme, not a user.
memory_redact_userinfo <- function(url) {
  sub("(^|[/[:space:]])([^:@/[:space:]]*):(?!/|[A-Za-z][A-Za-z0-9+.-]*:/).*@", "\\1\\2:****@",
      url, perl = TRUE)
}

# The value of every "password=" parameter, its key matched as libpq reads it
# (percent-decoded, in any case: "?pass%77ord=" is one too), in a URL's query or a libpq
# keyword string ("host=lab password='s e'").
memory_redact_password_params <- function(url) {
  pattern <- "(?<=^|[?&;[:space:]])([^=?&;[:space:]]+)=('(?:[^'\\\\]|\\\\.)*'|[^&;[:space:]]*)"
  m <- gregexpr(pattern, url, perl = TRUE)
  pairs <- regmatches(url, m)[[1]]
  if (!length(pairs)) return(url)
  key <- sub("=.*$", "", pairs)
  is_password <- tolower(vapply(key, url_decode_quietly, "")) == "password"
  pairs[is_password] <- paste0(key[is_password], "=****")
  regmatches(url, m) <- list(pairs)
  url
}

url_decode_quietly <- function(x) {
  tryCatch(utils::URLdecode(x), error = function(e) x, warning = function(w) x)
}

# A driver's message with the password, if it ever shows it, masked.
memory_redact_message <- function(msg, spec) {
  password <- spec$args$password
  if (is.null(password) || !nzchar(password)) return(msg)
  gsub(password, "****", msg, fixed = TRUE)
}

#' Close the long-term memory
#'
#' Closes the memory's connection, unless the memory was opened on a DBI connection that
#' the caller owns.
#'
#' @param memory A memory opened by [dcf_memory()].
#' @param con A memory opened by [dcf_memory()], for the [close()] method.
#' @param ... Unused.
#' @returns `memory`, invisibly.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' dcf_memory_close(memory)
dcf_memory_close <- function(memory) {
  if (!is_memory(memory)) {
    dcf_abort("{.arg memory} must be a memory, not {.obj_type_friendly {memory}}.",
              class = "argument")
  }
  if (!isTRUE(memory$closed)) {
    memory_finalize(memory)
    memory$closed <- TRUE
  }
  invisible(memory)
}

#' @rdname dcf_memory_close
#' @export
close.dcf_memory <- function(con, ...) {
  dcf_memory_close(con)
}

#' @export
format.dcf_memory <- function(x, ...) {
  where <- memory_dialect(x)$describe(x)
  state <- if (isTRUE(x$closed)) {
    "closed"
  } else {
    tryCatch(paste0("schema ", memory_schema_version(x)), error = function(e) "unreachable")
  }
  paste0("<dcf_memory> ", where, " (", state, ")")
}


#' @export
print.dcf_memory <- function(x, ...) {
  cli::cat_line(format(x))
  invisible(x)
}
