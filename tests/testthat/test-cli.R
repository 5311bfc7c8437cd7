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
  # `--objective` names the objective, never the object the task is about (no --object).
  expect_true(is.na(runs$object))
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

test_that("an objective file's dcf_objective() brings its space and its id, as in R", {
  cell <- local_objective_file(
    'objective <- dcf_objective(function(x) -(x[["u"]] - 0.5)^2, dcf_space(u = c(0, 1)), id = "bowl")')
  out <- cli_said(c("optimize", "--objective", cell$file, "--init", "3", "--infill", "1",
                    "--final", "1", "--seed", "1", "--memory", cell$url))
  expect_identical(out$status, 0L)
  memory <- local_memory(cell$url)
  expect_identical(dcf_runs(memory)$task, "bowl")
  expect_identical(space_names(memory_task_get(memory, "bowl")$space), "u")
  # A space the file defines beside it is the one searched, as dcf_optimize(space =) would.
  cell <- local_objective_file(c(
    'space <- dcf_space(u = c(0.4, 0.6))',
    'objective <- dcf_objective(function(x) -(x[["u"]] - 0.5)^2, dcf_space(u = c(0, 1)))'))
  out <- cli_said(c("optimize", "--objective", cell$file, "--init", "3", "--infill", "0",
                    "--final", "1", "--memory", cell$url))
  expect_identical(out$status, 0L)
  memory <- local_memory(cell$url)
  u <- dcf_iterations(memory)$u
  expect_true(all(u >= 0.4 & u <= 0.6))
  expect_identical(dcf_runs(memory)$task, "objective")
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

test_that("dcf_cli() called from R with arguments that are no strings is an R error", {
  # A shell gives no missing value: one from R is the caller's slip too.
  for (args in list(NULL, 1, TRUE, list("status"), factor("status"), c("status", NA))) {
    expect_error(dcf_cli(args), "`args` must be a character vector", class = "dcf_error_argument")
  }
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
  # A password from DCF_MEMORY_URL, as the warning advises, is no one's to see.
  withr::local_envvar(DCF_MEMORY_URL = "postgresql://u:pw@127.0.0.1:1/db")
  expect_no_warning(tryCatch(cli_existing_memory(NULL),
                             dcf_error_memory_connect = function(e) NULL))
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
  # The edit's code would run if the file were read before it is refused.
  marker <- file.path(dir, "ran")
  cat(sprintf("file.create('%s')\n", marker), file = file, append = TRUE)
  expect_message(status <- dcf_cli(c("resume", "--run", "1", "--memory", url)),
                 "another objective.*objective.R\" changed since the run recorded it.*`--force` to mix")
  expect_identical(status, 2L)
  expect_false(file.exists(marker))
  expect_identical(quiet(c("resume", "--run", "1", "--memory", url, "--force")), 0L)
  expect_identical(dcf_runs(memory)$status, "finished")
})

test_that("ask prints the next point as JSON or shell lines, tell and status record it", {
  withr::local_options(dcf.verbose = FALSE)
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  space <- withr::local_tempfile(fileext = ".R")
  writeLines("space <- dcf::dcf_space(a = c(0, 1), b = c(0, 10), c = c(-1, 1))", space)
  ask <- c("ask", "--task", "cell", "--space", space, "--seed", "4", "--init", "4",
           "--infill", "1", "--final", "1", "--transfer", "0", "--memory", url)
  json <- utils::capture.output(status <- dcf_cli(ask))
  expect_equal(status, 0L)
  p <- jsonlite::fromJSON(json)
  expect_equal(p[c("run_id", "iteration", "phase")], list(run_id = 1L, iteration = 1L,
                                                           phase = "init"))
  expect_named(p$parameters, c("a", "b", "c"))
  env <- utils::capture.output(dcf_cli(c(ask, "--format", "env")))
  expect_equal(env[1:3], c("run_id=1", "iteration=1", "phase=init"))
  # Numbers are written so that they read back exactly.
  memory <- local_memory(url)
  stored <- dcf:::memory_proposal_pending(memory, 1)$real
  expect_identical(as.numeric(sub("^.=", "", env[4:6])), unname(stored))
  expect_identical(unlist(p$parameters), stored)

  details <- withr::local_tempfile(fileext = ".json")
  writeLines('{"trials": [1, 0, 1], "operator": "ada"}', details)
  out <- utils::capture.output(status <- dcf_cli(c("tell", "--run", "1", "--iteration", "1",
                                                   "--score", "66.7", "--details", details,
                                                   "--memory", url)))
  expect_equal(status, 0L)
  expect_match(out[1], "run 1 of \"cell\"")
  ev <- dcf:::memory_run_evaluations(memory, 1)
  expect_equal(ev$raw, 66.7)
  expect_equal(ev$details[[1]]$objective, list(trials = c(1L, 0L, 1L), operator = "ada"))
  utils::capture.output(dcf_cli(ask))
  out <- utils::capture.output(dcf_cli(c("status", "--run", "1", "--memory", url)))
  expect_match(paste(out, collapse = "\n"), "1 of 6 evaluations.*pending: iteration 2")
  expect_message(status <- dcf_cli(c("tell", "--run", "1", "--iteration", "1", "--score", "1",
                                     "--memory", url)), "already told")
  # Told already: the score is in, a controller that retried goes on.
  expect_equal(status, 4L)
  expect_message(status <- dcf_cli(c("tell", "--run", "1", "--iteration", "2", "--score", "5",
                                     "--score", "6", "--memory", url)), "more than once")
  expect_equal(status, 2L)
  # A unique prefix is the option: given beside the option, it is given twice.
  expect_message(status <- dcf_cli(c("tell", "--run", "1", "--iteration", "2", "--score", "5",
                                     "--sc", "6", "--memory", url)), "--score.*more than once")
  expect_equal(status, 2L)
  expect_identical(nrow(dcf_iterations(memory)), 1L)
  utils::capture.output(dcf_cli(c("tell", "--run", "1", "--iteration", "2", "--abandon",
                                  "cell door open", "--memory", url)))
  expect_equal(dcf_iterations(memory)$error[2], "cell door open")
  # The point the cell ran, when its controller rounded one: --executed, checked as
  # dcf_tell() checks it.
  p <- jsonlite::fromJSON(utils::capture.output(dcf_cli(ask)))
  ran <- replace(unlist(p$parameters), "b", round(p$parameters$b))
  tell <- c("tell", "--run", "1", "--iteration", "3", "--score", "7", "--memory", url)
  for (bad in c("b=11", "b", "b=0x1", "b=1,,c=0")) {
    expect_message(status <- dcf_cli(c(tell, "--executed", bad)), "executed")
    expect_equal(status, 2L)
  }
  expect_message(status <- dcf_cli(c(tell[1:5], "--abandon", "x", "--executed", "b=1",
                                     "--memory", url)), "go with a")
  expect_equal(status, 2L)
  executed <- paste0(names(ran), "=", sprintf("%.17g", ran), collapse = ",")
  utils::capture.output(status <- dcf_cli(c(tell, "--executed", executed)))
  expect_equal(status, 0L)
  ev <- dcf_iterations(memory, details = TRUE)
  expect_equal(unlist(ev[3, c("a", "b", "c")]), ran)
  expect_equal(unlist(ev$details[[3]]$asked), unlist(p$parameters))
})

test_that("status says when a running run's owner is gone, and how to resume it", {
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  memory <- local_memory(url)
  run <- memory_run_start(memory, test_run_info(task = "killed"))
  memory_record_evaluation(memory, run, test_evaluation(1))
  status_lines <- function() {
    utils::capture.output(status <- dcf_cli(c("status", "--run", run, "--memory", url)))
  }
  expect_no_match(paste(status_lines(), collapse = "\n"), "owner")
  p <- processx::process$new("true")
  p$wait()
  DBI::dbExecute(memory$con, "UPDATE runs SET pid = $1 WHERE run_id = $2",
                 params = list(p$get_pid(), run))
  out <- paste(status_lines(), collapse = "\n")
  expect_match(out, ": running, owner gone\n")
  expect_match(out, sprintf("owner \\(pid %d on host %s\\) is gone: its process is gone",
                            p$get_pid(), memory_host()))
  expect_match(out, sprintf("`dcf resume --run %d`", run), fixed = TRUE)
})

test_that("errors name the option that was given, not the argument it was passed as", {
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  local_memory(url)
  cli_error <- function(...) {
    lines <- character()
    withCallingHandlers(status <- dcf_cli(c(...)), message = function(m) {
      lines <<- c(lines, conditionMessage(m))
      invokeRestart("muffleMessage")
    })
    expect_identical(status, 2L)
    paste(lines, collapse = "")
  }
  expect_match(cli_error("dashboard", "--port", "99999", "--memory", url),
               "^dcf: error: `--port` must be a whole number in \\[1, 65535\\], not 99999")
  expect_match(cli_error("dashboard", "--port", "0", "--memory", url), "`--port` .* not 0")
  rds <- withr::local_tempfile(fileext = ".rds")
  saveRDS(paper_protocol, rds)
  expect_match(cli_error("report", "--experiment", rds, "--output", "x.txt"),
               "^dcf: error: `--output` must end in")
  expect_match(cli_error("optimize", "--init", "0", "--memory", url), "^dcf: error: `--init` ")
  # Options that feed an argument of another name: --memory (`url`), --run (`run_id`).
  expect_match(cli_error("optimize", "--memory", "memory.sqlite"),
               "^dcf: error: `--memory` must start with")
  expect_match(cli_error("status", "--run", "0", "--memory", url),
               "^dcf: error: `--run` must be a whole number of at least 1, not 0")
})

test_that("dashboard serves an experiment's comparison given with --experiment", {
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  local_memory(url)
  rds <- withr::local_tempfile(fileext = ".rds")
  saveRDS(paper_protocol, rds)
  served <- NULL
  local_package_binding("dcf_dashboard", function(memory = NULL, experiment = NULL, ...) {
    served <<- list(memory = memory, experiment = experiment, ...)
  })
  expect_identical(dcf_cli(c("dashboard", "--experiment", rds, "--memory", url,
                             "--port", "8081")), 0L)
  expect_identical(served$experiment, paper_protocol)
  expect_identical(served$memory, url)
  expect_identical(served$port, 8081L)
  expect_identical(dcf_cli(c("dashboard", "--memory", url)), 0L)
  expect_null(served$experiment)
  # As for compare and report: a file saved by `dcf experiment`, checked before serving.
  served <- NULL
  expect_message(status <- dcf_cli(c("dashboard", "--experiment", "none.rds", "--memory", url)),
                 "^dcf: error: `--experiment` must name a file saved by `dcf experiment`")
  expect_identical(status, 2L)
  expect_null(served)
})

test_that("bad ask and tell input exits 2 with one line, before the memory is touched", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite://", path)
  bad <- list(
    c("ask", "--memory", url),
    c("ask", "--task", "t", "--format", "xml", "--memory", url),
    c("ask", "--task", "t", "--seed", "one", "--memory", url),
    c("ask", "--task", "t", "--strategy", "magic", "--memory", url),
    c("ask", "--task", "t", "--init", "3", "--space", example_file("robot-cell-space.R"),
      "--memory", url),
    c("ask", "--task", "t", "--space", "nowhere.R", "--memory", url),
    c("tell", "--run", "1", "--score", "3", "--memory", url),
    c("tell", "--run", "1", "--iteration", "1", "--memory", url),
    c("tell", "--run", "1", "--iteration", "1", "--score", "high", "--memory", url),
    c("tell", "--run", "1", "--iteration", "1", "--score", "1", "--abandon", "x",
      "--memory", url),
    c("tell", "--run", "1", "--iteration", "1", "--score", "1", "--details", "none.json",
      "--memory", url),
    c("status", "--memory", url),
    # Fractions and overflowing numbers are not whole numbers (optparse truncated 2.5 to 2).
    c("ask", "--task", "t", "--seed", "2.5", "--memory", url),
    c("tell", "--run", "1", "--iteration", "1.5", "--score", "1", "--memory", url),
    c("status", "--run", "1e400", "--memory", url),
    c("optimize", "--seed", "2.5", "--memory", url),
    c("optimize", "--bogus", "--memory", url),
    c("resume", "--run", "2.5", "--memory", url),
    c("resume", "--run", "1", "--memory", url),
    c("reduce-bounds", "--task", "t", "--memory", url),
    c("experiment", "--workers", "abc", "--memory", url),
    c("experiment", "--workers", "0", "--memory", url),
    c("experiment", "--out", file.path(tempdir(), "no-such-folder", "x.rds"), "--memory", url),
    c("report", "--experiment", "none.rds", "--output", "/no-such-folder/r.html"),
    c("dashboard", "--port", "99999", "--memory", url)
  )
  for (args in bad) {
    lines <- character()
    status <- withCallingHandlers(dcf_cli(args), message = function(m) {
      lines <<- c(lines, conditionMessage(m))
      invokeRestart("muffleMessage")
    })
    expect_equal(status, 2L, label = paste(args, collapse = " "))
    expect_length(lines, 1L)
    expect_match(lines, "^dcf: error: ", label = paste(args, collapse = " "))
    expect_no_match(lines, "Error in|getopt|is not TRUE", label = paste(args, collapse = " "))
    expect_false(file.exists(path), label = paste(args, collapse = " "))
  }
})

test_that("ask continues an open run with its budget without --space, and checks a new run's", {
  withr::local_options(dcf.verbose = FALSE)
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  sizes <- c("--init", "4", "--infill", "1", "--final", "1", "--transfer", "0")
  ask <- function(...) {
    lines <- character()
    out <- utils::capture.output(status <- withCallingHandlers(dcf_cli(c("ask", ...)),
      message = function(m) {
        lines <<- c(lines, conditionMessage(m))
        invokeRestart("muffleMessage")
      }))
    list(status = status, out = out, lines = lines)
  }
  # A new run on the default space (9 parameters) can't start from 4 points: one line, no run.
  new <- ask("--task", "cell", sizes, "--memory", url)
  expect_equal(new$status, 2L)
  expect_length(new$lines, 1L)
  expect_match(new$lines, "at least 10 initial points")
  first <- ask("--task", "cell", sizes, "--space", example_file("robot-cell-space.R"),
               "--seed", "2", "--memory", url)
  expect_equal(first$status, 0L)
  # The same sizes without --space continue the open run on its own 3 parameters.
  again <- ask("--task", "cell", sizes, "--memory", url)
  expect_equal(again$status, 0L)
  expect_identical(jsonlite::fromJSON(again$out)$run_id, jsonlite::fromJSON(first$out)$run_id)
  memory <- local_memory(url)
  expect_equal(nrow(dcf_runs(memory)), 1L)
})

test_that("options read negative numbers as words and whole numbers exactly", {
  options <- list(optparse::make_option("--score"),
                  optparse::make_option("--seed", type = "integer"),
                  optparse::make_option("--force", action = "store_true", default = FALSE))
  parsed <- cli_parse(options, c("--score", "-5", "--seed", "-12", "--force"), "tell")
  expect_identical(parsed$score, "-5")
  expect_identical(parsed$seed, -12L)
  expect_true(parsed$force)
  expect_identical(cli_parse(options, c("--score", "-.5"), "tell")$score, "-.5")
  expect_identical(cli_parse(options, c("--seed=+7"), "tell")$seed, 7L)
  expect_error(cli_parse(options, c("--seed", "7.0"), "tell"), "whole number",
               class = "dcf_error_argument")
  expect_error(cli_parse(options, c("--seed", "99999999999"), "tell"), "whole number",
               class = "dcf_error_argument")
  # A flag still is one: "-x" after an option that takes a value is not a number.
  expect_error(cli_parse(options, c("--score", "-x"), "tell"), class = "dcf_error_argument")
})

test_that("an optimisation whose every evaluation failed exits 2 with the first error", {
  file <- withr::local_tempfile(fileext = ".R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(-1, 1))",
               "objective <- function(x) stop(\"the gripper is offline\")"), file)
  path <- withr::local_tempfile(fileext = ".sqlite")
  lines <- character()
  utils::capture.output(status <- withCallingHandlers(dcf_cli(c(
    "optimize", "--objective", file, "--init", "4", "--infill", "1", "--final", "1",
    "--memory", paste0("sqlite:///", path)
  )), message = function(m) {
    lines <<- c(lines, conditionMessage(m))
    invokeRestart("muffleMessage")
  }))
  expect_equal(status, 2L)
  expect_match(paste(lines, collapse = " "), "Every evaluation of run 1 failed.*gripper is offline")
  # The run is recorded all the same.
  memory <- local_memory(paste0("sqlite:///", path))
  expect_equal(dcf_runs(memory)$n_evaluations, 6L)
})

test_that("tell and status on a missing or empty SQLite memory exit 2 and create nothing", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite://", path)
  cli_lines <- function(args) {
    lines <- character()
    status <- withCallingHandlers(dcf_cli(args), message = function(m) {
      lines <<- c(lines, conditionMessage(m))
      invokeRestart("muffleMessage")
    })
    list(status = status, lines = lines)
  }
  commands <- list(c("tell", "--run", "1", "--iteration", "1", "--score", "3"),
                   c("tell", "--run", "1", "--iteration", "1", "--abandon", "door open"),
                   c("status", "--run", "1"))
  for (args in commands) {
    label <- paste(args, collapse = " ")
    out <- cli_lines(c(args, "--memory", url))
    expect_equal(out$status, 2L, label = label)
    expect_length(out$lines, 1L)
    expect_match(out$lines, "^dcf: error: There is no memory at .*must name an existing one",
                 label = label)
    expect_false(file.exists(path), label = label)
    # The memory named by DCF_MEMORY_URL is checked alike.
    withr::with_envvar(c(DCF_MEMORY_URL = url), out <- cli_lines(args))
    expect_equal(out$status, 2L, label = label)
    expect_false(file.exists(path), label = label)
  }
  # An empty file (which opening would turn into a memory) is refused and left empty.
  file.create(path)
  out <- cli_lines(c("status", "--run", "1", "--memory", url))
  expect_equal(out$status, 2L)
  expect_equal(file.size(path), 0)
  expect_error(dcf:::cli_existing_memory(url), class = "dcf_error_memory_missing")
})

test_that("ask records the objective's name and trials given on the command line", {
  withr::local_options(dcf.verbose = FALSE)
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  ask <- c("ask", "--task", "cell", "--seed", "4", "--init", "10", "--infill", "1",
           "--final", "1", "--memory", url)
  out <- utils::capture.output(status <- dcf_cli(c(ask, "--objective", "cell v2",
                                                   "--trials", "15")))
  expect_equal(status, 0L)
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_identical(runs$objective, "cell v2")
  expect_true(is.na(runs$object))
  expect_identical(runs$trials, 15L)
  # Continuing the open run with another objective is refused; without one, continued.
  expect_message(status <- dcf_cli(c(ask, "--objective", "cell v3")), "another")
  expect_equal(status, 2L)
  expect_equal(jsonlite::fromJSON(utils::capture.output(dcf_cli(ask)))$run_id, 1L)
  expect_message(status <- dcf_cli(c(ask, "--trials", "0")), "at least 1")
  expect_equal(status, 2L)
})

test_that("a shell loop of dcf ask and dcf tell, no R process between calls, is the dcf_optimize() run", {
  skip_on_cran()
  skip_if(Sys.which("bash") == "" || Sys.which("python3") == "")
  withr::local_options(dcf.verbose = FALSE)
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "cell.sqlite"))
  # The example and dcf's command at paths that hold spaces, as a library's may.
  examples <- file.path(dir, "my examples")
  dir.create(examples)
  for (f in c("robot-cell-loop.sh", "robot-cell-space.R", "robot-cell.py")) file.copy(example_file(f), examples)
  dcf <- file.path(dir, "dcf bin", "dcf")
  dir.create(dirname(dcf))
  file.copy(local_dcf_executable(), dcf)
  Sys.chmod(dcf, "0755")
  withr::local_envvar(DCF = dcf)
  out <- system2("bash", c(shQuote(file.path(examples, "robot-cell-loop.sh")), url, "3", "4",
                           "2", "1"), stdout = TRUE, stderr = TRUE)
  expect_match(paste(out, collapse = "\n"), "7 of 7 evaluations.*finished|finished.*7 of 7")
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_equal(runs$status, "finished")
  expect_equal(runs$n_evaluations, 7L)
  run <- dcf_optimize(cell_objective, space = cell_space(), task = "robot cell",
                      budget = dcf_budget(init = 4, infill = 2, final = 1, transfer = 0),
                      seed = 3, memory = NULL)
  it <- dcf_iterations(memory)
  expect_identical(it[c("speed", "force", "depth", "score")],
                   as.data.frame(run)[c("speed", "force", "depth", "score")], ignore_attr = TRUE)
  expect_identical(memory_run_info(memory, runs$run_id)$result$real, run$final$real)
})

test_that("the shell hears warnings when they happen, and bad input before any work", {
  cli_lines <- function(args) {
    lines <- character()
    out <- utils::capture.output(status <- withCallingHandlers(dcf_cli(args), message = function(m) {
      lines <<- c(lines, conditionMessage(m))
      invokeRestart("muffleMessage")
    }))
    list(status = status, lines = lines, out = out)
  }
  # No command: the usage, and a failure.
  none <- cli_lines(character())
  expect_equal(none$status, 2L)
  expect_match(paste(none$lines, collapse = "\n"), "Usage: dcf <command>")
  # A password in --memory: the warning comes first, in one line, then the error.
  pw <- cli_lines(c("status", "--run", "1", "--memory", "postgresql://u:secret@127.0.0.1:1/db"))
  expect_equal(pw$status, 3L) # no server there: the memory is out of reach
  expect_match(pw$lines[1], "^dcf: warning: .*password")
  expect_match(pw$lines[length(pw$lines)], "^dcf: error: ")
  expect_no_match(paste(pw$lines, collapse = " "), "secret")

  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "m.sqlite"))
  # A bad strategy or budget is refused before the objective file runs.
  touched <- file.path(dir, "touched")
  objective <- file.path(dir, "objective.R")
  writeLines(c(sprintf("file.create(%s)", deparse(touched)), "objective <- function(x) 1"),
             objective)
  for (bad in list(c("--strategy", "magic"), c("--init", "3", "--transfer", "3"))) {
    out <- cli_lines(c("optimize", "--objective", objective, bad, "--memory", url))
    expect_equal(out$status, 2L)
    expect_false(file.exists(touched))
    expect_false(file.exists(file.path(dir, "m.sqlite")))
  }
  expect_match(cli_lines(c("optimize", "--objective", dir))$lines, "is a folder")
  space <- file.path(dir, "space.R")
  writeLines("space <- dcf_space(a = c(0, 1)", space)
  bad_space <- cli_lines(c("ask", "--task", "t", "--space", space, "--memory", url))
  expect_equal(bad_space$status, 2L)
  expect_match(bad_space$lines, "Can't read the space file")
  details <- file.path(dir, "details.json")
  writeLines('{"camera": "ok"}', details)
  abandon <- cli_lines(c("tell", "--run", "1", "--iteration", "1", "--abandon", "fell",
                         "--details", details, "--memory", url))
  expect_equal(abandon$status, 2L)
  expect_match(abandon$lines, "--details")
})

test_that("resume says so when the objective file a run recorded is gone", {
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "m.sqlite"))
  objective <- file.path(dir, "objective.R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(0, 1))",
               "objective <- function(x) sum(x)"), objective)
  run <- NULL
  utils::capture.output(suppressMessages(status <- dcf_cli(c(
    "optimize", "--objective", objective, "--init", "4", "--infill", "1", "--final", "1",
    "--memory", url))))
  expect_equal(status, 0L)
  out <- utils::capture.output(suppressMessages(dcf_cli(c(
    "optimize", "--objective", objective, "--init", "4", "--infill", "1", "--final", "1",
    "--memory", url))))
  # The run's id is on stdout, with the summary.
  expect_match(paste(out, collapse = "\n"), "Recorded as run 2 of")
  unlink(objective)
  lines <- character()
  status <- withCallingHandlers(dcf_cli(c("resume", "--run", "1", "--memory", url)),
                                message = function(m) {
                                  lines <<- c(lines, conditionMessage(m))
                                  invokeRestart("muffleMessage")
                                })
  expect_equal(status, 2L)
  expect_match(lines, "recorded the objective file .*no longer exists")
})

test_that("an interrupted optimisation exits 130 and can be resumed", {
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "m.sqlite"))
  objective <- file.path(dir, "objective.R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(0, 1))",
               "calls <- 0",
               "objective <- function(x) {",
               "  calls <<- calls + 1",
               "  if (calls == 3) rlang::interrupt()",
               "  sum(x)",
               "}"), objective)
  lines <- character()
  utils::capture.output(status <- withCallingHandlers(dcf_cli(c(
    "optimize", "--objective", objective, "--init", "4", "--infill", "1", "--final", "1",
    "--memory", url)), message = function(m) {
      lines <<- c(lines, conditionMessage(m))
      invokeRestart("muffleMessage")
    }))
  expect_equal(status, 130L)
  expect_match(lines[length(lines)], "^dcf: interrupted; run 1 continues with `dcf resume --run 1`")
  memory <- local_memory(url)
  expect_identical(dcf_runs(memory)$status, "interrupted")
  expect_identical(dcf_runs(memory)$n_evaluations, 2L)
})

test_that("help after --help, hexadecimal scores and the default memory are handled", {
  out <- system2(local_dcf_executable(), c("--help", "optimize"), stdout = TRUE, stderr = TRUE)
  expect_null(attr(out, "status"))
  expect_match(paste(out, collapse = "\n"), "dcf optimize \\[options\\]")
  # A command's help returns to the R session that asked for it (optparse quit R).
  out <- utils::capture.output(status <- dcf_cli(c("experiment", "--help")))
  expect_identical(status, 0L)
  expect_match(paste(out, collapse = " "), "raw runs per reference \\[as many as --runs\\]")
  path <- withr::local_tempfile(fileext = ".sqlite")
  url <- paste0("sqlite://", path)
  expect_message(status <- dcf_cli(c("tell", "--run", "1", "--iteration", "1", "--score", "0x10",
                                     "--memory", url)), "finite number")
  expect_equal(status, 2L)
  # The default memory, when it is missing, is called that.
  withr::local_envvar(R_USER_DATA_DIR = withr::local_tempdir(), DCF_MEMORY_URL = NA)
  expect_message(status <- dcf_cli(c("status", "--run", "1")), "the default memory")
  expect_equal(status, 2L)
  expect_message(status <- dcf_cli(c("compare", "--experiment", tempdir())), "is not one")
  expect_equal(status, 2L)
  # A 3-point design on a 2-parameter objective needs no --transfer.
  file <- withr::local_tempfile(fileext = ".R")
  writeLines(c("space <- dcf::dcf_space(a = c(0, 1), b = c(0, 1))",
               "objective <- function(x) sum(x)"), file)
  utils::capture.output(suppressMessages(status <- dcf_cli(c(
    "optimize", "--objective", file, "--init", "3", "--infill", "1", "--final", "1",
    "--memory", url))))
  expect_equal(status, 0L)
})

test_that("exit statuses tell a cell's loop an outage and a busy run from bad input", {
  # A memory out of reach: try again later.
  expect_message(status <- dcf_cli(c("status", "--run", "1", "--memory",
                                     "postgresql://dcf@127.0.0.1:1/none?connect_timeout=2")),
                 "dcf: error")
  expect_identical(status, 3L)
  busy <- rlang::error_cnd(class = dcf_condition_class("run_busy"), message = "busy")
  expect_identical(cli_exit_status(busy), 5L)
  expect_identical(cli_exit_status(rlang::error_cnd(class = dcf_condition_class("argument"))), 2L)
})

test_that("ask --format env refuses parameter names the shell can't read before it asks", {
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  space <- file.path(dir, "space.R")
  writeLines('space <- dcf::dcf_space(grip.force = c(0, 1), speed = c(0, 1))', space)
  expect_message(status <- dcf_cli(c("ask", "--task", "cell", "--space", space, "--init", "3",
                                     "--infill", "1", "--final", "1", "--transfer", "0",
                                     "--format", "env", "--memory", url)), "shell names")
  expect_identical(status, 2L)
  memory <- local_memory(url)
  expect_identical(nrow(dcf_runs(memory)), 0L)
})

test_that("objective and space files call dcf's functions without dcf::, as the help writes them", {
  dir <- withr::local_tempdir()
  space <- file.path(dir, "space.R")
  writeLines("space <- dcf_space(speed = c(0.1, 1), force = c(5, 40))", space)
  objective <- file.path(dir, "cell.R")
  writeLines(c("space <- dcf_space(a = c(0, 1), b = c(0, 1))",
               "objective <- function(x) -sum((x - 0.3)^2)"), objective)
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  dcf <- local_dcf_executable()
  out <- system2(dcf, c("ask", "--task", "files", "--space", space, "--seed", "1", "--init", "3",
                        "--infill", "1", "--final", "1", "--memory", url),
                 stdout = TRUE, stderr = TRUE)
  expect_null(attr(out, "status"))
  expect_match(paste(out, collapse = "\n"), "speed")
  out <- system2(dcf, c("optimize", "--objective", objective, "--seed", "1", "--init", "3",
                        "--infill", "1", "--final", "1", "--memory", url),
                 stdout = TRUE, stderr = TRUE)
  expect_null(attr(out, "status"))
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_identical(runs$status[runs$task == "cell"], "finished")
})

test_that("a unique prefix of an option is written out in full; UTF-8 arguments read as UTF-8", {
  options <- cli_tell_options()
  expect_identical(cli_expand_prefixes(c("--sc", "-5", "--run=3", "--memory", "x", "--", "--zz"),
                                       options),
                   c("--score", "-5", "--run=3", "--memory", "x", "--", "--zz"))
  cafe <- "caf\xc3\xa9"
  Encoding(cafe) <- "unknown"
  got <- cli_args_utf8(c("optimize", "--task", cafe, "caf\xe9"))
  expect_identical(Encoding(got), c("unknown", "unknown", "UTF-8", "unknown"))
  expect_identical(got[[3]], "caf\u00e9")
})

test_that("under LANG=C a UTF-8 task name on the command line names the same task", {
  skip_on_os("windows")
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  dcf <- local_dcf_executable()
  run <- function(locale) {
    system2(dcf, c("optimize", "--objective", "toy", "--task", "caf\u00e9", "--seed", "1",
                   "--init", "10", "--infill", "0", "--final", "1", "--memory", url),
            stdout = TRUE, stderr = TRUE, env = c(paste0("LANG=", locale), paste0("LC_ALL=", locale)))
  }
  for (locale in c("C.UTF-8", "C")) expect_null(attr(run(locale), "status"))
  memory <- local_memory(url)
  expect_identical(unique(dcf_runs(memory)$task), "caf\u00e9")
})

test_that("resume --stale-after takes over a run another host left running", {
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  memory <- local_memory(url)
  info <- test_run_info(budget = dcf_budget(init = 10, infill = 0, final = 1), objective = "toy")
  run <- memory_run_start(memory, info)
  # As a job killed by SIGTERM on another host leaves it: running, silent for 100 s.
  DBI::dbExecute(memory$con, "UPDATE runs SET host = 'robot-7', heartbeat_at = heartbeat_at - 100")
  resume <- c("resume", "--run", run, "--objective", "toy", "--memory", url)
  expect_message(status <- dcf_cli(resume), "--stale-after")
  expect_identical(status, 5L)
  utils::capture.output(status <- dcf_cli(c(resume, "--stale-after", "60")))
  expect_identical(status, 0L)
  expect_identical(dcf_runs(memory)$status, "finished")
})

test_that("errors about an R file's objects name them as code, not as the options", {
  dir <- withr::local_tempdir()
  empty <- file.path(dir, "empty.R")
  writeLines("x <- 1", empty)
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  expect_message(status <- dcf_cli(c("optimize", "--objective", empty, "--memory", url)),
                 "must define a function: `objective <- function\\(x\\) ...`")
  expect_identical(status, 2L)
  expect_message(status <- dcf_cli(c("ask", "--task", "t", "--space", empty, "--memory", url)),
                 "must define its space: `space <- dcf_space\\(...\\)`")
  expect_identical(status, 2L)
})

test_that("help of no command, an out-of-range number and DCF_MEMORY_URL's errors say what is wrong", {
  expect_message(status <- dcf_cli(c("help", "bogus")), "Unknown command \"bogus\"")
  expect_identical(status, 2L)
  expect_message(status <- dcf_cli(c("optimize", "--seed", "99999999999")),
                 "whole number from -2147483647 to 2147483647 \\(R's integer range\\), not 99999999999")
  expect_identical(status, 2L)
  withr::local_envvar(DCF_MEMORY_URL = "/tmp/a-bare-path.sqlite")
  expect_message(status <- dcf_cli(c("status", "--run", "1")), "`DCF_MEMORY_URL` must start")
  expect_identical(status, 2L)
  expect_message(dcf_cli(c("status", "--run", "1", "--memory", "/tmp/x.sqlite")),
                 "`--memory` must start")
})

test_that("a reader of stdout that went away ends the command as SIGPIPE would, silently", {
  skip_on_os("windows")
  dir <- withr::local_tempdir()
  dcf <- local_dcf_executable()
  script <- file.path(dir, "pipe.sh")
  # The reader is gone before R starts writing: every write meets a closed pipe.
  writeLines(c(sprintf("'%s' optimize --help | true", dcf),
               "echo \"${PIPESTATUS[0]}\""), script)
  out <- system2("bash", script, stdout = TRUE, stderr = TRUE)
  expect_identical(out[length(out)], "141")
  expect_false(any(grepl("dcf: error", out)))
})

test_that("an interrupted command says what continues its work", {
  expect_match(cli_interrupted_message(c("optimize"), run = 7L), "dcf resume --run 7")
  expect_match(cli_interrupted_message(c("experiment", "--memory", "x"), run = 3L),
               "same command again continues the experiment")
  expect_identical(cli_interrupted_message("status"), "dcf: interrupted")
})

test_that("an objective's error is shown as it is, never read as markup", {
  cell <- local_objective_file(c("space <- dcf_space(a = c(0, 1), b = c(-1, 1))",
    "objective <- function(x) stop('robot said {\"code\": 5} {Sys.getpid()}')"))
  out <- cli_said(c("optimize", "--objective", cell$file, "--init", "3", "--infill", "0",
                    "--final", "1", "--memory", cell$url))
  expect_identical(out$status, 2L)
  expect_match(out$said, "robot said {\"code\": 5} {Sys.getpid()}", fixed = TRUE)
})

test_that("errors set in R code are named as the options, and an ignored --transfer is said", {
  cell <- local_objective_file(c("space <- dcf::dcf_space(a = c(0, 1), b = c(-1, 1), c = c(0, 1))",
                                 "objective <- function(x) -sum(x^2)"))
  dir <- cell$dir
  url <- cell$url
  file <- cell$file
  expect_message(status <- dcf_cli(c("optimize", "--objective", file, "--init", "3",
                                     "--memory", url)),
                 "3 parameters need at least 4 initial points.* The budget has 3 \\(`--init`\\)")
  expect_identical(status, 2L)
  expect_message(dcf_cli(c("optimize", "--strategy", "tl", "--transfer", "0", "--memory", url)),
                 "Give `--transfer` 1 or more")
  expect_false(file.exists(file.path(dir, "memory.sqlite")))
  out <- cli_said(c("optimize", "--objective", file, "--transfer", "2", "--init", "4",
                    "--infill", "0", "--final", "1", "--seed", "1", "--memory", url))
  expect_identical(out$status, 0L)
  expect_match(out$said, "Strategy \"raw\" transfers no points: `--transfer` is ignored")
  # A tell of a point outside the space names the parameter and its range.
  utils::capture.output(suppressMessages(
    dcf_cli(c("ask", "--task", "cell", "--space", file, "--init", "4", "--memory", url))))
  expect_message(status <- dcf_cli(c("tell", "--run", "2", "--iteration", "1", "--score", "1",
                                     "--executed", "a=2,b=0.5,c=0", "--memory", url)),
                 "`--executed` must be a point of the space.* a = 2 is outside \\[0, 1\\]")
  expect_identical(status, 2L)
})

test_that("under LANG=C files and memories at UTF-8 paths are found, and their names stored as UTF-8", {
  skip_on_os("windows")
  dir <- file.path(withr::local_tempdir(), "caf\u00e9")
  dir.create(dir)
  url <- paste0("sqlite://", file.path(dir, "m\u00e9moire.sqlite"))
  file <- file.path(dir, "\u00e9lan.R")
  writeLines(c("space <- dcf_space(a = c(0, 1), b = c(-1, 1))",
               "objective <- function(x) -sum(x^2)"), file)
  dcf <- local_dcf_executable()
  c_locale <- c("LANG=C", "LC_ALL=C")
  out <- system2(dcf, c("optimize", "--objective", file, "--init", "3", "--infill", "0",
                        "--final", "1", "--seed", "1", "--memory", url),
                 stdout = TRUE, stderr = TRUE, env = c_locale)
  expect_null(attr(out, "status"))
  out <- system2(dcf, c("ask", "--task", "cell", "--space", file, "--init", "3", "--memory", url),
                 stdout = TRUE, stderr = TRUE, env = c_locale)
  expect_null(attr(out, "status"))
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_identical(runs$task, c("\u00e9lan", "cell"))
  expect_identical(memory_run_info(memory, 1)$objective, cli_file_id(file))
  # The recorded file is found again under C, to resume on.
  DBI::dbExecute(memory$con, "UPDATE runs SET status = 'interrupted' WHERE run_id = 1")
  DBI::dbExecute(memory$con, "DELETE FROM evaluations WHERE run_id = 1 AND iteration > 2")
  DBI::dbExecute(memory$con, "DELETE FROM results WHERE run_id = 1")
  out <- system2(dcf, c("resume", "--run", "1", "--memory", url), stdout = TRUE, stderr = TRUE,
                 env = c_locale)
  expect_null(attr(out, "status"))
  expect_identical(dcf_runs(memory)$status[[1]], "finished")
})

test_that("resume refuses an objective file whose dcf_objective() evaluates other data since", {
  withr::local_options(dcf.verbose = FALSE)
  # The objective's id digests the data its code reads, as a grasp_objective()'s digests
  # its mesh: the R file itself does not change.
  cell <- local_objective_file(c(
    'data <- "target.txt"',
    'target <- as.numeric(readLines(data))',
    'objective <- dcf_objective(function(x) -(x[["u"]] - target)^2, dcf_space(u = c(0, 1)),',
    '  id = paste0("target@", substr(digest::digest(file = data), 1, 8)))'))
  data <- file.path(cell$dir, "target.txt")
  writeLines("0.3", data)
  withr::local_dir(cell$dir)
  interrupt_after_two <- function() {
    memory <- local_memory(cell$url)
    DBI::dbExecute(memory$con, "UPDATE runs SET status = 'interrupted'")
    DBI::dbExecute(memory$con, "DELETE FROM evaluations WHERE iteration > 2")
    DBI::dbExecute(memory$con, "DELETE FROM results")
    dcf_memory_close(memory)
  }
  args <- c("--objective", cell$file, "--memory", cell$url)
  out <- cli_said(c("optimize", args, "--init", "3", "--infill", "0", "--final", "1",
                    "--seed", "1"))
  expect_identical(out$status, 0L)
  memory <- local_memory(cell$url)
  recorded <- memory_run_info(memory, 1)$objective
  expect_identical(cli_objective_file_part(recorded), cli_file_id(cell$file))
  expect_match(recorded, " with target@[0-9a-f]{8}$")
  expect_identical(cli_recorded_objective(recorded), as_path_bytes(normalizePath(cell$file)))
  interrupt_after_two()
  writeLines("0.7", data)
  out <- cli_said(c("resume", "--run", "1", "--memory", cell$url))
  expect_identical(out$status, 2L)
  expect_match(out$said, "changed since the run recorded it")
  expect_identical(nrow(dcf_iterations(memory)), 2L)
  # The same data again: it resumes.
  writeLines("0.3", data)
  expect_identical(cli_said(c("resume", "--run", "1", "--memory", cell$url))$status, 0L)
  expect_identical(dcf_runs(memory)$status, "finished")
  # A run recorded with the file's id alone (before the objective's id was added) resumes,
  # with a warning that the data can't be checked.
  interrupt_after_two()
  DBI::dbExecute(memory$con, "UPDATE runs SET objective = $1", list(cli_file_id(cell$file)))
  out <- cli_said(c("resume", "--run", "1", "--memory", cell$url))
  expect_identical(out$status, 0L)
  expect_match(out$said, "dcf: warning: Run 1 was recorded as .*before objective ids carried a digest")
})

test_that("--similarity label finds the reference of an object known by its label", {
  withr::local_options(dcf.verbose = TRUE)
  cell <- local_objective_file(c("space <- dcf::dcf_space(a = c(0, 1), b = c(-1, 1))",
                                 "objective <- function(x) -sum(x^2)"))
  memory <- dcf_memory(cell$url)
  dcf_object("iris", label = "tabular", memory = memory)
  dcf_object("wine", label = "tabular", memory = memory)
  dcf_memory_close(memory)
  sizes <- c("--init", "4", "--infill", "0", "--final", "1", "--transfer", "1")
  run <- function(...) cli_said(c("optimize", "--objective", cell$file, sizes, ..., "--memory", cell$url))
  expect_identical(run("--task", "tune wine", "--object", "wine", "--seed", "1")$status, 0L)
  # By shape there is nothing to compare, and the hint names the option.
  by_shape <- run("--task", "tune iris", "--object", "iris", "--strategy", "tl")
  expect_identical(by_shape$status, 2L)
  expect_match(by_shape$said, "--similarity label")
  by_label <- run("--task", "tune iris", "--object", "iris", "--strategy", "tl",
                  "--similarity", "label", "--seed", "2")
  expect_identical(by_label$status, 0L)
  expect_match(by_label$said, "Reference for \"tune iris\": \"tune wine\"")
  expect_match(run("--similarity", "colour")$said, "`--similarity` must be one of")
  asked <- cli_said(c("ask", "--task", "cell iris", "--object", "iris", "--strategy", "tl",
                      "--similarity", "label", "--space", cell$file, sizes, "--memory", cell$url))
  expect_identical(asked$status, 0L)
  expect_match(asked$said, "\"tune wine\"")
})

test_that("every command of the one list has its function and its options", {
  for (command in names(cli_commands)) {
    expect_true(is.function(cli_command_function(command)), info = command)
    options <- cli_command_options(command)
    expect_true(length(options) > 0L, info = command)
    for (o in options) expect_s4_class(o, "OptionParserOption")
    expect_identical(cli_said(c(command, "--help"))$status, 0L)
  }
})
