# The simulation's own process. pybullet and V-HACD are C++ that can segfault, abort or hang on
# a file a user brings; run in R's process they would take the session (and a night's protocol)
# down with them. So every simulation call goes to a worker: a callr R session, started by dcf
# on first use and reused, that imports the simulation module (`dcf.binpick`) with reticulate.
# One worker per R process: parallel runs (future multisession) each have their own. A crash
# or a timeout kills the worker; the next call starts a new one. The worker dies with the R
# process that started it, however that ends: it asks the kernel for that itself
# (dcf.worker.die_with_parent), as callr's `supervise` never reaches an r_session's process.
# What it writes to its standard output and error (a segfault's traceback, V-HACD's
# assertions) is copied into its log file while a call is awaited: callr gives both as pipes,
# which nobody else reads, and a full pipe would block the worker in write().

# The module the worker imports, and from where. Tests point option `dcf.grasp_worker_module`
# at a stand-in for pybullet (tests/testthat/fixtures/standin): CI has no pybullet.
grasp_worker_module <- function() {
  getOption("dcf.grasp_worker_module", c(module = "dcf.binpick", path = python_path()))
}

# Seconds a worker may take to start (R, reticulate, the module's imports: a second or two),
# apart from the call's own timeout: a worker stopped or crashing while it starts is
# killed, not waited for.
grasp_worker_start_timeout <- function() {
  getOption("dcf.grasp_worker_start_timeout", 60)
}

# The worker, started if there is none or the last one died; or, when the start failed,
# list(failure = "crash"/"timeout", message =, killed =, stage = "start").
grasp_worker <- function(call = rlang::caller_env()) {
  module <- grasp_worker_module()
  w <- the$grasp_worker
  if (!is.null(w) && w$session$is_alive() && identical(w$module, module)) return(w)
  grasp_worker_stop()
  w <- grasp_worker_start(module, timeout = grasp_worker_start_timeout(), call = call)
  if (is.null(w$failure)) the$grasp_worker <- w
  w
}

grasp_worker_start <- function(module, timeout, call = rlang::caller_env()) {
  # The worker's Python: the one this session already runs, else option `dcf.python`. It
  # starts there only, not in this process.
  python <- python_in_use()
  if (!file.exists(python)) {
    dcf_abort(c("The simulation needs Python at {.file {python}}, which does not exist.",
                i = "Point {.code options(dcf.python = )} at a Python 3 with numpy and pybullet."),
              class = "python", call = call)
  }
  deadline <- proc.time()[["elapsed"]] + timeout
  log <- tempfile("dcf-sim-", fileext = ".log")
  # callr gives the worker pipes whatever `stdout` and `stderr` say; a file here only keeps
  # it from capturing each call's output in a file of its own, read whole into memory at the
  # call's end (slowly: 20 s for 10 MB), and lost with a crash. grasp_worker_drain() copies
  # the pipes into `log` instead.
  options <- callr::r_session_options(stdout = log, stderr = log,
                                      env = c(RETICULATE_MINICONDA_ENABLED = "FALSE"))
  # Not waited for by callr, whose wait has no way out but an error that leaves the process.
  session <- callr::r_session$new(options = options, wait = FALSE)
  w <- list(session = session, module = module, log = log, pid = session$get_pid())
  started <- FALSE
  on.exit(if (!started) try(session$kill(), silent = TRUE), add = TRUE)
  ready <- grasp_worker_await(w, deadline) && grasp_worker_read(w)$code %in% 201L
  if (ready) {
    session$call(function(python, module, path, dcf_path, parent) {
      reticulate::use_python(python, required = TRUE)
      # First, so that the worker never outlives R, even while it imports.
      reticulate::import_from_path("dcf.worker", path = dcf_path)$die_with_parent(parent)
      sim <- reticulate::import_from_path(module, path = path)
      assign(".dcf_sim", sim, envir = globalenv())
      TRUE
    }, list(python, module[["module"]], module[["path"]], python_path(), Sys.getpid()))
    ready <- grasp_worker_await(w, deadline)
  }
  if (!ready) {
    return(list(failure = "timeout", stage = "start", killed = FALSE,
                message = sprintf(paste("the simulation's worker process did not start within",
                                        "%s s; it was stopped"), format(signif(timeout, 3)))))
  }
  res <- grasp_worker_read(w)
  if (!res$code %in% 200L || !session$is_alive()) {
    return(c(grasp_worker_crash(w, "while starting"), stage = "start"))
  }
  if (!is.null(res$error)) {
    dcf_abort(c("The simulation's worker process could not import {.val {module[['module']]}}.",
                x = escape_braces(conditionMessage(res$error))),
              class = "python", call = call)
  }
  started <- TRUE
  w
}

grasp_worker_stop <- function() {
  w <- the$grasp_worker
  the$grasp_worker <- NULL
  if (!is.null(w)) try(w$session$kill(), silent = TRUE)
  invisible(NULL)
}

# Calls `fun` of the simulation module with `args` in the worker, waiting at most `timeout`
# seconds. Returns list(value =) on success, or list(failure = "crash"/"timeout"/"error",
# message =) when the call did not return a value, with `killed = TRUE` for a worker killed
# from outside (signal 9 or 15) and `stage = "start"` when the worker could not be started;
# the worker is gone after a crash or a timeout. An interrupt (Ctrl-C) while waiting stops
# the worker too: it would still be busy.
grasp_worker_call <- function(fun, args, timeout = Inf, call = rlang::caller_env()) {
  w <- grasp_worker(call = call)
  if (!is.null(w$failure)) return(w)
  session <- w$session
  done <- FALSE
  on.exit(if (!done) grasp_worker_stop(), add = TRUE)
  sent <- tryCatch({
    session$call(function(fun, args) {
      sim <- get(".dcf_sim", envir = globalenv())
      tryCatch(list(value = do.call(sim[[fun]], args)),
               error = function(e) list(error = conditionMessage(e)))
    }, list(fun, args))
    TRUE
  }, error = function(e) e)
  if (!isTRUE(sent)) {
    # callr sends a call as two writes, the call and then a request to report back: a
    # simulation that dies at once (V-HACD aborting on the part) closes the pipe in between.
    if (!session$is_alive()) return(grasp_worker_crash(w))
    stop(sent)
  }
  if (!grasp_worker_await(w, proc.time()[["elapsed"]] + timeout)) {
    return(list(failure = "timeout",
                message = sprintf("the simulation took longer than %s s; its worker was stopped",
                                  format(signif(timeout, 3)))))
  }
  res <- grasp_worker_read(w)
  if (!res$code %in% 200L || !session$is_alive()) return(grasp_worker_crash(w))
  done <- TRUE
  out <- res$result
  if (!is.null(res$error)) out <- list(error = conditionMessage(res$error))
  if (!is.null(out$error)) return(list(failure = "error", message = out$error))
  list(value = out$value)
}

# Waits for the worker's next message until `deadline` (elapsed seconds), copying what it
# writes meanwhile into its log. TRUE when a message (or the end of a dead worker's
# connection) is there to read, FALSE at the deadline.
grasp_worker_await <- function(w, deadline) {
  repeat {
    left <- deadline - proc.time()[["elapsed"]]
    if (left <= 0) return(FALSE)
    ready <- w$session$poll_io(as.integer(min(left, 1) * 1000) + 1L)
    grasp_worker_drain(w)
    if (ready[["process"]] == "ready") return(TRUE)
  }
}

# The worker's message, or code NA when there is none (it died before it wrote one).
grasp_worker_read <- function(w) {
  tryCatch(w$session$read(), error = function(e) NULL) %||% list(code = NA_integer_)
}

# Copies what the worker wrote to its standard output and error into its log, the log kept
# under grasp_worker_log_limit bytes (its last part: a crash's last lines are what counts).
grasp_worker_drain <- function(w) {
  read <- function(f) tryCatch(f(), error = function(e) "")
  text <- paste0(read(w$session$read_output), read(w$session$read_error))
  if (!nzchar(text)) return(invisible(FALSE))
  cat(text, file = w$log, append = TRUE)
  size <- file.size(w$log)
  if (size > grasp_worker_log_limit) {
    keep <- grasp_worker_log_limit %/% 4
    con <- file(w$log, "rb")
    seek(con, size - keep)
    tail <- readBin(con, "raw", keep)
    close(con)
    writeBin(tail, w$log)
  }
  invisible(TRUE)
}

grasp_worker_log_limit <- 1e6

# A worker that died: list(failure = "crash", message =, killed =), the message saying how
# (the exit status; a signal is negative), when (`during`) and the last lines it wrote to its
# standard output or error (a fatal Python error, an assertion). Signal 9 or 15 is another
# process's (or the system's, out of memory), not the simulation's: `killed`.
grasp_worker_crash <- function(w, during = NULL) {
  Sys.sleep(0.05)
  status <- tryCatch(w$session$get_exit_status(), error = function(e) NULL)
  try(w$session$kill(), silent = TRUE)
  # What the dead worker left in its pipes.
  for (i in 1:100) if (!grasp_worker_drain(w)) break
  killed <- !is.null(status) && !is.na(status) && -status %in% c(9L, 15L)
  how <- if (is.null(status) || is.na(status)) {
    "died"
  } else if (killed) {
    sprintf("was killed (signal %d) by another process or the system (out of memory?)", -status)
  } else if (status < 0) {
    sprintf("died (signal %d)", -status)
  } else {
    sprintf("died (exit status %d)", status)
  }
  tail <- grasp_worker_log_tail(w$log)
  list(failure = "crash", killed = killed,
       message = paste0("the simulation's worker process ", how,
                        if (!is.null(during)) paste0(" ", during),
                        if (length(tail)) paste0(": ", paste(tail, collapse = " / "))))
}

# The last `n` lines of a worker's log that say something, each cut to 200 characters.
grasp_worker_log_tail <- function(log, n = 3L) {
  if (!file.exists(log)) return(character())
  lines <- suppressWarnings(readLines(log, warn = FALSE))
  # Whatever bytes the worker wrote, the message must print.
  lines <- trimws(iconv(lines, "", "UTF-8", sub = "?"))
  lines <- utils::tail(lines[nzchar(lines)], n)
  ifelse(nchar(lines) > 200L, paste0(substr(lines, 1L, 200L), "..."), lines)
}
