# The loop's side of the long-term memory: each call is a no-op for an
# amnesic run (memory = NULL). The memory contract is in ARCHITECTURE.md.

record_run_start <- function(ctx) {
  if (is.null(ctx$memory)) return(NA_integer_)
  memory_run_start(ctx$memory, run_record(ctx))
}

# The run's record, built in one place: what memory_run_start() stores (the `info` of the
# memory contract) is what the dcf_run result carries (see new_dcf_run()).
run_record <- function(ctx) {
  list(
    task = ctx$task,
    space = ctx$space,
    object = ctx$object,
    strategy = ctx$strategy,
    reference = ctx$plan$reference,
    seed = ctx$seed,
    budget = ctx$budget,
    bounds = ctx$plan$box,
    transfer = transfer_frame(ctx),
    # An ask/tell run has no objective in the process: it records what it was told.
    trials = ctx$objective$trials %||% ctx$trials,
    objective = ctx$objective_id %||% ctx$objective$id,
    notes = ctx$plan$notes,
    settings = c(mbo_settings_record(ctx$settings, ctx$control, ctx$learner),
                 guard_record(ctx$plan))
  )
}

transfer_frame <- function(ctx) {
  tu <- ctx$plan$transfer_unit
  if (nrow(tu) == 0L) return(as.data.frame(tu))
  space_to_real(ctx$space, tu)
}

record_evaluation <- function(ctx, ev) {
  if (!is.null(ctx$memory)) {
    record_held_evaluation(ctx$memory, ctx$run_id, ev, call = ctx$call %||% rlang::caller_env())
    memory_check_file_attached(ctx$memory)
  }
  run_beat_hooks()
  invisible(ev)
}

# An evaluation is what the robot's time bought: when the memory can't be reached (a server
# restarting, a network down for longer than a reconnection's few seconds, a SQLite lock held
# past the busy timeout), it is held and its write retried for
# `getOption("dcf.memory.hold", 300)` seconds before the run stops. A write whose commit got
# through before the connection broke is not written twice.
record_held_evaluation <- function(memory, run_id, ev, hold = getOption("dcf.memory.hold", 300),
                                   call = rlang::caller_env()) {
  with_memory_hold(
    function() {
      tryCatch(memory_record_evaluation(memory, run_id, ev, call = call),
               dcf_error_memory_duplicate = function(e) abort_foreign_writer(e, call))
    },
    done = function() {
      memory_do(memory, function() memory_evaluation_exists(memory, run_id, ev$iteration))
    },
    what = sprintf("evaluation %d of run %d", ev$iteration, run_id),
    then = "{.fn dcf_resume} evaluates it again.", hold = hold, call = call
  )
  invisible(run_id)
}

# Runs `write()` until it gets through, holding it while the memory is out of reach or locked
# (dcf_error_memory_connect), for `hold` seconds; then stops with that class. Before each
# retry, `done()` tells whether a write whose commit got through is already in the memory.
with_memory_hold <- function(write, done, what, then, hold = getOption("dcf.memory.hold", 300),
                             call = rlang::caller_env()) {
  deadline <- Sys.time() + hold
  wait <- 1
  held <- FALSE
  repeat {
    lost <- tryCatch({
      if (!held || !done()) write()
      NULL
    }, dcf_error_memory_connect = function(e) e)
    if (is.null(lost)) {
      if (held) dcf_inform("The memory is back: {what} is recorded.")
      return(invisible(TRUE))
    }
    if (memory_error_lasting(lost)) abort_memory_lasting(lost, what, then, call)
    left <- as.numeric(difftime(deadline, Sys.time(), units = "secs"))
    if (left <= 0) abort_memory_held(lost, what, then, hold, call = call)
    if (!held) {
      dcf_inform("The memory can't be reached: {what} is held, and written once it can (for up to {hold} s).")
      held <- TRUE
    }
    Sys.sleep(min(wait, left))
    wait <- min(2 * wait, 15)
  }
}

# The end of a hold: what kept the memory from writing, and how to go on. Waiting longer is
# no help to a full disk; space is.
abort_memory_held <- function(lost, what, then, hold, call) {
  class <- intersect(c("dcf_error_memory_locked", "dcf_error_memory_full"), class(lost))[1]
  if (identical(class, "dcf_error_memory_full")) {
    dcf_abort(c("Couldn't record {what}: the memory's disk was full for {hold} s.",
                i = paste("Free space on the disk that holds the memory, then continue the run:",
                          then)),
              class = "memory_full", parent = lost, call = call)
  }
  locked <- identical(class, "dcf_error_memory_locked")
  why <- if (locked) "locked" else "out of reach"
  dcf_abort(c("Couldn't record {what}: the memory was {why} for {hold} s.",
              i = paste("Raise {.code options(dcf.memory.hold)} to wait longer;", then)),
            class = if (locked) "memory_locked" else "memory_connect", parent = lost, call = call)
}

# A memory that refuses for a reason no wait mends (its credentials, say, changed under the
# run) is not held for: the run stops at once, saying how to go on once it is mended.
abort_memory_lasting <- function(lost, what, then, call) {
  dcf_abort(c("Couldn't record {what}: the memory refuses it, and waiting won't change that.",
              i = paste("Mend what it says (below), then continue the run:", then)),
            class = dcf_error_class_of(lost), parent = lost, call = call)
}

# The loop never writes an iteration twice (with_memory_hold() asks done() before it writes
# again), so one already there was written by another process that writes to the run
# without checking who owns it: a dcf of before run ownership, whose run this one took over
# as silent. This one stops and leaves the run, and its status, to it.
abort_foreign_writer <- function(e, call) {
  dcf_abort(c("Another process wrote iteration {e$iteration} of run {e$run_id}, which this process had taken over.",
              i = "It writes without checking who owns the run (a dcf older than run ownership); this process stops and leaves the run to it.",
              i = "Update or stop that process; {.fn dcf_resume} then continues the run."),
            class = "run_busy", run_id = e$run_id, parent = e, call = call)
}

# The run's end is held through an outage as its evaluations are: the run is all done.
record_run_finish <- function(ctx, result) {
  if (is.null(ctx$memory)) return(invisible(result))
  memory <- ctx$memory
  run_id <- ctx$run_id
  call <- ctx$call %||% rlang::caller_env()
  with_memory_hold(
    function() {
      memory_run_finish(memory, run_id, c(result[c("unit", "real", "predicted", "final_mean")],
                                          list(notes = ctx$plan$notes)), call = call)
    },
    done = function() {
      memory_do(memory, function() identical(memory_run_status_of(memory, run_id), "finished"))
    },
    what = sprintf("the end of run %d", run_id),
    then = "{.fn dcf_resume} finishes it.", call = call
  )
  invisible(result)
}

# Marking a stopped run must never hide why it stopped (the memory itself may be what
# failed), so a failure to mark it is only a warning. A process that lost the run to another
# one leaves its status alone.
record_run_status <- function(ctx, status, error = NA_character_) {
  if (is.null(ctx$memory) || is.na(ctx$run_id)) return(invisible(FALSE))
  memory_abandon_transaction(ctx$memory)
  # For the command line's last word on a Ctrl-C: which run to resume.
  if (identical(status, "interrupted")) the$interrupted_run <- ctx$run_id
  tryCatch(
    memory_run_release(ctx$memory, ctx$run_id, status, error = error),
    dcf_error_run_busy = function(e) NULL,
    error = function(e) {
      # A run forgotten meanwhile has nothing to mark; its error said so.
      if (isTRUE(e$run_missing)) return(NULL)
      dcf_warn("Could not mark run {ctx$run_id} as {status} in the memory: {conditionMessage(e)}",
               class = "memory")
    }
  )
  invisible(TRUE)
}

# ---- Heartbeats ---------------------------------------------------------------------------
# A run's heartbeat moves with each recorded evaluation. An evaluation that takes longer than
# a resume's `stale_after` (a simulator's episode) calls dcf_heartbeat() now and then, so no
# other process takes the run for abandoned. Other owners (an experiment's claim on its unit)
# beat along through hooks.

#' Tell other processes that the running optimisation is alive
#'
#' Every recorded evaluation updates the run's heartbeat in the memory; a run whose
#' heartbeat is older than `stale_after` seconds may be taken over by [dcf_resume()] in
#' another process, and an experiment's unit by another worker of [dcf_experiment()]. An
#' objective whose evaluations take longer than that (a long simulation, a robot's episode)
#' calls `dcf_heartbeat()` every few seconds or minutes; the call is cheap, writes at most
#' every `getOption("dcf.heartbeat_every", 10)` seconds, and does nothing outside a run or
#' for a run with no memory.
#'
#' A heartbeat that can't reach the memory (a server restarting) is skipped: the evaluation
#' goes on, and the run holds its result until the memory is back (see [dcf_memory()]).
#'
#' @returns `TRUE` when a heartbeat was written, `FALSE` otherwise, invisibly. When another
#'   process has taken the run over (with `force = TRUE`), an error of class
#'   `dcf_error_run_busy`, which stops the run without changing its status.
#' @family optimisation
#' @export
#' @examples
#' slow <- function(x) {
#'   for (step in 1:3) {
#'     Sys.sleep(0.01) # a long simulation, step by step
#'     dcf_heartbeat()
#'   }
#'   sum(x)
#' }
#' slow(c(a = 1, b = 2))
dcf_heartbeat <- function() {
  active <- the$active_run
  every <- getOption("dcf.heartbeat_every", 10)
  if (is.null(active) || now_seconds() - active$last < every) return(invisible(FALSE))
  active$last <- now_seconds()
  # Best effort: a memory out of reach must not fail the evaluation under way (the loop's
  # next write holds it until the memory is back). Losing the run (dcf_error_run_busy)
  # still stops the objective.
  beat <- tryCatch({
    memory_run_heartbeat(active$memory, active$run_id)
    run_beat_hooks(force = TRUE)
    TRUE
  }, dcf_error_memory_connect = function(e) FALSE)
  invisible(beat)
}

# The run this process is evaluating, for dcf_heartbeat(), until `frame` ends.
local_active_run <- function(ctx, frame = parent.frame()) {
  old <- the$active_run
  if (!is.null(ctx$memory) && !is.na(ctx$run_id)) {
    active <- new.env(parent = emptyenv())
    active$memory <- ctx$memory
    active$run_id <- ctx$run_id
    active$last <- now_seconds()
    the$active_run <- active
  }
  withr::defer(the$active_run <- old, envir = frame)
}

# Other heartbeats that follow the run's (an experiment's claim on its unit): `f()` is
# called at most every `every` seconds while `frame` lasts.
local_beat_hook <- function(f, every = 10, frame = parent.frame()) {
  hook <- new.env(parent = emptyenv())
  hook$f <- f
  hook$every <- every
  hook$last <- now_seconds()
  old <- the$beat_hooks
  the$beat_hooks <- c(old, list(hook))
  withr::defer(the$beat_hooks <- old, envir = frame)
}

run_beat_hooks <- function(force = FALSE) {
  for (hook in the$beat_hooks) {
    if (force || now_seconds() - hook$last >= hook$every) {
      hook$last <- now_seconds()
      hook$f()
    }
  }
}
