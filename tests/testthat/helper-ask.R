# Ask/tell fixtures: a small space and budget, and a deterministic black box standing for a
# robot cell (its score depends on the point only, so any process that evaluates a point
# gets the same score).

ask_space <- function() dcf_space(a = c(0, 1), b = c(0, 10), c = c(-1, 1))

ask_budget <- function() dcf_budget(init = 4, infill = 3, final = 2, transfer = 0)

ask_cell <- function(x) {
  x <- unname(x)
  round(100 * exp(-sum(((x - c(0.6, 3, 0.2)) / c(0.4, 5, 0.8))^2)), 6)
}

# Drives a run through ask/tell until it finishes (`...` to every dcf_ask()); returns its
# status.
ask_tell_loop <- function(task, memory, seed, budget = ask_budget(), space = ask_space(),
                          cell = ask_cell, ...) {
  repeat {
    p <- dcf_ask(task, space = space, budget = budget, seed = seed, memory = memory, ...)
    status <- dcf_tell(p, score = cell(p$parameters), memory = memory)
    if (status$status == "finished") return(status)
  }
}

# The rows that define a run in the memory, without timings.
run_rows <- function(memory, run_id) {
  ev <- dcf_iterations(memory, run_id = run_id)
  ev[setdiff(names(ev), c("run_id", "task", "duration", "time"))]
}

# The example robot cell (inst/examples), as an R objective: the same program the shell
# loop calls, given the same text for each number, so both get the same scores.
example_file <- function(name) {
  path <- system.file("examples", name, package = "dcf")
  if (!nzchar(path)) path <- testthat::test_path("..", "..", "inst", "examples", name)
  normalizePath(path)
}

cell_objective <- function(x) {
  args <- c(example_file("robot-cell.py"), paste0(names(x), "=", sprintf("%.17g", x)))
  as.numeric(system2("python3", args, stdout = TRUE))
}

cell_space <- function() {
  env <- new.env()
  sys.source(example_file("robot-cell-space.R"), envir = env)
  env$space
}

# An executable that runs dcf's command line as the tests load dcf (source tree or installed
# package), one fresh R process per call; removed when `env` ends.
local_dcf_executable <- function(env = parent.frame()) {
  path <- withr::local_tempfile(.local_envir = env)
  # Loaded, not attached, as inst/bin/dcf leaves it: what a command's files see is theirs.
  writeLines(c("#!/usr/bin/env Rscript", dcf_load_code(attach = FALSE),
               "quit(status = dcf::dcf_cli(commandArgs(TRUE)))"),
             path)
  Sys.chmod(path, "0755")
  path
}

# A SQLite memory file holding a finished run, a running ask/tell run with a pending point,
# reduced bounds and two embedded objects: what the dashboard tests look at.
local_dashboard_memory <- function(env = parent.frame()) {
  dir <- withr::local_tempdir(.local_envir = env)
  url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
  memory <- dcf_memory(url)
  withr::defer(dcf_memory_close(memory), envir = env)
  withr::local_options(dcf.verbose = FALSE, .local_envir = env)
  budget <- dcf_budget(init = 4, infill = 2, final = 2, transfer = 0)
  for (seed in 1:3) {
    dcf_optimize(ask_cell, space = ask_space(), task = "cell A", budget = budget, seed = seed,
                 memory = memory)
  }
  dcf_reduce_bounds("cell A", memory, top = 0.5, seed = 1)
  dcf_ask("cell B", space = ask_space(), budget = budget, seed = 1, memory = memory)
  memory_objects_save(memory, "bracket", embedding = c(0, 0, 1), model = "test-net",
                      label = "bracket")
  memory_objects_save(memory, "flange", embedding = c(0, 1, 1), model = "test-net",
                      label = "flange")
  memory_objects_save(memory, "hammer", embedding = c(3, 3, 3), model = "test-net",
                      label = "hammer")
  list(memory = memory, url = url)
}

# A command run from R as the shell would run it: its exit status, and what it said on
# stderr (its messages, one line each, joined); what it printed on stdout is dropped.
cli_said <- function(args) {
  lines <- character()
  utils::capture.output(withCallingHandlers(status <- dcf_cli(args), message = function(m) {
    lines <<- c(lines, conditionMessage(m))
    invokeRestart("muffleMessage")
  }))
  list(status = status, said = paste(lines, collapse = ""))
}

# An objective file (`lines` of R) and a memory URL, in a folder of their own.
local_objective_file <- function(lines, env = parent.frame()) {
  dir <- withr::local_tempdir(.local_envir = env)
  file <- file.path(dir, "objective.R")
  writeLines(lines, file)
  list(dir = dir, file = file, url = paste0("sqlite://", file.path(dir, "memory.sqlite")))
}
