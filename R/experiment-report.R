# A report of an experiment for people who were not at the terminal: the
# comparison table, the tests and the figures in one HTML (or PDF) file.

#' Write a report of an experiment
#'
#' Renders the comparison of [dcf_compare()] (the paper's Table II, its
#' paired tests) and the figures (Figs. 4, 7, 8, 9 and convergence curves)
#' into one self-contained file.
#'
#' @param experiment A [dcf_experiment()] result.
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
  # What the report's template compares, checked before pandoc and knitr are started.
  dcf_compare(experiment)
  template <- system.file("templates", "report.Rmd", package = "dcf", mustWork = TRUE)
  workdir <- withr::local_tempdir()
  file.copy(template, file.path(workdir, "report.Rmd"))
  out_format <- if (format == "pdf") rmarkdown::pdf_document() else rmarkdown::html_document()
  rendered <- rmarkdown::render(file.path(workdir, "report.Rmd"), output_format = out_format,
                                params = list(experiment = experiment), quiet = TRUE,
                                envir = new.env(parent = globalenv()))
  dir.create(dirname(normalizePath(output, mustWork = FALSE)), showWarnings = FALSE,
             recursive = TRUE)
  file.copy(rendered, output, overwrite = TRUE)
  invisible(normalizePath(output))
}
