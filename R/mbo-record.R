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
    trials = ctx$objective$trials,
    objective = ctx$objective$id,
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
  if (!is.null(ctx$memory)) memory_record_evaluation(ctx$memory, ctx$run_id, ev)
  invisible(ev)
}

record_run_finish <- function(ctx, result) {
  if (!is.null(ctx$memory)) {
    memory_run_finish(ctx$memory, ctx$run_id,
                      c(result[c("unit", "real", "predicted", "final_mean")],
                        list(notes = ctx$plan$notes)))
  }
  invisible(result)
}

# Marking a stopped run must never hide why it stopped (the memory itself may
# be what failed), so a failure to mark it is only a warning.
record_run_status <- function(ctx, status, error = NA_character_) {
  if (is.null(ctx$memory) || is.na(ctx$run_id)) return(invisible(FALSE))
  tryCatch(
    memory_run_status(ctx$memory, ctx$run_id, status, error = error),
    error = function(e) {
      dcf_warn("Could not mark run {ctx$run_id} as {status} in the memory: {conditionMessage(e)}",
               class = "memory")
    }
  )
  invisible(TRUE)
}
