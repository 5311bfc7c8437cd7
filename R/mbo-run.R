# The result of an optimisation run: the `dcf_run` class and its methods.

# The run's record (run_record(), as stored at its start, `settings` renamed
# `mbo_settings`) with its evaluations, result and model.
new_dcf_run <- function(ctx, result) {
  record <- run_record(ctx)
  names(record)[names(record) == "settings"] <- "mbo_settings"
  evaluations <- records_frame(ctx$records, ctx$space)
  structure(
    c(
      list(run_id = ctx$run_id),
      record,
      list(
        evaluations = evaluations,
        final = result[c("unit", "real", "predicted", "predicted_se", "final_mean", "final_sd")],
        model = result$model,
        control = ctx$control,
        settings = ctx$settings,
        # From the evaluations, as the memory holds them: a resumed run lists
        # the decisions taken before it stopped too.
        guard = guard_decisions(evaluations$iteration, lapply(ctx$records, function(r) r$details))
      )
    ),
    class = "dcf_run"
  )
}

records_frame <- function(records, space) {
  ids <- space_names(space)
  unit <- do.call(rbind, lapply(records, function(r) r$unit[ids]))
  real <- do.call(rbind, lapply(records, function(r) r$real[ids]))
  colnames(unit) <- paste0(ids, "_unit")
  num <- function(f) vapply(records, function(r) as.numeric(r[[f]]), numeric(1))
  out <- data.frame(
    iteration = vapply(records, function(r) as.integer(r$iteration), integer(1)),
    phase = vapply(records, function(r) r$phase, character(1)),
    as.data.frame(real),
    as.data.frame(unit),
    score = num("score"),
    raw = num("raw"),
    error = vapply(records, function(r) as.character(r$error), character(1)),
    proposal = vapply(records, function(r) as.character(r$details$proposal %||% NA), character(1)),
    duration = num("duration"),
    stringsAsFactors = FALSE
  )
  # In UTC, as dcf_iterations() and dcf_runs() give times, whatever the session's zone.
  out$time <- as_time(vapply(records, function(r) as.numeric(r$time), numeric(1)))
  out
}

#' Inspect an optimisation run
#'
#' `as.data.frame()` gives one row per evaluation: `iteration`, `phase`
#' (`init`, `transfer`, `infill` or `final`), the parameters on the real scale
#' (named as in the space) and normalised (suffix `_unit`), `score` (what the
#' optimiser used: imputed for failures), `raw` (what the objective returned,
#' `NA` on failure), `error`, `proposal` (for infill points, how they were
#' proposed: `infill_eqi` by mlrMBO's criterion; `spread` by an `auto` run's
#' spread of points outside the box (`dcf_settings(guard_spread = )`);
#' `random_error` when the surrogate failed, or `random_criterion` when its
#' criterion had no finite value anywhere, as on scores of about 1e100 and more,
#' which overflow its variances; for final points, how the point was chosen:
#' `best_predicted`, the visited point the final model predicts best, or
#' `best_observed`, the best-scored one, when that model could not be fitted or
#' predicts all of them alike, or `none_scored` when every evaluation before
#' failed; `NA` for the initial design),
#' `duration` (seconds) and `time` (when the evaluation started, in UTC).
#' `summary()` gives per-phase statistics: for each phase the number of
#' evaluations `n`, how many `failed`, the `mean` and `max` of their raw scores,
#' and `duration`, the phase's total seconds (the sum over its evaluations,
#' not seconds per evaluation). `plot()` gives the score per iteration by
#' phase with the best-so-far line; a failed evaluation, which measured nothing, is a red
#' tick on the axis rather than a point at its imputed score. Both print methods write to
#' standard output; the best observed score they give is the search's (the final
#' evaluations repeat one point), and they end with the run's `notes`: why its result
#' looks as it does (a final model that failed to fit, so the best observed point was
#' taken; a run that scored nothing and has no prediction; fewer transfer points than
#' asked for).
#'
#' @param x,object A `dcf_run` from [dcf_optimize()].
#' @param ... Unused.
#' @returns `as.data.frame()`: a data frame. `summary()`: a `dcf_run_summary`.
#'   `plot()`: a ggplot object. `print()`: `x`, invisibly.
#' @family optimisation
#' @name dcf_run
#' @examples
#' \donttest{
#' run <- dcf_optimize(toy_objective(), budget = dcf_budget(infill = 2, final = 2),
#'   seed = 1, memory = NULL)
#' head(as.data.frame(run))
#' summary(run)
#' plot(run)
#' }
NULL

#' @rdname dcf_run
#' @export
as.data.frame.dcf_run <- function(x, ...) {
  x$evaluations
}

#' @rdname dcf_run
#' @export
print.dcf_run <- function(x, ...) {
  ev <- x$evaluations
  n_failed <- sum(!is.na(ev$error))
  phases <- table(factor(ev$phase, levels = c("init", "transfer", "infill", "final")))
  phases <- phases[phases > 0]
  d <- score_digits(ev$raw) - 1L
  cat_text("{.cls dcf_run} task {shown_name(x$task)}, strategy {.val {x$strategy}}",
          "{reference_words(x$reference)}, seed {x$seed}",
          "{if (!is.na(x$run_id)) paste0(', run ', x$run_id) else ''}")
  cat_bullets(c(
    "*" = "{nrow(ev)} evaluation{?s}: {paste(phases, names(phases), collapse = ', ')}; {n_failed} failed",
    "*" = "best observed before the final phase: {best_searched_words(best_searched(ev), nrow(ev), sum(ev$phase != 'final'), d)}",
    "*" = "final point ({final_prediction_words(x$final, d)}): {fmt_point(x$final$real)}",
    "*" = "final performance: {final_performance_words(ev, x$final$final_mean, d)}",
    run_notes_bullets(x$notes)
  ))
  invisible(x)
}

# "55.6 (mean of 1 scored evaluation; 1 failed)": the final mean is over the scored final
# evaluations only (mean_scored()), so those are what it counts; with none, why.
final_performance_words <- function(ev, final_mean, digits) {
  final <- ev$raw[ev$phase == "final"]
  n_failed <- sum(is.na(final))
  n_scored <- length(final) - n_failed
  if (length(final) == 0L) return("none: the run has no final evaluations")
  if (n_scored == 0L) {
    return(if (n_failed == 1L) "none: its final evaluation failed" else
      sprintf("none: all %d of its final evaluations failed", n_failed))
  }
  counted <- if (n_failed == 0L) cli::pluralize("{n_scored} evaluation{?s}") else
    cli::pluralize("{n_scored} scored evaluation{?s}; {n_failed} failed")
  sprintf("%s (mean of %s)", fmt_num(final_mean, digits), counted)
}

# " from <reference>" after a run's strategy, or nothing for a run without one.
reference_words <- function(reference) {
  if (is.null(reference)) "" else paste0(" from ", shown_name(reference, quote = ""))
}

# The best score the search measured: the final evaluations repeat one point, and a lucky
# repetition is not a better point (summary(), dcf_status() and the dashboard say the same).
best_searched <- function(ev) max_scored(ev$raw[ev$phase != "final"])

# That best score, or why there is none, in the words plot() of a run uses ("Nothing
# evaluated yet"): NA says neither. `evaluations` counts all of the run's, `searched` those
# before the final phase.
best_searched_words <- function(best, evaluations, searched, digits) {
  if (!is.na(best)) return(fmt_num(best, digits))
  if (evaluations == 0L) return("none: nothing evaluated yet")
  if (searched == 0L) return("none: no evaluation before the final phase")
  "none: every evaluation before the final phase failed"
}

# "best predicted: 71.2 ± 1.3", or why there is no prediction.
final_prediction_words <- function(final, digits) {
  if (is.na(final$predicted %||% NA)) return("no prediction: see the notes")
  paste0("best predicted: ", fmt_num(final$predicted, digits), " ", plus_minus(), " ",
         fmt_num(final$predicted_se))
}

# The final evaluations' mean, or that none scored, where the evaluations themselves are not
# at hand (final_performance_words() counts them).
final_mean_words <- function(final_mean, digits) {
  if (is.na(final_mean %||% NA)) return("no final evaluation scored")
  paste("evaluated", fmt_num(final_mean, digits), "on average")
}

# What the run noted as it went (a model that failed, a box it widened): why a result
# looks as it does. Lines for cat_bullets(), whose inline markup the notes must not take.
run_notes_bullets <- function(notes) {
  if (length(notes) == 0L) return(character())
  stats::setNames(paste("note:", escape_braces(unname(notes))), rep("*", length(notes)))
}

# The best and the mean of a run's scores, NA where none was scored (every evaluation
# failed), not max()'s -Inf and its warning.
max_scored <- function(x) if (all(is.na(x))) NA_real_ else max(x, na.rm = TRUE)
mean_scored <- function(x) if (all(is.na(x))) NA_real_ else mean(x, na.rm = TRUE)

# Significant digits that show a run's scores to a hundredth of their spread: a score
# offset by 1000 (1004.21 against 1003.74) keeps the differences that matter, and one of
# 1e10 shows as 1.235e+10, not with its eleven digits; never fewer than fmt_num()'s 4.
score_digits <- function(scores) {
  scores <- scores[is.finite(scores)]
  if (length(scores) < 2L) return(4L)
  spread <- diff(range(scores))
  top <- max(abs(scores))
  if (spread == 0 || top == 0) return(4L)
  digits <- floor(log10(top)) - floor(log10(spread / 100)) + 1
  as.integer(min(12, max(4, digits)))
}

fmt_num <- function(x, digits = 3) {
  if (length(x) == 0L || is.na(x)) return("NA")
  format(signif(x, digits + 1L), nsmall = 0)
}

fmt_point <- function(x) {
  paste(names(x), "=", vapply(x, fmt_num, character(1)), collapse = ", ")
}

#' @rdname dcf_run
#' @export
summary.dcf_run <- function(object, ...) {
  ev <- object$evaluations
  phases <- intersect(c("init", "transfer", "infill", "final"), ev$phase)
  by_phase <- do.call(rbind, lapply(phases, function(p) {
    s <- ev$raw[ev$phase == p]
    data.frame(phase = p, n = length(s), failed = sum(is.na(s)),
               mean = mean_scored(s), max = max_scored(s),
               duration = sum(ev$duration[ev$phase == p]))
  }))
  structure(
    list(run_id = object$run_id, task = object$task, strategy = object$strategy,
         reference = object$reference, seed = object$seed,
         by_phase = by_phase, final = object$final, guard = object$guard,
         best_observed = best_searched(ev), notes = object$notes,
         digits = score_digits(ev$raw),
         settings = object$mbo_settings),
    class = "dcf_run_summary"
  )
}

#' @export
print.dcf_run_summary <- function(x, ...) {
  run <- if (is.na(x$run_id)) "Run" else paste("Run", x$run_id)
  cat_text("{run} on task {shown_name(x$task)} ",
           "({x$strategy}{reference_words(x$reference)}, ",
           "seed {x$seed}); duration: the phase's total seconds")
  d <- x$digits %||% 4L
  print(x$by_phase, row.names = FALSE, digits = d)
  cat_bullets(c(
    "*" = "best observed before the final phase: {best_searched_words(x$best_observed, sum(x$by_phase$n), sum(x$by_phase$n[x$by_phase$phase != 'final']), d - 1L)}",
    "*" = "final point: {fmt_point(x$final$real)}",
    "*" = "final point {final_prediction_words(x$final, d - 1L)}, {final_mean_words(x$final$final_mean, d - 1L)}",
    "*" = "surrogate {x$settings$surrogate} ({x$settings$covtype}), {x$settings$infill_crit} beta {x$settings$eqi_beta}, optimiser {x$settings$infill_opt}",
    run_notes_bullets(x$notes)
  ))
  if (NROW(x$guard)) {
    cat_text("Guard decisions:")
    cli::cat_bullet(sprintf("after evaluation %d: %s", x$guard$after, x$guard$text))
  }
  invisible(x)
}

#' @rdname dcf_run
#' @export
plot.dcf_run <- function(x, ...) {
  plot_evaluations(x$evaluations, x$final$final_mean,
                   title = sprintf("%s (%s)", plot_title_name(x$task), x$strategy))
}

# A task's name in a plot's title: escaped as print() shows it (a newline would split the
# title) and cut with "…" past `width` characters, where a long name ran off the plot's
# right edge.
plot_title_name <- function(name, width = 50L) {
  name <- shown_name(name, quote = "")
  long <- nchar(name) > width
  name[long] <- paste0(substr(name[long], 1L, width - 1L), "\u2026")
  name
}

# A run's score per evaluation by phase, its best-so-far line and the mean of
# its final evaluations (NA: none yet); `ev` has iteration, phase, score, raw
# and error, as from as.data.frame.dcf_run() or dcf_iterations(). A failed evaluation
# measured nothing: it is a tick on the axis, not a point at its imputed score (which
# would sit at 0 or at the worst score and stretch the scale).
plot_evaluations <- function(ev, final_mean, title) {
  ev$phase <- factor(ev$phase, levels = c("init", "transfer", "infill", "final"))
  scored <- ev[!is.na(ev$raw), , drop = FALSE]
  failed <- ev[is.na(ev$raw), , drop = FALSE]
  search <- scored[scored$phase != "final", , drop = FALSE]
  search$best <- cummax(search$raw)
  # A line needs two points (one draws nothing, with a message from ggplot).
  if (nrow(search) < 2L) search <- search[0L, , drop = FALSE]
  final_mean <- final_mean[!is.na(final_mean)]
  ggplot2::ggplot(scored, ggplot2::aes(.data$iteration, .data$raw, colour = .data$phase)) +
    ggplot2::geom_step(data = search, ggplot2::aes(y = .data$best), colour = "grey40") +
    ggplot2::geom_point(size = 2) +
    ggplot2::geom_rug(data = failed, ggplot2::aes(x = .data$iteration), inherit.aes = FALSE,
                      sides = "b", colour = "firebrick", linewidth = 0.8) +
    ggplot2::geom_hline(yintercept = final_mean, linetype = "dashed", colour = "grey40") +
    ggplot2::scale_x_continuous(limits = evaluations_range(ev$iteration), breaks = whole_breaks) +
    ggplot2::scale_colour_discrete(limits = levels(droplevels(ev$phase)),
                                   guide = if (nrow(scored)) "legend" else "none") +
    ggplot2::labs(x = "Evaluation", y = "Score", colour = "Phase", title = title,
                  subtitle = evaluations_plot_legend(nrow(search) > 1L, length(final_mean) > 0L,
                                                     nrow(failed), nrow(ev))) +
    ggplot2::theme_minimal()
}

# The x axis's limits: the evaluations', or ggplot's default for a run with none yet (a
# run just asked for, or interrupted before its first evaluation ended), where range()
# would warn and give Inf.
evaluations_range <- function(iteration) if (length(iteration)) range(iteration)

# What the lines and ticks of plot_evaluations() are, naming only those drawn.
evaluations_plot_legend <- function(searched, final, n_failed, n) {
  if (n == 0L) return("Nothing evaluated yet")
  if (n_failed == n) return("Every evaluation failed (red ticks): nothing was scored")
  lines <- c(if (searched) "line: best score so far",
             if (final) "dashed: mean of the final evaluations")
  lines <- c(paste(lines, collapse = "; "),
             if (n_failed) sprintf("red ticks: %d failed evaluation%s, not scored", n_failed,
                                   if (n_failed == 1L) "" else "s"))
  text <- paste(lines[nzchar(lines)], collapse = "\n")
  paste0(toupper(substring(text, 1, 1)), substring(text, 2))
}

# Axis breaks at whole numbers only: evaluations are counted.
whole_breaks <- function(limits) {
  breaks <- pretty(limits)
  breaks[breaks == round(breaks)]
}

#' @importFrom rlang .data
NULL
