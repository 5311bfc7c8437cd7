# The command line for batch jobs (inst/bin/dcf): parses options and calls the
# exported functions; every failure becomes a one-line reason and an exit code.

#' Command-line interface
#'
#' `dcf_cli()` is what the `dcf` script shipped in `system.file("bin", "dcf",
#' package = "dcf")` runs: `Rscript path/to/dcf <command> [options]`.
#' Commands:
#' * `optimize`: one run of [dcf_optimize()] on an objective given by name
#'   (`toy`) or by an R file that defines a function `objective` and,
#'   optionally, a `space`.
#' * `resume`: continue an interrupted run ([dcf_resume()]).
#' * `experiment`: run, or resume, the paper's protocol ([dcf_experiment()])
#'   on the object library, with the `landscape` or `grasp` objective, in
#'   parallel with `--workers`; saves the result to an RDS file.
#' * `reduce-bounds`: the paper's Algorithm 1 on a task ([dcf_reduce_bounds()]).
#' * `compare`: print the comparison table and tests of a saved experiment
#'   ([dcf_compare()]).
#' * `report`: write an HTML (or PDF) report of a saved experiment with its
#'   table, tests and figures ([dcf_report()]).
#'
#' Run `dcf <command> --help` for a command's options. The memory is
#' `--memory URL`, else the environment variable `DCF_MEMORY_URL`, else the
#' default SQLite file (see [dcf_memory()]). Keep passwords out of `--memory`:
#' every user of the machine sees a command's arguments. Put the URL in
#' `DCF_MEMORY_URL`, or leave the password out of the URL and let PostgreSQL
#' find it in its password file (`~/.pgpass`, or `PGPASSFILE`) or a service
#' file (`postgresql:///?service=name`).
#'
#' A run records its objective: `toy`, or the R file's path and SHA-256.
#' `dcf resume --run N` continues the run on that objective and refuses
#' another one (or a file that changed since) unless `--force`.
#'
#' @param args Character vector of arguments, as from
#'   `commandArgs(trailingOnly = TRUE)`.
#' @returns The exit status, invisibly: 0 on success, 2 for bad input (a
#'   `dcf_error`, reported in one line), 1 for any other failure.
#' @family batch
#' @export
#' @examples
#' dcf_cli("--help")
dcf_cli <- function(args = commandArgs(trailingOnly = TRUE)) {
  status <- tryCatch(
    {
      cli_dispatch(args)
      0L
    },
    dcf_error = function(e) cli_fail(e, 2L),
    error = function(e) cli_fail(e, 1L)
  )
  invisible(status)
}

cli_fail <- function(e, status) {
  msg <- gsub("\\s+", " ", paste(cli::ansi_strip(conditionMessage(e)), collapse = " "))
  message("dcf: error: ", trimws(msg))
  status
}

cli_commands <- c(
  optimize = "run one optimisation and record it in the memory",
  resume = "continue an interrupted run",
  experiment = "run or resume the paper's protocol on the object library",
  `reduce-bounds` = "reduce a task's bounds from its best iterations (Algorithm 1)",
  compare = "print the comparison table and tests of a saved experiment",
  report = "write an HTML or PDF report of a saved experiment"
)

cli_dispatch <- function(args) {
  if (length(args) == 0L || args[[1]] %in% c("-h", "--help", "help")) {
    cli_usage()
    return(invisible())
  }
  command <- args[[1]]
  if (!command %in% names(cli_commands)) {
    dcf_abort(c("Unknown command {.val {command}}; commands: {.val {names(cli_commands)}}."),
              class = "argument", call = NULL)
  }
  rest <- args[-1]
  switch(command,
    optimize = cli_optimize(rest),
    resume = cli_resume(rest),
    experiment = cli_experiment(rest),
    `reduce-bounds` = cli_reduce_bounds(rest),
    compare = cli_compare(rest),
    report = cli_report(rest)
  )
}

cli_usage <- function() {
  lines <- c("Usage: dcf <command> [options]", "", "Commands:",
             sprintf("  %-12s %s", names(cli_commands), cli_commands),
             "", "Run 'dcf <command> --help' for a command's options.", "",
             "The memory: --memory URL, else the environment variable DCF_MEMORY_URL, else the",
             "SQLite file in the user's data folder. Keep passwords out of --memory (every user",
             "sees command lines): set DCF_MEMORY_URL, or give postgresql://user@host/db and",
             "let PostgreSQL read the password from ~/.pgpass (PGPASSFILE) or a service file",
             "(postgresql:///?service=name).")
  cat(lines, sep = "\n")
}

cli_parse <- function(option_list, args, prog) {
  parser <- optparse::OptionParser(usage = paste("dcf", prog, "[options]"),
                                   option_list = option_list)
  parsed <- tryCatch(
    optparse::parse_args(parser, args = args, positional_arguments = FALSE),
    error = function(e) dcf_abort("Bad options: {conditionMessage(e)}", class = "argument", call = NULL)
  )
  parsed
}

cli_optimize_options <- function() {
  list(
    optparse::make_option("--objective", default = "toy",
                          help = "'toy' or an R file defining `objective` (and optionally `space`) [%default]"),
    optparse::make_option("--task", default = NULL, help = "task name (default: the objective's)"),
    optparse::make_option("--object", default = NULL, help = "object the task is about"),
    optparse::make_option("--strategy", default = "raw",
                          help = "raw, tl, ml, ml+tl or auto (guarded ML+TL) [%default]"),
    optparse::make_option("--reference", default = NULL, help = "known task to learn from"),
    cli_memory_option(),
    optparse::make_option("--seed", type = "integer", default = NULL, help = "random seed"),
    optparse::make_option("--init", type = "integer", default = 10L, help = "initial points [%default]"),
    optparse::make_option("--infill", type = "integer", default = 20L, help = "infill iterations [%default]"),
    optparse::make_option("--final", type = "integer", default = 10L, help = "final evaluations [%default]"),
    optparse::make_option("--transfer", type = "integer", default = 3L, help = "transferred points [%default]"),
    optparse::make_option("--progress", action = "store_true", default = FALSE, help = "show progress")
  )
}

cli_optimize <- function(args) {
  opts <- cli_parse(cli_optimize_options(), args, "optimize")
  target <- cli_objective(opts$objective)
  memory <- cli_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  run <- dcf_optimize(
    target$objective, space = target$space, task = opts$task %||% target$task,
    strategy = opts$strategy, reference = opts$reference, object = opts$object,
    budget = dcf_budget(init = opts$init, infill = opts$infill, final = opts$final,
                        transfer = opts$transfer),
    seed = opts$seed, progress = opts$progress, memory = memory, objective_id = target$id
  )
  print(summary(run))
  cli::cli_text("Recorded as run {run$run_id} of {.val {run$task}} in {format(memory)}.")
  invisible(run)
}

# An objective by name, or from an R file that defines `objective`; `id` is what the run
# records: the name, or the file's path and the SHA-256 of its content.
cli_objective <- function(spec) {
  if (identical(spec, "toy")) {
    return(list(objective = toy_objective(), space = grasp_space(), task = "toy", id = "toy"))
  }
  if (!file.exists(spec) || dir.exists(spec)) {
    dcf_abort("{.arg --objective} must be {.val toy} or an R file; {.file {spec}} does not exist.",
              class = "objective", call = NULL)
  }
  env <- new.env(parent = globalenv())
  tryCatch(sys.source(spec, envir = env), error = function(e) {
    dcf_abort("Can't read the objective file {.file {spec}}: {conditionMessage(e)}",
              class = "objective", call = NULL)
  })
  if (!is.function(env$objective)) {
    dcf_abort("{.file {spec}} must define a function {.code objective}.", class = "objective", call = NULL)
  }
  list(objective = env$objective, space = env$space %||% grasp_space(),
       task = tools::file_path_sans_ext(basename(spec)), id = cli_file_id(spec))
}

cli_file_id <- function(path) {
  path <- normalizePath(path, mustWork = TRUE)
  paste0("file:", path, "#sha256:", digest::digest(file = path, algo = "sha256"))
}

# The objective a run recorded: "toy", or "file:<path>#sha256:<hash>" (NULL if unknown).
cli_recorded_objective <- function(id) {
  if (is.null(id) || is.na(id)) return(NULL)
  if (identical(id, "toy")) return("toy")
  if (startsWith(id, "file:")) return(sub("#sha256:[0-9a-f]*$", "", substring(id, 6L)))
  NULL
}

cli_memory_option <- function() {
  optparse::make_option("--memory", default = NULL, help = paste(
    "memory URL (default: DCF_MEMORY_URL, else the SQLite file). Keep passwords out of it:",
    "other users see command lines. Set DCF_MEMORY_URL, or give a URL without password",
    "(postgresql://user@host/db) and let PostgreSQL read it from ~/.pgpass (PGPASSFILE) or",
    "a service file (postgresql:///?service=name)"
  ))
}

# The memory of --memory; a password in it is visible to every user in the process list.
cli_memory <- function(url) {
  if (!is.null(url) && !identical(memory_redact_url(url), url)) {
    dcf_warn(c("{.arg --memory} holds a password, which other users can see in the process list.",
               i = "Set {.envvar DCF_MEMORY_URL}, or use PostgreSQL's password or service file."),
             class = "password")
  }
  dcf_memory(url)
}

cli_resume <- function(args) {
  opts <- cli_parse(list(
    optparse::make_option("--run", type = "integer", default = NULL, help = "run id"),
    optparse::make_option("--objective", default = NULL,
                          help = "as for optimize (default: the objective the run recorded)"),
    cli_memory_option(),
    optparse::make_option("--force", action = "store_true", default = FALSE,
                          help = paste("continue with another objective than the recorded one,",
                                       "or take the run from a live process")),
    optparse::make_option("--progress", action = "store_true", default = FALSE,
                          help = "show progress")
  ), args, "resume")
  if (is.null(opts$run)) dcf_abort("{.arg --run} is required.", class = "argument", call = NULL)
  memory <- cli_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  recorded <- memory_run_info(memory, opts$run, call = NULL)$objective
  spec <- opts$objective %||% cli_recorded_objective(recorded)
  if (is.null(spec)) {
    dcf_abort(c("Run {opts$run} recorded no objective the command line knows.",
                i = "Give it with {.arg --objective}."), class = "objective", call = NULL)
  }
  target <- cli_objective(spec)
  run <- dcf_resume(opts$run, target$objective, memory = memory, progress = opts$progress,
                    objective_id = target$id, force = opts$force)
  print(run)
  invisible(run)
}

cli_experiment_options <- function() {
  list(
    optparse::make_option("--objective", default = "landscape",
                          help = "landscape or grasp [%default]"),
    optparse::make_option("--targets", default = NULL,
                          help = "comma-separated target objects (default: the library's)"),
    optparse::make_option("--conditions", default = "raw,tl,ml,ml+tl", help = "[%default]"),
    optparse::make_option("--runs", type = "integer", default = 6L,
                          help = "runs per target and condition [%default]"),
    optparse::make_option("--reference-runs", type = "integer", default = 6L,
                          dest = "reference_runs", help = "raw runs per reference [%default]"),
    optparse::make_option("--init", type = "integer", default = 10L, help = "[%default]"),
    optparse::make_option("--infill", type = "integer", default = 20L, help = "[%default]"),
    optparse::make_option("--final", type = "integer", default = 10L, help = "[%default]"),
    optparse::make_option("--seed", type = "integer", default = 1L, help = "[%default]"),
    optparse::make_option("--name", default = "dcf", help = "experiment name [%default]"),
    optparse::make_option("--workers", type = "integer", default = 1L,
                          help = "parallel worker processes [%default]"),
    optparse::make_option("--out", default = "experiment.rds", help = "result file [%default]"),
    cli_memory_option()
  )
}

cli_experiment <- function(args) {
  opts <- cli_parse(cli_experiment_options(), args, "experiment")
  objective <- switch(opts$objective, landscape = landscape_objective, grasp = grasp_objective,
    dcf_abort("{.arg --objective} must be {.val landscape} or {.val grasp}.",
              class = "objective", call = NULL))
  targets <- cli_targets(opts$targets)
  memory <- cli_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  if (opts$workers > 1L) {
    if (!requireNamespace("future", quietly = TRUE)) {
      dcf_abort("{.arg --workers} needs the package future.", class = "argument", call = NULL)
    }
    old <- future::plan(future::multisession, workers = opts$workers)
    on.exit(future::plan(old), add = TRUE)
  }
  ex <- dcf_experiment(
    targets = targets$name, references = stats::setNames(targets$reference, targets$name),
    conditions = trimws(strsplit(opts$conditions, ",")[[1]]), runs = opts$runs,
    reference_runs = opts$reference_runs, objective = objective,
    budget = dcf_budget(init = opts$init, infill = opts$infill, final = opts$final),
    memory = memory, seed = opts$seed, name = opts$name
  )
  saveRDS(ex, opts$out)
  print(ex)
  cli::cli_text("Saved to {.file {opts$out}}.")
  invisible(ex)
}

# The library's targets, all or those named in a comma-separated list.
cli_targets <- function(spec) {
  lib <- dcf_library()
  targets <- lib[lib$role == "target", ]
  if (is.null(spec)) return(targets)
  wanted <- trimws(strsplit(spec, ",")[[1]])
  unknown <- setdiff(wanted, targets$name)
  if (length(unknown)) {
    dcf_abort("Unknown target{?s}: {.val {unknown}}.", class = "argument", call = NULL)
  }
  targets[match(wanted, targets$name), ]
}

cli_reduce_bounds <- function(args) {
  opts <- cli_parse(list(
    optparse::make_option("--task", default = NULL,
                          help = "task name (a group: comma-separated)"),
    optparse::make_option("--top", type = "double", default = 0.35, help = "[%default]"),
    optparse::make_option("--seed", type = "integer", default = NULL, help = "random seed"),
    cli_memory_option()
  ), args, "reduce-bounds")
  if (is.null(opts$task)) dcf_abort("{.arg --task} is required.", class = "argument", call = NULL)
  memory <- cli_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  bounds <- dcf_reduce_bounds(trimws(strsplit(opts$task, ",")[[1]]), memory, top = opts$top,
                              seed = opts$seed)
  print(bounds)
  invisible(bounds)
}

cli_read_experiment <- function(file) {
  if (is.null(file) || !file.exists(file)) {
    dcf_abort("{.arg --experiment} must name a file saved by {.code dcf experiment}.",
              class = "argument", call = NULL)
  }
  ex <- tryCatch(readRDS(file), error = function(e) NULL)
  if (!inherits(ex, "dcf_experiment")) {
    dcf_abort("{.file {file}} holds no experiment.", class = "argument", call = NULL)
  }
  ex
}

cli_compare <- function(args) {
  opts <- cli_parse(list(
    optparse::make_option("--experiment", default = "experiment.rds", help = "[%default]")
  ), args, "compare")
  cmp <- dcf_compare(cli_read_experiment(opts$experiment))
  print(cmp)
  invisible(cmp)
}

cli_report <- function(args) {
  opts <- cli_parse(list(
    optparse::make_option("--experiment", default = "experiment.rds", help = "[%default]"),
    optparse::make_option("--output", default = "report.html",
                          help = "report file, .html or .pdf [%default]")
  ), args, "report")
  file <- dcf_report(cli_read_experiment(opts$experiment), opts$output)
  cli::cli_text("Wrote {.file {file}}.")
  invisible(file)
}
