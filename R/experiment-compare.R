# The experiment's results: the dcf_experiment class, dcf_compare() with the
# paper's Table II and Wilcoxon tests, and the paper's figures.

new_dcf_experiment <- function(name, pairs, conditions, runs, reference_runs, budget, seed,
                               units, memory, objective) {
  runs_df <- dcf_runs(memory)
  units$final_mean <- runs_df$final_mean[match(units$run_id, runs_df$run_id)]
  units$status <- runs_df$status[match(units$run_id, runs_df$run_id)]
  truth <- experiment_truth(units, memory, objective)
  units$final_expected <- truth$final_expected
  units$optimum <- truth$optimum
  units$regret <- units$optimum - units$final_expected
  ref_tasks <- unique(units$task[units$stage == "reference"])
  bounds <- stats::setNames(lapply(ref_tasks, function(t) memory_bounds_load(memory, t)),
                            unique(units$target[units$stage == "reference"]))
  structure(
    list(name = name, pairs = pairs, conditions = conditions, runs_per_condition = runs,
         reference_runs = reference_runs, budget = budget, seed = seed,
         memory = memory_redact_url(memory_url(memory) %||% "<connection>"),
         runs = units, convergence = experiment_convergence(units, memory), bounds = bounds),
    class = "dcf_experiment"
  )
}

# For benchmark objectives that know their optimum: the noise-free expected
# score of each run's final point, and the optimum's.
experiment_truth <- function(units, memory, objective) {
  out <- data.frame(final_expected = rep(NA_real_, nrow(units)), optimum = NA_real_)
  cache <- list()
  for (i in seq_len(nrow(units))) {
    target <- units$target[i]
    f <- cache[[target]] %||% objective(target)
    cache[[target]] <- f
    if (!is_objective(f) || is.null(f$expected) || is.na(units$run_id[i])) next
    result <- memory_run_info(memory, units$run_id[i])$result
    if (is.null(result)) next
    out$final_expected[i] <- f$expected(result$real)
    out$optimum[i] <- objective_optimum_score(f)
  }
  out
}

# Best score so far per evaluation of every target run (final evaluations
# left out), for convergence curves.
experiment_convergence <- function(units, memory) {
  ids <- units$run_id[units$stage == "target" & !is.na(units$run_id)]
  if (length(ids) == 0L) return(data.frame())
  it <- dcf_iterations(memory, run_id = ids)
  it <- it[it$phase != "final", c("run_id", "iteration", "raw")]
  it <- it[order(it$run_id, it$iteration), ]
  it$best <- stats::ave(ifelse(is.na(it$raw), -Inf, it$raw), it$run_id, FUN = cummax)
  key <- match(it$run_id, units$run_id)
  data.frame(target = units$target[key], condition = units$condition[key],
             rep = units$rep[key], iteration = it$iteration, best = it$best)
}

#' @export
print.dcf_experiment <- function(x, ...) {
  tgt <- x$runs[x$runs$stage == "target", ]
  cat_text("{.cls dcf_experiment} {.val {x$name}}: {length(unique(tgt$target))} target{?s}, ",
          "{length(x$conditions)} condition{?s}, {x$runs_per_condition} run{?s} each ",
          "({sum(tgt$status == 'finished', na.rm = TRUE)}/{nrow(tgt)} finished)")
  means <- tapply(tgt$final_mean, factor(tgt$condition, levels = x$conditions), mean, na.rm = TRUE)
  shown <- paste(names(means), vapply(means, fmt_num, character(1)), collapse = ", ")
  cat_text("Mean final performance: {shown}")
  invisible(x)
}

#' @export
as.data.frame.dcf_experiment <- function(x, ...) x$runs

#' Compare the conditions of an experiment
#'
#' The paper's analysis: per object and condition, the mean ± sd and median of
#' the final performance over runs, the worst and the best run (Table II); the
#' overall means and the mean of the worst runs; and paired Wilcoxon
#' signed-rank tests over the per-object means and over the per-object worst
#' runs: TL > Raw, ML > Raw, ML vs TL (two-sided), ML+TL > TL, ML+TL > ML.
#'
#' @param experiment A [dcf_experiment()] result.
#' @returns A `dcf_comparison` object: `table` (one row per object and
#'   condition), `overall` (one row per condition), `tests` (one row per test
#'   and statistic), and `experiment`. It has `print()` and `plot()` methods;
#'   `plot(x, type = )` draws `"box"` (the paper's Fig. 7), `"paired_tl"` and
#'   `"paired_ml"` (Figs. 8 and 9), or `"convergence"`.
#' @family experiment
#' @export
dcf_compare <- function(experiment) {
  if (!inherits(experiment, "dcf_experiment")) {
    dcf_abort("{.arg experiment} must be a {.fn dcf_experiment} result.", class = "argument")
  }
  tgt <- experiment$runs[experiment$runs$stage == "target" & !is.na(experiment$runs$final_mean), ]
  conditions <- experiment$conditions
  tgt$condition <- factor(tgt$condition, levels = conditions)
  groups <- split(tgt, list(tgt$target, tgt$condition), drop = TRUE)
  table <- do.call(rbind, lapply(groups, function(g) {
    data.frame(object = g$target[1], reference = g$reference[1],
               condition = as.character(g$condition[1]), runs = nrow(g),
               mean = mean(g$final_mean), sd = if (nrow(g) > 1) stats::sd(g$final_mean) else NA_real_,
               median = stats::median(g$final_mean), worst = min(g$final_mean),
               best = max(g$final_mean),
               regret = if (all(is.na(g$regret))) NA_real_ else mean(g$regret, na.rm = TRUE))
  }))
  table <- table[order(table$object, match(table$condition, conditions)), ]
  rownames(table) <- NULL
  overall <- do.call(rbind, lapply(conditions, function(cond) {
    t <- table[table$condition == cond, ]
    data.frame(condition = cond, objects = nrow(t), mean = mean(t$mean),
               mean_worst = mean(t$worst), mean_best = mean(t$best),
               mean_regret = if (all(is.na(t$regret))) NA_real_ else mean(t$regret, na.rm = TRUE))
  }))
  tests <- comparison_tests(table, conditions)
  structure(list(table = table, overall = overall, tests = tests, experiment = experiment),
            class = "dcf_comparison")
}

# The paper's paired tests, where both conditions were run.
comparison_tests <- function(table, conditions) {
  plan <- data.frame(
    a = c("tl", "ml", "ml", "ml+tl", "ml+tl"),
    b = c("raw", "raw", "tl", "tl", "ml"),
    alternative = c("greater", "greater", "two.sided", "greater", "greater")
  )
  plan <- plan[plan$a %in% conditions & plan$b %in% conditions, , drop = FALSE]
  rows <- list()
  for (i in seq_len(nrow(plan))) {
    for (stat in c("mean", "worst")) {
      wide <- stats::reshape(table[table$condition %in% c(plan$a[i], plan$b[i]),
                                   c("object", "condition", stat)],
                             idvar = "object", timevar = "condition", direction = "wide")
      x <- wide[[paste0(stat, ".", plan$a[i])]]
      y <- wide[[paste0(stat, ".", plan$b[i])]]
      ok <- !is.na(x) & !is.na(y)
      p <- if (sum(ok) >= 2L && any(x[ok] != y[ok])) {
        suppressWarnings(stats::wilcox.test(x[ok], y[ok], paired = TRUE,
                                            alternative = plan$alternative[i])$p.value)
      } else {
        NA_real_
      }
      rows[[length(rows) + 1L]] <- data.frame(
        comparison = sprintf("%s %s %s", toupper(plan$a[i]),
                             if (plan$alternative[i] == "greater") ">" else "vs", toupper(plan$b[i])),
        statistic = stat, objects = sum(ok), mean_a = mean(x[ok]), mean_b = mean(y[ok]),
        wins = sum(x[ok] > y[ok]), p_value = p, alternative = plan$alternative[i]
      )
    }
  }
  if (length(rows) == 0L) return(data.frame())
  do.call(rbind, rows)
}

#' @export
print.dcf_comparison <- function(x, ...) {
  t <- x$table
  shown <- data.frame(
    object = ifelse(t$condition == "raw", t$object,
                    sprintf("%s_%s_%s", t$object, toupper(t$condition), t$reference)),
    `mean +- sd, median` = sprintf("%.1f \u00b1 %.2f, %.1f", t$mean, t$sd, t$median),
    worst = sprintf("%.1f", t$worst), best = sprintf("%.1f", t$best),
    check.names = FALSE
  )
  cat_text("Final performance (% success) by object and condition:")
  print(shown, row.names = FALSE, right = FALSE)
  cat_text("")
  cat_text("Overall:")
  print(x$overall, row.names = FALSE, digits = 4)
  if (nrow(x$tests)) {
    cat_text("")
    cat_text("Paired Wilcoxon signed-rank tests over objects:")
    print(x$tests[c("comparison", "statistic", "objects", "mean_a", "mean_b", "wins", "p_value")],
          row.names = FALSE, digits = 4)
  }
  invisible(x)
}

#' @export
plot.dcf_comparison <- function(x, type = c("box", "paired_tl", "paired_ml", "convergence"), ...) {
  type <- arg_match_dcf(type)
  switch(type,
    box = comparison_plot_box(x),
    paired_tl = comparison_plot_paired(x, c("raw", "tl", "ml+tl")),
    paired_ml = comparison_plot_paired(x, c("raw", "ml", "ml+tl")),
    convergence = comparison_plot_convergence(x)
  )
}

condition_labels <- c(raw = "Raw", tl = "TL", ml = "ML", `ml+tl` = "ML+TL")
condition_colours <- c(Raw = "#d7301f", TL = "#31a354", ML = "#3182bd", `ML+TL` = "#756bb1")

comparison_plot_box <- function(x) {
  t <- x$table
  t$condition <- factor(condition_labels[t$condition], levels = condition_labels)
  ggplot2::ggplot(t, ggplot2::aes(.data$condition, .data$mean, fill = .data$condition)) +
    ggplot2::geom_boxplot(alpha = 0.5, outlier.shape = NA) +
    ggplot2::geom_jitter(width = 0.08, height = 0, size = 2) +
    ggplot2::scale_fill_manual(values = condition_colours, guide = "none") +
    ggplot2::labs(x = NULL, y = "Mean final performance (% success)",
                  title = "Mean final performance per object, by condition",
                  subtitle = "Each dot is one object's mean over its runs (the paper's Fig. 7)") +
    ggplot2::theme_minimal()
}

comparison_plot_paired <- function(x, conditions) {
  t <- x$table[x$table$condition %in% conditions, ]
  t$condition <- factor(condition_labels[t$condition], levels = condition_labels[conditions])
  ggplot2::ggplot(t, ggplot2::aes(.data$condition, .data$mean, group = .data$object)) +
    ggplot2::geom_line(ggplot2::aes(colour = .data$object)) +
    ggplot2::geom_point(ggplot2::aes(colour = .data$object), size = 2) +
    ggplot2::labs(x = NULL, y = "Mean final performance (% success)", colour = "Object",
                  title = sprintf("Paired per-object means: %s",
                                  paste(condition_labels[conditions], collapse = " vs ")),
                  subtitle = "The paper's Figs. 8 and 9") +
    ggplot2::theme_minimal()
}

comparison_plot_convergence <- function(x) {
  cv <- x$experiment$convergence
  if (nrow(cv) == 0L) dcf_abort("The experiment has no recorded target runs.", class = "argument")
  agg <- stats::aggregate(best ~ condition + iteration, data = cv, FUN = mean)
  agg$condition <- factor(condition_labels[agg$condition], levels = condition_labels)
  ggplot2::ggplot(agg, ggplot2::aes(.data$iteration, .data$best, colour = .data$condition)) +
    ggplot2::geom_line(linewidth = 1) +
    ggplot2::scale_colour_manual(values = condition_colours) +
    ggplot2::labs(x = "Evaluation", y = "Best score so far (mean over runs and objects)",
                  colour = "Condition", title = "Convergence by condition") +
    ggplot2::theme_minimal()
}
