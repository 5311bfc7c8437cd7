# The one way dcf signals errors, warnings and messages: classed conditions in a
# hierarchy (one table below), built on cli, so callers (and the optimisation loop) can
# catch them by class.

# Every condition class dcf raises, its parent and when it is raised. dcf_abort() builds a
# condition's class vector by walking the parents; ?dcf_conditions is written from it.
# Argument errors (bad input, raised before any evaluation is spent) all inherit
# dcf_error_argument; runtime failures (the memory, Python, an evaluation, a missing
# reference) do not, so a handler that retries a failed query never swallows a typo.
dcf_condition_table <- data.frame(
  class = c(
    "dcf_error", "dcf_error_argument", "dcf_error_space", "dcf_error_names",
    "dcf_error_bounds", "dcf_error_budget", "dcf_error_objective", "dcf_error_strategy",
    "dcf_error_seed", "dcf_error_memory_url", "dcf_error_mesh",
    "dcf_error_memory", "dcf_error_memory_connect", "dcf_error_memory_query",
    "dcf_error_schema",
    "dcf_error_reference", "dcf_error_resume", "dcf_error_evaluation", "dcf_error_python",
    "dcf_error_pybullet", "dcf_error_worker", "dcf_error_cache_full", "dcf_error_run_busy",
    "dcf_error_objective_mismatch",
    "dcf_error_objective_changed",
    "dcf_error_proposal", "dcf_error_proposal_unknown", "dcf_error_proposal_told",
    "dcf_error_proposal_phase", "dcf_error_dashboard", "dcf_error_memory_missing",
    "dcf_error_memory_locked", "dcf_error_memory_foreign", "dcf_error_memory_full",
    "dcf_error_memory_moved", "dcf_error_memory_duplicate", "dcf_error_memory_setup",
    "dcf_error_report",
    "dcf_warning", "dcf_warning_memory", "dcf_warning_bounds_degenerate",
    "dcf_warning_password", "dcf_warning_guard_foregone", "dcf_warning_details",
    "dcf_warning_reference_ignored", "dcf_warning_run_unscored", "dcf_warning_guard_blind",
    "dcf_warning_part_small", "dcf_warning_part_hulls", "dcf_warning_part_bodies",
    "dcf_warning_reference_empty", "dcf_warning_objective_unchecked",
    "dcf_warning_task_undigested", "dcf_warning_memory_locale", "dcf_warning_transfer_ignored",
    "dcf_warning_part_wide", "dcf_warning_criterion_undefined"
  ),
  parent = c(
    NA, "dcf_error", rep("dcf_error_argument", 9),
    "dcf_error", rep("dcf_error_memory", 3),
    "dcf_error", "dcf_error", "dcf_error", "dcf_error", "dcf_error_python",
    "dcf_error", "dcf_error", "dcf_error", "dcf_error_objective", "dcf_error",
    "dcf_error", rep("dcf_error_proposal", 3), "dcf_error", "dcf_error_argument",
    "dcf_error_memory_connect", "dcf_error_memory_connect", "dcf_error_memory_connect",
    "dcf_error_memory", "dcf_error_memory", "dcf_error_memory_connect", "dcf_error",
    NA, rep("dcf_warning", 18)
  ),
  raised = c(
    "Every error dcf raises.",
    "A bad argument to an exported function, before any evaluation is spent.",
    "A parameter space that is malformed, or not the task's stored space.",
    "Parameter names that are missing, repeated, invalid or clash with reader columns.",
    "Bounds or a search box outside `0 <= lower < upper <= 1`, or of other parameters.",
    "A budget not built by `dcf_budget()`, or too small for the space.",
    "An objective that is not a function (or a `dcf_objective()`), or a malformed one.",
    "A strategy (or experimental condition) other than raw, tl, ml, ml+tl, auto.",
    "A seed that is not `NULL` or a whole number within R's integer range.",
    "A memory URL that is malformed (e.g. a bare file name).",
    paste("A mesh file that can't be read, has no faces, is not a closed surface, crashes",
          "the convex decomposition, or, once scaled, is too large for the simulated cell or",
          "too small for its planner to see (checked by `grasp_objective()` before any",
          "evaluation)."),
    "The memory failed: an unknown run or task, a refused write, a value it can't store.",
    "The memory can't be opened or reached, or the connection was lost.",
    "The memory couldn't carry out a query.",
    paste("The memory's schema is newer than this dcf, or lacks versions below its latest",
          "(a development dcf's), or the database is another program's."),
    paste("No usable reference task: none given or found, unknown, its bounds don't fit, or",
          "no scored initial design to take the guard's baseline from."),
    "A run that can't be resumed (already finished).",
    "An evaluation failed under `on_error = \"stop\"`, or the simulation failed.",
    "Python (or a Python module dcf needs) can't be started or imported.",
    "The bin-picking simulation needs pybullet, which can't be imported.",
    paste("The simulation's worker process was killed from outside (signal 9 or 15: another",
          "process, the system out of memory) while it checked a mesh, or it died or hung",
          "while starting: not the mesh's fault (`grasp_objective()`); or a parallel worker",
          "of `dcf_experiment()` died (its units done are kept)."),
    paste("The disk of the simulation's cache directory is full (or over quota) while a",
          "part is prepared: not the mesh's fault (`grasp_objective()`)."),
    paste("A run belongs to a live process (a resume refused), or this process lost it to",
          "another one (it stops and leaves the run's status alone); names the owner."),
    "A run is resumed with another objective than the one it recorded.",
    paste("An objective can no longer evaluate what it was built for (its mesh file changed",
          "since): the run stops, its evaluations kept, rather than mix two parts."),
    "An ask/tell run can't take this tell or ask (e.g. the run is no longer running).",
    "A tell of an iteration the run was never asked for, or of another point.",
    "A tell of an iteration that is already told or abandoned.",
    "A tell with another phase than the asked point's.",
    "The dashboard can't start (shiny is missing, or its port is taken).",
    paste("A command that reads an existing memory (`dcf tell`, `dcf status`) is given a SQLite",
          "file that does not exist or is empty."),
    paste("Another process held the memory's lock past the busy timeout (SQLite), or",
          "PostgreSQL's `lock_timeout` or `statement_timeout` ended a query: like a memory",
          "out of reach, a run holds its evaluation until the lock is free."),
    paste("The memory's SQLite file is not a database: no wait opens it (the command line",
          "exits 2, not 3)."),
    paste("The disk of a SQLite memory, or of a PostgreSQL server, is full (or fails to",
          "write): like a memory out of reach, a run holds its evaluation until there is",
          "room, then says to free space."),
    paste("A SQLite memory's file was deleted or replaced while a run wrote to it: the run",
          "stops, and what the old file held is saved beside the path, to resume from."),
    paste("An evaluation of an iteration the run already holds; in a run's loop, written by",
          "another process that ignores run ownership (then `dcf_error_run_busy`)."),
    paste("The memory's address or credentials are wrong, which no wait mends: a SQLite",
          "file's folder that does not exist, a path that is a folder, a default folder",
          "that can't be made, a SQLite memory this user can't write opened to record, a",
          "PostgreSQL password, role or database refused (the command line exits 2, not 3)."),
    "A report that pandoc (or LaTeX, for a PDF) failed to render (`dcf_report()`).",
    "Every warning dcf raises.",
    "A stopped run could not be marked as stopped in the memory.",
    "Algorithm 1 kept a parameter's old bounds: the new ones would have no width.",
    "A memory URL on the command line holds a password, which other users can see.",
    paste("A guarded run's reference points all scored no better than the trust check's",
          "baseline there: the guard will distrust the reference (a negated cost from 0)."),
    paste("An objective's details hold values the memory can't store (an environment, a",
          "function): they are recorded as their type, with the evaluation."),
    "A reference given to a `\"raw\"` run, which learns from none: the run ignores it.",
    "Every evaluation of a run failed: it finishes, measured nothing, and transfer leaves it out.",
    paste("A guarded run's baseline is so far below the reference's scores that a typical point",
          "would pass the trust check (a score with an offset, measured from 0)."),
    paste("A part that, once scaled, shows the grasp planner a surface it takes only where",
          "parts touch or lie on one another: most trials will score 0 (`grasp_objective()`)."),
    paste("A part whose convex decomposition, its collision shape, holds more than 1.2 times",
          "its volume even at 16 times the given `vhacd_resolution`: its holes and pockets",
          "are solid in the simulation (`grasp_objective()`)."),
    paste("A part file that holds several bodies apart (pieces that neither touch nor nest:",
          "their bounding boxes are apart), which the simulation moves as one rigid part",
          "(`grasp_objective()`)."),
    paste("A tl, ml or ml+tl run whose reference lends it nothing (no measured point to",
          "transfer, too few scored evaluations to reduce bounds): it searches as a raw run",
          "would, recorded under its strategy."),
    paste("A run recorded before objective ids carried a digest of what they evaluate",
          "(`grasp:<name>`, dcf 0.1.0) is resumed on the objective of that name, whose",
          "content can't be checked against the run's (`dcf_resume()`)."),
    paste("A grasp objective's run whose task is named by default, in a memory that holds the",
          "task dcf 0.1.0 named after the same file (`grasp:<name>`, no digest): the run is",
          "another task unless `task` names the old one."),
    paste("A PostgreSQL memory's session gives its messages in a language other than English",
          "(`lc_messages`), which its role may not change: dcf knows a lock or statement",
          "timeout by its English message (once per memory; the warning says what an",
          "administrator runs)."),
    paste("A number of points to transfer given on the command line (`--transfer`) to a",
          "strategy that transfers none (raw, ml): the run ignores it."),
    paste("A part that, once scaled, is wider than the gripper's jaws open in every",
          "direction: no grasp can close on it, and every trial will score 0",
          "(`grasp_objective()`)."),
    paste("An infill criterion with no finite value anywhere (the surrogate's variances",
          "overflow on scores of about 1e100 and more): the iteration evaluates a random",
          "point (proposal `random_criterion`), as after a surrogate that failed to fit",
          "(`random_error`); the warning is kept in the iteration's details.")
  ),
  stringsAsFactors = FALSE
)

# The class a dcf error was raised with ("bounds" for dcf_error_bounds), to raise another
# of the same class around it.
dcf_error_class_of <- function(e) sub("^dcf_error_?", "", class(e)[[1L]])

# The class vector of a condition, most specific first: dcf_condition_class("memory_connect")
# is c("dcf_error_memory_connect", "dcf_error_memory", "dcf_error").
dcf_condition_class <- function(class, kind = "dcf_error") {
  class <- if (nzchar(class)) paste0(kind, "_", class) else kind
  out <- character()
  while (!is.na(class)) {
    row <- match(class, dcf_condition_table$class)
    if (is.na(row)) stop("Internal error: unknown dcf condition class '", class, "'.")
    out <- c(out, class)
    class <- dcf_condition_table$parent[[row]]
  }
  out
}

#' Conditions signalled by dcf
#'
#' Every error dcf raises has class `dcf_error` and, in a hierarchy, the classes of what
#' went wrong, most specific first, so a handler catches a whole family by its parent:
#' `tryCatch(dcf_memory(url), dcf_error_memory = function(e) ...)` catches a failed
#' connection (`dcf_error_memory_connect`) as well as a failed query. Errors in the
#' arguments of a call all inherit `dcf_error_argument` and never a runtime class, so a
#' handler that retries on `dcf_error_memory` does not swallow a typo such as
#' `dcf_optimize(f, memory = "db.sqlite")`. Every condition also records the call of the
#' exported function that raised it. Warnings have class `dcf_warning`; informational
#' messages `dcf_message` (silenced by option `dcf.verbose = FALSE` or the environment
#' variable `DCF_VERBOSE=false`).
#'
#' `r dcf_conditions_doc()`
#'
#' @name dcf_conditions
#' @returns Not a function: a help page.
#' @examples
#' # A file that is not a database (in the session's temporary directory).
#' notes <- tempfile(fileext = ".txt")
#' writeLines("notes, not a database", notes)
#' tryCatch(dcf_memory(paste0("sqlite://", notes)),
#'   dcf_error_memory = function(e) class(e))
#' tryCatch(dcf_optimize(toy_objective(), memory = "x"),
#'   dcf_error_argument = function(e) class(e))
NULL

# The table of ?dcf_conditions, in Rd markdown.
dcf_conditions_doc <- function() {
  table <- dcf_condition_table
  classes <- vapply(table$class, function(cl) {
    paste0("`", dcf_condition_class("", kind = cl), "`", collapse = " < ")
  }, character(1))
  paste(c("| class (and its parents) | raised when |", "|---|---|",
          paste("|", classes, "|", table$raised, "|")), collapse = "\n")
}

#' Signal a classed dcf error
#'
#' `class` names a row of `dcf_condition_table`; the condition gets that class and its
#' parents, the caller's call and the parent condition.
#' @noRd
dcf_abort <- function(message, class, ..., call = rlang::caller_env(),
                      parent = NULL, .envir = parent.frame()) {
  cli::cli_abort(
    message,
    class = dcf_condition_class(class),
    ...,
    call = call,
    parent = parent,
    .envir = .envir
  )
}

# Text already formatted (where its values are) made literal for cli, whose inline markup
# dcf_abort() and the print methods apply again.
escape_braces <- function(text) {
  stats::setNames(gsub("}", "}}", gsub("{", "{{", text, fixed = TRUE), fixed = TRUE),
                  names(text))
}

dcf_warn <- function(message, class, ..., .envir = parent.frame()) {
  cli::cli_warn(
    message,
    class = dcf_condition_class(class, kind = "dcf_warning"),
    ...,
    .envir = .envir
  )
}

# rlang::arg_match() with dcf's argument error (or one of its children, `class`): `arg` must
# be one of `values` (by default the choices in the caller's formals, the first being the
# default).
arg_match_dcf <- function(arg, values = NULL, error_arg = rlang::caller_arg(arg),
                          error_call = rlang::caller_env(), class = "argument") {
  if (is.null(values)) {
    fn <- rlang::caller_fn()
    values <- eval(formals(fn)[[error_arg]], environment(fn))
  }
  if (identical(arg, values)) return(values[[1]])
  if (is.character(arg) && length(arg) == 1L && !is.na(arg) && arg %in% values) return(arg)
  # Several choices are a character vector too: "not a character vector" would read wrong.
  if (is.character(arg) && length(arg) > 1L) {
    dcf_abort(c("{.arg {error_arg}} takes one value, not {length(arg)}: {.val {arg}}.",
                i = "It must be one of {.or {.val {values}}}."),
              class = class, call = error_call)
  }
  given <- if (is.character(arg) && length(arg) == 1L) {
    cli::format_inline("{.val {arg}}")
  } else {
    cli::format_inline("{.obj_type_friendly {arg}}")
  }
  dcf_abort("{.arg {error_arg}} must be one of {.or {.val {values}}}, not {given}.",
            class = class, call = error_call)
}

# Informational messages respect the user's choice: the option `dcf.verbose`
# or the environment variable DCF_VERBOSE (FALSE silences them).
dcf_inform <- function(message, ..., .envir = parent.frame()) {
  if (dcf_verbose()) cli::cli_inform(message, ..., class = "dcf_message", .envir = .envir)
}

dcf_verbose <- function() {
  opt <- getOption("dcf.verbose")
  if (!is.null(opt)) return(isTRUE(opt))
  env <- Sys.getenv("DCF_VERBOSE", "")
  if (nzchar(env)) return(!toupper(env) %in% c("FALSE", "0", "NO"))
  TRUE
}
