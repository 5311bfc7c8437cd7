# dcf_report() and its template: knitted to markdown where pandoc is absent, rendered to
# HTML where it is there.

# Two objects on a small scale (a negated cost), with the control, a run that failed and the
# protocol's seed; one reference's bounds, whose p-values are small.
report_experiment <- function() {
  set.seed(1)
  unit <- function(obj, cond, pairing, level) {
    data.frame(stage = "target", target = obj, reference = paste0(obj, "_", pairing),
               condition = cond, rep = 1:3, pairing = pairing,
               final_mean = -1e-6 * (level + stats::runif(3, 0, 0.05)), regret = NA,
               status = "finished", run_id = NA_integer_)
  }
  runs <- do.call(rbind, lapply(c("o1", "o2", "o3"), function(obj) rbind(
    unit(obj, "raw", "right", 1.10), unit(obj, "tl", "right", 1.02),
    unit(obj, "tl", "mismatched", 1.20)
  )))
  runs$run_id <- seq_len(nrow(runs))
  failed <- runs$target == "o2" & runs$condition == "tl" & runs$pairing == "right" &
    runs$rep == 3
  runs$final_mean[failed] <- NA
  runs$status[failed] <- "failed"
  structure(list(name = "tiny", pairs = data.frame(target = c("o1", "o2", "o3")),
                 conditions = c("raw", "tl"), runs_per_condition = 3,
                 budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 20190521,
                 memory = "sqlite://tiny.sqlite", runs = runs, convergence = data.frame(),
                 bounds = paper_protocol$bounds[1]),
            class = "dcf_experiment")
}

knit_report <- function(experiment) {
  skip_if_not_installed("knitr")
  dir <- withr::local_tempdir(.local_envir = parent.frame())
  envir <- report_envir()
  envir$params <- list(experiment = experiment)
  md <- file.path(dir, "report.md")
  withr::with_dir(dir, knitr::knit(report_template(), output = md, envir = envir,
                                   quiet = TRUE))
  readLines(md, warn = FALSE)
}

test_that("the report has the control, the runs left out and scores as print() gives them", {
  ex <- report_experiment()
  cmp <- dcf_compare(ex)
  md <- knit_report(ex)
  # Whole lines or fixed strings: a failure names what is missing, not the whole report.
  has <- function(x) any(grepl(x, md, fixed = TRUE))
  expect_true(has("seed 20190521;"))
  # Scores of a millionth keep their digits, as print(cmp) shows them.
  num <- table_formatter(cmp$table)
  expect_false(has("-0.0 \u00b1"))
  expect_true(has(sprintf("%s \u00b1 %s", num(cmp$table$mean[2]), num(cmp$table$sd[2], 1L))))
  # Raw learns from no reference.
  expect_true(any(grepl("^\\| *o1 *\\| *- *\\| *Raw *\\|", md)))
  expect_true("## Runs left out" %in% md)
  expect_true(any(grepl("^\\| *o2 *\\| *TL *\\| *3 *\\|.*failed", md)))
  expect_true("## Negative-transfer control: mismatched references" %in% md)
  expect_true(has("o1_mismatched"))
  expect_true(has("TL < RAW"))
  # p-values of the bounds keep their digits: 8.1e-07, not 0.000.
  expect_true(has("8.1e-07"))
  expect_false(has("| 0.000 |"))
})

test_that("a report without paired tests says so in words", {
  ex <- report_experiment()
  ex$runs <- ex$runs[ex$runs$condition == "tl", ]
  ex$conditions <- "tl"
  md <- knit_report(ex)
  said <- grep("No paired tests", md, value = TRUE)
  expect_length(said, 2L)
  expect_false(any(startsWith(said, "#")))
  expect_true(any(grepl("needs Raw runs", md)))
})

test_that("dcf_report() writes an HTML report with the control", {
  skip_if_not(rmarkdown::pandoc_available())
  withr::local_options(dcf.verbose = FALSE)
  out <- withr::local_tempfile(fileext = ".html")
  expect_identical(dcf_report(report_experiment(), out), normalizePath(out))
  # pandoc wraps the lines of a paragraph anew.
  html <- gsub("\\s+", " ", paste(readLines(out, warn = FALSE), collapse = " "))
  has <- function(x) grepl(x, html, fixed = TRUE)
  expect_true(has("seed 20190521;"))
  expect_true(has("Negative-transfer control"))
  expect_true(has("Runs left out"))
  expect_false(has("-0.0 \u00b1"))
})
