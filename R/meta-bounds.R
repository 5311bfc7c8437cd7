# Algorithm 1 of the paper, Parameters Bounds Reduction: from the best past
# evaluations of a task, narrower bounds for the parameters whose best values
# leave part of their range empty.

#' Reduce a task's parameter bounds from its best past evaluations
#'
#' The paper's Algorithm 1 (Meta-Learning, section III-F). All evaluations of
#' all runs of `task` are read from the memory, on the task's normalised
#' scale; the best `top` share by score is kept and each parameter is tested:
#'
#' 1. Dudewicz-van der Meulen test of uniformity on \[0, 1\] ([dvdm_test()]).
#'    If its p-value is at least `alpha_dm`, the best values fill the range:
#'    the bounds are kept (`"keep"`).
#' 2. Otherwise a one-sample Wilcoxon signed-rank test of \eqn{\mu = 0.5}
#'    ([stats::wilcox.test()]). If its p-value is below `alpha_w` and the
#'    median of the kept values is above 0.5, the lower bound is raised to their
#'    `probs[1]` quantile (`"raise_lower"`); below `alpha_w` with the median
#'    below 0.5, the upper bound is lowered to their `probs[2]` quantile
#'    (`"reduce_upper"`); otherwise both (`"both"`).
#'
#' The result is stored in the procedural memory with its settings and the
#' number of evaluations analysed, and can be handed to a run of a similar
#' task with the `ml` strategy of [dcf_optimize()].
#'
#' @section Choices the paper leaves open:
#' * **Scale.** Values are on the task's normalised scale, relative to its
#'   default space, and the old bounds are that whole space, \[0, 1\].
#'   Evaluations of `ml` runs, which searched a sub-box, enter on the same
#'   scale: the concentration that the sub-box imposed is seen as such, and
#'   the new bounds never reach outside the region those runs could explore
#'   unless other runs found good values there. (Internally the algorithm can
#'   also refine a sub-box: it then drops the evaluations outside it and tests
#'   the values rescaled to it, so "uniform" and "median 0.5" are relative to
#'   the sub-box.)
#' * **Evaluations analysed.** Scores are maximised: the best evaluations have
#'   the highest measured score. Failed evaluations count as without a score
#'   (their imputed score, which the surrogate saw, says nothing of their
#'   point), as in [dcf_top_iterations()]. Evaluations without a score are dropped, and so
#'   are the `final` re-evaluations of a run's chosen point: they repeat one
#'   point up to ten times per run, and as many tied copies of the best point
#'   among the kept values would pass for a concentration of the best
#'   iterations (ties raise the statistic of [dvdm_test()]).
#' * **Top share.** The `ceiling(top * n)` best of the `n` evaluations
#'   analysed are kept (computed with a tolerance of 1e-9, so 35 % of 20 is 7),
#'   and with them every evaluation whose score ties with the last of them.
#'   Scores tie often (15 grasps give 31 possible scores), and a tie cut by the
#'   order of the evaluations would make the bounds depend on the order of the
#'   runs in the memory, that is on which worker or robot started first: kept
#'   whole, the same evaluations give the same bounds in any memory. (An
#'   earlier rule kept the earlier evaluations of a tie; the reduced bounds
#'   shipped with `paper_protocol` and `binpick_protocol` come from it.)
#' * **Too few evaluations.** With fewer than 10 evaluations kept (fewer than
#'   26 analysed at the default `top`) the tests have little power (see
#'   [dvdm_test()]):
#'   nothing is reduced, every parameter's decision is `"too_few"`, and a
#'   message of class `dcf_message_bounds_too_few` says so.
#' * **No contrast.** When ties stretch the kept set over every evaluation
#'   analysed (a flat objective: every score equal), the tests would measure
#'   where the optimiser sampled, not where the good scores lie: nothing is
#'   reduced, every parameter's decision is `"no_contrast"`, and a message of
#'   class `dcf_message_bounds_no_contrast` says so. (`top = 1` keeps every
#'   evaluation on purpose, and tests them.)
#' * **Median.** The sample median of the kept values ([stats::median()]),
#'   not the test's pseudo-median. When the Wilcoxon test is significant but
#'   the median is exactly 0.5, both bounds move, as in the algorithm's
#'   `else` branch.
#' * **Wilcoxon test.** Values equal to 0.5 are dropped by the test; with
#'   ties or such zeros it uses the normal approximation with continuity
#'   correction. Its warnings about this are silenced and recorded in the
#'   `note` of the parameter. When every kept value is 0.5 the p-value is
#'   `NA`, read as "not significant": both bounds move.
#' * **Percentiles.** [stats::quantile()] type 7, R's default: linear
#'   interpolation between order statistics, so with 11 kept values the 5 %
#'   quantile lies half way between the two smallest.
#' * **Degenerate bounds.** New bounds always lie within the old ones. When
#'   nearly all kept values are equal (for example all on a bound, which the
#'   optimiser often proposes), the new interval can have no width: that
#'   parameter keeps its old bounds (`"degenerate"`) with a warning of class
#'   `dcf_warning_bounds_degenerate`.
#' * **Monte Carlo.** One seed serves every parameter: they share `n` and
#'   `m`, so one null distribution is simulated and reused, and the result is
#'   reproducible from the seed stored with it.
#'
#' @param task Name of the task, or several names: the evaluations of a group
#'   of tasks (for example every task whose object is a hammer) are pooled.
#'   Their spaces must have the same parameters.
#' @param memory A `dcf_memory`, from [dcf_memory()].
#' @param top Share of the evaluations kept, the best by score, in (0, 1].
#' @param alpha_dm Level of the Dudewicz-van der Meulen test of uniformity.
#' @param alpha_w Level of the Wilcoxon signed-rank test of a median of 0.5.
#' @param probs Quantiles of the kept values that become the new lower and
#'   upper bounds, `0 <= probs[1] < probs[2] <= 1`.
#' @param nrepl Monte Carlo replicates of the uniformity test.
#' @param seed Seed of the uniformity tests' Monte Carlo, or `NULL` to draw
#'   one from the session's random stream; the one used is stored with the
#'   result.
#' @param scope Name under which the bounds are stored in the procedural
#'   memory, and that the `ml` strategies take as `reference`: by default the
#'   task, or for a group the tasks' sorted names joined by `" + "`.
#' @returns A `dcf_bounds` object: the old and new bounds on the normalised
#'   and real scales and, per parameter, the test statistic, p-values, median
#'   and decision. See [as.data.frame.dcf_bounds()] and [plot.dcf_bounds()].
#' @family bounds reduction
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' for (seed in 1:2) {
#'   dcf_optimize(toy_objective(), task = "toy", seed = seed, memory = memory,
#'     budget = dcf_budget(init = 10, infill = 10, final = 1))
#' }
#' b <- dcf_reduce_bounds("toy", memory, seed = 1)
#' b
#' plot(b)
#' }
dcf_reduce_bounds <- function(task, memory, top = 0.35, alpha_dm = 0.15, alpha_w = 0.15,
                              probs = c(0.05, 0.95), nrepl = 2000, seed = NULL, scope = NULL) {
  check_tasks(task)
  # A task named twice would count its evaluations twice.
  task <- unique(task)
  check_reduction_settings(top, alpha_dm, alpha_w, probs, nrepl, seed)
  if (is.null(scope)) {
    check_group_scope(bounds_scope(task))
  } else {
    check_task_name(scope)
  }
  check_memory(memory)
  history <- bounds_history(memory, task)
  # Asked for by name, bounds of a task with no evaluation at all are a mistake (a task not
  # yet run, a misspelt group member); a run's reference may be as young as that, and
  # reference_reduce_bounds() reduces its bounds to "too few" instead.
  if (NROW(history$evaluations) == 0L) {
    dcf_abort(c("Can't reduce the bounds of {.val {task}}.",
                x = paste("The memory holds no evaluation of",
                          "{cli::qty(length(task))}{?this/these} task{?s}.")),
              class = "reference")
  }
  bounds_reduce_store(memory, task, scope %||% bounds_scope(task), history = history,
                      top = top, alpha_dm = alpha_dm, alpha_w = alpha_w, probs = probs,
                      nrepl = nrepl, seed = seed)
}

# Algorithm 1 on the evaluations of `task` (its `history`, from bounds_history()), stored
# under `scope`; `...` are reduce_bounds_unit()'s settings. With no evaluation every
# decision is "too_few".
bounds_reduce_store <- function(memory, task, scope, ..., history = bounds_history(memory, task)) {
  unit <- reduce_bounds_unit(history$evaluations, ..., params = space_names(history$space),
                             label = task)
  bounds <- new_dcf_bounds(unit, history$space, task)
  bounds_store(memory, scope, task, bounds)
  bounds
}

# ---- Wiring to the memory ---------------------------------------------------
# The only two places where the bounds reduction touches the memory;
# everything else is the pure reduce_bounds_unit() below.

# A group of tasks is stored under its names joined by " + ", sorted in byte order so that
# every locale names the group alike.
bounds_scope <- function(task) paste(sort(unique(task), method = "radix"), collapse = " + ")

# A group's scope is a key of the memory as a task's name is: as long at most, checked
# before the reduction rather than refused by the store after it.
check_group_scope <- function(scope, call = rlang::caller_env()) {
  n <- nchar(scope, "chars", allowNA = TRUE)
  if (!is.na(n) && n <= task_name_max) return(invisible(scope))
  dcf_abort(c("The group's scope, its task names joined by {.val {' + '}}, would be {n} characters: at most {task_name_max}.",
              i = "Name the group with {.arg scope}."),
            class = "argument", call = call)
}

# Every evaluation of every run of the tasks, ordered by run then iteration,
# with `run_id`, `phase`, `score` and one column per parameter on the tasks'
# normalised scale; and the tasks' space, which they must share.
bounds_history <- function(memory, task, call = rlang::caller_env()) {
  spaces <- lapply(task, function(t) memory_task_get(memory, t, call = call)$space)
  unknown <- task[vapply(spaces, is.null, logical(1))]
  if (length(unknown)) {
    dcf_abort("The memory has no task {.val {unknown}}.", class = "reference", call = call)
  }
  same <- vapply(spaces, function(s) isTRUE(all.equal(s, spaces[[1]])), logical(1))
  if (!all(same)) {
    dcf_abort(c("Can't pool the evaluations of {.val {task}}.",
                x = "These tasks don't share one parameter space."),
              class = "space", call = call)
  }
  space <- spaces[[1]]
  ids <- space_names(space)
  evaluations <- do.call(rbind, lapply(task, function(t) dcf_iterations(memory, task = t)))
  unit <- evaluations[paste0(ids, "_unit")]
  names(unit) <- ids
  # Algorithm 1 ranks what the evaluations measured: a failed one's imputed score (for the
  # surrogate) says nothing of its point, and counts as without score.
  evaluations <- cbind(evaluations[c("run_id", "phase")], score = evaluations$raw, unit)
  list(evaluations = evaluations[order(evaluations$run_id), , drop = FALSE], space = space)
}

# How many evaluations of the tasks Algorithm 1 would analyse now (scored, not final): the
# count stored bounds are compared with, to tell whether the tasks have changed since.
bounds_analysed <- function(memory, task, call = rlang::caller_env()) {
  history <- bounds_history(memory, task, call = call)
  params <- space_names(history$space)
  used <- bounds_usable(history$evaluations, params, bounds_box(NULL, params))
  used$counts[["analysed"]]
}

# Stores the whole dcf_bounds object (tests included) in the procedural
# memory under its scope.
bounds_store <- function(memory, scope, task, bounds) {
  memory_bounds_save(memory, scope, bounds, settings = bounds$settings,
                     n_evaluations = bounds$counts[["analysed"]] %||% NA, tasks = task)
  invisible(bounds)
}
# ------------------------------------------------------------------------------

# Columns of an evaluation table that are not parameters.
bounds_meta_columns <- c("task", "run_id", "iteration", "phase", "score")

# Evaluations kept below this many make the tests powerless (see dvdm_test()).
bounds_min_kept <- 10L

# Algorithm 1 on a table of evaluations, normalised scale only. `values` has
# a `score` column, an optional `phase` column and one column per parameter
# in `params` (by default every column not in bounds_meta_columns). `bounds`
# is the old box on the task's normalised scale: NULL for [0, 1], a list
# `lower`, `upper`, or a `dcf_bounds` (its new box), to refine a box. `label`
# names the task(s) in the messages that say when too few evaluations are kept, or when
# their scores have no contrast.
#
# With a sub-box the algorithm runs relative to it: evaluations outside it
# (from runs in a wider box) are dropped before the top share is taken, the
# kept values are rescaled to the box for the tests (uniform on the box, a
# median at its centre) and the quantiles are taken on the task's scale,
# which is the same since type 7 quantiles are affine equivariant.
reduce_bounds_unit <- function(values, bounds = NULL, top = 0.35, alpha_dm = 0.15,
                               alpha_w = 0.15, probs = c(0.05, 0.95), nrepl = 2000,
                               seed = NULL, params = NULL, min_kept = bounds_min_kept,
                               label = NULL, call = rlang::caller_env()) {
  check_reduction_settings(top, alpha_dm, alpha_w, probs, nrepl, seed, call = call)
  if (is.null(params)) params <- setdiff(names(values), bounds_meta_columns)
  check_evaluations(values, params, call = call)
  old <- bounds_box(bounds, params, call = call)

  used <- bounds_usable(values, params, old)
  best <- top_rows(used$values$score, top_count(nrow(used$values), top))
  k <- length(best)
  kept <- used$values[best, params, drop = FALSE]
  rownames(kept) <- NULL
  counts <- c(used$counts, kept = k)
  settings <- list(top = top, alpha_dm = alpha_dm, alpha_w = alpha_w, probs = probs,
                   nrepl = as.integer(nrepl), seed = NULL, m = NA_integer_,
                   min_kept = as.integer(min_kept), quantile_type = 7L,
                   median = "sample")

  if (k < min_kept) {
    bounds_inform_too_few(k, nrow(used$values), min_kept, label)
    tests <- lapply(params, function(p) untested_parameter(p, old, "too_few"))
    return(unit_result(tests, old, kept, counts, settings))
  }
  # Ties that stretch the top share over every evaluation leave nothing to contrast the best
  # with: the tests would measure where the optimiser sampled, not where the good scores lie
  # (a flat objective). A top of 1 keeps everything on purpose, and is tested.
  if (k == nrow(used$values) && k > top_count(k, top)) {
    bounds_inform_no_contrast(k, label)
    tests <- lapply(params, untested_parameter, old = old, decision = "no_contrast",
                    note = "every evaluation analysed ties with the top share's last: no contrast")
    return(unit_result(tests, old, kept, counts, settings))
  }

  if (is.null(seed)) seed <- draw_seed()
  settings$seed <- as.integer(seed)
  settings$m <- k %/% 2L
  tests <- lapply(params, function(p) {
    reduce_parameter(p, kept[[p]], old, alpha_dm, alpha_w, probs, nrepl, seed)
  })
  degenerate <- vapply(tests, function(t) t$decision == "degenerate", logical(1))
  if (any(degenerate)) bounds_warn_degenerate(params[degenerate])
  unit_result(tests, old, kept, counts, settings)
}

# One parameter: the tests on the values rescaled to the old box, the new
# bounds on the task's normalised scale.
reduce_parameter <- function(param, x, old, alpha_dm, alpha_w, probs, nrepl, seed) {
  lo <- old$lower[[param]]
  up <- old$upper[[param]]
  v <- (x - lo) / (up - lo)
  dm <- dvdm_test(v, nrepl = nrepl, seed = seed)
  out <- untested_parameter(param, old, "keep")
  out$statistic <- unname(dm$statistic)
  out$m <- unname(dm$parameter[["m"]])
  out$p_dm <- dm$p.value
  out$median <- stats::median(x)
  if (dm$p.value >= alpha_dm) return(out)

  w <- wilcox_centre(v)
  out$p_w <- w$p
  out$note <- w$note
  significant <- !is.na(w$p) && w$p < alpha_w
  centre <- stats::median(v)
  out$decision <- if (significant && centre > 0.5) {
    "raise_lower"
  } else if (significant && centre < 0.5) {
    "reduce_upper"
  } else {
    "both"
  }
  q <- stats::quantile(x, probs, type = 7, names = FALSE)
  if (out$decision != "reduce_upper") out$new_lower <- max(q[[1]], lo)
  if (out$decision != "raise_lower") out$new_upper <- min(q[[2]], up)
  # A zero-width box can't be searched: keep the old bounds.
  if (out$new_upper - out$new_lower <= 1e-9) {
    out$decision <- "degenerate"
    out$new_lower <- lo
    out$new_upper <- up
  }
  out
}

# Wilcoxon signed-rank test of a median of 0.5. Its warnings (no exact
# p-value with ties or zeros) are expected on such data: record, don't raise.
wilcox_centre <- function(v) {
  notes <- character()
  p <- withCallingHandlers(
    stats::wilcox.test(v, mu = 0.5)$p.value,
    warning = function(w) {
      notes <<- c(notes, conditionMessage(w))
      invokeRestart("muffleWarning")
    }
  )
  if (is.nan(p)) {
    p <- NA_real_
    notes <- c(notes, "every value is at the centre: no test")
  }
  list(p = p, note = if (length(notes)) paste(unique(notes), collapse = "; ") else NA_character_)
}

untested_parameter <- function(param, old, decision, note = NA_character_) {
  list(parameter = param, decision = decision, statistic = NA_real_, m = NA_integer_,
       p_dm = NA_real_, p_w = NA_real_, median = NA_real_,
       old_lower = old$lower[[param]], old_upper = old$upper[[param]],
       new_lower = old$lower[[param]], new_upper = old$upper[[param]],
       note = note)
}

unit_result <- function(tests, old, kept, counts, settings) {
  table <- do.call(rbind, lapply(tests, as.data.frame, stringsAsFactors = FALSE))
  params <- table$parameter
  list(
    table = table,
    old = old,
    new = list(lower = stats::setNames(table$new_lower, params),
               upper = stats::setNames(table$new_upper, params)),
    kept = kept,
    counts = counts,
    settings = settings
  )
}

# Drops the evaluations that don't enter the analysis and counts why.
bounds_usable <- function(values, params, old, tol = 1e-9) {
  final <- if ("phase" %in% names(values)) values$phase %in% "final" else FALSE
  final <- rep_len(final, nrow(values))
  missing <- !final & is.na(values$score)
  inside <- rep(TRUE, nrow(values))
  for (p in params) {
    inside <- inside & values[[p]] >= old$lower[[p]] - tol & values[[p]] <= old$upper[[p]] + tol
  }
  outside <- !final & !missing & !inside
  keep <- !(final | missing | outside)
  out <- values[keep, c(params, "score"), drop = FALSE]
  # Clamp what lies within the tolerance of a bound.
  for (p in params) out[[p]] <- pmin(pmax(out[[p]], old$lower[[p]]), old$upper[[p]])
  list(
    values = out,
    counts = c(evaluations = nrow(values), final = sum(final), missing = sum(missing),
               outside = sum(outside), analysed = sum(keep))
  )
}

# ceiling(top * n) with a tolerance: 0.35 * 20 or 0.07 * 100 must not round up
# because of binary floating point. The one top-share rule, dcf_top_iterations()'s too.
top_count <- function(n, top) {
  # At least one of any evaluations: a top above 0 keeps the best, however small it is.
  as.integer(min(n, max(1, ceiling(top * n - 1e-9))))
}

# The rows of the `k` best scores and of every score tied with the k-th, best first (ties
# in row order). Keeping the whole tie makes the kept set a function of the scores alone:
# a tie cut by row order would depend on the order of the runs in the memory, which is the
# order in which parallel workers or robots happened to start them.
top_rows <- function(score, k) {
  if (k == 0L) return(integer())
  ranked <- order(-score)
  ranked[score[ranked] >= score[ranked[k]]]
}

# `label`: the task(s) or reference whose bounds these are, which a long job (an experiment
# with several references) needs to say which one had too few. `purpose` and `outcome`: what
# the evaluations were too few for, and what is done instead (a guarded run's box of a
# reference's top evaluations reduces no bounds).
bounds_inform_too_few <- function(k, n, min_kept, label = NULL,
                                  purpose = "to reduce the bounds",
                                  outcome = "the bounds are kept") {
  if (!dcf_verbose()) return(invisible())
  of <- if (length(label)) " of {.val {label}}" else ""
  cli::cli_inform(
    c(paste0("Too few evaluations ", purpose, of, ": ", outcome, "."),
      i = "{k} evaluation{?s} kept out of {n}; at least {min_kept} are needed."),
    class = c("dcf_message_bounds_too_few", "dcf_message")
  )
}

bounds_inform_no_contrast <- function(n, label = NULL) {
  if (!dcf_verbose()) return(invisible())
  of <- if (length(label)) " of {.val {label}}" else ""
  cli::cli_inform(
    c(paste0("No contrast in the scores to reduce the bounds", of, ": the bounds are kept."),
      i = "Every one of the {n} evaluations analysed ties with the top share's last score."),
    class = c("dcf_message_bounds_no_contrast", "dcf_message")
  )
}

bounds_warn_degenerate <- function(params) {
  dcf_warn(
    c("Kept the old bounds of {.field {params}}: the new ones would have no width.",
      i = paste("Nearly all the best values of",
                "{cli::qty(length(params))}{?this/these} parameter{?s} are equal.")),
    class = "bounds_degenerate"
  )
}

# ---- Argument checks ---------------------------------------------------------

# One or more task names, each as a run's `task` is checked (a blank one is no task's).
check_tasks <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  check_strings(x, arg = arg, call = call)
  for (task in x) check_task_name(task, arg = arg, call = call)
  invisible(x)
}

check_reduction_settings <- function(top, alpha_dm, alpha_w, probs, nrepl, seed,
                                     call = rlang::caller_env()) {
  check_number(top, min = 0, max = 1, above_min = TRUE, call = call)
  check_number(alpha_dm, min = 0, max = 1, call = call)
  check_number(alpha_w, min = 0, max = 1, call = call)
  ok <- is.numeric(probs) && length(probs) == 2L && !anyNA(probs) &&
    probs[[1]] >= 0 && probs[[1]] < probs[[2]] && probs[[2]] <= 1
  if (!ok) {
    dcf_abort("{.arg probs} must be two numbers with {.code 0 <= probs[1] < probs[2] <= 1}.",
              class = "argument", call = call)
  }
  check_count(nrepl, min = 1, call = call)
  check_seed(seed, call = call)
  invisible()
}

check_evaluations <- function(values, params, call = rlang::caller_env()) {
  if (!is.data.frame(values)) {
    dcf_abort("The evaluations must be a data frame, not {.obj_type_friendly {values}}.",
              class = "argument", call = call)
  }
  need <- c(params, "score")
  absent <- setdiff(need, names(values))
  if (length(params) == 0L || length(absent) > 0L) {
    dcf_abort(c("The evaluations must have a {.field score} column and one column per parameter.",
                x = if (length(absent)) "Missing: {.field {absent}}." else "No parameter column."),
              class = "argument", call = call)
  }
  for (p in need) {
    if (!is.numeric(values[[p]])) {
      dcf_abort("Column {.field {p}} of the evaluations must be numeric.",
                class = "argument", call = call)
    }
  }
  for (p in params) {
    x <- values[[p]]
    if (anyNA(x) || any(x < -1e-9 | x > 1 + 1e-9)) {
      dcf_abort(c("Column {.field {p}} must hold values on the task's normalised scale, in [0, 1].",
                  x = "It has missing values or values outside [0, 1]."),
                class = "argument", call = call)
    }
  }
  invisible(values)
}

# The old box as a list of named `lower`, `upper` on the normalised scale.
bounds_box <- function(bounds, params, call = rlang::caller_env()) {
  d <- length(params)
  if (is.null(bounds)) {
    return(list(lower = stats::setNames(rep(0, d), params),
                upper = stats::setNames(rep(1, d), params)))
  }
  if (inherits(bounds, "dcf_bounds")) bounds <- bounds_to_box(bounds)
  ok <- is.list(bounds) && all(c("lower", "upper") %in% names(bounds)) &&
    is.numeric(bounds$lower) && is.numeric(bounds$upper) &&
    all(params %in% names(bounds$lower)) && all(params %in% names(bounds$upper))
  if (!ok) {
    dcf_abort(paste("{.arg bounds} must be a list of named {.field lower} and {.field upper}",
                    "with every parameter."),
              class = "bounds", call = call)
  }
  lower <- bounds$lower[params]
  upper <- bounds$upper[params]
  if (anyNA(c(lower, upper)) || any(lower < 0 | upper > 1 | lower >= upper)) {
    dcf_abort("{.arg bounds} must satisfy {.code 0 <= lower < upper <= 1} on the normalised scale.",
              class = "bounds", call = call)
  }
  list(lower = lower, upper = upper)
}
