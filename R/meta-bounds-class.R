# The dcf_bounds class: the result of a bounds reduction, on the normalised
# and the real scales, and the ways to read it, plot it and search inside it.

# `unit` is what reduce_bounds_unit() returns; `space` the task's dcf_space,
# which gives the real values; `task` the task or tasks analysed.
new_dcf_bounds <- function(unit, space, task, call = rlang::caller_env()) {
  check_space(space, call = call)
  params <- unit$table$parameter
  if (!identical(sort(params), sort(space_names(space)))) {
    dcf_abort(c("The bounds and the space must have the same parameters.",
                x = "Bounds: {.field {params}}; space: {.field {space_names(space)}}."),
              class = "names", call = call)
  }
  space <- new_space(Map(c, space$lower[params], space$upper[params]), call = call)
  to_real <- function(box) {
    list(lower = space_to_real(space, box$lower), upper = space_to_real(space, box$upper))
  }
  structure(
    list(
      task = task,
      space = space,
      parameters = unit$table,
      old = unit$old,
      new = unit$new,
      old_real = to_real(unit$old),
      new_real = to_real(unit$new),
      kept = unit$kept,
      counts = unit$counts,
      settings = unit$settings
    ),
    class = "dcf_bounds"
  )
}

# The normalised sub-box of the task's space the optimiser searches under the
# `ml` strategy: the `bounds` of memory_run_start()'s `info`.
bounds_to_box <- function(bounds) {
  list(lower = bounds$new$lower, upper = bounds$new$upper)
}

#' Reduced bounds as a data frame
#'
#' @param x A `dcf_bounds`, from [dcf_reduce_bounds()].
#' @param ... Not used.
#' @returns A data frame with one row per parameter: `parameter`, `decision`
#'   (`keep`, `raise_lower`, `reduce_upper`, `both`, `degenerate`, `too_few`
#'   or `no_contrast`), the old and new bounds on the real scale (`old_lower`,
#'   `old_upper`, `new_lower`, `new_upper`) and on the task's normalised scale
#'   (the same with a `_unit` suffix), the uniformity test's statistic `H`,
#'   window `m` and p-value `p_dm`, the Wilcoxon test's p-value `p_w` (`NA`
#'   when it was not run or is undefined), the `median` of the kept values on
#'   the normalised scale, `n` the number of evaluations kept and a `note` (the
#'   Wilcoxon test's caveats).
#' @family bounds reduction
#' @export
as.data.frame.dcf_bounds <- function(x, ...) {
  t <- x$parameters
  p <- t$parameter
  data.frame(
    parameter = p,
    decision = t$decision,
    old_lower = unname(x$old_real$lower[p]),
    old_upper = unname(x$old_real$upper[p]),
    new_lower = unname(x$new_real$lower[p]),
    new_upper = unname(x$new_real$upper[p]),
    old_lower_unit = t$old_lower,
    old_upper_unit = t$old_upper,
    new_lower_unit = t$new_lower,
    new_upper_unit = t$new_upper,
    H = t$statistic,
    m = t$m,
    p_dm = t$p_dm,
    p_w = t$p_w,
    median = t$median,
    n = unname(x$counts[["kept"]]),
    note = t$note,
    stringsAsFactors = FALSE
  )
}

#' @export
print.dcf_bounds <- function(x, ...) {
  n <- x$counts
  cat_text(
    "{.cls dcf_bounds} for {shown_name(x$task)}: the best {n[['kept']]} of {n[['analysed']]} ",
    "evaluation{?s} analysed ({bounds_share_text(n, x$settings$top)})."
  )
  dropped <- n[c("final", "missing", "outside")]
  if (any(dropped > 0)) {
    cat_text("Left out: {dropped[['final']]} final, {dropped[['missing']]} without score, ",
            "{dropped[['outside']]} outside the old bounds.")
  }
  df <- as.data.frame(x)
  show <- data.frame(
    parameter = df$parameter,
    decision = df$decision,
    p_dm = format_p(df$p_dm),
    p_w = format_p(df$p_w),
    median = ifelse(is.na(df$median), "", format(round(df$median, 2), nsmall = 2)),
    old = format_interval(df$old_lower, df$old_upper),
    new = format_interval(df$new_lower, df$new_upper)
  )
  print(show, row.names = FALSE, right = FALSE)
  s <- x$settings
  cat_text(
    "alpha_dm {s$alpha_dm}, alpha_w {s$alpha_w}, quantiles {s$probs[[1]]}/{s$probs[[2]]}, ",
    "nrepl {s$nrepl}, seed {if (is.null(s$seed)) 'none' else s$seed}."
  )
  invisible(x)
}

# The share kept, as the header says it: ties with the last of the top share are kept whole
# (top_rows()), so the share actually kept can exceed `top`, up to every evaluation.
bounds_share_text <- function(counts, top) {
  kept <- counts[["kept"]]
  analysed <- counts[["analysed"]]
  if (kept <= top_count(analysed, top)) return(sprintf("top %s %%", format(100 * top)))
  sprintf("%s %% kept: the top %s %% and every evaluation tied with its last",
          format(round(100 * kept / analysed)), format(100 * top))
}

format_p <- function(p) ifelse(is.na(p), "", formatC(p, digits = 2, format = "g"))

format_interval <- function(lower, upper) {
  paste0("[", signif(lower, 3), ", ", signif(upper, 3), "]")
}

#' Plot the kept values and the reduced bounds
#'
#' The paper's Fig. 4: for each parameter, a histogram of the normalised
#' values of the best evaluations, with the new bounds as red lines (the old
#' ones are dashed grey when they are not \[0, 1\]).
#'
#' @param x A `dcf_bounds`, from [dcf_reduce_bounds()].
#' @param bins Number of histogram bins over \[0, 1\].
#' @param ... Not used.
#' @returns A ggplot object.
#' @family bounds reduction
#' @importFrom rlang .data
#' @export
plot.dcf_bounds <- function(x, bins = 10, ...) {
  check_count(bins, min = 1)
  p <- x$parameters$parameter
  label <- stats::setNames(paste0(p, " (", x$parameters$decision, ")"), p)
  values <- data.frame(
    parameter = factor(rep(p, each = nrow(x$kept)), levels = p),
    value = unlist(x$kept[p], use.names = FALSE)
  )
  lines <- data.frame(
    parameter = factor(rep(p, 2), levels = p),
    bound = c(x$new$lower[p], x$new$upper[p]),
    old = c(x$old$lower[p], x$old$upper[p])
  )
  old <- lines[lines$old > 0 & lines$old < 1, , drop = FALSE]
  ggplot2::ggplot(values, ggplot2::aes(x = .data$value)) +
    ggplot2::geom_histogram(breaks = seq(0, 1, length.out = bins + 1),
                            fill = "grey70", colour = "grey30") +
    ggplot2::geom_vline(data = old, ggplot2::aes(xintercept = .data$old),
                        colour = "grey40", linetype = "dashed") +
    ggplot2::geom_vline(data = lines, ggplot2::aes(xintercept = .data$bound),
                        colour = "red", linewidth = 0.8) +
    ggplot2::facet_wrap(ggplot2::vars(.data$parameter),
                        labeller = ggplot2::as_labeller(label)) +
    ggplot2::scale_x_continuous(limits = c(0, 1), breaks = c(0, 0.5, 1)) +
    # Evaluations are counted: no tick at half of one.
    ggplot2::scale_y_continuous(breaks = whole_breaks) +
    ggplot2::labs(x = "normalised value", y = "evaluations",
                  title = paste0("Reduced bounds of ", paste(x$task, collapse = ", ")),
                  subtitle = paste0("best ", x$counts[["kept"]], " of ",
                                    x$counts[["analysed"]], " evaluations")) +
    ggplot2::theme_minimal()
}
