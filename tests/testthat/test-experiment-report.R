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

test_that("the report's opening counts right and shows outside text as text", {
  ex <- report_experiment()
  ex$pairs <- data.frame(target = "o1")
  ex$runs_per_condition <- 1
  ex$conditions <- "tl"
  ex$budget <- dcf_budget(init = 10, infill = 2, final = 1)
  opening <- report_opening(ex)
  expect_match(opening, "1 target, condition tl, 1 run each", fixed = TRUE)
  expect_match(opening, "(evaluations per run: 10 initial, 2 infill, 1 final)", fixed = TRUE)
  expect_match(report_opening(report_experiment()), "3 targets, conditions raw, tl, 3 runs each",
               fixed = TRUE)
  # A name or a memory holding markup is text: no tag, no file for pandoc to inline.
  expect_identical(report_text("<binpick protocol>"), "&#60;binpick protocol&#62;")
  expect_identical(report_text("*a_b* [x](y) $z$"),
                   "&#42;a&#95;b&#42; &#91;x&#93;&#40;y&#41; &#36;z&#36;")
  expect_identical(report_text("cell\n2"), "cell&#92;n2")
  ex$name <- "<script>alert(1)</script>"
  ex$memory <- "<connection>"
  md <- knit_report(ex)
  expect_false(any(grepl("<script>", md, fixed = TRUE)))
  expect_false(any(grepl("<connection>", md, fixed = TRUE)))
})

test_that("dcf_report() shows an experiment's name and memory as text in the HTML", {
  skip_if_not(rmarkdown::pandoc_available())
  withr::local_options(dcf.verbose = FALSE)
  ex <- report_experiment()
  ex$name <- "<script>alert(document.cookie)</script>"
  ex$memory <- "<binpick protocol>"
  out <- withr::local_tempfile(fileext = ".html")
  dcf_report(ex, out)
  html <- paste(readLines(out, warn = FALSE), collapse = " ")
  expect_false(grepl("<script>alert", html, fixed = TRUE))
  expect_true(grepl("<strong>&lt;script&gt;alert(document.cookie)&lt;/script&gt;</strong>", html,
                    fixed = TRUE))
  expect_true(grepl("memory &lt;binpick protocol&gt;.", html, fixed = TRUE))
  # A file named in markup is not inlined into the "self-contained" report.
  secret <- withr::local_tempfile(lines = "SECRET-4242")
  ex$name <- sprintf("<img src=\"%s\">", secret)
  dcf_report(ex, out)
  html <- paste(readLines(out, warn = FALSE), collapse = " ")
  expect_false(grepl("SECRET%2D4242|U0VDUkVU", html))
  expect_false(grepl("<img src=\"data:text/plain", html, fixed = TRUE))
})

test_that("a report pandoc fails to render is a classed error", {
  skip_if_not(rmarkdown::pandoc_available())
  withr::local_options(dcf.verbose = FALSE)
  # An image pandoc can't find fails its self-contained HTML.
  broken <- withr::local_tempfile(fileext = ".Rmd",
                                  lines = c("---", "title: broken", "---", "![a](missing.png)"))
  local_package_binding("report_template", function() broken)
  out <- withr::local_tempfile(fileext = ".html")
  err <- expect_error(dcf_report(report_experiment(), out), "could not be rendered",
                      class = "dcf_error_report")
  expect_match(conditionMessage(err$parent), "pandoc")
  expect_false(file.exists(out))
})

test_that("a report that can't be written is refused before anything is rendered", {
  skip_if_not(rmarkdown::pandoc_available())
  file <- withr::local_tempfile()
  writeLines("a file, not a folder", file)
  started <- FALSE
  local_package_binding("report_envir", function(...) {
    started <<- TRUE
    new.env()
  })
  expect_error(dcf_report(paper_protocol, file.path(file, "report.html")),
               "can't be written|does not exist", class = "dcf_error_argument")
  expect_false(started)
})
