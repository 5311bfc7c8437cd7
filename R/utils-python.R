# The R/Python boundary, in one file: which interpreter dcf uses, the modules of the `dcf`
# Python package shipped in inst/python (reached only through dcf_py_module()), and the one
# message that names the Debian packages a missing module comes from. Python starts when
# dcf first takes one of its modules, never at load.

# The third-party Python modules each submodule of `dcf` imports, and the Debian package
# of each (dcf never downloads Python packages).
python_modules_needed <- list(shapes = "numpy", pointnet = c("numpy", "torch"),
                              planner = "numpy", picture = "numpy", binpick = "numpy")
python_module_packages <- c(numpy = "python3-numpy", torch = "python3-torch")

# What each submodule gives the user, for the messages.
python_features <- c(shapes = "Shape features", pointnet = "Shape features",
                     planner = "The grasp planner", picture = "Grasp pictures",
                     binpick = "The bin-picking simulation")

# The Python submodule `dcf.<name>`, imported and cached for the session. Python starts
# here (every caller uses the module at once), inside dcf's handlers: an interpreter that
# does not start or a module that does not import is a dcf_error_python saying what to do.
# (reticulate's delay_load starts Python outside its own error handler.)
dcf_py_module <- function(name = names(python_modules_needed), call = rlang::caller_env()) {
  name <- arg_match_dcf(name)
  if (is.null(the$python[[name]])) {
    python_start(name, call = call)
    module <- tryCatch(
      reticulate::import_from_path(paste0("dcf.", name), path = python_path()),
      error = function(e) python_abort_import(name, e, call = call)
    )
    if (is.null(the$python)) the$python <- list()
    the$python[[name]] <- module
  }
  the$python[[name]]
}

python_path <- function() {
  system.file("python", package = "dcf", mustWork = TRUE)
}

# The interpreter dcf asks for, and what named it: RETICULATE_PYTHON when it is set
# (reticulate lets it override any choice made in R), else option `dcf.python`, by default
# Debian's /usr/bin/python3 (the one with python3-torch).
python_requested <- function() {
  env <- Sys.getenv("RETICULATE_PYTHON", unset = NA)
  if (!is.na(env)) return(list(python = env, by = "RETICULATE_PYTHON"))
  list(python = getOption("dcf.python", "/usr/bin/python3"), by = "dcf.python")
}

python_binary <- function() python_requested()$python

# Starts Python for `dcf.<name>` unless it runs already (then the interpreter can't change
# in this R session, and dcf uses whichever it is).
python_start <- function(name, call = rlang::caller_env()) {
  if (reticulate::py_available(initialize = FALSE)) return(invisible(FALSE))
  requested <- python_requested()
  python <- requested$python
  if (requested$by == "dcf.python") check_string(python, arg = "options(dcf.python)", call = call)
  if (!nzchar(python) || !file.exists(python) || dir.exists(python)) {
    dcf_abort(python_missing_message(name, python, modules = "python3", by = requested$by),
              class = "python", call = call)
  }
  # No conda prompt, no download: dcf only ever uses an interpreter that is already there.
  # Only while Python starts (the only time reticulate would offer one): the user's setting
  # is theirs again after.
  withr::local_envvar(RETICULATE_MINICONDA_ENABLED = "FALSE")
  if (requested$by == "dcf.python") reticulate::use_python(python, required = TRUE)
  tryCatch(reticulate::py_config(), error = function(e) {
    feature <- python_features[[name]]
    msg <- c("{feature} can't run: Python at {.file {python}} did not start.",
             i = python_choice_hint(requested$by, running = reticulate::py_available()))
    dcf_abort(escape_braces(vapply(msg, cli::format_inline, character(1),
                                   .envir = environment())),
              class = "python", call = call, parent = e)
  })
  invisible(TRUE)
}

# How to choose another interpreter, given what chose this one; `needs` names what the
# other one must have.
python_choice_hint <- function(by, running = FALSE, needs = "them") {
  how <- if (by == "RETICULATE_PYTHON") {
    "Fix or unset the environment variable {.envvar RETICULATE_PYTHON} (it overrides {.code options(dcf.python = )})"
  } else {
    paste("Point {.code options(dcf.python = )} at a Python 3 that has", needs)
  }
  if (!running) return(paste0(how, "."))
  paste0("Python already runs in this R session and can't be changed in it: restart R. ",
         how, " before Python's first use.")
}

python_in_use <- function() {
  if (!reticulate::py_available(initialize = FALSE)) return(python_binary())
  reticulate::py_config()$python
}

# Python runs by now (the import was tried): which of the modules `name` needs are missing.
python_abort_import <- function(name, error, call = rlang::caller_env()) {
  needed <- python_modules_needed[[name]]
  available <- vapply(needed, function(m) {
    tryCatch(reticulate::py_module_available(m), error = function(e) FALSE)
  }, logical(1))
  missing <- needed[!available]
  if (length(missing) == 0L) {
    dcf_abort(c("The Python module {.val dcf.{name}} could not be imported.",
                x = "{conditionMessage(error)}"),
              class = "python", call = call, parent = error)
  }
  dcf_abort(python_missing_message(name, python_in_use(), modules = missing, running = TRUE),
            class = "python", call = call)
}

# The one message for a Python that lacks what `dcf.<name>` needs: `modules` are the
# missing Python modules, or "python3" for a missing interpreter; `by` what named the
# interpreter (python_requested()); `running` whether Python already runs in this session.
python_missing_message <- function(name, python, modules, by = python_requested()$by,
                                   running = FALSE) {
  feature <- python_features[[name]]
  if (identical(modules, "python3")) {
    packages <- c("python3", python_module_packages[python_modules_needed[[name]]])
    problem <- if (nzchar(python)) "{feature} can't run: Python at {.file {python}} does not exist."
               else "{feature} can't run: {.envvar RETICULATE_PYTHON} is set but empty."
  } else {
    packages <- python_module_packages[modules]
    problem <- "{feature} can't run: {.file {python}} can't import {.val {modules}}."
  }
  install <- paste("apt-get install", paste(packages, collapse = " "))
  # apt installs into Debian's own interpreters only, not into a venv's or pyenv's.
  debian <- startsWith(python, "/usr/bin/")
  msg <- c(problem,
           i = if (debian) "On Debian: {.code {install}}."
               else "Debian's {.file /usr/bin/python3} has them after {.code {install}}.",
           i = python_choice_hint(by, running),
           i = paste("dcf never downloads Python packages. Without Python, everything but",
                     "shape features, the grasp planner and its pictures, and the bin-picking",
                     "simulation works."))
  escape_braces(vapply(msg, cli::format_inline, character(1), .envir = environment()))
}

#' Is PointNet usable in this session?
#'
#' Checks that Python starts, imports numpy and torch, runs a tiny torch computation and
#' loads dcf's PointNet weights. Shape features ([dcf_embed()], [dcf_object()],
#' [dcf_similar()]) need it; the rest of dcf does not, and starts no Python.
#'
#' The interpreter is the one the environment variable `RETICULATE_PYTHON` names when it
#' is set (reticulate lets it override any choice made in R), else option `dcf.python`, by
#' default Debian's `/usr/bin/python3`. dcf makes that choice when it first needs Python,
#' over an earlier `reticulate::use_python()`; once Python runs in an R session it can't
#' change there, and dcf uses whichever it is. dcf never installs Python packages: on
#' Debian, `apt-get install python3-torch python3-numpy` provides them.
#'
#' @returns `TRUE` or `FALSE`.
#' @family similarity
#' @export
#' @examples
#' dcf_has_torch()
dcf_has_torch <- function() {
  tryCatch({
    pn <- dcf_py_module("pointnet")
    isTRUE(pn$selftest()) && is.character(pointnet_check_weights(pn, pointnet_model_file()))
  }, error = function(e) FALSE)
}
