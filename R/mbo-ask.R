# Ask/tell: the optimisation loop driven from outside, for black boxes that are not R
# functions (a robot cell, a person, a ROS node). The state lives only in the memory, so
# ask and tell can run in different processes, on different hosts, days apart: each call
# rebuilds the run from its record and its evaluations, and next_step() proposes what
# dcf_optimize() would have proposed from the same evaluations.

#' Ask for the next point to evaluate, tell its score
#'
#' `dcf_ask()` returns the next point of a task's optimisation run and records it as
#' pending in the memory; `dcf_tell()` records its score; `dcf_abandon()` gives a pending
#' point up (recorded as a failed evaluation with the reason, scored as [dcf_settings()]
#' say, as [dcf_optimize()] does with a failure). Nothing but the memory holds the state:
#' ask and tell may run in separate processes, on separate hosts, days apart.
#'
#' The protocol is [dcf_optimize()]'s (initial design with the transferred points, EQI
#' infill on the kriging model, best predicted point, final evaluations), and a run driven
#' by ask/tell is recorded like one by [dcf_optimize()]: with the same seed and the same
#' scores it proposes the same points, in one process or across restarts. Each step's
#' random state derives from the run's seed and the iteration.
#'
#' Asking for a task whose ask/tell run is open continues that run; asking again before
#' telling returns the same pending point; an ask that crosses another process's tell
#' plans again from the evaluations as they are then. Arguments given explicitly must then agree with
#' the open run (else an error of class `dcf_error_argument`). When the run's budget is
#' spent, the last tell finishes it (status `finished`, the final point stored in the
#' procedural memory) and the next ask starts a new run.
#'
#' Telling an iteration that was never asked (`dcf_error_proposal_unknown`), that is
#' already told (`dcf_error_proposal_told`) or with another phase than the one asked
#' (`dcf_error_proposal_phase`) is an error that changes nothing in the memory; all three
#' also have class `dcf_error_proposal`.
#'
#' @param task Name of the task, at most 500 characters.
#' @param space The task's parameter space, a [dcf_space()]. Left out, an open run goes on
#'   on its own space and a new run of a task the memory knows takes the task's; a new
#'   task's is [grasp_space()].
#' @param seed A whole number, or `NULL` to draw one (recorded with the run).
#' @param objective_id A string naming the black box (the cell, its program and version),
#'   recorded with the run as [dcf_optimize()] records its objective's id; `NULL`: unknown.
#' @param trials Trials (e.g. grasps) per evaluation, recorded with the run as
#'   [dcf_optimize()] records a [dcf_objective()]'s; `NA`: unknown.
#' @param memory The [dcf_memory()] that holds the run.
#' @inheritParams dcf_optimize
#' @returns `dcf_ask()`: a `dcf_proposal`, a list with `run_id`, `task`, `iteration`,
#'   `phase` (`init`, `transfer`, `infill` or `final`), `parameters` (named, real scale:
#'   what to try), `unit` (normalised), `predicted` and `predicted_se` (the surrogate's
#'   prediction there, `NA` before there is a model), `asked_at`, `details` and `digits`
#'   (the significant digits that show the run's scores, as its [dcf_status()] does).
#'   `dcf_tell()` and `dcf_abandon()`: the run's [dcf_status()], invisibly.
#' @family ask/tell
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' space <- dcf_space(speed = c(0.1, 1), force = c(5, 40), depth = c(0, 0.02))
#' cell <- function(x) 100 * exp(-sum(((x - c(0.6, 20, 0.01)) / c(0.5, 20, 0.02))^2))
#' budget <- dcf_budget(init = 4, infill = 2, final = 2, transfer = 0)
#' repeat {
#'   p <- dcf_ask("demo cell", space = space, budget = budget, seed = 1, memory = memory)
#'   status <- dcf_tell(p, score = cell(p$parameters), memory = memory)
#'   if (status$status == "finished") break
#' }
#' status
#' }
dcf_ask <- function(task, strategy = "raw", reference = NULL, space = grasp_space(),
                    budget = dcf_budget(), seed = NULL, object = NULL,
                    objective_id = NULL, trials = NA,
                    settings = dcf_settings(), memory = dcf_memory()) {
  check_task_name(task)
  # Asked before check_strategy() assigns it: missing() is FALSE once it has been.
  strategy_given <- !missing(strategy)
  strategy <- check_strategy(strategy)
  check_string(reference, allow_null = TRUE)
  check_space(space)
  # Checked against the space only when one is given: an open run is continued on its own
  # space (the default is the grasp space), and a new run's budget is checked below.
  check_budget(budget, if (!missing(space)) space)
  check_seed(seed)
  check_string(object, allow_null = TRUE)
  check_string(objective_id, allow_null = TRUE)
  check_trials(trials)
  check_settings(settings)
  check_asktell_memory(memory)
  given <- list(strategy = if (strategy_given) strategy, reference = reference,
                space = if (!missing(space)) space, budget = if (!missing(budget)) budget,
                seed = seed, object = object, objective_id = objective_id,
                trials = if (!is.na(trials)) as.integer(trials),
                settings = if (!missing(settings)) settings)

  local_infill_optimizer()
  local_quiet_mlr()
  proposal <- ask_open_run_fresh(memory, task, given)
  if (!is.null(proposal)) return(proposal)
  # Of several processes asking at once for a task without an open run, one starts it: the
  # others wait for that start and then continue the run it opened.
  start <- ask_claim_start(memory, task)
  on.exit(memory_claim_release(memory, start$key, start$token), add = TRUE)
  proposal <- ask_open_run_fresh(memory, task, given)
  if (!is.null(proposal)) return(proposal)
  ask_release_orphans(memory, task)
  # The next run of a known task is on the task's space unless another one is given (which
  # the run's start then checks against the task's).
  if (missing(space)) space <- memory_task_get(memory, task)$space %||% space
  check_budget(budget, space)
  seed <- seed %||% draw_seed()
  plan <- plan_new_run(strategy, task, reference, object, space, budget, memory, seed,
                       settings)
  ctx <- new_run_context(NULL, space, task, strategy, budget, seed, FALSE, memory, plan,
                         object, "impute", settings)
  ctx$objective_id <- objective_id
  ctx$trials <- as.integer(trials)
  ctx$run_id <- record_run_start(ctx)
  # Stopped before its first point is recorded (a Ctrl-C while it plans), the new run would
  # stay running with nothing in it, owned by this live session: no later ask could take it.
  with_run_marked_on_stop(ctx, ask_step(ctx))
}

# The next point of the task's open ask/tell run; NULL when it has none (or had one whose
# evaluations were all told, which this finishes).
ask_open_run <- function(memory, task, given, call = rlang::caller_env()) {
  run_id <- memory_proposal_open_run(memory, task, call = call)
  if (is.null(run_id)) return(NULL)
  ctx <- asktell_context(memory, run_id, call = call)
  # Every evaluation is told but the process that told the last one stopped before it
  # finished the run: finish it, and the ask starts the next run, with its own arguments.
  if (length(ctx$records) >= budget_total(ctx$budget)) {
    asktell_finish(ctx)
    return(NULL)
  }
  check_open_run_agrees(ctx, given, call = call)
  ask_step(ctx)
}

# A process that died between starting a run and storing its first proposal (an ask killed
# while it planned) left a run marked running with nothing in it: while this process holds
# the start claim no other ask is starting one, so such a run whose owner is gone is taken
# and marked interrupted (resumable like any), before the next run starts.
ask_release_orphans <- function(memory, task, call = rlang::caller_env()) {
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT r.run_id FROM runs r JOIN tasks t ON t.task_id = r.task_id",
      "WHERE t.name = $1 AND r.status = 'running'",
      "AND NOT EXISTS (SELECT 1 FROM proposals p WHERE p.run_id = r.run_id)",
      "AND NOT EXISTS (SELECT 1 FROM evaluations e WHERE e.run_id = r.run_id)"
    ), list(task))
  })
  for (run_id in as.integer(rows$run_id)) {
    taken <- tryCatch({
      memory_run_claim(memory, run_id, call = call)
      TRUE
    }, dcf_error_run_busy = function(e) FALSE)
    if (taken) {
      memory_run_release(memory, run_id, "interrupted", call = call,
                         error = "the process that started it stopped before its first point")
    }
  }
  invisible()
}

# Another process may tell the pending point after this one read the run's records: the point
# planned from them is then told already (dcf_error_proposal_told). Planning again from fresh
# records gives the next point; after `tries` such races, the error.
ask_open_run_fresh <- function(memory, task, given, tries = 5L, call = rlang::caller_env()) {
  for (k in seq_len(tries)) {
    out <- tryCatch(list(value = ask_open_run(memory, task, given, call = call)),
                    dcf_error_proposal_told = function(e) list(error = e))
    if (is.null(out$error)) return(out$value)
  }
  stop(out$error)
}

# The claim (see memory-claims.R) on starting the task's next ask/tell run, waited for while
# another live process holds it: that process is starting the run. Planning a run takes
# seconds, so a claim silent for `stale_after` was left by a process that died (on another
# host, where its pid can't be checked): the wait outlasts it and takes the claim over.
ask_claim_start <- function(memory, task, stale_after = 180, wait = stale_after + 30,
                            call = rlang::caller_env()) {
  key <- paste0("ask-start:", task)
  deadline <- Sys.time() + wait
  repeat {
    token <- memory_claim_unit(memory, "dcf_ask", key, stale_after = stale_after, call = call)
    if (!is.null(token)) return(list(key = key, token = token))
    if (Sys.time() > deadline) {
      dcf_abort(c("Another process has been starting an ask/tell run of {.val {task}} for over {wait} s.",
                  i = "Ask again once it has: the run it opens is continued."),
                class = "proposal", call = call)
    }
    Sys.sleep(0.2)
  }
}

check_asktell_memory <- function(memory, call = rlang::caller_env()) {
  if (is.null(memory)) {
    dcf_abort(c("{.arg memory} must be a {.fn dcf_memory}: ask/tell keeps its state there.",
                i = "An amnesic run can use {.fn dcf_optimize} with {.code memory = NULL}."),
              class = "argument", call = call)
  }
  check_memory(memory, call = call)
}

# The loop's context of a run in the memory, with its evaluations as records.
asktell_context <- function(memory, run_id, call = rlang::caller_env()) {
  info <- memory_run_info(memory, run_id, call = call)
  if (!identical(info$status, "running")) {
    dcf_abort("Run {run_id} is {.val {info$status}}: it takes no more points.",
              class = "proposal", call = call)
  }
  ctx <- resumed_context(info, objective = NULL, memory = memory, progress = FALSE,
                         on_error = "impute")
  ctx$objective_id <- info$objective
  ctx$trials <- info$trials
  ctx$records <- evaluation_records(memory_run_evaluations(memory, run_id, call = call),
                                    info$space)
  ctx
}

# Arguments the caller gave must describe the open run it is about to continue.
check_open_run_agrees <- function(ctx, given, call = rlang::caller_env()) {
  differs <- c(
    strategy = !is.null(given$strategy) && !identical(given$strategy, ctx$strategy),
    reference = !is.null(given$reference) && !identical(given$reference, ctx$plan$reference),
    space = !is.null(given$space) && !isTRUE(all.equal(unclass(given$space), unclass(ctx$space))),
    budget = !is.null(given$budget) && !identical(unclass(given$budget), unclass(ctx$budget)),
    seed = !is.null(given$seed) && !identical(as.integer(given$seed), ctx$seed),
    object = !is.null(given$object) && !identical(given$object, ctx$object),
    objective_id = !is.null(given$objective_id) &&
      !identical(given$objective_id, ctx$objective_id),
    trials = !is.null(given$trials) && !identical(given$trials, as.integer(ctx$trials)),
    settings = !is.null(given$settings) &&
      !isTRUE(all.equal(unclass(given$settings), unclass(ctx$settings)))
  )
  if (any(differs)) {
    dcf_abort(c("Task {.val {ctx$task}} has an open run ({ctx$run_id}) with another {.arg {names(differs)[differs]}}.",
                i = "Leave {.arg {names(differs)[differs]}} out to continue it, or finish it first."),
              class = "argument", call = call)
  }
}

# The pending point of the run, or the next one, recorded as pending; NULL when the run's
# budget is spent.
ask_step <- function(ctx) {
  pending <- memory_proposal_pending(ctx$memory, ctx$run_id)
  digits <- score_digits(vapply(ctx$records, function(r) as.numeric(r$raw), numeric(1)))
  if (!is.null(pending)) return(new_dcf_proposal(ctx, pending, digits))
  step <- next_step(ctx)
  if (is.null(step)) return(NULL)
  row <- memory_proposal_add(ctx$memory, ctx$run_id, list(
    iteration = step$iteration, phase = step$phase, unit = step$unit,
    real = space_to_real(ctx$space, step$unit),
    predicted = step$details$predicted %||% NA_real_,
    predicted_se = step$details$predicted_se %||% NA_real_,
    details = step$details
  ))
  new_dcf_proposal(ctx, row, digits)
}

# `digits`: what shows the run's scores so far (score_digits()), as its status shows them.
new_dcf_proposal <- function(ctx, row, digits = 4L) {
  structure(
    list(run_id = ctx$run_id, task = ctx$task, iteration = row$iteration, phase = row$phase,
         parameters = row$real, unit = row$unit, predicted = row$predicted,
         predicted_se = row$predicted_se, asked_at = row$asked_at, details = row$details,
         digits = digits),
    class = "dcf_proposal"
  )
}

#' @export
format.dcf_proposal <- function(x, ...) {
  c(sprintf("<dcf_proposal> run %d of %s, iteration %d (%s)", x$run_id, shown_name(x$task),
            x$iteration, x$phase),
    paste0("* try: ", fmt_point(x$parameters)),
    paste0("* predicted score: ", proposal_prediction_words(x)))
}

# "1000.336 ± 0.05858", to the digits of the run's status (a score offset by 1000 reads
# 1000 at fmt_num()'s default), or why there is none.
proposal_prediction_words <- function(x) {
  if (is.na(x$predicted %||% NA)) {
    return(if (x$phase %in% c("init", "transfer")) {
      "none yet: the design's points come before the model"
    } else {
      "none: the model gave no prediction here"
    })
  }
  d <- (x$digits %||% 4L) - 1L
  paste(fmt_num(x$predicted, d), plus_minus(), fmt_num(x$predicted_se))
}

#' @export
print.dcf_proposal <- function(x, ...) {
  cli::cat_line(format(x))
  invisible(x)
}

#' @rdname dcf_ask
#' @param proposal A `dcf_proposal` from `dcf_ask()`, or a run id (then give `iteration`).
#' @param iteration The iteration told, when `proposal` is a run id.
#' @param score The score observed at the point, one finite number.
#' @param details A list of what else to record with the evaluation (JSON-able: per-trial
#'   outcomes, the operator's notes, a fault's codes), or `NULL`; read back with
#'   `dcf_iterations(details = TRUE)`, under `objective`.
#' @param phase Optionally, the phase the caller believes it is telling; another phase is
#'   an error.
#' @param executed The point the cell actually ran, when it differs from the one asked (a
#'   controller that rounds to its resolution, a person who adjusted a setting): named as
#'   the space's parameters, on their real scale, within their bounds. It is recorded as
#'   the evaluation's point, so the surrogate learns what was measured, with the asked
#'   point in its details (`asked`). `NULL`: the point asked. A proposal whose
#'   `parameters` were edited is refused: give what ran as `executed`.
#' @export
dcf_tell <- function(proposal, iteration = NULL, score, details = NULL, phase = NULL,
                     executed = NULL, memory = dcf_memory()) {
  target <- tell_target(proposal, iteration, phase)
  target$executed <- executed
  abandon <- "A point that could not be evaluated is given up with {.fn dcf_abandon}."
  if (missing(score)) {
    dcf_abort(c("{.arg score} is needed: the score the point got.", i = abandon), class = "argument")
  }
  if (!(is.numeric(score) && length(score) == 1L && is.finite(score))) {
    dcf_abort(c("{.arg score} must be one finite number, not {what_was(score)}.", i = abandon),
              class = "argument")
  }
  check_tell_details(details)
  check_asktell_memory(memory)
  tell_outcome(memory, target, list(raw = as.double(score), error = NA_character_,
                                    details = storable_details(details)), "told")
}

#' @rdname dcf_ask
#' @param reason Why the point could not be evaluated (recorded as the evaluation's error).
#' @export
dcf_abandon <- function(proposal, iteration = NULL, reason, details = NULL, phase = NULL,
                        memory = dcf_memory()) {
  target <- tell_target(proposal, iteration, phase)
  if (missing(reason)) {
    dcf_abort("{.arg reason} is needed: why the point could not be evaluated.", class = "argument")
  }
  check_string(reason)
  check_tell_details(details)
  check_asktell_memory(memory)
  tell_outcome(memory, target, list(raw = NA_real_, error = reason,
                                    details = storable_details(details)), "abandoned")
}

check_tell_details <- function(details, call = rlang::caller_env()) {
  if (!(is.null(details) || is.list(details))) {
    dcf_abort("{.arg details} must be a list or {.code NULL}, not {.obj_type_friendly {details}}.",
              class = "argument", call = call)
  }
}

# Which iteration of which run a tell is about, from a proposal or a run id.
tell_target <- function(proposal, iteration, phase, call = rlang::caller_env()) {
  if (!is.null(phase)) phase <- arg_match_dcf(phase, memory_phases, error_call = call)
  if (inherits(proposal, "dcf_proposal")) {
    if (!is.null(iteration)) {
      check_count(iteration, min = 1, call = call)
      if (!identical(as.integer(iteration), proposal$iteration)) {
        dcf_abort("{.arg iteration} ({iteration}) is not the proposal's ({proposal$iteration}).",
                  class = "argument", call = call)
      }
    }
    return(list(run_id = proposal$run_id, iteration = proposal$iteration,
                phase = phase %||% proposal$phase, unit = proposal$unit,
                parameters = proposal$parameters))
  }
  check_count(proposal, min = 1, arg = "proposal", call = call)
  if (is.null(iteration)) {
    dcf_abort("{.arg iteration} is needed when {.arg proposal} is a run id.",
              class = "argument", call = call)
  }
  check_count(iteration, min = 1, call = call)
  list(run_id = as.integer(proposal), iteration = as.integer(iteration), phase = phase,
       unit = NULL)
}

# Records the outcome of a pending point (told or abandoned) as the run's evaluation, and
# finishes the run when that was its last.
tell_outcome <- function(memory, target, out, status, call = rlang::caller_env()) {
  ctx <- tryCatch(
    tell_record(memory, target, out, status, call),
    dcf_error_memory_connect = function(e) abort_tell_unrecorded(e, target, status, call)
  )
  if (length(ctx$records) >= budget_total(ctx$budget)) asktell_finish(ctx)
  invisible(dcf_status(target$run_id, memory))
}

# A tell that can't reach the memory recorded nothing (its write is one transaction): the
# caller tells again once the memory is back. dcf_resume() refuses ask/tell runs.
abort_tell_unrecorded <- function(e, target, status, call) {
  again <- if (identical(status, "told")) "dcf_tell" else "dcf_abandon"
  what <- if (identical(status, "told")) "The score" else "The abandon"
  dcf_abort(c("Couldn't record iteration {target$iteration} of run {target$run_id}.",
              i = paste("{what} was not recorded: call {.fn {again}} again once the memory",
                        "can be reached.")),
            class = dcf_error_class_of(e), parent = e, call = call)
}

# The checks of a tell, and its write: the run's context with the new evaluation.
tell_record <- function(memory, target, out, status, call) {
  run_id <- target$run_id
  iteration <- target$iteration
  pending <- memory_proposal_get(memory, run_id, iteration, call = call)
  if (is.null(pending)) {
    memory_run_space(memory, run_id, call) # an unknown run is an error of its own
    told <- memory_do(memory, call = call, function() {
      memory_evaluation_exists(memory, run_id, iteration)
    })
    if (told) {
      dcf_abort("Iteration {iteration} of run {run_id} is already recorded.",
                class = "proposal_told", call = call)
    }
    dcf_abort(c("Run {run_id} was never asked for iteration {iteration}.",
                i = "{.code dcf ask} gives the pending iteration; {.code dcf status} shows it."),
              class = "proposal_unknown", call = call)
  }
  if (pending$status != "pending") {
    dcf_abort("Iteration {iteration} of run {run_id} is already {pending$status}.",
              class = "proposal_told", call = call)
  }
  if (!is.null(target$phase) && !identical(target$phase, pending$phase)) {
    dcf_abort("Iteration {iteration} of run {run_id} is a point of phase {.val {pending$phase}}, not {.val {target$phase}}.",
              class = "proposal_phase", call = call)
  }
  if (!is.null(target$unit) && !identical(unname(target$unit), unname(pending$unit))) {
    dcf_abort("Run {run_id} was not asked for this point at iteration {iteration}.",
              class = "proposal_unknown", call = call)
  }
  # Another cell may tell the point between the check above and the write below; when it
  # was the run's last, what this tell meets then is a finished run.
  told_meanwhile(memory, target, call, tell_write(memory, target, pending, out, status, call))
}

# The write of a tell whose checks passed: the run's context with the new evaluation.
tell_write <- function(memory, target, pending, out, status, call) {
  run_id <- target$run_id
  iteration <- target$iteration
  ctx <- asktell_context(memory, run_id, call = call)
  step <- list(iteration = iteration, phase = pending$phase,
               unit = executed_unit(ctx$space, target, pending, call),
               details = pending$details)
  if (!is.null(target$executed)) step$details$asked <- as.list(pending$real)
  # An evaluation's time is when it started (the ask), its duration the time to the tell,
  # both by the memory's clock (memory_proposal_add()).
  out$time <- pending$asked_at
  out$duration <- memory_do(memory, call = call, function() db_now(memory)) -
    as.numeric(pending$asked_at)
  ev <- evaluation_record(ctx, step, out)
  memory_proposal_close(memory, run_id, ev, status, call = call)
  ctx$records <- c(ctx$records, list(ev))
  ctx
}

# `write` (a tell's write, evaluated here) as it fails when the point was told or abandoned
# by another cell after this tell's checks: that is dcf_error_proposal_told, as the same race
# gives on any other iteration, whatever the finished run made the write meet ("Run 1 is
# finished"). A cell's loop goes on after it (the command line's exit 4).
told_meanwhile <- function(memory, target, call, write) {
  tryCatch(write, dcf_error = function(e) {
    if (inherits(e, c("dcf_error_proposal_told", "dcf_error_memory_connect"))) stop(e)
    now <- memory_proposal_get(memory, target$run_id, target$iteration, call = call)
    if (is.null(now) || identical(now$status, "pending")) stop(e)
    dcf_abort("Iteration {target$iteration} of run {target$run_id} was {now$status} meanwhile, by another cell.",
              class = "proposal_told", call = call)
  })
}

# The normalised point a tell records: the one asked, or what the cell executed instead.
# A proposal whose parameters were edited would have its edit dropped without a word (the
# asked point is what the memory holds): that is refused, and `executed` says what ran.
executed_unit <- function(space, target, pending, call) {
  if (!is.null(target$parameters) &&
      !isTRUE(all.equal(unname(target$parameters[names(pending$real)]), unname(pending$real),
                        tolerance = 1e-12))) {
    dcf_abort(c("The proposal's {.field parameters} are not the point asked at iteration {pending$iteration} of run {pending$run_id}.",
                i = "Tell the point the cell ran as {.arg executed}, with the proposal as asked."),
              class = "argument", call = call)
  }
  if (is.null(target$executed)) return(pending$unit)
  executed <- check_objective_point(target$executed, space, arg = "executed",
                                    class = "argument", call = call)
  # Within the bounds' tolerance is within the space.
  pmin(pmax(space_to_unit(space, executed), 0), 1)
}

# Finishes a run whose every evaluation is told: its final point is the one the final
# evaluations used, predicted as recorded when it was chosen.
asktell_finish <- function(ctx) {
  finals <- Filter(function(r) r$phase == "final", ctx$records)
  if (length(finals)) {
    first <- finals[[1]]
    unit <- first$unit
    predicted <- first$details$predicted %||% NA_real_
  } else {
    final <- final_point(ctx)
    unit <- final$unit
    predicted <- final$details$predicted
  }
  scores <- vapply(finals, function(r) r$raw, numeric(1))
  memory_proposal_finish(ctx$memory, ctx$run_id, list(
    unit = unit, real = space_to_real(ctx$space, unit), predicted = predicted,
    final_mean = mean_scored(scores)
  ))
}

#' Where a run stands
#'
#' What a run has done and what it waits for: for a run driven by [dcf_ask()] and
#' [dcf_tell()], its pending point.
#'
#' @param run_id The run's id, as in [dcf_runs()].
#' @param memory The [dcf_memory()] that holds the run.
#' @returns A `dcf_status`: a list with `run_id`, `task`, `strategy`, `reference`, `seed`,
#'   `status`, `budget`, `evaluations` (the number recorded), `total` (of the budget),
#'   `phases` (evaluations per phase), `failed`, `best` (best score observed before the
#'   final phase), `pending` (the pending `dcf_proposal` or `NULL`), `result` (once finished,
#'   as a run's `final`: `unit`, `real`, `predicted`, `predicted_se`, `final_mean` and
#'   `final_sd`), `guard`
#'   (the guarded strategy's decisions so far, as from [dcf_guard_decisions()]; no rows for
#'   another strategy), `owner_gone` (for a run still marked `"running"` whose process is
#'   gone, why, as in [dcf_runs()]; else `NA`: [dcf_resume()] continues such a run), `host`
#'   and `pid` (of the run's process) and
#'   `digits` (the significant digits that show its scores, as `print()` of a run does).
#' @family ask/tell
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' space <- dcf_space(speed = c(0.1, 1), force = c(5, 40))
#' p <- dcf_ask("demo cell", space = space, seed = 1, memory = memory,
#'              budget = dcf_budget(init = 3, infill = 0, final = 1, transfer = 0))
#' dcf_status(p$run_id, memory)
#' dcf_memory_close(memory)
dcf_status <- function(run_id, memory = dcf_memory()) {
  check_count(run_id, min = 1)
  check_asktell_memory(memory)
  info <- memory_run_info(memory, run_id)
  owner <- memory_run_owner(memory, run_id)
  ev <- memory_run_evaluations(memory, run_id)
  pending <- memory_proposal_pending(memory, run_id)
  phases <- table(factor(ev$phase, levels = memory_phases))
  structure(
    list(run_id = info$run_id, task = info$task, strategy = info$strategy,
         reference = info$reference, seed = info$seed, status = info$status,
         budget = info$budget, evaluations = nrow(ev), total = budget_total(info$budget),
         phases = stats::setNames(as.integer(phases), names(phases)),
         failed = sum(!is.na(ev$error)),
         best = best_searched(ev),
         pending = if (!is.null(pending)) {
           new_dcf_proposal(list(run_id = info$run_id, task = info$task), pending,
                            score_digits(ev$raw))
         },
         result = status_result(info$result, ev),
         guard = guard_decisions(ev$iteration, ev$details),
         owner_gone = owner$owner_gone, host = owner$host, pid = owner$pid,
         digits = score_digits(ev$raw)),
    class = "dcf_status"
  )
}

# The stored result with what the run's result from dcf_optimize() also gives: the
# prediction's standard error (recorded with the final evaluations when the point was
# chosen) and the spread of the final evaluations.
status_result <- function(result, ev) {
  if (is.null(result)) return(NULL)
  finals <- ev$phase == "final"
  first <- which(finals)[1]
  result$predicted_se <- if (is.na(first)) NA_real_ else
    as.numeric(ev$details[[first]]$predicted_se %||% NA_real_)
  scores <- ev$raw[finals & !is.na(ev$raw)]
  result$final_sd <- if (length(scores) > 1L) stats::sd(scores) else NA_real_
  result[c("unit", "real", "predicted", "predicted_se", "final_mean", "final_sd")]
}

#' @export
format.dcf_status <- function(x, ...) {
  phases <- x$phases[x$phases > 0]
  # As print() of a run shows its scores: to a hundredth of their spread (score_digits()).
  d <- (x$digits %||% 4L) - 1L
  gone <- !is.null(x$owner_gone) && !is.na(x$owner_gone)
  lines <- c(
    sprintf("<dcf_status> run %d of %s (%s%s, seed %s): %s%s", x$run_id, shown_name(x$task),
            x$strategy, reference_words(x$reference), x$seed, x$status,
            if (gone) ", owner gone" else ""),
    sprintf("* %d of %d evaluations%s; %d failed", x$evaluations, x$total,
            if (length(phases)) paste0(": ", paste(phases, names(phases), collapse = ", ")) else "",
            x$failed),
    paste0("* best score before the final phase: ",
           best_searched_words(x$best, x$evaluations,
                               x$evaluations - (x$phases[["final"]] %||% 0L), d))
  )
  if (gone) {
    resume <- sprintf("dcf_resume(%d, objective) (from the shell: `dcf resume --run %d`)",
                      x$run_id, x$run_id)
    lines <- c(lines, paste("*", owner_gone_text(x$run_id, x$owner_gone, x$pid,
                                                 shown_name(x$host, quote = ""),
                                                 resume = resume)))
  }
  if (!is.null(x$pending)) {
    lines <- c(lines, sprintf("* pending: iteration %d (%s), %s", x$pending$iteration,
                              x$pending$phase, fmt_point(x$pending$parameters)))
  }
  if (NROW(x$guard)) {
    lines <- c(lines, sprintf("* guard, after evaluation %d: %s", x$guard$after, x$guard$text))
  }
  if (!is.null(x$result)) {
    scored <- if (is.na(x$result$final_mean)) {
      "no final evaluation scored (every one failed)"
    } else {
      sprintf("scored %s on average", fmt_num(x$result$final_mean, d))
    }
    lines <- c(lines, sprintf("* final point %s, %s, %s", fmt_point(x$result$real),
                              final_prediction_words(x$result, d), scored))
  }
  lines
}

#' @export
print.dcf_status <- function(x, ...) {
  cli::cat_line(format(x))
  invisible(x)
}
