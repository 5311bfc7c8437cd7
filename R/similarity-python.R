# The Python side of the similarity module: which interpreter dcf uses, the lazy imports of
# the `dcf` Python package shipped in inst/python, and the classed error raised when numpy
# or torch are missing. Nothing here runs when dcf loads: Python starts on first use.

# Debian packages that provide each Python module dcf needs; dcf never downloads them.
python_debian_packages <- c(numpy = "python3-numpy", torch = "python3-torch")

python_modules_needed <- list(shapes = "numpy", pointnet = c("numpy", "torch"),
                              planner = "numpy", picture = "numpy", binpick = "numpy")

python_path <- function() {
  system.file("python", package = "dcf", mustWork = TRUE)
}

python_binary <- function() {
  getOption("dcf.python", "/usr/bin/python3")
}

# Chooses the interpreter before Python starts: option `dcf.python`, by default Debian's
# /usr/bin/python3 (the one with python3-torch). Once Python runs in this R session, the
# choice is made and dcf uses whichever interpreter it is.
python_use_system <- function(call = rlang::caller_env()) {
  if (reticulate::py_available(initialize = FALSE)) {
    return(invisible(FALSE))
  }
  python <- python_binary()
  if (!file.exists(python)) {
    dcf_abort(
      c("Shape features need Python at {.file {python}}, which does not exist.",
        i = "Install it with {.code apt-get install python3 python3-numpy python3-torch}.",
        i = "Or point {.code options(dcf.python = )} at a Python 3 that has numpy and torch.",
        i = "Everything in dcf but shape features works without Python."),
      class = "python", call = call
    )
  }
  reticulate::use_python(python, required = TRUE)
  # No conda prompt, no download: dcf only ever uses an interpreter that is already there.
  withr::with_envvar(c(RETICULATE_MINICONDA_ENABLED = "FALSE"), {
    tryCatch(
      reticulate::py_config(),
      error = function(e) {
        dcf_abort(c("Python at {.file {python}} could not be started.",
                    i = "Set {.code options(dcf.python = )} to a working Python 3."),
                  class = "python", call = call, parent = e)
      }
    )
  })
  invisible(TRUE)
}

python_in_use <- function() {
  if (!reticulate::py_available(initialize = FALSE)) {
    return(python_binary())
  }
  reticulate::py_config()$python
}

# Fails with a classed error naming the missing modules and the Debian packages that
# provide them. `modules` are Python module names.
require_python_modules <- function(modules, call = rlang::caller_env()) {
  python_use_system(call = call)
  ok <- vapply(modules, reticulate::py_module_available, logical(1))
  if (all(ok)) {
    return(invisible(TRUE))
  }
  missing <- modules[!ok]
  python <- python_in_use()
  dcf_abort(
    c("dcf's Python side needs the module{?s} {.val {missing}}.",
      x = "{.file {python}} can't import {?it/them}.",
      i = "Install them with {.code apt-get install python3-torch python3-numpy}.",
      i = "dcf never downloads Python packages; everything else in dcf works without them."),
    class = "python", call = call
  )
}

# The Python submodule `dcf.<name>` (shapes, pointnet, planner, picture, binpick), checked
# once per session and then cached. The import itself is delayed by reticulate until first
# use. binpick imports pybullet only when a simulation starts (see dcf_has_pybullet()).
py_dcf <- function(name = names(python_modules_needed), call = rlang::caller_env()) {
  name <- arg_match_dcf(name)
  if (is.null(the$python[[name]])) {
    require_python_modules(python_modules_needed[[name]], call = call)
    module <- reticulate::import_from_path(paste0("dcf.", name), path = python_path(),
                                           delay_load = TRUE)
    if (is.null(the$python)) the$python <- list()
    the$python[[name]] <- module
  }
  the$python[[name]]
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
  tryCatch(isTRUE(py_dcf("pointnet")$selftest()), error = function(e) FALSE)
}
