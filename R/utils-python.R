# The R/Python boundary, in one file: which interpreter dcf uses, the modules of the `dcf`
# Python package shipped in inst/python (reached only through dcf_py_module()), and the one
# message that names the Debian packages a missing module comes from. Nothing here starts
# Python: it starts when a module's first attribute is used.

# The third-party Python modules each submodule of `dcf` imports, and the Debian package
# of each (dcf never downloads Python packages).
python_modules_needed <- list(shapes = "numpy", pointnet = c("numpy", "torch"),
                              planner = "numpy", picture = "numpy", binpick = "numpy")
python_module_packages <- c(numpy = "python3-numpy", torch = "python3-torch")

# What each submodule gives the user, for the messages.
python_features <- c(shapes = "Shape features", pointnet = "Shape features",
                     planner = "The grasp planner", picture = "Grasp pictures",
                     binpick = "The bin-picking simulation")

# The Python submodule `dcf.<name>`, imported lazily (reticulate's delay_load) and cached
# for the session. A failed import is a dcf_error_python naming what to install.
dcf_py_module <- function(name = names(python_modules_needed), call = rlang::caller_env()) {
  name <- arg_match_dcf(name)
  if (is.null(the$python[[name]])) {
    python_use_system(name, call = call)
    if (is.null(the$python)) the$python <- list()
    on_error <- function(e) {
      the$python[[name]] <- NULL
      python_abort_import(name, e, call = call)
    }
    module <- tryCatch(
      reticulate::import_from_path(paste0("dcf.", name), path = python_path(),
                                   delay_load = list(on_error = on_error)),
      error = on_error
    )
    the$python[[name]] <- module
  }
  the$python[[name]]
}

python_path <- function() {
  system.file("python", package = "dcf", mustWork = TRUE)
}

python_binary <- function() {
  getOption("dcf.python", "/usr/bin/python3")
}

# Chooses the interpreter before Python starts, without starting it: option `dcf.python`,
# by default Debian's /usr/bin/python3 (the one with python3-torch). Once Python runs in
# this R session, the choice is made and dcf uses whichever interpreter it is.
python_use_system <- function(name, call = rlang::caller_env()) {
  if (reticulate::py_available(initialize = FALSE)) return(invisible(FALSE))
  python <- python_binary()
  if (!file.exists(python)) {
    dcf_abort(python_missing_message(name, python, modules = "python3"), class = "python",
              call = call)
  }
  # No conda prompt, no download: dcf only ever uses an interpreter that is already there.
  Sys.setenv(RETICULATE_MINICONDA_ENABLED = "FALSE")
  reticulate::use_python(python, required = TRUE)
  invisible(TRUE)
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
  dcf_abort(python_missing_message(name, python_in_use(), modules = missing), class = "python",
            call = call)
}

# The one message for a Python that lacks what `dcf.<name>` needs: `modules` are the
# missing Python modules, or "python3" for a missing interpreter.
python_missing_message <- function(name, python, modules) {
  feature <- python_features[[name]]
  if (identical(modules, "python3")) {
    packages <- c("python3", python_module_packages[python_modules_needed[[name]]])
    problem <- "{feature} can't run: Python at {.file {python}} does not exist."
  } else {
    packages <- python_module_packages[modules]
    problem <- "{feature} can't run: {.file {python}} can't import {.val {modules}}."
  }
  install <- paste("apt-get install", paste(packages, collapse = " "))
  c(problem,
    i = "On Debian: {.code {install}}.",
    i = "Or point {.code options(dcf.python = )} at a Python 3 that has them.",
    i = paste("dcf never downloads Python packages. Without Python, everything but shape",
              "features and the bin-picking simulation works."))
}

#' Is PointNet usable in this session?
#'
#' Checks that Python (option `dcf.python`, by default Debian's `/usr/bin/python3`)
#' starts, imports numpy and torch, and runs a tiny torch computation. Shape features
#' ([dcf_embed()], [dcf_object()], [dcf_similar()]) need it; the rest of dcf does not.
#' dcf never installs Python packages: on Debian, `apt-get install python3-torch
#' python3-numpy` provides them.
#'
#' @returns `TRUE` or `FALSE`.
#' @family similarity
#' @export
#' @examples
#' dcf_has_torch()
dcf_has_torch <- function() {
  tryCatch(isTRUE(dcf_py_module("pointnet")$selftest()), error = function(e) FALSE)
}
