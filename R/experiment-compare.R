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
# left out), for convergence curves: NA until the run has a score, since a
# -Inf would make the mean of its condition -Inf.
experiment_convergence <- function(units, memory) {
  ids <- units$run_id[units$stage == "target" & !is.na(units$run_id)]
  if (length(ids) == 0L) return(data.frame())
  # The runs the memory still holds (dcf_iterations() refuses a list of none).
  it <- memory_iterations_query(memory, unique(as.integer(ids)), space = NULL, details = FALSE)
  it <- it[it$phase != "final", c("run_id", "iteration", "raw")]
  # In the units' order, as `runs` is: the order the runs were stored in (which worker
  # started first) changes no row.
  it <- it[order(match(it$run_id, units$run_id), it$iteration), ]
  it$best <- stats::ave(it$raw, it$run_id, FUN = best_so_far)
  key <- match(it$run_id, units$run_id)
  data.frame(target = units$target[key], condition = units$condition[key],
             rep = units$rep[key], pairing = units$pairing[key] %||% "right",
             iteration = it$iteration, best = it$best)
}

best_so_far <- function(x) {
  best <- cummax(ifelse(is.na(x), -Inf, x))
  best[best == -Inf] <- NA
  best
}

#' @export
print.dcf_experiment <- function(x, ...) {
  tgt <- x$runs[x$runs$stage == "target", ]
  cat_text("{.cls dcf_experiment} {shown_name(x$name)}: {length(unique(tgt$target))} target{?s}, ",
          "{length(x$conditions)} condition{?s}, {x$runs_per_condition} run{?s} each ",
          "({sum(tgt$status == 'finished', na.rm = TRUE)}/{nrow(tgt)} finished)")
  # The means dcf_compare() gives: over objects, each block of references apart.
  blocks <- comparison_runs(tgt)
  if (is.null(blocks$control)) {
    cat_text("Mean final performance: {experiment_means(blocks$right, x$conditions)}")
  } else {
    cat_text("Mean final performance, right references: ",
             "{experiment_means(blocks$right, x$conditions)}")
    cat_text("Mean final performance, mismatched references: ",
             "{experiment_means(blocks$control, x$conditions)}")
  }
  invisible(x)
}

# "raw 65.98, tl 72.80": each condition's overall mean as dcf_compare() computes and prints
# it; NA for a condition none of whose runs has a final performance yet.
experiment_means <- function(runs, conditions) {
  conditions <- intersect(conditions, runs$condition)
  if (length(conditions) == 0L) return("no target runs")
  scored <- runs[!is.na(runs$final_mean), , drop = FALSE]
  if (nrow(scored) == 0L) return(paste(conditions, "NA", collapse = ", "))
  table <- comparison_table(scored, conditions)
  overall <- comparison_overall(table, conditions)
  means <- overall$mean[match(conditions, overall$condition)]
  paste(conditions, table_formatter(table)(means, 1L), collapse = ", ")
}

#' @export
as.data.frame.dcf_experiment <- function(x, ...) x$runs

#' Combine the runs of experiments of one protocol
#'
#' Parts of one protocol run at different times (the paper's conditions, the
#' negative-transfer control, a strategy added later) become one experiment
#' for [dcf_compare()]. They must share the protocol: name, seed, budget and
#' runs per condition. A run present in several parts is kept once.
#'
#' @param ... [dcf_experiment()] results.
#' @returns A `dcf_experiment`.
#' @family experiment
#' @export
#' @examples
#' # The shipped protocol and its negative-transfer control, compared together:
#' both <- c(paper_protocol, negative_transfer)
#' dcf_compare(both)$control$overall
c.dcf_experiment <- function(...) {
  parts <- list(...)
  if (!all(vapply(parts, inherits, logical(1), "dcf_experiment"))) {
    dcf_abort("Only {.fn dcf_experiment} results can be combined.", class = "argument")
  }
  first <- parts[[1]]
  for (p in parts[-1]) {
    same <- identical(p$name, first$name) && identical(p$seed, first$seed) &&
      identical(unclass(p$budget), unclass(first$budget)) &&
      identical(p$runs_per_condition, first$runs_per_condition)
    if (!same) {
      dcf_abort("Experiments can be combined only when they share name, seed, budget and runs.",
                class = "argument")
    }
  }
  with_pairing <- function(df) {
    if (nrow(df) && is.null(df$pairing)) df$pairing <- ifelse(df$stage == "target", "right", NA)
    df
  }
  runs <- do.call(rbind, lapply(parts, function(p) with_pairing(p$runs)))
  key <- paste(runs$stage, runs$target, runs$condition, runs$rep, runs$seed,
               ifelse(runs$condition == "raw", "", runs$reference))
  keep <- !duplicated(key)
  runs <- runs[keep, , drop = FALSE]
  rownames(runs) <- NULL
  convergence <- do.call(rbind, lapply(parts, function(p) {
    cv <- p$convergence
    if (nrow(cv) && is.null(cv$pairing)) cv$pairing <- "right"
    cv
  }))
  cv_key <- paste(convergence$target, convergence$condition, convergence$rep,
                  ifelse(convergence$condition == "raw", "", convergence$pairing),
                  convergence$iteration)
  convergence <- convergence[!duplicated(cv_key), , drop = FALSE]
  pairs <- do.call(rbind, lapply(parts, function(p) {
    pr <- p$pairs
    data.frame(target = pr$target, reference = pr$reference,
               pairing = pr$pairing %||% rep("right", nrow(pr)))
  }))
  pairs <- pairs[!duplicated(paste(pairs$target, pairs$pairing)), , drop = FALSE]
  conditions <- unique(unlist(lapply(parts, `[[`, "conditions")))
  bounds <- do.call(c, lapply(parts, `[[`, "bounds"))
  structure(
    list(name = first$name, pairs = pairs,
         conditions = dcf_strategies[dcf_strategies %in% conditions],
         runs_per_condition = first$runs_per_condition, reference_runs = first$reference_runs,
         budget = first$budget, seed = first$seed, memory = first$memory, runs = runs,
         convergence = convergence, bounds = bounds[!duplicated(names(bounds))],
         elapsed = first$elapsed),
    class = "dcf_experiment"
  )
}

#' Compare the conditions of an experiment
#'
#' The paper's analysis: per object and condition, the mean, sd and median of
#' the final performance over runs, the worst and the best run (Table II); the
#' overall means and the mean of the worst runs; and paired Wilcoxon
#' signed-rank tests over the per-object means and over the per-object worst
#' runs: TL > Raw, ML > Raw, ML vs TL (two-sided), ML+TL > TL, ML+TL > ML, and
#' for the guarded strategy Auto > Raw and Auto vs ML+TL (two-sided).
#'
#' The tests are R's [stats::wilcox.test()] on the per-object differences: exact
#' when the differences are all distinct and none is zero, otherwise (ties, or an
#' object on which both conditions scored alike) the normal approximation with a
#' continuity correction, zeros dropped, as R does. Differences that are equal but
#' for floating-point rounding (a billionth of the scores' scale) count as equal:
#' scores on a grid, such as thirds of a percent of 15 grasps, would otherwise
#' break ties that are real.
#'
#' Runs of the negative-transfer control (`references = "mismatched"` in
#' [dcf_experiment()]) form a block of their own, `control`, with the same
#' table and overall means, and the tests that say whether a wrong reference
#' hurts: each strategy < Raw, one-sided, over objects. Raw runs need no
#' reference, so both blocks share them.
#'
#' @param experiment A [dcf_experiment()] result, or several combined with
#'   [c()][c.dcf_experiment] (for example `c(paper_protocol, negative_transfer)`).
#' @returns A `dcf_comparison` object, a list of:
#'   * `table`: one row per object and condition, for the right references:
#'     `object`, `reference` (`NA` for Raw, which learns from none),
#'     `condition`, `runs`, `mean`, `sd`, `median`, `worst`, `best` and `regret`
#'     (`NA` unless the objective knows its optimum).
#'   * `overall`: one row per condition: `condition`, `objects`, and the means
#'     over objects of the per-object `mean`, `worst`, `best` and `regret`
#'     (`mean`, `mean_worst`, `mean_best`, `mean_regret`).
#'   * `tests`: one row per test and `statistic` (`"mean"` or `"worst"`):
#'     `comparison` (such as `"TL > RAW"`: the first condition named is `a`, the
#'     second `b`, the sign the test's alternative), `objects` (those with both
#'     conditions), `mean_a` and `mean_b` (the statistic's mean over those
#'     objects), `wins`, `p_value` (`NA` when fewer than two objects or every
#'     pair tied) and `alternative`. `wins` counts the objects on which `a`
#'     scored above `b`, whatever the test's direction: for the control's
#'     `"TL < RAW"` it counts the objects on which TL beat Raw, those that speak
#'     against a loss.
#'   * `control`: `NULL`, or a list of `table`, `overall` and `tests` for the
#'     mismatched references (with the same Raw runs).
#'   * `left_out`: the target runs without a final performance (failed,
#'     interrupted, still running, or finished with no final evaluation
#'     scored), which no block counts: `target`, `condition`, `rep`, `run_id`
#'     and `status`; no rows when every run counts.
#'   * `experiment`: the experiment compared.
#'
#'   It has `print()` and `plot()` methods; `plot(x, type = )` draws `"box"`
#'   (the paper's Fig. 7), `"paired_tl"` and `"paired_ml"` (Figs. 8 and 9, for
#'   the conditions that were run, at least two), `"convergence"` (the right
#'   references and, with a control, the mismatched ones in a panel of their
#'   own), or `"control"` (each strategy's per-object gain over Raw with right
#'   and with mismatched references; it needs Raw runs).
#' @family experiment
#' @export
#' @examples
#' # The shipped protocol with its negative-transfer control:
#' cmp <- dcf_compare(c(paper_protocol, negative_transfer))
#' cmp$overall
#' cmp$tests[cmp$tests$statistic == "mean", c("comparison", "wins", "p_value")]
#' # Does a wrong reference hurt? wins: objects where the strategy beat Raw.
#' cmp$control$tests[cmp$control$tests$statistic == "mean", ]
#' plot(cmp, type = "control")
dcf_compare <- function(experiment) {
  if (!inherits(experiment, "dcf_experiment")) {
    dcf_abort("{.arg experiment} must be a {.fn dcf_experiment} result.", class = "argument")
  }
  runs <- experiment$runs
  target <- runs[runs$stage == "target", ]
  tgt <- target[!is.na(target$final_mean), ]
  if (nrow(tgt) == 0L) {
    what <- left_out_summary(target$status)
    dcf_abort(c("The experiment has no target run with a final performance to compare.",
                i = "{what}"),
              class = "argument")
  }
  blocks <- comparison_runs(tgt)
  right <- comparison_block(blocks$right, experiment$conditions, comparison_plan_right)
  control <- if (!is.null(blocks$control)) {
    comparison_block(blocks$control, experiment$conditions, comparison_plan_control)
  }
  # A run without a final performance can't count; the comparison says which are missing.
  left_out <- target[is.na(target$final_mean), intersect(c("target", "condition", "rep", "run_id",
                                                            "status"), names(target))]
  rownames(left_out) <- NULL
  structure(c(right, list(control = control, left_out = left_out, experiment = experiment)),
            class = "dcf_comparison")
}

# What became of target runs without a final performance, by status: a finished one
# scored none of its final evaluations.
left_out_summary <- function(status) {
  status <- ifelse(is.na(status), "not run", status)
  what <- c(finished = "finished without a final performance (no final evaluation was scored)",
            failed = "failed", interrupted = "{?was/were} interrupted",
            running = "{?is/are} still running", `not run` = "{?was/were} not run")
  counts <- table(factor(status, levels = unique(c(names(what), status))))
  counts <- counts[counts > 0]
  told <- vapply(names(counts), function(s) {
    n <- counts[[s]]
    verb <- if (s %in% names(what)) what[[s]] else paste("{?has/have} status", s)
    cli::pluralize("{n} ", verb)
  }, character(1))
  if (length(told) == 1L) {
    return(paste0(cli::pluralize("Its {length(status)} target run{?s} "),
                  sub("^[0-9]+ ", "", told), "."))
  }
  cli::format_inline("Of its {length(status)} target runs, {told}.")
}

# The paper's paired tests, then the guarded strategy's, where both conditions were run.
comparison_plan_right <- data.frame(
  a = c("tl", "ml", "ml", "ml+tl", "ml+tl", "auto", "auto"),
  b = c("raw", "raw", "tl", "tl", "ml", "raw", "ml+tl"),
  alternative = c("greater", "greater", "two.sided", "greater", "greater", "greater",
                  "two.sided")
)

# With a wrong reference the question is whether transfer hurts.
comparison_plan_control <- data.frame(
  a = c("tl", "ml", "ml+tl", "auto"), b = "raw", alternative = "less"
)

# The target runs of each block: the right references with Raw, which needs none, and the
# control's mismatched references with the same Raw runs (NULL where there are none).
comparison_runs <- function(target) {
  pairing <- target$pairing %||% rep("right", nrow(target))
  is_raw <- target$condition == "raw"
  mismatched <- !is_raw & pairing %in% "mismatched"
  list(right = target[is_raw | pairing %in% c("right", NA), , drop = FALSE],
       control = if (any(mismatched)) target[is_raw | mismatched, , drop = FALSE])
}

comparison_block <- function(tgt, conditions, plan) {
  conditions <- intersect(conditions, unique(tgt$condition))
  table <- comparison_table(tgt, conditions)
  list(table = table, overall = comparison_overall(table, conditions),
       tests = comparison_tests(table, conditions, plan))
}

# Table II: one row per object and condition, over the runs with a final performance.
comparison_table <- function(tgt, conditions) {
  tgt$condition <- factor(tgt$condition, levels = conditions)
  groups <- split(tgt, list(tgt$target, tgt$condition), drop = TRUE)
  table <- do.call(rbind, lapply(groups, function(g) {
    # Raw learns from no reference, though its units carry the pair's (so do the datasets).
    data.frame(object = g$target[1],
               reference = if (g$condition[1] == "raw") NA_character_ else g$reference[1],
               condition = as.character(g$condition[1]), runs = nrow(g),
               mean = mean(g$final_mean), sd = if (nrow(g) > 1) stats::sd(g$final_mean) else NA_real_,
               median = stats::median(g$final_mean), worst = min(g$final_mean),
               best = max(g$final_mean),
               regret = if (all(is.na(g$regret))) NA_real_ else mean(g$regret, na.rm = TRUE))
  }))
  table <- table[order(table$object, match(table$condition, conditions)), ]
  rownames(table) <- NULL
  table
}

# Each condition's means over objects: every object counts once, whatever its runs.
comparison_overall <- function(table, conditions) {
  do.call(rbind, lapply(intersect(conditions, table$condition), function(cond) {
    t <- table[table$condition == cond, ]
    data.frame(condition = cond, objects = nrow(t), mean = mean(t$mean),
               mean_worst = mean(t$worst), mean_best = mean(t$best),
               mean_regret = if (all(is.na(t$regret))) NA_real_ else mean(t$regret, na.rm = TRUE))
  }))
}

# Paired Wilcoxon signed-rank tests over objects, where both conditions were run.
comparison_tests <- function(table, conditions, plan = comparison_plan_right) {
  plan <- plan[plan$a %in% conditions & plan$b %in% conditions, , drop = FALSE]
  sign <- c(greater = ">", less = "<", two.sided = "vs")
  rows <- list()
  for (i in seq_len(nrow(plan))) {
    for (stat in c("mean", "worst")) {
      wide <- stats::reshape(table[table$condition %in% c(plan$a[i], plan$b[i]),
                                   c("object", "condition", stat)],
                             idvar = "object", timevar = "condition", direction = "wide")
      x <- wide[[paste0(stat, ".", plan$a[i])]]
      y <- wide[[paste0(stat, ".", plan$b[i])]]
      ok <- !is.na(x) & !is.na(y)
      d <- paired_differences(x[ok], y[ok])
      p <- signed_rank_p(d, plan$alternative[i])
      rows[[length(rows) + 1L]] <- data.frame(
        comparison = sprintf("%s %s %s", toupper(plan$a[i]), sign[[plan$alternative[i]]],
                             toupper(plan$b[i])),
        statistic = stat, objects = sum(ok), mean_a = mean(x[ok]), mean_b = mean(y[ok]),
        wins = sum(d > 0), p_value = p, alternative = plan$alternative[i]
      )
    }
  }
  if (length(rows) == 0L) return(data.frame())
  do.call(rbind, rows)
}

# x - y, with differences equal but for rounding made equal (and zero, zero): scores on a
# grid (thirds of a percent, 15 grasps) differ by 1e-14 when computed by two roads, and the
# signed-rank test then ranked a tie as two values and took the exact test as if untied.
# The grid is a billionth of the scores' scale, so any objective's scale keeps its digits.
paired_differences <- function(x, y) {
  d <- x - y
  tol <- 1e-9 * max(abs(c(x, y)), 0)
  if (tol > 0) d <- tol * round(d / tol)
  d
}

# The paired Wilcoxon signed-rank test of x against y (the one-sample test of their
# differences, paired_differences()), as the benchmarks in bench/ report it and dcf_compare()
# does from the differences it also counts wins with: NA with fewer than two pairs or none
# that differ.
paired_signed_rank <- function(x, y, alternative = "two.sided") {
  signed_rank_p(paired_differences(x, y), alternative)
}

signed_rank_p <- function(d, alternative) {
  if (length(d) < 2L || all(d == 0)) return(NA_real_)
  # R's notice that ties or zeros call for the normal approximation: ?dcf_compare says so.
  suppressWarnings(stats::wilcox.test(d, alternative = alternative)$p.value)
}

#' @export
print.dcf_comparison <- function(x, ...) {
  comparison_print_block(x)
  if (NROW(x$left_out)) {
    cat_text("")
    lo <- x$left_out
    cat_text("Left out: {nrow(lo)} target run{?s} without a final performance ",
             "({paste(lo$target, lo$condition, 'rep', lo$rep, collapse = '; ')}).")
  }
  if (!is.null(x$control)) {
    cat_text("")
    cli::cat_rule("Negative-transfer control: mismatched references")
    comparison_print_block(x$control)
  }
  invisible(x)
}

comparison_print_block <- function(block) {
  t <- block$table
  num <- table_formatter(t)
  pm <- plus_minus()
  shown <- data.frame(
    object = ifelse(t$condition == "raw", t$object,
                    sprintf("%s_%s_%s", t$object, toupper(t$condition), t$reference)),
    spread = sprintf("%s %s %s, %s", num(t$mean), pm, num(t$sd, 1L), num(t$median)),
    worst = num(t$worst), best = num(t$best)
  )
  names(shown)[[2L]] <- paste("mean", pm, "sd, median")
  cat_text("Final performance by object and condition:")
  print(shown, row.names = FALSE, right = FALSE)
  cat_text("")
  cat_text("Overall:")
  print(comparison_shown_overall(block$overall, num), row.names = FALSE)
  if (length(unique(block$overall$objects)) > 1L) {
    cat_text("The conditions cover different objects: their overall means are not comparable; the paired tests are.")
  }
  if (nrow(block$tests)) {
    cat_text("")
    cat_text("Paired Wilcoxon signed-rank tests over objects:")
    print(comparison_shown_tests(block$tests, num), row.names = FALSE)
    # Read beside "TL < RAW", a count of wins could be taken for the objects where TL lost.
    cat_text("wins: the objects on which the first condition named scored above the second, ",
             "whatever the test's direction.")
  }
}

# Means over objects take one decimal more than the table's scores (the paper's 72.80),
# the same in every column: print(digits = ) gave each column its own.
comparison_shown_overall <- function(overall, num) {
  shown <- overall
  for (col in c("mean", "mean_worst", "mean_best", "mean_regret")) {
    shown[[col]] <- num(overall[[col]], 1L)
  }
  shown
}

comparison_shown_tests <- function(tests, num) {
  shown <- tests[c("comparison", "statistic", "objects", "mean_a", "mean_b", "wins", "p_value")]
  shown$mean_a <- num(tests$mean_a, 1L)
  shown$mean_b <- num(tests$mean_b, 1L)
  shown$p_value <- ifelse(is.na(tests$p_value), "NA", format_p(tests$p_value))
  shown
}

#' @export
plot.dcf_comparison <- function(x, type = c("box", "paired_tl", "paired_ml", "convergence",
                                             "control"), ...) {
  type <- arg_match_dcf(type)
  switch(type,
    box = comparison_plot_box(x),
    paired_tl = comparison_plot_paired(x, c("raw", "tl", "ml+tl")),
    paired_ml = comparison_plot_paired(x, c("raw", "ml", "ml+tl")),
    convergence = comparison_plot_convergence(x),
    control = comparison_plot_control(x)
  )
}

# Scores as the comparison prints them: one decimal for scores like success percentages,
# three significant digits of the largest for scores on a smaller scale (a cost of 0.01).
score_formatter <- function(scores) {
  largest <- max(abs(scores), na.rm = TRUE)
  decimals <- if (!is.finite(largest) || largest >= 10) 1L else
    max(1L, 2L - floor(log10(max(largest, 1e-12))))
  # `extra` decimals for a spread (the sd), as the paper's Table II prints it.
  function(x, extra = 0L) ifelse(is.na(x), "NA", formatC(x, format = "f", digits = decimals + extra))
}

# One formatter for a block, so that its table, overall means and tests share decimals.
table_formatter <- function(table) score_formatter(c(table$mean, table$worst, table$best))

condition_labels <- c(raw = "Raw", tl = "TL", ml = "ML", `ml+tl` = "ML+TL", auto = "Auto")
# Auto, beyond the paper, in near-black: an orange beside Raw's red was hard to tell apart.
condition_colours <- c(Raw = "#d7301f", TL = "#31a354", ML = "#3182bd", `ML+TL` = "#756bb1",
                       Auto = "#252525")

# Each strategy's per-object gain over Raw, with the right and with the
# mismatched references: transfer that cannot hurt stays above zero on both.
comparison_plot_control <- function(x, call = rlang::caller_env()) {
  if (is.null(x$control)) {
    dcf_abort("The experiment has no runs with mismatched references.", class = "argument",
              call = call)
  }
  if (!"raw" %in% x$control$table$condition) {
    dcf_abort(c("The control plot needs Raw runs: each strategy's gain is measured from Raw.",
                i = "Compare the control with the protocol that ran Raw, for example {.code c(paper_protocol, negative_transfer)}."),
              class = "argument", call = call)
  }
  gains <- function(table, pairing) {
    raw <- table[table$condition == "raw", c("object", "mean")]
    other <- table[table$condition != "raw", c("object", "condition", "mean")]
    other$gain <- other$mean - raw$mean[match(other$object, raw$object)]
    other$pairing <- pairing
    other
  }
  g <- rbind(gains(x$table, "right reference"), gains(x$control$table, "mismatched reference"))
  g <- g[!is.na(g$gain), , drop = FALSE] # an object without Raw runs has no gain to show
  g$condition <- factor(condition_labels[g$condition],
                        levels = setdiff(condition_labels, "Raw"))
  g$pairing <- factor(g$pairing, levels = c("right reference", "mismatched reference"))
  ggplot2::ggplot(g, ggplot2::aes(.data$condition, .data$gain, fill = .data$condition)) +
    ggplot2::geom_hline(yintercept = 0, colour = "grey40") +
    ggplot2::geom_boxplot(alpha = 0.5, outlier.shape = NA) +
    ggplot2::geom_jitter(width = 0.08, height = 0, size = 1.6) +
    ggplot2::facet_wrap(~pairing) +
    ggplot2::scale_fill_manual(values = condition_colours, guide = "none") +
    ggplot2::labs(x = NULL, y = "Gain over Raw (final performance)",
                  title = "What transfer gains with a right reference, and costs with a wrong one",
                  subtitle = "Each dot is one object: mean over its runs, less Raw's") +
    ggplot2::theme_minimal()
}

comparison_plot_box <- function(x) {
  t <- x$table
  t$condition <- factor(condition_labels[t$condition], levels = condition_labels)
  ggplot2::ggplot(t, ggplot2::aes(.data$condition, .data$mean, fill = .data$condition)) +
    ggplot2::geom_boxplot(alpha = 0.5, outlier.shape = NA) +
    ggplot2::geom_jitter(width = 0.08, height = 0, size = 2) +
    ggplot2::scale_fill_manual(values = condition_colours, guide = "none") +
    ggplot2::labs(x = NULL, y = "Mean final performance",
                  title = "Mean final performance per object, by condition",
                  subtitle = "Each dot is one object's mean over its runs (the paper's Fig. 7)") +
    ggplot2::theme_minimal()
}

# The paper's Figs. 8 and 9 for the conditions that were run: a line per object needs two.
comparison_plot_paired <- function(x, conditions, call = rlang::caller_env()) {
  run <- intersect(conditions, x$table$condition)
  missing <- condition_labels[setdiff(conditions, run)]
  if (length(run) < 2L) {
    dcf_abort(c("A paired plot needs at least two of {.val {condition_labels[conditions]}}.",
                x = "The comparison has no {.or {.val {missing}}} runs with a final performance."),
              class = "argument", call = call)
  }
  t <- x$table[x$table$condition %in% run, ]
  t$condition <- factor(condition_labels[t$condition], levels = condition_labels[run])
  # Two of the three were run, or all of them.
  subtitle <- if (length(missing)) {
    sprintf("%s was not run (the paper's Figs. 8 and 9 have it)", missing)
  } else {
    "The paper's Figs. 8 and 9"
  }
  # Each line is named at its right end: ten colours in a legend can't be told apart, nor
  # read without colour vision.
  ends <- t[t$condition == utils::tail(levels(t$condition), 1L), , drop = FALSE]
  ends$label_y <- spread_apart(ends$mean, gap = 0.04 * diff(range(t$mean, na.rm = TRUE)))
  ggplot2::ggplot(t, ggplot2::aes(.data$condition, .data$mean, group = .data$object,
                                  colour = .data$object)) +
    ggplot2::geom_line() +
    ggplot2::geom_point(size = 2) +
    ggplot2::geom_segment(data = ends, ggplot2::aes(xend = as.numeric(.data$condition) + 0.1,
                                                    yend = .data$label_y),
                          linewidth = 0.3, show.legend = FALSE) +
    ggplot2::geom_text(data = ends, ggplot2::aes(x = as.numeric(.data$condition) + 0.13,
                                                 y = .data$label_y, label = .data$object),
                       hjust = 0, size = 3, show.legend = FALSE) +
    ggplot2::scale_x_discrete(expand = ggplot2::expansion(add = c(0.3, 1.4))) +
    ggplot2::guides(colour = "none") +
    ggplot2::labs(x = NULL, y = "Mean final performance",
                  title = sprintf("Paired per-object means: %s",
                                  paste(condition_labels[run], collapse = " vs ")),
                  subtitle = subtitle) +
    ggplot2::theme_minimal()
}

# Positions for labels at `y` that keep them at least `gap` apart, moved as little as a
# shift of the whole stack allows (their mean stays): labels of lines that end close together.
spread_apart <- function(y, gap) {
  out <- y
  ok <- which(!is.na(y))
  if (length(ok) < 2L || !(gap > 0)) return(out)
  o <- ok[order(y[ok])]
  s <- y[o]
  for (i in seq_along(s)[-1L]) s[i] <- max(s[i], s[i - 1L] + gap)
  out[o] <- s - mean(s - y[o])
  out
}

# The right references' curves; with a control, its curves in a panel of their own, since
# a mean over both pairings is neither (Raw, which needs no reference, is in both).
comparison_plot_convergence <- function(x, call = rlang::caller_env()) {
  cv <- x$experiment$convergence
  if (nrow(cv) == 0L) {
    dcf_abort("The experiment has no recorded target runs.", class = "argument", call = call)
  }
  # Experiments saved before best_so_far() marked a run without a score yet with -Inf.
  cv$best[cv$best == -Inf] <- NA
  if (all(is.na(cv$best))) {
    dcf_abort("No target run of the experiment has a score yet.", class = "argument", call = call)
  }
  cv$pairing <- cv$pairing %||% rep("right", nrow(cv))
  raw <- cv$condition == "raw"
  cv$pairing[raw | is.na(cv$pairing)] <- "right"
  control <- any(cv$pairing == "mismatched")
  if (control) {
    baseline <- cv[raw, , drop = FALSE]
    baseline$pairing <- rep("mismatched", nrow(baseline))
    cv <- rbind(cv, baseline)
  }
  # A run without a score yet (NA) is left out of its condition's mean until it has one.
  agg <- stats::aggregate(best ~ condition + pairing + iteration, data = cv, FUN = mean,
                          na.action = stats::na.omit)
  agg$condition <- factor(condition_labels[agg$condition], levels = condition_labels)
  panels <- c(right = "Right references", mismatched = "Mismatched references (control)")
  agg$pairing <- factor(panels[agg$pairing], levels = panels)
  p <- ggplot2::ggplot(agg, ggplot2::aes(.data$iteration, .data$best, colour = .data$condition)) +
    ggplot2::geom_line(linewidth = 1) +
    # Evaluations are counted: no break at 2.5 of them (as plot() of a run).
    ggplot2::scale_x_continuous(breaks = whole_breaks) +
    ggplot2::scale_colour_manual(values = condition_colours) +
    ggplot2::labs(x = "Evaluation", y = "Best score so far (mean over runs and objects)",
                  colour = "Condition", title = "Convergence by condition",
                  subtitle = if (anyNA(cv$best)) {
                    "A run counts in the mean from its first score on"
                  }) +
    ggplot2::theme_minimal()
  if (control) p <- p + ggplot2::facet_wrap(~pairing)
  p
}
