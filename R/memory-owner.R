# Who owns what in a shared memory: a running run, or a claimed unit of an experiment, has an
# owner (host, pid, the process's start time, a random token). Every write of the owner checks
# the token in the statement that writes; another process takes over only when the owner is
# provably gone, by compare-and-set on the token. The rules are in ARCHITECTURE.md.

# How long (s) a running run's or claimed unit's heartbeat may be silent before its owner on
# another host counts as gone: the default of dcf_resume(), dcf_experiment() and the command
# line (written out in their usage, where a reader sees it; a test keeps them equal), and
# what dcf_runs(), dcf status, the dashboard and dcf_forget() judge by.
stale_after_default <- 600

# A fresh owner: this process, with a token nobody else can guess or repeat. The token is
# drawn without touching R's random stream (runs are replayed from their seeds).
memory_new_owner <- function() {
  list(token = owner_token(), host = memory_host(), pid = Sys.getpid(),
       started = process_identity(Sys.getpid()))
}

owner_token <- function() {
  bytes <- if (file.exists("/dev/urandom")) {
    con <- file("/dev/urandom", "rb", raw = TRUE)
    on.exit(close(con))
    readBin(con, "raw", 16L)
  }
  if (length(bytes) != 16L) {
    bytes <- withr::with_preserve_seed({
      set.seed(NULL)
      as.raw(sample.int(256L, 16L, replace = TRUE) - 1L)
    })
  }
  paste(c(format(as.hexmode(Sys.getpid())), "-", as.character(bytes)), collapse = "")
}

memory_host <- function() Sys.info()[["nodename"]]

# What tells a live process from a later one with the same pid: the boot and the process's
# start (clock ticks since boot), from /proc on Linux, and its pid namespace
# ("<boot>:<ticks>:<namespace>"); NA elsewhere (then only the pid and the heartbeat tell).
# Owners recorded before the namespace was have "<boot>:<ticks>".
process_identity <- function(pid) {
  stat <- file.path("/proc", pid, "stat")
  boot <- "/proc/sys/kernel/random/boot_id"
  if (is.na(pid) || !file.exists(stat) || !file.exists(boot)) return(NA_character_)
  fields <- tryCatch(strsplit(sub("^.*\\) ", "", readLines(stat, 1L, warn = FALSE)), " ")[[1]],
                     error = function(e) character())
  # Field 22 of stat is the start time; the text after "(comm) " begins at field 3.
  if (length(fields) < 20L) return(NA_character_)
  paste(readLines(boot, 1L, warn = FALSE), fields[[20]], pid_namespace(pid), sep = ":")
}

# The pid namespace of a process ("4026531836"), "" where it can't be read.
pid_namespace <- function(pid) {
  link <- Sys.readlink(file.path("/proc", pid, "ns", "pid"))
  gsub("[^0-9]", "", link)
}

identity_parts <- function(identity) {
  parts <- strsplit(identity, ":", fixed = TRUE)[[1]]
  # A namespace that could not be read (another user's process) tells nothing.
  namespace <- if (length(parts) > 2L && nzchar(parts[3L])) parts[3L] else NA
  list(boot = parts[1L], ticks = parts[2L], namespace = namespace)
}

# Whether an owner's process could be looked up here: its host's name is this one's, and,
# where its identity was recorded, its boot and pid namespace are this process's. Robots
# cloned from one image, or containers sharing the host's network, have one host name and
# their own processes: a pid probed here would be another machine's, and a live owner on
# it would be taken for gone. (A machine rebooted since is such another one: its owner is
# judged by its heartbeat, like any other host's.)
owner_on_this_machine <- function(row) {
  if (!identical(row$host, memory_host())) return(FALSE)
  started <- row$owner_started
  if (is.null(started) || is.na(started)) return(TRUE)
  here <- process_identity(Sys.getpid())
  if (is.na(here)) return(TRUE)
  recorded <- identity_parts(started)
  mine <- identity_parts(here)
  identical(recorded$boot, mine$boot) &&
    (is.na(recorded$namespace) || identical(recorded$namespace, mine$namespace))
}

# Whether the owner in `row` is this very process (a run it started or took over).
owner_is_this_process <- function(row) {
  owner_on_this_machine(row) && identical(as.integer(row$pid), Sys.getpid()) &&
    same_process_identity(row$owner_started, process_identity(Sys.getpid()))
}

# Two identities of one process: the parts both have agree (an owner recorded without the
# pid namespace has none to compare).
same_process_identity <- function(recorded, current) {
  if (is.null(recorded) || is.na(recorded) || is.na(current)) return(TRUE)
  a <- identity_parts(recorded)
  b <- identity_parts(current)
  identical(a$boot, b$boot) && identical(a$ticks, b$ticks) &&
    (is.na(a$namespace) || is.na(b$namespace) || identical(a$namespace, b$namespace))
}

# Linux: a zombie (killed, not yet reaped) counts as gone. Elsewhere, signal 0 probes.
process_alive <- function(pid) {
  if (is.na(pid)) return(FALSE)
  stat <- file.path("/proc", pid, "stat")
  if (dir.exists("/proc/self")) {
    if (!file.exists(stat)) return(FALSE)
    state <- tryCatch(strsplit(sub("^.*\\) ", "", readLines(stat, 1L)), " ")[[1]][[1]],
                      error = function(e) "X")
    return(!state %in% c("Z", "X"))
  }
  isTRUE(tools::pskill(pid, 0L))
}

# Why the owner recorded in `row` (host, pid, owner_started, heartbeat_at, and the memory's
# clock as `now`: see owner_columns()) is gone, or NA
# while it may be alive: on this host its process no longer exists or is another process
# (pid reused: another start time); on any host it has been silent for `stale_after` s.
owner_gone_reason <- function(row, stale_after, now = row$now) {
  if (!is.na(row$pid) && owner_on_this_machine(row)) {
    if (!process_alive(row$pid)) return("its process is gone")
    if (!same_process_identity(row$owner_started, process_identity(row$pid))) {
      return("its pid now belongs to another process")
    }
  }
  if (as.numeric(row$heartbeat_at) < now - stale_after) {
    return(sprintf("it has been silent for %.0f s", now - as.numeric(row$heartbeat_at)))
  }
  NA_character_
}

owner_describe <- function(row, now = row$now) {
  sprintf("pid %s on host %s, last heartbeat %.0f s ago", row$pid %||% NA, row$host %||% NA,
          now - as.numeric(row$heartbeat_at))
}

# What a reader is told of a run still marked running whose owner is gone (the `reason`
# from owner_gone_reason()): the stored status stays "running" until a resume takes the run
# over, so the reader learns why it looks alive and what continues it. `resume`: the call
# that does, in the reader's words (R or the shell).
owner_gone_text <- function(run_id, reason, pid, host,
                            resume = sprintf("dcf_resume(%d, objective)", run_id)) {
  sprintf("Run %d is marked running, but its owner (pid %s on host %s) is gone: %s. Resume it with %s.",
          run_id, pid, host, reason, resume)
}

# The memory's clock (seconds since 1970), by which every owner's heartbeat is written and
# judged: the PostgreSQL server's, so that a host whose clock is off neither looks silent
# nor takes a live owner's run. SQLite's is each writing process's own (SQLite computes it
# in the library), which is one clock for the processes of one machine that share a file.
# Ownership rows read with
# `owner_columns()` carry it as `now`; a plain heartbeat writes the dialect's `now_sql`.
db_now <- function(memory) {
  as.numeric(db_get(memory, paste("SELECT", memory_dialect(memory)$now_sql, "AS now"))$now)
}

# The columns an owner is judged by, and the memory's clock as `now`.
owner_columns <- function(memory) {
  paste0("host, pid, owner_started, heartbeat_at, ", memory_dialect(memory)$now_sql, " AS now")
}

# The tokens this process holds, by memory and run: a memory object remembers the runs it
# started or took over, so the loop's writes carry the token without threading it around.
memory_held_token <- function(memory, run_id) {
  memory$tokens[[as.character(run_id)]] %||% NA_character_
}

memory_hold_token <- function(memory, run_id, token) {
  memory$tokens[[as.character(run_id)]] <- token
  invisible(token)
}

# Retries an idempotent memory operation on a failure that may pass (a lock held too long,
# a server restarting): `getOption("dcf.memory.retries", 4)` more tries with exponential
# back-off, then the error itself, loudly. Never a default value in its place. A failure
# that no wait mends (memory_error_lasting()) is raised at once.
with_memory_retry <- function(f, tries = getOption("dcf.memory.retries", 4L)) {
  for (k in seq_len(tries + 1L)) {
    result <- tryCatch(list(value = f()), dcf_error_memory = function(e) {
      if (memory_error_lasting(e)) stop(e)
      list(error = e)
    })
    if (is.null(result$error)) return(result$value)
    if (k <= tries) Sys.sleep(min(0.25 * 2^(k - 1L), 8))
  }
  stop(result$error)
}

# A memory failure that no wait mends: a database that is not dcf's, an address or
# credentials that are wrong (both children of dcf_error_memory_connect, whose other
# failures pass), a SQLite file deleted or replaced, an evaluation already recorded. The one
# list for every retry, hold and exit status.
memory_error_lasting <- function(e) {
  inherits(e, c("dcf_error_memory_foreign", "dcf_error_memory_setup",
                "dcf_error_memory_moved", "dcf_error_memory_duplicate"))
}
