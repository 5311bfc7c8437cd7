# The command line for batch jobs (inst/bin/dcf): parses options and calls the
# exported functions; every failure becomes a one-line reason and an exit code.

#' Command-line interface
#'
#' `dcf_cli()` is what the `dcf` script shipped in `system.file("bin", "dcf",
#' package = "dcf")` runs: `Rscript path/to/dcf <command> [options]`.
#' Commands:
#' * `optimize`: one run of [dcf_optimize()] on an objective given by name
#'   (`toy`) or by an R file that defines a function `objective` and,
#'   optionally, a `space` (by default the space of a [dcf_objective()], else
#'   [grasp_space()]; the task, by default, is the objective's `id` or the
#'   file's name). Without `--reference`, a transfer strategy takes the task of
#'   the object most similar to `--object` by shape, or by class label with
#'   `--similarity label` (as [dcf_settings()]`(similarity = )`); `ask` takes
#'   the same option.
#' * `resume`: continue an interrupted run ([dcf_resume()]).
#' * `experiment`: run, or resume, the paper's protocol ([dcf_experiment()])
#'   on the object library, with the `landscape` or `grasp` objective, in
#'   parallel with `--workers`; saves the result to an RDS file.
#' * `reduce-bounds`: the paper's Algorithm 1 on a task ([dcf_reduce_bounds()]).
#' * `compare`: print the comparison table and tests of a saved experiment
#'   ([dcf_compare()]).
#' * `report`: write an HTML (or PDF) report of a saved experiment with its
#'   table, tests and figures ([dcf_report()]).
#' * `ask`: the next point of a task's run driven from outside ([dcf_ask()]), as JSON
#'   (`run_id`, `task`, `iteration`, `phase`, `parameters`, `predicted`,
#'   `predicted_se`) or, with `--format env`, as `name=value` lines a shell can `eval`
#'   (`run_id`, `iteration`, `phase`, then one line per parameter). Numbers are written
#'   with 17 significant digits, so they read back exactly.
#' * `tell`: record the score of an asked point ([dcf_tell()]), with `--executed
#'   name=value,...` the point the cell actually ran when it differs from the one asked,
#'   or give the point up with `--abandon REASON` ([dcf_abandon()]).
#' * `status`: where a run stands ([dcf_status()]).
#' * `dashboard`: serve the live dashboard of a memory ([dcf_dashboard()]); with
#'   `--experiment FILE` (saved by `experiment`), its comparison too.
#'
#' Run `dcf <command> --help` for a command's options. The memory is
#' `--memory URL`, else the environment variable `DCF_MEMORY_URL`, else the
#' default SQLite file (see [dcf_memory()]). Keep passwords out of `--memory`:
#' every user of the machine sees a command's arguments. Put the URL in
#' `DCF_MEMORY_URL`, or leave the password out of the URL and let PostgreSQL
#' find it in its password file (`~/.pgpass`, or `PGPASSFILE`) or a service
#' file (`postgresql:///?service=name`).
#'
#' Objective and space files (`--objective FILE`, `--space FILE`) are R code, run
#' with the user's rights as `source()` would run them: give only files you would
#' source. A run records its objective: `toy`, or the R file's path and SHA-256,
#' followed by the id of the [dcf_objective()] it defines, if any (a
#' [grasp_objective()]'s digests its part's mesh). `dcf resume --run N` continues
#' the run on that objective and refuses another one (a file that changed since,
#' before any of it runs, or a part re-exported since) unless `--force`.
#'
#' Under a locale that is not UTF-8 (cron's `LANG=C`), arguments that are valid UTF-8 are
#' read as UTF-8 (a task `café` is the same task from any shell), and file and URL
#' options as the bytes given, so that a file at a UTF-8 path is found.
#'
#' Ctrl-C (SIGINT) marks the run interrupted: `dcf resume` continues it at once,
#' on any host. SIGTERM and SIGHUP, which schedulers and `timeout` send, end R at
#' once (Rscript has no handler for them), leaving the run `running`: on the same
#' host `resume` sees its process gone and continues it at once; on another host
#' (a job requeued elsewhere) only once its heartbeat is `--stale-after` seconds
#' old (600 by default), or with `--force`. Have the scheduler send SIGINT first:
#' `timeout -s INT`, SLURM's `--signal=INT@60`, systemd's `KillSignal=SIGINT`.
#'
#' @param args Character vector of arguments, as from
#'   `commandArgs(trailingOnly = TRUE)`.
#' @returns The exit status, invisibly: 0 on success; 2 for bad input (a `dcf_error`,
#'   reported in one line, and a memory's wrong address or credentials,
#'   `dcf_error_memory_setup`); 3 when the memory can't be reached or stays locked
#'   (`dcf_error_memory_connect`: try again later); 4 for a tell of a point already told
#'   or abandoned (`dcf_error_proposal_told`: its outcome is recorded); 5 when another
#'   live process holds the run (`dcf_error_run_busy`); 130 when interrupted; 1 for any
#'   other failure.
#' @family batch
#' @export
#' @examples
#' dcf_cli("--help")
dcf_cli <- function(args = commandArgs(trailingOnly = TRUE)) {
  # A caller's mistake in R, not a command line's: an error, not an exit status.
  if (!is.character(args) || is.object(args) || anyNA(args)) {
    given <- if (is.character(args) && !is.object(args)) "one with a missing value" else what_was(args)
    dcf_abort("{.arg args} must be a character vector of command-line arguments, not {given}.",
              class = "argument")
  }
  the$interrupted_run <- NULL
  args <- cli_args_utf8(args)
  status <- tryCatch(
    {
      # A warning is said when it happens, in the command's words: Rscript would hold it
      # to the end, after the error it may explain, as "Warning message: In f(...)".
      withCallingHandlers(cli_dispatch(args), warning = function(w) {
        message("dcf: warning: ", cli_condition_line(w, args))
        invokeRestart("muffleWarning")
      })
    },
    dcf_cli_help = function(e) 0L,
    dcf_error = function(e) cli_fail(e, cli_exit_status(e), args),
    error = function(e) {
      # The reader of stdout went away (`dcf ... | head -1`): nobody is left to tell, and
      # the shell's status for a process ended by SIGPIPE is 141.
      if (grepl("ignoring SIGPIPE signal", conditionMessage(e), fixed = TRUE)) return(141L)
      cli_fail(e, 1L, args)
    },
    # Ctrl-C: the run is marked interrupted (run_optimization()); the shell's status for it.
    interrupt = function(e) {
      message(cli_interrupted_message(args, the$interrupted_run))
      130L
    }
  )
  invisible(status)
}

# What continues the work a Ctrl-C stopped: the run's resume, or the experiment's command
# again (its finished units are kept, its interrupted runs resumed).
cli_interrupted_message <- function(args, run = NULL) {
  # An experiment's unit stopped is resumed by the experiment, with the units after it.
  if (length(args) && identical(args[[1]], "experiment")) {
    return(paste("dcf: interrupted; the same command again continues the experiment",
                 "(its finished runs are kept)"))
  }
  if (is.null(run)) return("dcf: interrupted")
  sprintf("dcf: interrupted; run %d continues with `dcf resume --run %d`", run, run)
}

# A cell's controller loop acts on the status: 3, the memory is out of reach or locked (try
# again later); 4, the point was told already (its score is in: go on); 5, another live
# process holds the run (wait for it); 2, the command itself is wrong (stop).
cli_exit_status <- function(e) {
  if (inherits(e, "dcf_error_memory_connect") && !memory_error_lasting(e)) return(3L)
  if (inherits(e, "dcf_error_proposal_told")) return(4L)
  if (inherits(e, "dcf_error_run_busy")) return(5L)
  2L
}

cli_fail <- function(e, status, args) {
  message("dcf: error: ", cli_condition_line(e, args))
  status
}

# A condition's message in one line, in the command's words: the functions a command calls
# name their arguments (`port`, `run_id`), the shell user gave options (`--port`, `--run`).
cli_condition_line <- function(condition, args) {
  msg <- gsub("\\s+", " ", paste(cli::ansi_strip(conditionMessage(condition)), collapse = " "))
  command <- if (length(args)) args[[1]] else ""
  # A URL no --memory gave came from the environment: the message names where to fix it.
  if (!any(grepl("^--mem", args)) && nzchar(Sys.getenv("DCF_MEMORY_URL"))) {
    msg <- gsub("`url`", "`DCF_MEMORY_URL`", msg, fixed = TRUE)
  }
  if (command %in% names(cli_commands)) msg <- cli_name_options(msg, cli_command_options(command))
  trimws(msg)
}

# Arguments that an option feeds under another name than its own.
cli_option_aliases <- c(url = "--memory", run_id = "--run", proposal = "--run",
                        objective_id = "--objective", reason = "--abandon")

# `msg` with each argument a command's option gives, as cli marks it up (`port`), or as R
# code sets it (`force = TRUE`, `dcf_budget(init = )`), named as the option (`--port`).
cli_name_options <- function(msg, option_list) {
  flags <- unlist(lapply(option_list, function(o) stats::setNames(o@long_flag, o@dest)))
  aliases <- cli_option_aliases[cli_option_aliases %in% flags]
  flags <- c(flags, aliases[setdiff(names(aliases), names(flags))])
  for (arg in names(flags)) {
    code <- paste0("`", c(arg, paste(arg, "= TRUE"), paste0("dcf_budget(", arg, " = )")), "`")
    for (phrase in code) msg <- gsub(phrase, paste0("`", flags[[arg]], "`"), msg, fixed = TRUE)
  }
  msg
}

# Each command's options, for its parser and for naming them in its errors.
cli_command_options <- function(command) cli_command_function(command, "_options")()

# The commands and their one-line help: the one list of them. Command `reduce-bounds` runs
# cli_reduce_bounds(args) and parses cli_reduce_bounds_options() (cli_command_function()).
cli_commands <- c(
  optimize = "run one optimisation and record it in the memory",
  resume = "continue an interrupted run",
  experiment = "run or resume the paper's protocol on the object library",
  `reduce-bounds` = "reduce a task's bounds from its best iterations (Algorithm 1)",
  compare = "print the comparison table and tests of a saved experiment",
  report = "write an HTML or PDF report of a saved experiment",
  ask = "the next point to evaluate in a task's run driven from outside",
  tell = "record the score of an asked point",
  status = "where a run stands",
  dashboard = "serve the live dashboard of a memory"
)

# The command's exit status: 0, or 2 for no command at all (after the usage, on stderr, so
# a batch job that lost its arguments fails).
cli_dispatch <- function(args) {
  if (length(args) == 0L) {
    message(paste(utils::capture.output(cli_usage()), collapse = "\n"))
    dcf_abort("No command given.", class = "argument", call = NULL)
  }
  if (args[[1]] %in% c("-h", "--help", "help")) {
    # "dcf --help optimize" is the command's help; "dcf help bogus" names no command.
    if (length(args) >= 2L) {
      if (!args[[2]] %in% names(cli_commands)) cli_abort_unknown_command(args[[2]])
      return(cli_dispatch(c(args[[2]], "--help")))
    }
    cli_usage()
    return(0L)
  }
  command <- args[[1]]
  if (!command %in% names(cli_commands)) cli_abort_unknown_command(command)
  cli_command_function(command)(args[-1])
  0L
}

# The function of a command of cli_commands, by its name: cli_<command>, with "_" for "-",
# then `suffix`.
cli_command_function <- function(command, suffix = "") {
  get(paste0("cli_", gsub("-", "_", command, fixed = TRUE), suffix), mode = "function",
      envir = asNamespace("dcf"), inherits = FALSE)
}

cli_abort_unknown_command <- function(command) {
  dcf_abort(c("Unknown command {.val {command}}; commands: {.val {names(cli_commands)}}."),
            class = "argument", call = NULL)
}

cli_usage <- function() {
  lines <- c("Usage: dcf <command> [options]", "", "Commands:",
             sprintf("  %-13s %s", names(cli_commands), cli_commands),
             "", "Run 'dcf <command> --help' for a command's options.", "",
             "The memory: --memory URL, else the environment variable DCF_MEMORY_URL, else the",
             "SQLite file in the user's data folder. Keep passwords out of --memory (every user",
             "sees command lines): set DCF_MEMORY_URL, or give postgresql://user@host/db and",
             "let PostgreSQL read the password from ~/.pgpass (PGPASSFILE) or a service file",
             "(postgresql:///?service=name).")
  cat(lines, sep = "\n")
}

# Arguments come in the session's native encoding: under cron's LANG=C, R took a UTF-8
# `--task café` for bytes and stored "caf<c3><a9>", another task. Valid UTF-8 is read as
# UTF-8 in any locale.
cli_args_utf8 <- function(args) {
  utf8 <- validUTF8(args) & !grepl("^[[:ascii:]]*$", args, perl = TRUE)
  Encoding(args[utf8]) <- "UTF-8"
  args
}

# A file or URL option's value is for the file system, which takes the bytes given: marked
# UTF-8 under LANG=C, R would translate "café" to "caf<U+00E9>" and find no such file. The
# options that name files say so by their metavar (FILE, URL).
cli_path_options <- c("FILE", "URL")

cli_native_paths <- function(parsed, option_list) {
  for (o in option_list) {
    if (o@metavar %in% cli_path_options && is.character(parsed[[o@dest]])) {
      parsed[[o@dest]] <- as_path_bytes(parsed[[o@dest]])
    }
  }
  parsed
}

# A path as the bytes the file system holds, whatever encoding R had marked.
as_path_bytes <- function(path) {
  Encoding(path) <- "unknown"
  path
}

# getopt takes a unique prefix of a long flag for the flag (`--sc` for `--score`): each is
# written out in full first, so that the checks after see every option by its name (a
# prefix escaped the check for an option given twice: `--score 5 --sc 6` recorded 6).
cli_expand_prefixes <- function(args, option_list) {
  flags <- vapply(option_list, function(o) o@long_flag, character(1))
  vapply(args, function(a) {
    if (!startsWith(a, "--") || a == "--") return(a)
    name <- sub("=.*$", "", a)
    if (name %in% flags) return(a)
    hit <- flags[startsWith(flags, name)]
    if (length(hit) != 1L) return(a)
    paste0(hit, substring(a, nchar(name) + 1L))
  }, character(1), USE.NAMES = FALSE)
}

cli_parse <- function(option_list, args, prog) {
  args <- cli_expand_prefixes(args, option_list)
  # Whole-number options are read as text and checked here: optparse would truncate 2.5 to 2
  # and keep 1e400 or "abc" as a string for a later, R-worded error.
  whole <- vapply(option_list, function(o) identical(o@type, "integer"), logical(1))
  for (i in which(whole)) option_list[[i]]@type <- "character"
  parser <- optparse::OptionParser(usage = paste("dcf", prog, "[options]"),
                                   option_list = option_list)
  parsed <- tryCatch(
    suppressWarnings(optparse::parse_args(parser, args = cli_join_negative(args, option_list),
                                          positional_arguments = FALSE,
                                          print_help_and_exit = FALSE)),
    error = function(e) {
      # getopt's own words, without its call: "long flag "bogus" is invalid".
      reason <- sub("^Error in [^:]*: *", "", trimws(conditionMessage(e)))
      dcf_abort("Bad options for {.code dcf {prog}}: {reason}. See {.code dcf {prog} --help}.",
                class = "argument", call = NULL)
    }
  )
  # A command's --help is its whole output: optparse would quit R after printing it, which
  # would end the session of whoever called dcf_cli() from R.
  if (isTRUE(parsed$help)) {
    optparse::print_help(parser)
    rlang::abort(class = "dcf_cli_help")
  }
  for (o in option_list[whole]) parsed[[o@dest]] <- cli_whole_number(parsed[[o@dest]], o@long_flag)
  cli_check_once(args, option_list, prog)
  structure(cli_native_paths(parsed, option_list), class = "dcf_cli_options")
}

# An option given twice is a mistake to say, not one to settle: getopt keeps the last
# (`--score 5 --score 6` recorded 6).
cli_check_once <- function(args, option_list, prog) {
  flags <- vapply(option_list, function(o) o@long_flag, character(1))
  given <- sub("=.*$", "", args[startsWith(args, "--")])
  twice <- unique(given[duplicated(given) & given %in% flags])
  if (length(twice)) {
    dcf_abort("Bad options for {.code dcf {prog}}: {.arg {twice}} given more than once.",
              class = "argument", call = NULL)
  }
}

# A list's `$` matches partially: an option left out (`--object`, NULL, so absent) would be
# read as a longer one that is given (`--objective`). The parsed options match exactly.
#' @export
#' @noRd
`$.dcf_cli_options` <- function(x, name) x[[name, exact = TRUE]]

# getopt reads "--score -5" as two flags: a negative number after an option that takes a
# value is joined to it ("--score=-5"), so negative scores and seeds can be given as words.
cli_join_negative <- function(args, option_list) {
  valued <- unlist(lapply(option_list, function(o) if (o@action == "store") o@long_flag))
  out <- character()
  i <- 1L
  while (i <= length(args)) {
    if (args[[i]] %in% valued && i < length(args) &&
        grepl("^-([0-9]|\\.[0-9])", args[[i + 1L]])) {
      out <- c(out, paste0(args[[i]], "=", args[[i + 1L]]))
      i <- i + 2L
    } else {
      out <- c(out, args[[i]])
      i <- i + 1L
    }
  }
  out
}

# A whole-number option's text as an integer, or a one-line error naming the option.
cli_whole_number <- function(value, flag) {
  if (is.null(value) || is.integer(value)) return(value)
  number <- if (grepl("^[+-]?[0-9]+$", value)) suppressWarnings(as.numeric(value)) else NA
  if (is.na(number)) {
    dcf_abort("{.arg {flag}} must be a whole number, not {.val {value}}.", class = "argument",
              call = NULL)
  }
  if (abs(number) > .Machine$integer.max) {
    dcf_abort("{.arg {flag}} must be a whole number from -{(.Machine$integer.max)} to {(.Machine$integer.max)} (R's integer range), not {value}.",
              class = "argument", call = NULL)
  }
  as.integer(number)
}

cli_optimize_options <- function() {
  list(
    optparse::make_option("--objective", default = "toy", metavar = "FILE",
                          help = paste("'toy' or an R file (run as R code) defining `objective`",
                                       "(and optionally `space`) [%default]")),
    optparse::make_option("--task", default = NULL, help = "task name (default: the objective's)"),
    optparse::make_option("--object", default = NULL, help = "object the task is about"),
    optparse::make_option("--strategy", default = "raw",
                          help = "raw, tl, ml, ml+tl or auto (guarded transfer) [%default]"),
    optparse::make_option("--reference", default = NULL, help = "known task to learn from"),
    cli_similarity_option(),
    cli_memory_option(),
    optparse::make_option("--seed", type = "integer", default = NULL, help = "random seed"),
    optparse::make_option("--init", type = "integer", default = 10L, help = "initial points [%default]"),
    optparse::make_option("--infill", type = "integer", default = 20L, help = "infill iterations [%default]"),
    optparse::make_option("--final", type = "integer", default = 10L, help = "final evaluations [%default]"),
    optparse::make_option("--transfer", type = "integer", default = NULL,
                          help = "transferred points [3, or init - 1 when init is 3 or less]"),
    optparse::make_option("--progress", action = "store_true", default = FALSE, help = "show progress")
  )
}

cli_optimize <- function(args) {
  opts <- cli_parse(cli_optimize_options(), args, "optimize")
  # What needs no objective is checked before the objective file runs or the memory opens.
  check_strategy(opts$strategy, call = NULL)
  settings <- cli_settings(opts) %||% dcf_settings()
  sizes <- list(init = opts$init, infill = opts$infill, final = opts$final,
                transfer = opts$transfer)
  budget <- do.call(dcf_budget, Filter(Negate(is.null), sizes))
  check_strategy_budget(opts$strategy, budget, call = NULL)
  cli_warn_transfer_ignored(opts$strategy, opts$transfer)
  target <- cli_objective(opts$objective)
  # The budget against the file's space before the memory is opened, or made.
  check_space(target$space, arg = "space", call = NULL)
  check_budget(budget, target$space, call = NULL)
  memory <- cli_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  # A run that measured nothing is the command's error (exit 2), said after its summary.
  unscored <- NULL
  run <- withCallingHandlers(dcf_optimize(
    target$objective, space = target$space, task = opts$task %||% target$task,
    strategy = opts$strategy, reference = opts$reference, object = opts$object,
    budget = budget, seed = opts$seed, progress = opts$progress, memory = memory,
    objective_id = target$id, settings = settings
  ), dcf_warning_run_unscored = function(w) {
    unscored <<- w
    invokeRestart("muffleWarning")
  })
  print(summary(run))
  # On stdout with the summary: the run's id is what a batch job needs next.
  cat(cli::format_inline("Recorded as run {run$run_id} of {shown_name(run$task)} in {memory_dialect(memory)$describe(memory)}."),
      "\n", sep = "")
  if (!is.null(unscored)) {
    dcf_abort(c(escape_braces(conditionMessage(unscored)), i = "Fix the objective, then run again."),
              class = "objective", call = NULL)
  }
  invisible(run)
}

# dcf_budget() always holds a number of points to transfer, which raw and ml runs leave
# alone: only an explicit --transfer says the user meant transfer, and is warned of.
cli_warn_transfer_ignored <- function(strategy, transfer) {
  if (is.null(strategy) || is.null(transfer) ||
      "transfer" %in% strategy_components[[strategy]]) return(invisible())
  dcf_warn(c("Strategy {.val {strategy}} transfers no points: {.arg --transfer} is ignored.",
             i = "Give {.arg --strategy} {.val tl}, {.val ml+tl} or {.val auto} to transfer them."),
           class = "transfer_ignored")
}

# An objective by name, or from an R file that defines `objective`; `id` is what the run
# records: the name, or the file's path and the SHA-256 of its content. A dcf_objective()
# brings its space and its id (the default task) as it does to dcf_optimize(); a `space`
# the file defines beside it is the one searched, as dcf_optimize(space =) would be.
cli_objective <- function(spec) {
  if (identical(spec, "toy")) {
    return(list(objective = toy_objective(), space = grasp_space(), task = "toy", id = "toy"))
  }
  if (!file.exists(spec) || dir.exists(spec)) {
    what <- if (dir.exists(spec)) "is a folder" else "does not exist"
    dcf_abort("{.arg --objective} must be {.val toy} or an R file; {.file {spec}} {what}.",
              class = "objective", call = NULL)
  }
  env <- cli_source(spec, "objective")
  if (!is.function(env$objective)) {
    # Written as the code the file holds: a bare `objective` would read as the option
    # --objective (cli_name_options()).
    dcf_abort("{.file {spec}} must define a function: {.code objective <- function(x) ...}.",
              class = "objective", call = NULL)
  }
  own <- if (is_objective(env$objective)) env$objective
  # The task and the id are text the memory stores: UTF-8, like a --task given.
  list(objective = env$objective, space = env$space %||% own$space %||% grasp_space(),
       task = own$id %||% cli_args_utf8(tools::file_path_sans_ext(basename(spec))),
       id = cli_objective_id(cli_args_utf8(cli_file_id(spec)), own$id))
}

# What a run of an objective file records: the file's id, and the id of the dcf_objective()
# it defines, which digests what the file's code reads (a grasp_objective()'s mesh): a run
# resumes on the part it started on, not only on the same code.
cli_objective_id <- function(file_id, own_id = NULL) {
  if (is.null(own_id)) return(file_id)
  paste0(file_id, " with ", own_id)
}

# The file's id in a recorded objective id (see cli_objective_id()); NULL for no file's.
cli_objective_file_part <- function(id) {
  pattern <- "^(file:.*#sha256:[0-9a-f]{64})( with .*)?$"
  if (is.null(id) || is.na(id) || !grepl(pattern, id)) return(NULL)
  sub(pattern, "\\1", id)
}

# The definitions of an objective or space file (`what`), evaluated where dcf's functions
# are found as in a session that attached it: the command line does not attach dcf, and a
# file written as the help shows it (`dcf_space(...)`, not `dcf::dcf_space(...)`) must work.
cli_source <- function(file, what) {
  ns <- asNamespace("dcf")
  exports <- mget(getNamespaceExports(ns), envir = ns, inherits = FALSE)
  env <- new.env(parent = list2env(exports, parent = globalenv()))
  tryCatch(sys.source(file, envir = env), error = function(e) {
    dcf_abort("Can't read the {what} file {.file {file}}: {conditionMessage(e)}",
              class = what, call = NULL)
  })
  env
}

cli_file_id <- function(path) {
  path <- normalizePath(path, mustWork = TRUE)
  paste0("file:", path, "#sha256:", digest::digest(file = path, algo = "sha256"))
}

# The objective a run recorded: "toy", or the path of its file (NULL if unknown).
cli_recorded_objective <- function(id) {
  if (is.null(id) || is.na(id)) return(NULL)
  if (identical(id, "toy")) return("toy")
  file <- cli_objective_file_part(id)
  if (!is.null(file)) return(as_path_bytes(substring(objective_id_source(file), 6L)))
  NULL
}

cli_similarity_option <- function() {
  optparse::make_option("--similarity", default = NULL, help = paste(
    "how a run given no --reference picks one: the task of the object most similar to",
    "--object by 'shape' or by class 'label' [shape]"
  ))
}

# The settings a command's --similarity asks for; NULL when it is not given.
cli_settings <- function(opts) {
  if (is.null(opts$similarity)) return(NULL)
  dcf_settings(similarity = opts$similarity)
}

cli_memory_option <- function() {
  optparse::make_option("--memory", default = NULL, metavar = "URL", help = paste(
    "memory URL (default: DCF_MEMORY_URL, else the SQLite file). Keep passwords out of it:",
    "other users see command lines. Set DCF_MEMORY_URL, or give a URL without password",
    "(postgresql://user@host/db) and let PostgreSQL read it from ~/.pgpass (PGPASSFILE) or",
    "a service file (postgresql:///?service=name)"
  ))
}

# The memory of --memory; a password in it is visible to every user in the process list.
# A command that only reads opens the memory read-only, as the dashboard does: a memory that
# this user may read but not write beside (a lab's, owned by the robot's account) is read.
cli_memory <- function(url, read_only = FALSE) {
  if (!is.null(url) && !identical(memory_redact_url(url), url)) {
    dcf_warn(c("{.arg --memory} holds a password, which other users can see in the process list.",
               i = "Set {.envvar DCF_MEMORY_URL}, or use PostgreSQL's password or service file."),
             class = "password")
  }
  if (read_only) return(memory_open_read_only(url %||% memory_default_url(create = FALSE)))
  dcf_memory(url)
}

# The memory of --memory for commands that read what is already there (tell, status): a
# SQLite file that does not exist, or is empty, is refused before anything is created (opening
# it would make an empty memory, and report the run unknown from it).
cli_existing_memory <- function(option, read_only = FALSE) {
  given <- !is.null(option) || nzchar(Sys.getenv("DCF_MEMORY_URL"))
  url <- option %||% memory_default_url(create = FALSE)
  spec <- memory_parse_url(url, call = NULL)
  missing <- identical(spec$dialect, "sqlite") && !identical(spec$path, ":memory:") &&
    !isTRUE(file.size(spec$path) > 0)
  if (missing) {
    where <- if (given) "{.file {spec$path}}" else "{.file {spec$path}}, the default memory"
    dcf_abort(paste0("There is no memory at ", where, ": {.arg --memory} must name an existing one."),
              class = "memory_missing", call = NULL)
  }
  # The option, not the URL it resolved to: a password from DCF_MEMORY_URL is no one's to see.
  cli_memory(option, read_only = read_only)
}

cli_resume_options <- function() {
  list(
    optparse::make_option("--run", type = "integer", default = NULL, help = "run id"),
    optparse::make_option("--objective", default = NULL, metavar = "FILE",
                          help = "as for optimize (default: the objective the run recorded)"),
    cli_memory_option(),
    optparse::make_option("--force", action = "store_true", default = FALSE,
                          help = paste("continue with another objective than the recorded one,",
                                       "or take the run from a live process")),
    optparse::make_option("--stale-after", dest = "stale_after", type = "integer",
                          default = stale_after_default,
                          help = paste("take over a run left running on another host once its",
                                       "heartbeat is this many seconds old [default %default]")),
    optparse::make_option("--progress", action = "store_true", default = FALSE,
                          help = "show progress")
  )
}

cli_resume <- function(args) {
  opts <- cli_parse(cli_resume_options(), args, "resume")
  if (is.null(opts$run)) dcf_abort("{.arg --run} is required.", class = "argument", call = NULL)
  memory <- cli_existing_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  recorded <- memory_run_info(memory, opts$run, call = NULL)$objective
  spec <- opts$objective %||% cli_recorded_objective(recorded)
  if (is.null(spec)) {
    dcf_abort(c("Run {opts$run} recorded no objective the command line knows.",
                i = "Give it with {.arg --objective}."), class = "objective", call = NULL)
  }
  if (is.null(opts$objective) && !identical(spec, "toy") && !file.exists(spec)) {
    dcf_abort(c("Run {opts$run} recorded the objective file {.file {spec}}, which no longer exists.",
                i = "Give the objective with {.arg --objective} (and {.arg --force} if it is another one)."),
              class = "objective", call = NULL)
  }
  # An objective file is R code: one that changed since the run recorded it is refused
  # before it runs, not after.
  if (!identical(spec, "toy") && file.exists(spec)) {
    check_same_objective(opts$run, cli_objective_file_part(recorded) %||% recorded,
                         cli_args_utf8(cli_file_id(spec)), opts$force, call = NULL)
  }
  target <- cli_objective(spec)
  run <- dcf_resume(opts$run, target$objective, memory = memory, progress = opts$progress,
                    objective_id = target$id, force = opts$force,
                    stale_after = opts$stale_after)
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
    optparse::make_option("--reference-runs", type = "integer", default = NULL,
                          dest = "reference_runs",
                          help = "raw runs per reference [as many as --runs]"),
    optparse::make_option("--init", type = "integer", default = 10L, help = "[%default]"),
    optparse::make_option("--infill", type = "integer", default = 20L, help = "[%default]"),
    optparse::make_option("--final", type = "integer", default = 10L, help = "[%default]"),
    optparse::make_option("--seed", type = "integer", default = 1L, help = "[%default]"),
    optparse::make_option("--name", default = "dcf", help = "experiment name [%default]"),
    optparse::make_option("--workers", type = "integer", default = 1L,
                          help = "parallel worker processes [%default]"),
    optparse::make_option("--out", default = "experiment.rds", metavar = "FILE",
                          help = "result file [%default]"),
    cli_memory_option()
  )
}

cli_experiment <- function(args) {
  opts <- cli_parse(cli_experiment_options(), args, "experiment")
  objective <- switch(opts$objective, landscape = landscape_objective, grasp = grasp_objective,
    dcf_abort("{.arg --objective} must be {.val landscape} or {.val grasp}.",
              class = "objective", call = NULL))
  targets <- cli_targets(opts$targets)
  check_writable_file(opts$out, "--out", call = NULL)
  if (opts$workers < 1L) {
    dcf_abort("{.arg --workers} must be at least 1, not {opts$workers}.", class = "argument",
              call = NULL)
  }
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
    reference_runs = opts$reference_runs %||% opts$runs, objective = objective,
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

cli_reduce_bounds_options <- function() {
  list(
    optparse::make_option("--task", default = NULL,
                          help = "task name (a group: comma-separated)"),
    optparse::make_option("--top", type = "double", default = 0.35, help = "[%default]"),
    optparse::make_option("--seed", type = "integer", default = NULL, help = "random seed"),
    cli_memory_option()
  )
}

cli_reduce_bounds <- function(args) {
  opts <- cli_parse(cli_reduce_bounds_options(), args, "reduce-bounds")
  if (is.null(opts$task)) dcf_abort("{.arg --task} is required.", class = "argument", call = NULL)
  memory <- cli_existing_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  bounds <- dcf_reduce_bounds(trimws(strsplit(opts$task, ",")[[1]]), memory, top = opts$top,
                              seed = opts$seed)
  print(bounds)
  invisible(bounds)
}

cli_read_experiment <- function(file) {
  if (is.null(file) || !file.exists(file) || dir.exists(file)) {
    dcf_abort("{.arg --experiment} must name a file saved by {.code dcf experiment}; {.file {file}} is not one.",
              class = "argument", call = NULL)
  }
  ex <- tryCatch(readRDS(file), error = function(e) NULL)
  if (!inherits(ex, "dcf_experiment")) {
    dcf_abort("{.file {file}} holds no experiment.", class = "argument", call = NULL)
  }
  ex
}

cli_compare_options <- function() {
  list(optparse::make_option("--experiment", default = "experiment.rds", metavar = "FILE",
                             help = "[%default]"))
}

cli_compare <- function(args) {
  opts <- cli_parse(cli_compare_options(), args, "compare")
  cmp <- dcf_compare(cli_read_experiment(opts$experiment))
  print(cmp)
  invisible(cmp)
}

cli_report_options <- function() {
  list(
    optparse::make_option("--experiment", default = "experiment.rds", metavar = "FILE",
                          help = "[%default]"),
    optparse::make_option("--output", default = "report.html", metavar = "FILE",
                          help = "report file, .html or .pdf [%default]")
  )
}

cli_report <- function(args) {
  opts <- cli_parse(cli_report_options(), args, "report")
  check_writable_file(opts$output, "--output", call = NULL)
  file <- dcf_report(cli_read_experiment(opts$experiment), opts$output)
  cli::cli_text("Wrote {.file {file}}.")
  invisible(file)
}

# Ask/tell from the shell. Every option is checked before the memory is opened, so bad
# input exits 2 without touching it.

cli_ask_options <- function() {
  list(
    optparse::make_option("--task", default = NULL, help = "task name (required)"),
    optparse::make_option("--strategy", default = NULL,
                          help = "raw, tl, ml, ml+tl or auto (guarded transfer) [raw]"),
    optparse::make_option("--reference", default = NULL, help = "known task to learn from"),
    cli_similarity_option(),
    optparse::make_option("--object", default = NULL, help = "object the task is about"),
    optparse::make_option("--space", default = NULL, metavar = "FILE",
                          help = "R file (run as R code) defining `space` (default: grasp_space())"),
    optparse::make_option("--seed", type = "integer", default = NULL, help = "random seed"),
    optparse::make_option("--init", type = "integer", default = NULL, help = "initial points [10]"),
    optparse::make_option("--infill", type = "integer", default = NULL,
                          help = "infill iterations [20]"),
    optparse::make_option("--final", type = "integer", default = NULL,
                          help = "final evaluations [10]"),
    optparse::make_option("--transfer", type = "integer", default = NULL,
                          help = "transferred points [3, or init - 1 when init is 3 or less]"),
    optparse::make_option("--objective", default = NULL,
                          help = "name of the black box, recorded with the run"),
    optparse::make_option("--trials", type = "integer", default = NULL,
                          help = "trials (e.g. grasps) per evaluation, recorded with the run"),
    optparse::make_option("--format", default = "json", help = "json or env [%default]"),
    cli_memory_option()
  )
}

cli_ask <- function(args) {
  opts <- cli_parse(cli_ask_options(), args, "ask")
  cli_require(opts, "task")
  format <- cli_format(opts$format, c("json", "env"))
  ask <- list(task = opts$task, reference = opts$reference, object = opts$object,
              seed = opts$seed, objective_id = opts$objective, trials = opts$trials)
  if (!is.null(opts$trials) && opts$trials < 1) {
    dcf_abort("{.arg --trials} must be at least 1.", class = "argument", call = NULL)
  }
  if (!is.null(opts$strategy)) ask$strategy <- check_strategy(opts$strategy, call = NULL)
  ask$settings <- cli_settings(opts)
  cli_warn_transfer_ignored(ask$strategy, opts$transfer)
  if (!is.null(opts$space)) ask$space <- cli_space(opts$space)
  sizes <- opts[intersect(c("init", "infill", "final", "transfer"), names(opts))]
  if (length(sizes)) ask$budget <- do.call(dcf_budget, sizes)
  # Without --space the budget can only be checked against the space once the memory says
  # whether an open run (with its own space) is continued: dcf_ask() does that.
  if (!is.null(ask$budget) && !is.null(ask$space)) check_budget(ask$budget, ask$space, call = NULL)
  memory <- dcf_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  # Checked before the ask records its point, which the shell could not then read.
  if (format == "env") {
    space <- ask$space %||% memory_task_get(memory, opts$task)$space %||% grasp_space()
    cli_check_env_names(space_names(space))
  }
  proposal <- do.call(dcf_ask, c(Filter(Negate(is.null), ask), list(memory = memory)))
  cat(switch(format, json = cli_proposal_json(proposal), env = cli_proposal_env(proposal)),
      sep = "\n")
  invisible(proposal)
}

# `--format env` writes name=value lines: the names must be shell names, and not the
# proposal's own fields.
cli_check_env_names <- function(names) {
  bad <- names[!grepl("^[A-Za-z_][A-Za-z0-9_]*$", names) |
                 names %in% c("run_id", "iteration", "phase")]
  if (length(bad)) {
    dcf_abort("{.arg --format env} needs parameter names that are shell names; {.val {bad}} {?is/are} not.",
              class = "argument", call = NULL)
  }
}

cli_require <- function(opts, name) {
  if (is.null(opts[[name]])) {
    dcf_abort("{.arg --{name}} is required.", class = "argument", call = NULL)
  }
}

cli_format <- function(format, allowed) {
  if (!format %in% allowed) {
    dcf_abort("{.arg --format} must be {.or {.val {allowed}}}, not {.val {format}}.",
              class = "argument", call = NULL)
  }
  format
}

cli_space <- function(file) {
  if (!file.exists(file)) {
    dcf_abort("{.arg --space} must be an R file; {.file {file}} does not exist.",
              class = "space", call = NULL)
  }
  env <- cli_source(file, "space")
  if (!inherits(env$space, "dcf_space")) {
    dcf_abort("{.file {file}} must define its space: {.code space <- dcf_space(...)}.", class = "space",
              call = NULL)
  }
  env$space
}

cli_number_json <- function(x) if (is.na(x)) "null" else sprintf_c("%.17g", x)

cli_string_json <- function(x) as.character(jsonlite::toJSON(x, auto_unbox = TRUE))

cli_proposal_json <- function(p) {
  params <- paste0(vapply(names(p$parameters), cli_string_json, character(1)), ":",
                   vapply(p$parameters, cli_number_json, character(1)), collapse = ",")
  paste0("{\"run_id\":", p$run_id, ",\"task\":", cli_string_json(p$task),
         ",\"iteration\":", p$iteration, ",\"phase\":", cli_string_json(p$phase),
         ",\"parameters\":{", params, "},\"predicted\":", cli_number_json(p$predicted),
         ",\"predicted_se\":", cli_number_json(p$predicted_se), "}")
}

cli_proposal_env <- function(p) {
  names <- names(p$parameters)
  cli_check_env_names(names)
  c(paste0("run_id=", p$run_id), paste0("iteration=", p$iteration), paste0("phase=", p$phase),
    paste0(names, "=", vapply(p$parameters, cli_number_json, character(1))))
}

cli_tell_options <- function() {
  list(
    optparse::make_option("--run", type = "integer", default = NULL, help = "run id (required)"),
    optparse::make_option("--iteration", type = "integer", default = NULL,
                          help = "iteration told (required)"),
    optparse::make_option("--score", default = NULL, help = "the score observed"),
    optparse::make_option("--abandon", default = NULL,
                          help = "give the point up, for this reason (instead of --score)"),
    optparse::make_option("--phase", default = NULL, help = "the phase told, checked"),
    optparse::make_option("--details", default = NULL, metavar = "FILE",
                          help = "JSON file of details to record with the evaluation"),
    optparse::make_option("--executed", default = NULL, metavar = "NAME=VALUE,...",
                          help = paste("the point the cell actually ran, when it differs from",
                                       "the one asked (e.g. force=15,speed=0.4)")),
    cli_memory_option()
  )
}

# A decimal number given on the command line, or NA: as.numeric() would also read "0x10"
# as 16.
cli_decimal <- function(x) {
  decimal <- "^[+-]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][+-]?[0-9]+)?$"
  if (grepl(decimal, x)) as.numeric(x) else NA_real_
}

# --executed "force=15,speed=0.4" as a named vector, checked by dcf_tell() against the space.
cli_executed <- function(text) {
  pairs <- strsplit(strsplit(text, ",", fixed = TRUE)[[1]], "=", fixed = TRUE)
  ok <- length(pairs) > 0L && all(lengths(pairs) == 2L)
  values <- if (ok) vapply(pairs, function(p) cli_decimal(trimws(p[[2]])), numeric(1))
  if (!ok || !all(is.finite(values))) {
    dcf_abort(c("{.arg --executed} must be {.code name=value} pairs of finite numbers, separated by commas.",
                x = "Not {.val {text}}."),
              class = "argument", call = NULL)
  }
  stats::setNames(values, trimws(vapply(pairs, `[[`, "", 1L)))
}

cli_tell <- function(args) {
  opts <- cli_parse(cli_tell_options(), args, "tell")
  cli_require(opts, "run")
  cli_require(opts, "iteration")
  if (is.null(opts$score) == is.null(opts$abandon)) {
    dcf_abort("Give either {.arg --score} or {.arg --abandon}.", class = "argument", call = NULL)
  }
  if (!is.null(opts$abandon) && (!is.null(opts$details) || !is.null(opts$executed))) {
    dcf_abort("{.arg --details} and {.arg --executed} go with a {.arg --score}; an abandoned point records its reason only.",
              class = "argument", call = NULL)
  }
  executed <- if (!is.null(opts$executed)) cli_executed(opts$executed)
  score <- NULL
  if (!is.null(opts$score)) {
    score <- cli_decimal(opts$score)
    if (!is.finite(score)) {
      dcf_abort("{.arg --score} must be a finite number, not {.val {opts$score}}.",
                class = "argument", call = NULL)
    }
  }
  details <- if (!is.null(opts$details)) cli_details(opts$details)
  memory <- cli_existing_memory(opts$memory)
  on.exit(dcf_memory_close(memory), add = TRUE)
  status <- if (is.null(score)) {
    dcf_abandon(opts$run, opts$iteration, reason = opts$abandon, phase = opts$phase,
                memory = memory)
  } else {
    dcf_tell(opts$run, opts$iteration, score = score, details = details, phase = opts$phase,
             executed = executed, memory = memory)
  }
  print(status)
  invisible(status)
}

cli_details <- function(file) {
  if (!file.exists(file)) {
    dcf_abort("{.arg --details} must be a JSON file; {.file {file}} does not exist.",
              class = "argument", call = NULL)
  }
  details <- tryCatch(with_c_numeric(jsonlite::fromJSON(file, simplifyVector = TRUE)),
                      error = function(e) {
                        dcf_abort("{.file {file}} is not valid JSON: {conditionMessage(e)}",
                                  class = "argument", call = NULL)
                      })
  if (!is.list(details) || is.null(names(details))) {
    dcf_abort("{.file {file}} must hold a JSON object.", class = "argument", call = NULL)
  }
  details
}

cli_status_options <- function() {
  list(
    optparse::make_option("--run", type = "integer", default = NULL, help = "run id (required)"),
    cli_memory_option()
  )
}

cli_status <- function(args) {
  opts <- cli_parse(cli_status_options(), args, "status")
  cli_require(opts, "run")
  memory <- cli_existing_memory(opts$memory, read_only = TRUE)
  on.exit(dcf_memory_close(memory), add = TRUE)
  status <- dcf_status(opts$run, memory)
  print(status)
  invisible(status)
}

cli_dashboard_options <- function() {
  list(
    cli_memory_option(),
    optparse::make_option("--experiment", default = NULL, metavar = "FILE",
                          help = paste("an experiment saved by `dcf experiment`, to compare",
                                       "as its runs finish")),
    optparse::make_option("--port", type = "integer", default = 8080L, help = "[%default]"),
    optparse::make_option("--host", default = "127.0.0.1",
                          help = paste("address to listen on [%default: this machine only;",
                                       "the dashboard has no login, see ?dcf_dashboard]"))
  )
}

cli_dashboard <- function(args) {
  opts <- cli_parse(cli_dashboard_options(), args, "dashboard")
  # Read (as compare and report read it) before the server starts, so a wrong file exits 2.
  experiment <- if (!is.null(opts$experiment)) cli_read_experiment(opts$experiment)
  dcf_dashboard(opts$memory, experiment = experiment, port = opts$port, host = opts$host,
                launch.browser = FALSE)
}
