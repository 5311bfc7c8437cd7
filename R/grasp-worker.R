# The simulation's own process. pybullet and V-HACD are C++ that can segfault, abort or hang on
# a file a user brings; run in R's process they would take the session (and a night's protocol)
# down with them. So every simulation call goes to a worker: a callr R session, started by dcf
# on first use and reused, that imports the simulation module (`dcf.binpick`) with reticulate.
# One worker per R process: parallel runs (future multisession) each have their own. A crash
# or a timeout kills the worker; the next call starts a new one. The worker is supervised, so
# it dies with the R process that started it, however that ends.

# The module the worker imports, and from where. Tests point option `dcf.grasp_worker_module`
# at a stand-in for pybullet (tests/testthat/fixtures/standin): CI has no pybullet.
grasp_worker_module <- function() {
  getOption("dcf.grasp_worker_module", c(module = "dcf.binpick", path = python_path()))
}

# The worker, started if there is none or the last one died.
grasp_worker <- function(call = rlang::caller_env()) {
  module <- grasp_worker_module()
  w <- the$grasp_worker
  if (!is.null(w) && w$session$is_alive() && identical(w$module, module)) return(w)
  grasp_worker_stop()
  the$grasp_worker <- grasp_worker_start(module, call = call)
  the$grasp_worker
}

grasp_worker_start <- function(module, call = rlang::caller_env()) {
  # The worker's Python: the one this session already runs, else option `dcf.python`. It
  # starts there only, not in this process.
  python <- python_in_use()
  if (!file.exists(python)) {
    dcf_abort(c("The simulation needs Python at {.file {python}}, which does not exist.",
                i = "Point {.code options(dcf.python = )} at a Python 3 with numpy and pybullet."),
              class = "python", call = call)
  }
  log <- tempfile("dcf-sim-", fileext = ".log")
  options <- callr::r_session_options(supervise = TRUE, stdout = NULL, stderr = log,
                                      env = c(RETICULATE_MINICONDA_ENABLED = "FALSE"))
  session <- callr::r_session$new(options = options, wait = TRUE)
  started <- tryCatch(
    session$run(function(python, module, path) {
      reticulate::use_python(python, required = TRUE)
      sim <- reticulate::import_from_path(module, path = path)
      assign(".dcf_sim", sim, envir = globalenv())
      TRUE
    }, list(python, module[["module"]], module[["path"]])),
    error = function(e) e
  )
  if (inherits(started, "error")) {
    session$kill()
    dcf_abort(c("The simulation's worker process could not import {.val {module[['module']]}}.",
                x = conditionMessage(started)),
              class = "python", call = call)
  }
  list(session = session, module = module, log = log, pid = session$get_pid())
}

grasp_worker_stop <- function() {
  w <- the$grasp_worker
  the$grasp_worker <- NULL
  if (!is.null(w)) try(w$session$kill(), silent = TRUE)
  invisible(NULL)
}

# Calls `fun` of the simulation module with `args` in the worker, waiting at most `timeout`
# seconds. Returns list(value =) on success, or list(failure = "crash"/"timeout"/"error",
# message =) when the call did not return a value; the worker is gone after a crash or a
# timeout. An interrupt (Ctrl-C) while waiting stops the worker too: it would still be busy.
grasp_worker_call <- function(fun, args, timeout = Inf, call = rlang::caller_env()) {
  w <- grasp_worker(call = call)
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
    if (!session$is_alive()) {
      return(list(failure = "crash", message = grasp_worker_crash_message(w)))
    }
    stop(sent)
  }
  deadline <- proc.time()[["elapsed"]] + timeout
  repeat {
    left <- deadline - proc.time()[["elapsed"]]
    if (left <= 0) {
      return(list(failure = "timeout",
                  message = sprintf("the simulation took longer than %s s; its worker was stopped",
                                    format(signif(timeout, 3)))))
    }
    if (session$poll_process(as.integer(min(left, 1) * 1000) + 1L) == "ready") break
  }
  res <- tryCatch(session$read(), error = function(e) NULL)
  if (is.null(res) || res$code != 200L || !session$is_alive()) {
    return(list(failure = "crash", message = grasp_worker_crash_message(w)))
  }
  done <- TRUE
  out <- res$result
  if (!is.null(res$error)) out <- list(error = conditionMessage(res$error))
  if (!is.null(out$error)) return(list(failure = "error", message = out$error))
  list(value = out$value)
}

# What we know of a crash: the exit status (a signal is negative) and the last lines the
# worker wrote to its standard error (a fatal Python error, an assertion).
grasp_worker_crash_message <- function(w) {
  Sys.sleep(0.05)
  status <- tryCatch(w$session$get_exit_status(), error = function(e) NULL)
  try(w$session$kill(), silent = TRUE)
  tail <- if (file.exists(w$log)) utils::tail(readLines(w$log, warn = FALSE), 3L) else character()
  tail <- tail[nzchar(trimws(tail))]
  paste0("the simulation's worker process died",
         if (!is.null(status) && !is.na(status)) {
           if (status < 0) sprintf(" (signal %d)", -status) else sprintf(" (exit status %d)", status)
         },
         if (length(tail)) paste0(": ", paste(tail, collapse = " / ")))
}
