test_that("the command line optimises and records a run", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite:///", path)
  out <- utils::capture.output(suppressMessages(
    status <- dcf_cli(c("optimize", "--objective", "toy", "--task", "toy cli", "--seed", "3",
                        "--init", "10", "--infill", "1", "--final", "1", "--memory", url))
  ))
  expect_match(paste(out, collapse = "\n"), "final")
  expect_equal(status, 0L)
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_equal(runs$task, "toy cli")
  expect_equal(runs$status, "finished")
  expect_equal(runs$seed, 3L)
  expect_equal(nrow(dcf_iterations(memory)), 12L)
})

test_that("an objective can come from an R file", {
  file <- withr::local_tempfile(fileext = ".R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(-1, 1))",
               "objective <- function(x) -sum((x - c(0.3, 0.2))^2)"), file)
  path <- withr::local_tempfile(fileext = ".sqlite")
  utils::capture.output(status <- suppressMessages(dcf_cli(c(
    "optimize", "--objective", file, "--init", "4", "--infill", "1", "--final", "1",
    "--memory", paste0("sqlite:///", path)
  ))))
  expect_equal(status, 0L)
  memory <- local_memory(paste0("sqlite:///", path))
  it <- dcf_iterations(memory)
  expect_true(all(c("a", "b", "a_unit", "b_unit") %in% names(it)))
  expect_equal(dcf_runs(memory)$task, tools::file_path_sans_ext(basename(file)))
})

test_that("bad input exits 2 with a one-line reason, before any evaluation", {
  expect_message(status <- dcf_cli(c("optimize", "--objective", "nowhere.R")),
                 "^dcf: error: .*does not exist")
  expect_equal(status, 2L)
  expect_message(status <- dcf_cli(c("launch")), "Unknown command")
  expect_equal(status, 2L)
  expect_message(status <- dcf_cli(c("optimize", "--strategy", "magic", "--memory",
                                     "sqlite::memory:")), "strategy")
  expect_equal(status, 2L)
  expect_message(status <- dcf_cli(c("optimize", "--memory", "mysql://x")), "dcf: error")
  expect_equal(status, 2L)
})

test_that("help lists the commands", {
  out <- utils::capture.output(status <- dcf_cli("--help"))
  expect_equal(status, 0L)
  expect_match(paste(out, collapse = "\n"), "optimize")
})

test_that("experiment, reduce-bounds, compare and report work from the shell", {
  skip_if_not(rmarkdown::pandoc_available())
  withr::local_options(dcf.verbose = FALSE)
  dir <- withr::local_tempdir()
  url <- paste0("sqlite:///", file.path(dir, "m.sqlite"))
  rds <- file.path(dir, "ex.rds")
  utils::capture.output(suppressMessages({
    s1 <- dcf_cli(c("experiment", "--targets", "hammer_slim", "--conditions", "raw,tl",
                    "--runs", "1", "--reference-runs", "2", "--init", "10", "--infill", "1",
                    "--final", "1", "--name", "cli", "--memory", url, "--out", rds))
    s2 <- dcf_cli(c("reduce-bounds", "--task", "cli:hammer_claw", "--seed", "1",
                    "--memory", url))
    s3 <- dcf_cli(c("compare", "--experiment", rds))
    s4 <- dcf_cli(c("report", "--experiment", rds, "--output", file.path(dir, "r.html")))
  }))
  expect_equal(c(s1, s2, s3, s4), c(0L, 0L, 0L, 0L))
  ex <- readRDS(rds)
  expect_s3_class(ex, "dcf_experiment")
  expect_equal(nrow(ex$runs), 4L)
  html <- readLines(file.path(dir, "r.html"), warn = FALSE)
  expect_true(any(grepl("Paired Wilcoxon", html)))
  expect_true(any(grepl("<img", html)))
  expect_message(status <- dcf_cli(c("compare", "--experiment", file.path(dir, "none.rds"))),
                 "dcf: error")
  expect_equal(status, 2L)
  expect_message(status <- dcf_cli(c("experiment", "--targets", "teapot", "--memory", url)),
                 "Unknown target")
  expect_equal(status, 2L)
})

test_that("help says how to keep the memory's password out of the command line", {
  usage <- paste(utils::capture.output(status <- dcf_cli("--help")), collapse = " ")
  expect_identical(status, 0L)
  parser <- optparse::OptionParser(option_list = list(cli_memory_option()))
  option <- paste(utils::capture.output(optparse::print_help(parser)), collapse = " ")
  for (out in list(usage, option)) {
    out <- gsub("\\s+", " ", out)
    expect_match(out, "DCF_MEMORY_URL")
    expect_match(out, "pgpass")
    expect_match(out, "service")
  }
  # A password given anyway is used, with a warning.
  expect_warning(tryCatch(cli_memory("postgresql://u:pw@127.0.0.1:1/db"),
                          dcf_error_memory_connect = function(e) NULL),
                 class = "dcf_warning_password")
})

test_that("resume continues a run on its recorded objective and refuses another one", {
  withr::local_options(dcf.verbose = FALSE)
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "m.sqlite"))
  file <- file.path(dir, "objective.R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(-1, 1))",
               "objective <- function(x) -sum((x - c(0.3, 0.2))^2)"), file)
  memory <- local_memory(url)
  interrupt_run <- function(run_id) {
    DBI::dbExecute(memory$con, "UPDATE runs SET status = 'interrupted' WHERE run_id = $1",
                   params = list(run_id))
    DBI::dbExecute(memory$con, "DELETE FROM evaluations WHERE run_id = $1 AND iteration > 3",
                   params = list(run_id))
    DBI::dbExecute(memory$con, "DELETE FROM results WHERE run_id = $1", params = list(run_id))
  }
  quiet <- function(args) {
    utils::capture.output(status <- suppressMessages(dcf_cli(args)))
    status
  }
  expect_identical(quiet(c("optimize", "--objective", file, "--init", "4", "--infill", "1",
                           "--final", "1", "--seed", "1", "--memory", url)), 0L)
  id <- memory_run_info(memory, 1)$objective
  expect_match(id, paste0("^file:", normalizePath(file), "#sha256:[0-9a-f]{64}$"))
  interrupt_run(1)
  # The toy objective is not the run's: refused, exit 2, nothing evaluated.
  expect_message(status <- dcf_cli(c("resume", "--run", "1", "--objective", "toy",
                                     "--memory", url)), "another objective")
  expect_identical(status, 2L)
  expect_identical(nrow(dcf_iterations(memory)), 3L)
  # Without --objective, the recorded file is used.
  expect_identical(quiet(c("resume", "--run", "1", "--memory", url)), 0L)
  expect_identical(dcf_runs(memory)$status, "finished")
  expect_identical(nrow(dcf_iterations(memory)), 6L)
  # A file that changed since is another objective, unless --force.
  interrupt_run(1)
  cat("# edited\n", file = file, append = TRUE)
  expect_message(status <- dcf_cli(c("resume", "--run", "1", "--memory", url)),
                 "another objective")
  expect_identical(status, 2L)
  expect_identical(quiet(c("resume", "--run", "1", "--memory", url, "--force")), 0L)
  expect_identical(dcf_runs(memory)$status, "finished")
})
