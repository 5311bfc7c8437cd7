# dcf_optimize(): the paper's Bayesian optimisation module, driven step by step
# on mlrMBO so that every evaluation reaches the memory the moment it ends.

#' Optimise an expensive, noisy black box
#'
#' Runs the paper's Bayesian optimisation: `budget$init` initial points from a
#' maximin Latin hypercube on the normalised space (the last
#' `budget$transfer` of them transferred from a similar task under `tl` and
#' `ml+tl`; under `auto` they are evaluated first), `budget$infill` iterations of the expected quantile improvement
#' criterion on a Matern 3/2 kriging model, maximised by CMA-ES, then the
#' point with the best *predicted* score over all visited points, evaluated
#' `budget$final` times. The mean of those final evaluations is the run's
#' final performance.
#'
#' Every evaluation is handed to the long-term memory the moment it ends, in
#' its own transaction, so an interrupted run loses at most the evaluation in
#' flight and can be continued with [dcf_resume()].
#'
#' A failed evaluation (the objective signals an error, or returns `NA`,
#' `NaN`, `Inf`, a non-number or several numbers) is recorded with its error
#' message and scored as set by `settings` (by default the worst score seen so
#' far in the run, or 0 before any success), so the run goes on; with
#' `on_error = "stop"` the run stops instead with an error of class
#' `dcf_error_evaluation`, keeping every evaluation done: in the memory, and in
#' the condition's field `evaluations`.
#' A surrogate model that fails to fit makes mlrMBO propose a random point;
#' that is recorded with the evaluation too.
#'
#' @section Choosing a strategy:
#' * `"raw"` learns nothing and risks nothing: the choice for a task unlike
#'   any in the memory.
#' * `"tl"`, `"ml"` and `"ml+tl"` are the paper's strategies, kept exactly as
#'   it defines them. They trust the reference completely: TL puts its 3 best
#'   parameter sets into the initial design, ML searches only inside its
#'   reduced bounds, ML+TL does both. TL and ML+TL gain most when the
#'   reference is right (on the landscape protocol 72.8 and 72.9 % against
#'   Raw's 66.0 %; ML 66.5 %). When the reference is wrong they can lose to
#'   Raw, ML and ML+TL most, since the reduced box can leave the target's
#'   optimum out (on the landscape's poor pair ML ends 10 points below Raw and
#'   ML+TL 2; [negative_transfer] is the control).
#'   Pick them to reproduce the paper, or when a person has checked the
#'   pairing.
#' * `"auto"` is guarded transfer, for references chosen automatically (by
#'   [dcf_similar()]). It evaluates the reference's best points first. If
#'   they keep less than half the score they had on it (`guard_screen_share`
#'   of [dcf_settings()]), the reference is distrusted at once. Otherwise the
#'   rest of the initial design probes the reference's box (3 of its points,
#'   `guard_probe_outside`, drawn in the whole space as insurance), and the
#'   box is trusted for the infill only if the whole design keeps at least 80 % of
#'   what the reference gives its points (`guard_keep_share`): their scores
#'   there for the transferred points, a kriging model's predictions of the
#'   reference's scores for the others. Shares are measured from 0 by default:
#'   for an objective without a natural zero, such as a negated cost or a
#'   score with an offset, measure them from a typical point's score with
#'   `dcf_settings(guard_baseline = "reference")` (with the default, a
#'   reference whose points scored 0 or less is always distrusted). On the
#'   landscape family the right references were trusted in 88 % of draws,
#'   mismatched ones in 52 %, the poor pair in 1 % (`bench/guard-evidence.R`).
#'   The box is by default the spread of the reference's top 35 %
#'   evaluations, their mean plus or minus one standard deviation per
#'   parameter (`guard_box` of [dcf_settings()]; Algorithm 1's reduced box,
#'   ML+TL's, with `guard_box = "reduced"`). Trusted, the infill searches it,
#'   stretched to hold the best transferred point if that lies outside it,
#'   and widened on a face whenever the incumbent sits on one, checked after
#'   5, 10 and 15 infill evaluations (`guard_checkpoints`). Distrusted, the
#'   infill searches the whole space, with every evaluation kept as data; at
#'   the screen the run is TL's. Measured on the landscape protocol on the
#'   same seeds ([negative_transfer], `bench/guard-paired.R`): with the right
#'   references 73.7 %, 3.8 points above ML+TL (better on 9 of 10 objects,
#'   p = 0.006), 2.3 above Perrone et al.'s learned box (better on 8 of 10,
#'   one-sided p = 0.053) and 10.9 above Raw; with mismatched references 6.0
#'   points above Raw (better on 9 of 10, p = 0.011), where ML and ML+TL lose
#'   to it. On the poor pair (the flange hub) it distrusts the reference
#'   every time, twice at the screen and four times after probing its box: on
#'   the protocol's 6 seeds 52.8 % against Raw's 62.4 %, on 20 seeds of their
#'   own (`bench/guard-poor-pair.R`) 61.3 % against 62.5 % (p = 0.67), level
#'   with TL's 61.5 %. On 20 held-out families of the landscape benchmark
#'   (two sets of 10, `bench/guard-heldout.R`) it stays 1.7 points above
#'   ML+TL (better on 13 of 20, p = 0.038) and 0.9 above Raw with mismatched
#'   references, and 1.1 above Perrone's box (11 of 20, p = 0.21); its 4
#'   latent-grip targets, distrusted every time, end 4.2 points below Raw.
#'   Pick it when nobody has checked the pairing; pick
#'   `"ml+tl"` when a person has. Its decisions are in the memory with the
#'   first evaluation each one shaped, and read back from there into
#'   `run$guard` (the rows of [dcf_guard_decisions()], a resumed run's
#'   included), `summary(run)` and [dcf_status()].
#'
#' @param objective A [dcf_objective()], or a bare function taking a named
#'   numeric vector of parameters on the real scale and returning one finite
#'   number to maximise (for grasping, the percentage of successes). It may
#'   attach an attribute `"details"` (a list) that is recorded with the
#'   evaluation; an error it signals may carry a field `details`, recorded with
#'   the failed evaluation. When its function has an argument `stream`, each
#'   call gets `stream = c(seed = <the run's seed>, iteration = <the
#'   evaluation's number>, visit = <how many times the run has evaluated this
#'   point, this time included>)`, for objectives that draw their own noise (a
#'   simulation's heaps, see [grasp_objective()]); a resumed run passes the
#'   same. A `dcf_objective`'s `trials`
#'   and `id` are recorded with the run.
#' @param space The task's parameter space, a [dcf_space()]: its bounds are the
#'   default bounds that normalisation refers to. By default the objective's
#'   space ([grasp_space()] for a bare function).
#' @param task Name of the task in the memory, e.g. `"grasp hammer_t"`, at most 500
#'   characters.
#'   Defaults to the objective's id, or else its expression (an inline function's
#'   code on one line, shortened with a hash of the whole when it is long).
#' @param strategy `"raw"` (an amnesic run), `"tl"` (transfer learning),
#'   `"ml"` (meta-learning: reduced bounds), `"ml+tl"`, or `"auto"`, the
#'   guarded transfer beyond the paper; see "Choosing a strategy".
#' @param budget A [dcf_budget()].
#' @param seed A whole number from -2147483647 to 2147483647 (R's integer
#'   range); the same seed gives the same run. `NULL` draws one from the
#'   session's random stream; either way it is recorded.
#' @param progress Show a progress bar.
#' @param memory A [dcf_memory()] to record the run in (by default the
#'   user's embedded SQLite memory, or the one `DCF_MEMORY_URL` names), or
#'   `NULL` for an amnesic run that records nothing.
#' @param reference Under `tl`, `ml`, `ml+tl` and `auto`: the name of the known
#'   task to learn from. `NULL` picks the task of the most similar object (see
#'   [dcf_similar()]): by shape, or by class label under
#'   `dcf_settings(similarity = "label")`.
#'   Under `ml` and `ml+tl`, a reference whose bounds were never reduced has them
#'   reduced first, by [dcf_reduce_bounds()] with its defaults and the run's seed,
#'   and stored, which the run notes; reduce them yourself to choose its settings.
#'   Stored bounds that analysed another number of scored evaluations than the
#'   reference now has (it gained runs since) are reduced again the same way, with
#'   the settings they were reduced with. Bounds that reduced nothing (too few
#'   evaluations, say, or none yet) are noted: the run searches the whole space.
#'   The reference must have each of this task's parameters (by name). It may have
#'   more: what it lends (points, box, evaluations) is then projected onto this
#'   task's parameters, its values of the others left out, and the run notes so.
#' @param object Name of the object this task is about (a registered
#'   [dcf_object()]), used to find similar tasks; optional.
#' @param on_error `"impute"` or `"stop"`, see Details.
#' @param settings [dcf_settings()].
#' @param objective_id A string that identifies the objective, recorded with the
#'   run so that [dcf_resume()] can refuse to continue it on another one. By
#'   default the id of a [dcf_objective()], else the objective's expression.
#' @returns A `dcf_run` object, see [as.data.frame.dcf_run()].
#' @family optimisation
#' @export
#' @examples
#' \donttest{
#' run <- dcf_optimize(toy_objective(), space = grasp_space(),
#'   budget = dcf_budget(init = 10, infill = 3, final = 2), seed = 1, memory = NULL)
#' run
#' }
dcf_optimize <- function(objective, space = NULL, task = NULL, strategy = "raw",
                         budget = dcf_budget(), seed = NULL, progress = interactive(),
                         memory = dcf_memory(), reference = NULL, object = NULL,
                         on_error = c("impute", "stop"), settings = dcf_settings(),
                         objective_id = NULL) {
  expression <- expression_label(substitute(objective))
  objective <- as_objective(objective, space)
  space <- space %||% objective$space
  memory_check_space_names(space, call = rlang::current_env())
  check_budget(budget, space)
  strategy <- check_strategy(strategy)
  check_seed(seed)
  check_flag(progress)
  on_error <- arg_match_dcf(on_error)
  check_settings(settings)
  named_task <- !is.null(task)
  task <- task %||% objective$id %||% expression
  check_task_name(task)
  objective_id <- objective_id %||% objective$id %||% expression
  check_string(objective_id)
  check_string(reference, allow_null = TRUE)
  check_string(object, allow_null = TRUE)
  check_memory(memory, allow_null = TRUE)
  if (!named_task) warn_undigested_task(memory, task)

  seed <- seed %||% draw_seed()
  plan <- plan_new_run(strategy, task, reference, object, space, budget, memory, seed,
                       settings)
  ctx <- new_run_context(objective, space, task, strategy, budget, seed, progress,
                         memory, plan, object, on_error, settings)
  ctx$objective_id <- objective_id
  run_optimization(ctx)
}

#' @importFrom rlang %||%
NULL

# dcf 0.1.0 named a grasp objective's task by its part's file alone ("grasp:part"); the
# default task is now its id, which ends in the part's digest. A memory of before the
# upgrade would be split without a word: the runs of "grasp:part" are no longer this task's
# (the same name may be another part, which is why the digest is there).
warn_undigested_task <- function(memory, task, call = rlang::caller_env()) {
  old <- objective_id_source(task)
  if (is.null(memory) || !is_undigested_id(old, task)) return(invisible())
  if (is.null(memory_task_get(memory, old, call = call))) return(invisible())
  dcf_warn(c("The memory holds task {.val {old}}, named as dcf 0.1.0 named a grasp task: this run is task {.val {task}}, the part's file name and a digest of its content.",
             i = "If {.val {old}} is this part, give {.code task = \"{old}\"} to continue it, or {.code reference = \"{old}\"} to learn from it."),
           class = "task_undigested", call = call)
}

# The paper's strategies, then the ones beyond it.
paper_strategies <- c("raw", "tl", "ml", "ml+tl")
dcf_strategies <- c(paper_strategies, "auto")

check_strategy <- function(strategy, call = rlang::caller_env()) {
  arg_match_dcf(strategy, dcf_strategies, error_arg = "strategy", error_call = call,
                class = "strategy")
}

# Everything a run needs, in one environment that the loop updates.
new_run_context <- function(objective, space, task, strategy, budget, seed, progress,
                            memory, plan, object, on_error, settings) {
  ctx <- new.env(parent = emptyenv())
  ctx$objective <- objective
  ctx$space <- space
  ctx$task <- task
  ctx$object <- object
  ctx$strategy <- strategy
  ctx$budget <- budget
  ctx$seed <- as.integer(seed)
  ctx$progress <- progress
  ctx$memory <- memory
  ctx$plan <- plan
  ctx$on_error <- on_error
  ctx$settings <- settings
  ctx$control <- mbo_control(settings)
  # The box infill proposals come from: the search domain unless a strategy's
  # component narrows it during the run (the control shares this environment).
  ctx$search <- new.env(parent = emptyenv())
  ctx$control$dcf.search <- ctx$search
  ctx$param_set <- mbo_param_set(space, plan$box)
  ctx$learner <- mbo_learner(ctx$control, ctx$param_set, settings)
  ctx$records <- list()
  ctx$run_id <- NA_integer_
  ctx
}

# Runs the loop: initial design, infill iterations, final evaluations. Given
# a run to continue (ctx$run_id set, owned by this process) and its records
# `done`, possibly none, it continues it: each step depends only on the seed
# and the records before it (next_step()), so the continued run is the one
# the uninterrupted run would have been.
run_optimization <- function(ctx, done = list()) {
  # The exported function the user called (dcf_optimize(), dcf_resume()): the call that the
  # memory's errors in the loop name, not the loop's own closures.
  ctx$call <- rlang::caller_env()
  local_infill_optimizer()
  local_quiet_mlr()
  if (is.na(ctx$run_id)) ctx$run_id <- record_run_start(ctx)
  local_active_run(ctx)
  ctx$records <- done

  bar <- start_progress(ctx, already = length(done))

  # A run that stops early, its end's record included, is marked in the memory so it can be
  # resumed: calling handlers see the condition without unwinding it. A run another process
  # took over is no longer this one's to mark.
  result <- with_run_marked_on_stop(ctx, {
    while (!is.null(step <- next_step(ctx))) evaluate_and_record(ctx, step, bar = bar)
    record_run_finish(ctx, run_result(ctx))
  })
  finish_progress(bar)
  warn_if_unscored(ctx)
  new_dcf_run(ctx, result)
}

# Evaluates `code`; a Ctrl-C or an error in it marks the run interrupted or failed first.
with_run_marked_on_stop <- function(ctx, code, error_status = "failed") {
  withCallingHandlers(
    interrupt = function(cnd) record_run_status(ctx, "interrupted"),
    error = function(cnd) {
      if (!inherits(cnd, "dcf_error_run_busy")) {
        record_run_status(ctx, error_status, conditionMessage(cnd))
      }
    },
    code
  )
}

# A run whose every evaluation failed optimised nothing: it finishes (its evaluations are
# recorded, and transfer leaves it out), but the caller hears why, once.
warn_if_unscored <- function(ctx) {
  raw <- vapply(ctx$records, function(r) as.numeric(r$raw), numeric(1))
  if (length(raw) == 0L || any(is.finite(raw))) return(invisible())
  errors <- unlist(lapply(ctx$records, function(r) r$error))
  first <- errors[!is.na(errors)][1]
  which <- if (is.na(ctx$run_id)) "the run" else paste("run", ctx$run_id)
  dcf_warn(c("Every evaluation of {which} failed: it measured nothing, and transfer will not use it.",
             i = if (!is.na(first %||% NA)) "The first error: {first}"),
           class = "run_unscored")
}

# The protocol as a function of what has been evaluated: the next point to
# evaluate (iteration, phase, normalised point, proposal details), or NULL
# when the budget is spent. dcf_optimize() and dcf_ask() both call it, so a
# run driven from outside proposes exactly what dcf_optimize() would have.
next_step <- function(ctx) {
  records <- ctx$records
  iteration <- length(records) + 1L
  phases <- vapply(records, function(r) r$phase, character(1))
  design <- current_design(ctx)
  step <- function(phase, unit, details = NULL) {
    list(iteration = iteration, phase = phase, unit = unit[ctx$plan$ids], details = details)
  }
  if (iteration <= nrow(design)) {
    return(step(design$phase[iteration], unlist(design[iteration, ctx$plan$ids, drop = FALSE]),
                attr(design, "details")[[as.character(iteration)]]))
  }
  if (sum(phases == "infill") < ctx$budget$infill) {
    decided <- strategy_decisions(ctx)
    # A strategy may propose the point itself (the guard's spread after a distrusted box).
    proposal <- with_step_seed(ctx$seed, iteration,
                               run_hook(ctx, "propose") %||% propose_point(init_surrogate(ctx)))
    return(step("infill", proposal$x, c(proposal$details, decided)))
  }
  if (sum(phases == "final") < ctx$budget$final) {
    done_final <- records[phases == "final"]
    if (length(done_final)) {
      first <- done_final[[1]]
      return(step("final", first$unit, proposal_details(first$details)))
    }
    final <- final_point(ctx)
    return(step("final", final$unit, final$details))
  }
  NULL
}

# What an evaluation's details say about how its point was proposed (the rest
# is what the objective reported, under `objective`).
proposal_details <- function(details) {
  details[setdiff(names(details), "objective")]
}

# The initial design, drawn with the run's seed (step 0): a strategy's own
# (see transfer-guard.R) or the paper's. A strategy's design may come in
# stages, each decided on the evaluations of the one before: a design marked
# `complete = FALSE` is drawn again once its points are all evaluated. Its
# attribute `details` (a list named by iteration) goes with those evaluations.
current_design <- function(ctx) {
  design <- ctx$design
  if (is.null(design) ||
      (isFALSE(attr(design, "complete")) && length(ctx$records) >= nrow(design))) {
    design <- ctx$design <- run_design(ctx)
  }
  design
}

run_design <- function(ctx) {
  design <- ctx$plan$hooks$design %||% initial_design
  with_step_seed(ctx$seed, 0L, design(ctx))
}

# What a strategy's components decide before an infill proposal; it goes with
# that proposal's details. They decide from the recorded evaluations only, so
# a context rebuilt from the memory (a resume, an ask) decides the same: a
# check replayed there only restores its state (its decision is recorded
# already, with the evaluation it shaped).
strategy_decisions <- function(ctx) {
  run_hook(ctx, "before_infill")
}

# A strategy's component of the loop, when its plan has one.
run_hook <- function(ctx, name) {
  hook <- ctx$plan$hooks[[name]]
  if (is.function(hook)) hook(ctx) else NULL
}

# The paper's initial design: a maximin Latin hypercube in the search box, then
# the transferred points.
initial_design <- function(ctx) {
  box <- ctx$plan$box
  ids <- ctx$plan$ids
  transfer <- ctx$plan$transfer_unit
  n_lhs <- ctx$budget$init - nrow(transfer)
  lhs_points <- as.data.frame(latin_hypercube_in_box(n_lhs, box, ids))
  design <- rbind(lhs_points, as.data.frame(transfer)[ids])
  design$phase <- c(rep("init", n_lhs), rep("transfer", nrow(transfer)))
  design
}

# `n` points of a maximin Latin hypercube in a normalised `box`, one column per
# parameter `ids` (none drawn for n = 0).
latin_hypercube_in_box <- function(n, box, ids) {
  if (n == 0L) return(matrix(numeric(), 0L, length(ids), dimnames = list(NULL, ids)))
  u <- lhs::maximinLHS(n, length(ids))
  points <- sweep(sweep(u, 2, box$upper - box$lower, `*`), 2, box$lower, `+`)
  dimnames(points) <- list(NULL, ids)
  points
}

# A fresh mlrMBO state on every recorded evaluation except the final ones: the
# surrogate sees the same data in the same order whichever process built it.
init_surrogate <- function(ctx) {
  recs <- surrogate_records(ctx$records)
  # A matrix with the parameters' names: rbind() of one-parameter vectors alone would
  # leave its column unnamed.
  units <- matrix(unlist(lapply(recs, function(r) r$unit[ctx$plan$ids])), ncol = length(ctx$plan$ids),
                  byrow = TRUE, dimnames = list(NULL, ctx$plan$ids))
  design <- as.data.frame(units)
  design[[mbo_score_name]] <- surrogate_scores(recs, ctx$settings)
  # Models are read from the state when needed; storing one would fit it once more.
  control <- ctx$control
  control$store.model.at <- integer()
  mlrMBO::initSMBO(ctx$param_set, design, learner = ctx$learner, control = control,
                   minimize = FALSE, noisy = TRUE, show.info = FALSE)
}

# The scores the surrogate is fitted on: the recorded ones, but for failures before the
# run's first success under impute = "worst", which could only be given `impute_empty`
# then. Once a point has scored they count as the worst score, as a later failure does: 0
# for a negated cost would otherwise stand above every real score and pull the search back
# to the point that failed.
surrogate_scores <- function(recs, settings) {
  scores <- vapply(recs, function(r) r$score, numeric(1))
  raw <- vapply(recs, function(r) r$raw, numeric(1))
  if (!identical(settings$impute, "worst") || all(is.na(raw))) return(scores)
  iteration <- vapply(recs, function(r) as.numeric(r$iteration), numeric(1))
  early <- is.na(raw) & iteration < min(iteration[!is.na(raw)])
  scores[early] <- min(raw, na.rm = TRUE)
  scores
}

# The evaluations a surrogate is fitted on, in one order whatever the order of
# evaluation: the design's Latin hypercube points, the transferred points, the
# infill points (the paper's design is evaluated in this order; the guarded
# strategy evaluates the transferred points first, and then fits the model its
# design would have given).
surrogate_records <- function(records) {
  phase_rank <- c(init = 1L, transfer = 2L, infill = 3L)
  recs <- Filter(function(r) r$phase != "final", records)
  ranks <- phase_rank[vapply(recs, function(r) r$phase, character(1))]
  recs[order(ranks)]
}

# One infill proposal, with the surrogate's prediction there. mlrMBO falls
# back to a random point when the surrogate fails to fit (on.surrogate.error =
# "warn"), and dcf's optimiser when the criterion is undefined everywhere
# (dcf_infill_cmaes()); the loop records why.
propose_point <- function(state) {
  collected <- collect_warnings(mlrMBO::proposePoints(state))
  prop <- collected$value
  x <- unlist(prop$prop.points[1, , drop = FALSE])
  errors_model <- prop$errors.model[1]
  pred <- predict_at(state_model(state), x)
  undefined <- "dcf_warning_criterion_undefined" %in% collected$classes
  details <- list(
    proposal = if (undefined) "random_criterion" else prop$prop.type[1],
    criterion = -as.numeric(prop$crit.vals[1, 1]),
    predicted = pred$response,
    predicted_se = pred$se,
    propose_time = as.numeric(prop$propose.time[1]),
    surrogate_error = if (is.null(errors_model) || is.na(errors_model)) NULL else errors_model,
    warnings = collected$warnings
  )
  list(x = x, details = details)
}

# The surrogate the state fitted last (an OptState is an environment; mlrMBO
# exports no reader for it): the one that proposed or chose the point.
state_model <- function(state) state$models$models[[1L]]

predict_at <- function(model, x) {
  if (is.null(model) || inherits(model, "FailureModel")) {
    return(list(response = NA_real_, se = NA_real_))
  }
  pred <- stats::predict(model, newdata = as.data.frame(as.list(x)))$data
  list(response = pred$response[1], se = pred$se[1])
}

# mlr reports a surrogate that fails to fit as warnings; the loop records
# them with the evaluation instead of letting them pile up.
collect_warnings <- function(expr) {
  warnings <- character()
  classes <- character()
  value <- withCallingHandlers(expr, warning = function(w) {
    warnings <<- c(warnings, conditionMessage(w))
    classes <<- union(classes, class(w))
    invokeRestart("muffleWarning")
  })
  list(value = value, warnings = if (length(warnings)) warnings else NULL, classes = classes)
}

# The final point: the best prediction of the final model over all visited
# points (mlrMBO's "best.predicted"), drawn with the random state of the first
# final iteration. When even the final model cannot be fitted (e.g. every
# score equal), the best observed point stands in, and its details say so.
final_point <- function(ctx) {
  if (!is.null(ctx$final)) return(ctx$final)
  search <- surrogate_records(ctx$records)
  ctx$final <- with_step_seed(ctx$seed, length(search) + 1L, {
    state <- init_surrogate(ctx)
    finalized <- collect_warnings(mlrMBO::finalizeSMBO(state))
    res <- finalized$value
    model <- state_model(state)
    failed_model <- inherits(model, "FailureModel")
    # Nothing measured (every evaluation failed): a model of the imputed scores alone
    # predicts the imputed value everywhere, which is no prediction, and ranks nothing.
    measured <- any(vapply(search, function(r) is.finite(r$raw), logical(1)))
    x <- if (failed_model || !measured) best_observed_record(search)$unit else
      unlist(res$x)[ctx$plan$ids]
    choice <- if (!measured) "none_scored" else if (failed_model) "best_observed" else
      "best_predicted"
    checked <- if (!failed_model && measured) final_point_check(model, x, search, ctx$plan$ids)
    if (!is.null(checked)) {
      x <- checked$unit
      choice <- checked$proposal
    }
    pred <- if (measured) predict_at(model, x) else list(response = NA_real_, se = NA_real_)
    list(unit = x, model = model, opt_path = res$opt.path,
         details = list(proposal = choice, predicted = pred$response, predicted_se = pred$se,
                        warnings = finalized$warnings))
  })
  ctx$final
}

# mlrMBO's best predicted point, checked against what was measured (NULL when it stands):
# a point whose evaluation failed was never measured, so the best predicted among the
# scored points replaces it; a model that predicts every scored point alike (it has
# flattened to a constant) ranks nothing, so the best observed point replaces its choice,
# which would be a tie's first point. Flat is measured against the scores' own spread, and
# no finer than rounding at their magnitude, so neither their unit (1e-9) nor an offset
# (1e9 + g) makes a ranking model look flat. The predictions leave the random state as it
# was (the jittered km draws when it predicts).
final_point_check <- function(model, x, search, ids) {
  scored <- Filter(function(r) is.finite(r$raw), search)
  if (length(scored) == 0L) return(NULL)
  units <- do.call(rbind, lapply(scored, function(r) r$unit[ids]))
  pred <- withr::with_preserve_seed(
    stats::predict(model, newdata = as.data.frame(units))$data$response
  )
  raw <- vapply(scored, function(r) r$raw, numeric(1))
  flat <- diff(range(pred)) <= max(1e-9 * diff(range(raw)),
                                   64 * .Machine$double.eps * max(abs(pred)))
  if (flat) return(list(unit = best_observed_record(scored)$unit[ids], proposal = "best_observed"))
  same <- function(u) isTRUE(all.equal(unname(u[ids]), unname(x[ids]), tolerance = 1e-12))
  failed <- Filter(function(r) !is.finite(r$raw), search)
  if (!any(vapply(failed, function(r) same(r$unit), logical(1)))) return(NULL)
  list(unit = units[which.max(pred), ], proposal = "best_predicted")
}

# The run's outcome once its budget is spent: the final point (the one the
# final evaluations used) and the mean of their scores.
run_result <- function(ctx) {
  finals <- Filter(function(r) r$phase == "final", ctx$records)
  final <- final_point(ctx)
  x <- if (length(finals)) finals[[1]]$unit else final$unit
  if (final$details$proposal == "best_observed") {
    why <- if (inherits(final$model, "FailureModel")) "final model failed to fit" else
      "final model predicts every scored point alike"
    ctx$plan$notes <- c(ctx$plan$notes, paste0(why, ": best observed point used"))
  }
  if (final$details$proposal == "none_scored") {
    ctx$plan$notes <- c(ctx$plan$notes,
                        "no evaluation scored: the first design point used, with no prediction")
  }
  # The prediction made when the point was chosen: mlr's jittered km draws random
  # numbers when it predicts, so predicting again here would not give it back exactly.
  pred <- if (length(finals) && !is.null(finals[[1]]$details$predicted)) finals[[1]]$details
          else final$details
  final_scores <- vapply(finals, function(r) r$raw, numeric(1))
  list(
    unit = x,
    real = space_to_real(ctx$space, x),
    predicted = pred$predicted,
    predicted_se = pred$predicted_se,
    final_mean = mean_scored(final_scores),
    final_sd = if (length(final_scores) > 1L) stats::sd(final_scores, na.rm = TRUE) else NA_real_,
    model = final$model,
    opt_path = final$opt_path
  )
}

best_observed_record <- function(records) {
  scores <- vapply(records, function(r) r$score, numeric(1))
  records[[which.max(scores)]]
}

# Evaluates a step of next_step() with the random state of its iteration (the
# objective's own stream) and records it. A simulation is handed the run's heap
# stream (see call_objective()), and how often the run has now evaluated the point.
evaluate_and_record <- function(ctx, step, bar = NULL) {
  unit <- step$unit[ctx$plan$ids]
  real <- space_to_real(ctx$space, unit)
  stream <- c(seed = ctx$seed, iteration = step$iteration,
              visit = point_visit(ctx$records, unit))
  out <- with_step_seed(ctx$seed, step$iteration,
                        call_objective(ctx$objective, real, stream = stream),
                        stream = "evaluate")
  ev <- evaluation_record(ctx, step, out)
  ctx$records[[length(ctx$records) + 1L]] <- ev
  record_evaluation(ctx, ev)
  update_progress(bar, ctx)
  if (!is.na(ev$error) && ctx$on_error == "stop") {
    dcf_abort(c("Evaluation {ev$iteration} ({ev$phase}) failed: {ev$error}",
                i = if (is.null(ctx$memory)) "The run's {ev$iteration} evaluation{?s}, this failure included, {?is/are} in the error's {.field evaluations}." else
                  "The run's {ev$iteration} evaluation{?s}, this failure included, {?is/are} kept in the memory; a resume scores the failure as {.arg impute} says and goes on."),
              class = "evaluation", run_id = ctx$run_id,
              evaluations = records_frame(ctx$records, ctx$space), call = NULL)
  }
  ev
}

# How many times the run has evaluated `unit`, this time included (1 for a new point),
# counted in its records, a resumed run's recorded ones too: an objective with common random
# numbers gives the k-th evaluation of a point its k-th heap (grasp_objective()), which must
# not depend on the process or the objective object that evaluates it. Points are compared
# to 12 digits, as their values come back from the memory.
point_visit <- function(records, unit) {
  this <- point_key(unit)
  1L + sum(vapply(records, function(r) identical(point_key(r$unit), this), logical(1)))
}

# A point as text that names it, to 12 digits: what counting the evaluations of one point
# compares (point_visit(), a grasp objective's own count).
point_key <- function(x) paste(format(unname(x), digits = 12), collapse = ",")

# The record of one evaluation of a step, from its outcome `out` (as from
# call_objective(): raw, error, duration, time, details), whoever evaluated it.
# A failure is scored as the settings say, so the run goes on.
evaluation_record <- function(ctx, step, out) {
  unit <- step$unit[ctx$plan$ids]
  failed <- !is.na(out$error)
  scores <- vapply(ctx$records, function(r) r$raw, numeric(1))
  list(
    iteration = step$iteration,
    phase = step$phase,
    unit = unit,
    real = space_to_real(ctx$space, unit),
    score = if (failed) impute_score(ctx$settings, scores) else out$raw,
    raw = out$raw,
    error = out$error,
    duration = out$duration,
    time = out$time,
    details = c(step$details, if (!is.null(out$details)) list(objective = out$details))
  )
}

# mlr and DiceKriging talk a lot; a run shows its own progress instead. mlr is loaded
# first: its .onLoad sets these options, and loaded under them it would have them restored
# to unset on exit, which mlr then refuses (a dcf_ask() that was the session's first call).
local_quiet_mlr <- function(frame = parent.frame()) {
  loadNamespace("mlrMBO")
  withr::local_options(list(mlrMBO.show.info = FALSE, mlr.show.info = FALSE,
                            mlr.show.learner.output = FALSE, parallelMap.suppress.local.errors = TRUE),
                       .local_envir = frame)
}
