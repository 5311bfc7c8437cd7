# dcf_resume(): continue a run that stopped early (killed, interrupted,
# failed) from the evaluations its memory holds.

#' Continue an interrupted run
#'
#' Rebuilds a run from its record in the long-term memory (task, space,
#' strategy, search box, transferred points, seed, budget, settings) and its
#' recorded evaluations, then finishes the remaining budget without evaluating
#' any recorded point again. Each step's random state derives from the run's
#' seed and the iteration, and the surrogate is refitted on every recorded
#' evaluation, so the resumed run proposes exactly the points the
#' uninterrupted run would have (given the same scores).
#'
#' @param run_id The run's id, as in [dcf_runs()].
#' @param objective The same objective as the original run (the memory stores
#'   results, not code): a [dcf_objective()] or a bare function.
#' @param memory The [dcf_memory()] holding the run.
#' @param objective_id The objective's id; by default the id of a
#'   [dcf_objective()], if it has one. When both it and the run's recorded
#'   id are known and differ, the resume is refused (`dcf_error_objective_mismatch`).
#' @param stale_after A running run is taken over only when its process is
#'   provably gone: on this host, its process is dead or its pid now belongs
#'   to another process; on any host, its heartbeat is older than
#'   `stale_after` seconds. Otherwise the resume fails with an error of class
#'   `dcf_error_run_busy` that names the owner.
#' @param force Take the run even from a live owner, and even with another
#'   objective than the recorded one. The former owner then stops at its next
#'   write with `dcf_error_run_busy`, leaving the run's status alone.
#' @inheritParams dcf_optimize
#' @returns A `dcf_run`, as [dcf_optimize()].
#' @family optimisation
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' n <- 0
#' crashes <- function(x) {
#'   n <<- n + 1
#'   if (n == 12) stop("robot unplugged") else sum(x)
#' }
#' space <- dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1))
#' budget <- dcf_budget(init = 5, infill = 10, final = 2)
#' try(dcf_optimize(crashes, space = space, task = "demo", budget = budget, seed = 1,
#'   memory = memory, on_error = "stop"))
#' dcf_runs(memory)$status
#' run <- dcf_resume(1, function(x) sum(x), memory = memory)
#' table(as.data.frame(run)$phase)
#' }
dcf_resume <- function(run_id, objective, memory = dcf_memory(), progress = interactive(),
                       on_error = c("impute", "stop"), objective_id = NULL,
                       stale_after = 600, force = FALSE) {
  check_count(run_id, min = 1)
  check_objective_type(objective)
  if (is.null(memory)) {
    dcf_abort("{.arg memory} must be the {.fn dcf_memory} holding the run.",
              class = "argument")
  }
  check_memory(memory)
  check_flag(progress)
  on_error <- arg_match_dcf(on_error)
  objective_id <- objective_id %||% objective_id_of(objective)
  check_string(objective_id, allow_null = TRUE)
  check_number(stale_after, min = 0)
  check_flag(force)

  info <- memory_run_info(memory, run_id)
  if (identical(info$status, "finished")) {
    dcf_abort(c("Run {run_id} is already finished; there is nothing to resume.",
                i = "Read it with {.code dcf_iterations(memory, run_id = {run_id})}."),
              class = "resume")
  }
  # An ask/tell run is driven from outside: a resume would evaluate its pending point itself
  # and finish the run, and the cell's measurement of that point could no longer be told.
  if (length(memory_proposal_runs(memory, run_id))) {
    dcf_abort(c("Run {run_id} is driven by ask/tell: it is continued by {.fn dcf_ask} and {.fn dcf_tell}, not resumed.",
                i = "{.code dcf_status({run_id}, memory)} shows its pending point."),
              class = "resume")
  }
  check_same_objective(run_id, info$objective, objective_id, force)
  objective <- as_objective(objective, info$space)
  ctx <- resumed_context(info, objective, memory, progress, on_error)
  ctx$objective_id <- info$objective
  # Taken over first, read after: no other process writes to the run from now on.
  memory_run_claim(memory, run_id, stale_after = stale_after, force = force)
  done <- evaluation_records(memory_run_evaluations(memory, run_id), info$space)
  dcf_inform("Resuming run {run_id} of {.val {info$task}} after {length(done)} recorded evaluation{?s}.")
  run_optimization(ctx, done = done)
}

# A run continued on another objective would mix two tasks' scores in one run, and in
# everything later learnt from it.
check_same_objective <- function(run_id, recorded, given, force, call = rlang::caller_env()) {
  known <- !is.null(recorded) && !is.na(recorded) && !is.null(given)
  if (!known || identical(recorded, given) || force) return(invisible())
  if (is_undigested_id(recorded, given)) {
    dcf_warn(c("Run {run_id} was recorded as {.val {recorded}}, before objective ids carried a digest of what they evaluate: it resumes on {.val {given}}.",
               i = "Whether that is the part the run started on can't be checked."),
             class = "objective_unchecked", call = call)
    return(invisible())
  }
  changed <- identical(objective_id_source(recorded), objective_id_source(given))
  dcf_abort(c("Run {run_id} was recorded with another objective.",
              x = if (changed) "{.val {objective_id_source(given)}} changed since the run recorded it: its digest differs."
                  else "Recorded: {.val {recorded}}; given: {.val {given}}.",
              i = "Give the run's own objective, or {.code force = TRUE} to mix them anyway."),
            class = "objective_mismatch", call = call)
}

# An id of dcf 0.1.0 for the same objective as `given`, the id of now, which digests more of
# what it evaluates, so that an interrupted run of before the upgrade still resumes (with a
# warning: the part can't be checked). Two ids changed so: a grasp objective's, then its
# file's name alone ("grasp:part"), now followed by a digest of the part
# ("grasp:part@1a2b3c4d"); and an objective file's of the command line that defines a
# dcf_objective(), then the file's alone ("file:...#sha256:..."), now followed by the
# objective's own id. Any other id with a suffix is a changed objective.
is_undigested_id <- function(recorded, given) {
  if (grepl("^grasp:[^@]+@[0-9a-f]{8}$", given)) {
    return(identical(objective_id_source(given), recorded))
  }
  file <- cli_objective_file_part(given)
  !is.null(file) && !identical(file, given) && identical(file, recorded)
}

# What an id digests (a part, an objective file): the id without its digest.
objective_id_source <- function(id) sub("(@[0-9a-f]{8}|#sha256:[0-9a-f]+)$", "", id)

# The loop's context of a run recorded in the memory (`info` from memory_run_info()).
resumed_context <- function(info, objective, memory, progress, on_error) {
  budget <- dcf_budget(init = info$budget$init, infill = info$budget$infill,
                       final = info$budget$final, transfer = info$budget$transfer)
  ctx <- new_run_context(objective, info$space, info$task, info$strategy, budget, info$seed,
                         progress, memory, plan_from_record(info), info$object, on_error,
                         resumed_settings(info$settings))
  ctx$run_id <- info$run_id
  ctx
}

# Memory rows (dcf_iterations() columns) back into the loop's records.
evaluation_records <- function(evals, space) {
  ids <- space_names(space)
  lapply(seq_len(nrow(evals)), function(i) {
    row <- evals[i, , drop = FALSE]
    list(
      iteration = as.integer(row$iteration),
      phase = row$phase,
      unit = stats::setNames(as.numeric(row[paste0(ids, "_unit")]), ids),
      real = stats::setNames(as.numeric(row[ids]), ids),
      score = row$score,
      raw = row$raw,
      error = as.character(row$error),
      duration = row$duration,
      time = row$time,
      details = if ("details" %in% names(row)) row$details[[1]] else NULL
    )
  })
}

resumed_settings <- function(recorded) {
  args <- recorded$dcf_settings
  if (is.null(args)) return(dcf_settings())
  do.call(dcf_settings, lapply(args, function(a) if (is.list(a)) unlist(a) else a))
}
