# A report of an experiment for people who were not at the terminal: the
# comparison table, the tests and the figures in one HTML (or PDF) file.

#' Write a report of an experiment
#'
#' Renders the comparison of [dcf_compare()] (the paper's Table II, its
#' paired tests), its negative-transfer control when the experiment has
#' mismatched references, the target runs left out for want of a final
#' performance, and the figures (Figs. 4, 7, 8, 9, convergence curves and the
#' control's gains) into one self-contained file. Scores and p-values are
#' formatted as `print()` formats them, so that a score on a small scale (a
#' cost of a millionth) keeps its digits.
#'
#' @param experiment A [dcf_experiment()] result, or several combined with
#'   [c()][c.dcf_experiment].
#' @param output The file to write: `.html`, or `.pdf` when a LaTeX
#'   installation is available.
#' @returns The path of the written file, invisibly.
#' @family experiment
#' @export
#' @examplesIf rmarkdown::pandoc_available()
#' \donttest{
#' dcf_report(paper_protocol, tempfile(fileext = ".html"))
#' }
dcf_report <- function(experiment, output = "report.html") {
  if (!inherits(experiment, "dcf_experiment")) {
    dcf_abort("{.arg experiment} must be a {.fn dcf_experiment} result.", class = "argument")
  }
  check_string(output)
  format <- tolower(tools::file_ext(output))
  if (!format %in% c("html", "pdf")) {
    dcf_abort("{.arg output} must end in {.val .html} or {.val .pdf}.", class = "argument")
  }
  for (pkg in c("rmarkdown", "knitr")) {
    if (!requireNamespace(pkg, quietly = TRUE)) {
      dcf_abort("Writing a report needs the package {.pkg {pkg}}.", class = "argument")
    }
  }
  if (!rmarkdown::pandoc_available()) {
    dcf_abort("Writing a report needs pandoc ({.code apt-get install pandoc}).", class = "argument")
  }
  if (format == "pdf" && !nzchar(Sys.which("pdflatex"))) {
    dcf_abort(c("A PDF report needs LaTeX, which this machine lacks.",
                i = "Write an HTML report, or install {.code texlive-latex-base}."),
              class = "argument")
  }
  # The report's folder is made if need be; what can't take the file is said before pandoc
  # runs, not after (the report was rendered, then silently not written).
  dir.create(dirname(normalizePath(output, mustWork = FALSE)), showWarnings = FALSE,
             recursive = TRUE)
  check_writable_file(output)
  # What the report's template compares, checked before pandoc and knitr are started.
  dcf_compare(experiment)
  workdir <- withr::local_tempdir()
  file.copy(report_template(), file.path(workdir, "report.Rmd"))
  out_format <- if (format == "pdf") rmarkdown::pdf_document() else rmarkdown::html_document()
  rendered <- tryCatch(
    rmarkdown::render(file.path(workdir, "report.Rmd"), output_format = out_format,
                      params = list(experiment = experiment), quiet = TRUE,
                      envir = report_envir()),
    error = function(e) {
      dcf_abort(c("The report could not be rendered to {.file {output}}.",
                  i = "The reason is below; {.fn rmarkdown::pandoc_version} names the pandoc."),
                class = "report", parent = e)
    }
  )
  if (!file.copy(rendered, output, overwrite = TRUE)) {
    dcf_abort("The report was rendered but could not be written to {.file {output}}.",
              class = "report")
  }
  invisible(normalizePath(output))
}

# Text from outside the report (an experiment's name, its memory, a reference's name) as
# literal markdown: written as print() shows a name (a newline as "\n"), then every ASCII
# punctuation mark as its numeric character reference ("<" as "&#60;"), which pandoc reads
# as that character and nothing else, in HTML and LaTeX alike (a backslash escape would
# make "\(" math). A name like "<script>" or "<img src=/a/file>" is then text, not markup
# (nor a local file that pandoc's self-contained mode would inline), and "<binpick
# protocol>" is shown, not dropped as an unknown tag.
report_text <- function(x) {
  vapply(shown_name(x, quote = ""), function(text) {
    chars <- strsplit(text, "", fixed = TRUE)[[1]]
    markup <- chars %in% report_punctuation
    chars[markup] <- sprintf("&#%d;", vapply(chars[markup], utf8ToInt, integer(1)))
    paste(chars, collapse = "")
  }, character(1), USE.NAMES = FALSE)
}

report_punctuation <- strsplit("!\"#$%&'()*+,-./:;<=>?@[\\]^_`{|}~", "", fixed = TRUE)[[1]]

# The report's opening paragraph: what was run, in words that count right ("1 target",
# "1 run each").
report_opening <- function(ex) {
  n_targets <- length(unique(ex$pairs$target))
  runs <- ex$runs_per_condition
  seed <- if (is.null(ex$seed)) "none" else format(ex$seed, scientific = FALSE)
  paste0(
    "Experiment **", report_text(ex$name), "**: ",
    cli::pluralize("{n_targets} target{?s}, {cli::qty(length(ex$conditions))}condition{?s} "),
    paste(ex$conditions, collapse = ", "), ", ", cli::pluralize("{runs} run{?s} each "),
    "(evaluations per run: ", ex$budget$init, " initial, ", ex$budget$infill, " infill, ",
    ex$budget$final, " final), seed ", seed, "; memory ", report_text(ex$memory), "."
  )
}

report_template <- function() {
  system.file("templates", "report.Rmd", package = "dcf", mustWork = TRUE)
}

# The template runs in a child of dcf's namespace, so that its tables are formatted by the
# helpers print() uses and read as the console does.
report_envir <- function() new.env(parent = asNamespace("dcf"))

# Table II of one block as the report shows it: a column each for the object, its reference
# ("-" for Raw, which learns from none) and the condition; scores with the block's decimals.
report_table <- function(block) {
  t <- block$table
  num <- table_formatter(t)
  shown <- data.frame(
    object = t$object, reference = ifelse(is.na(t$reference), "-", t$reference),
    condition = unname(condition_labels[t$condition]), runs = t$runs,
    "mean \u00b1 sd" = sprintf("%s \u00b1 %s", num(t$mean), num(t$sd, 1L)),
    median = num(t$median), worst = num(t$worst), best = num(t$best),
    check.names = FALSE
  )
  if (!all(is.na(t$regret))) shown$regret <- num(t$regret)
  shown
}

report_overall <- function(block) {
  shown <- comparison_shown_overall(block$overall, table_formatter(block$table))
  shown$condition <- unname(condition_labels[shown$condition])
  if (all(is.na(block$overall$mean_regret))) shown$mean_regret <- NULL
  shown
}

report_tests <- function(block) comparison_shown_tests(block$tests, table_formatter(block$table))

# Why a block has no tests, in words: each test pairs two conditions run on the same objects.
report_no_tests <- function(block, control) {
  run <- paste(unname(condition_labels[block$overall$condition]), collapse = ", ")
  if (control) {
    return(paste0("No paired tests: the control tests each strategy against Raw, which has ",
                  "no runs here (conditions: ", run, "). Compare it with the protocol's Raw ",
                  "runs, for example `c(paper_protocol, negative_transfer)`."))
  }
  paste0("No paired tests: they need two of the paper's conditions run on the same objects ",
         "(conditions: ", run, ").")
}

report_left_out <- function(left_out) {
  data.frame(object = left_out$target, condition = unname(condition_labels[left_out$condition]),
             rep = left_out$rep, run = left_out$run_id %||% NA, status = left_out$status %||% NA)
}

# The reduced bounds as print() shows them: p-values with their significant digits (8.1e-07,
# where digits = 3 wrote 0.000), intervals on the real scale.
report_bounds <- function(bounds) {
  df <- as.data.frame(bounds)
  data.frame(parameter = df$parameter, decision = df$decision,
             old = format_interval(df$old_lower, df$old_upper),
             new = format_interval(df$new_lower, df$new_upper),
             p_dm = format_p(df$p_dm), p_w = format_p(df$p_w),
             median = ifelse(is.na(df$median), "", format(round(df$median, 2), nsmall = 2)))
}

# Numbers to the right, words to the left, as in the console.
report_kable <- function(df) {
  words <- c("object", "reference", "condition", "comparison", "statistic", "parameter",
             "decision", "status")
  knitr::kable(df, row.names = FALSE, align = ifelse(names(df) %in% words, "l", "r"))
}
