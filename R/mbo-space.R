# Parameter spaces: named real-valued bounds, and the mapping between real
# values and the normalised [0, 1] scale the optimiser works on.

#' Define a parameter space
#'
#' A parameter space is a set of named, bounded, continuous parameters. The
#' optimiser works on each parameter normalised to \[0, 1\] relative to these
#' bounds and hands the objective the values scaled back to the real scale.
#'
#' @param ... Named `c(lower, upper)` pairs, one per parameter, in the order
#'   the objective expects them. Names start with an ASCII letter, hold only ASCII
#'   letters, digits, `_` and `.`, and are not R's reserved words (`TRUE`, `NA`,
#'   `Inf`, `if`, ...; see [base::Reserved]) (they become columns of mlrMBO's design and of the
#'   memory's readers, and a cell's shell variables with `dcf ask --format env`, which
#'   takes no `.`). A run refuses, before any evaluation, the names of the readers' own
#'   columns and a run's (`score`, `phase`, `iteration`, `proposal`, ...) and another parameter's name followed
#'   by `_unit`. Parameters are continuous: a whole-number
#'   setting is proposed as a real number, for the cell to round (and tell what it ran,
#'   [dcf_tell()]'s `executed`).
#' @returns A `dcf_space` object: a list with named numeric vectors `lower`
#'   and `upper`.
#' @family spaces
#' @export
#' @examples
#' dcf_space(speed = c(0.1, 2), force = c(5, 40))
dcf_space <- function(...) {
  pairs <- list(...)
  if (length(pairs) == 1L && is.list(pairs[[1]]) && is.null(names(pairs))) {
    pairs <- pairs[[1]]
  }
  new_space(pairs)
}

# A parameter's name: the columns of mlrMBO's design and of the memory's readers, and a
# cell's shell variables (see ?dcf_space).
space_name_pattern <- "^[A-Za-z][A-Za-z0-9_.]*$"

# Names a data frame keeps as they are: mlrMBO's design and optimisation path go through
# make.names(), which renames R's reserved words (`TRUE` becomes `TRUE.`, `if` becomes `if.`),
# and a run would lose its parameters' columns after spending its initial design. A space
# read back from the memory (`stored`) may hold one, from a version that did not refuse
# them: it is read, so the task can be listed and forgotten, and refused by any run.
space_names_valid <- function(nms, stored = FALSE) {
  !is.na(nms) & grepl(space_name_pattern, nms) & (stored | make.names(nms) == nms)
}

new_space <- function(pairs, call = rlang::caller_env(), stored = FALSE) {
  if (length(pairs) == 0L) {
    dcf_abort("A space must have at least one parameter.", class = "space", call = call)
  }
  nms <- names(pairs)
  if (is.null(nms) || any(is.na(nms) | !nzchar(nms))) {
    dcf_abort(c("Every parameter of a space must be named.",
                i = "Write {.code dcf_space(name = c(lower, upper))}."),
              class = "names", call = call)
  }
  if (anyDuplicated(nms)) {
    dcf_abort("Parameter names must be unique; {.val {unique(nms[duplicated(nms)])}} is repeated.",
              class = "names", call = call)
  }
  bad <- nms[!space_names_valid(nms, stored)]
  if (length(bad)) {
    dcf_abort(c("Parameter names must start with an ASCII letter and hold only ASCII letters, digits, {.code _} and {.code .}, and not be one of R's reserved words.",
                x = "Not valid: {.val {bad}}."),
              class = "names", call = call)
  }
  for (nm in nms) {
    b <- pairs[[nm]]
    if (!is.numeric(b) || length(b) != 2L || any(!is.finite(b))) {
      dcf_abort("Bounds of {.field {nm}} must be two finite numbers {.code c(lower, upper)}.",
                class = "bounds", call = call)
    }
    if (b[[1]] >= b[[2]]) {
      dcf_abort("Lower bound of {.field {nm}} must be below its upper bound, not {b[[1]]} >= {b[[2]]}.",
                class = "bounds", call = call)
    }
    # The normalised scale divides by the width: one that overflows maps every point to Inf.
    if (!is.finite(b[[2]] - b[[1]])) {
      dcf_abort("The range of {.field {nm}} is too wide to normalise: {b[[2]]} - {b[[1]]} overflows.",
                class = "bounds", call = call)
    }
  }
  structure(
    list(
      lower = vapply(pairs, function(b) as.numeric(b[[1]]), numeric(1)),
      upper = vapply(pairs, function(b) as.numeric(b[[2]]), numeric(1))
    ),
    class = "dcf_space"
  )
}

#' The grasp planner's nine parameters
#'
#' The default bounds of the nine grasp-planner parameters `p1` to `p9`, as in
#' the paper's Table I, row "Def.". Their meaning is documented in
#' [grasp_objective()].
#'
#' @returns A `dcf_space`.
#' @family spaces
#' @export
#' @examples
#' grasp_space()
grasp_space <- function() {
  dcf_space(
    p1 = c(-20, 20), p2 = c(5, 15), p3 = c(16, 100), p4 = c(5, 30), p5 = c(5, 30),
    p6 = c(5, 40), p7 = c(30, 300), p8 = c(5, 20), p9 = c(1, 10)
  )
}

is_space <- function(x) inherits(x, "dcf_space")

check_space <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  if (!is_space(x)) {
    dcf_abort(c("{.arg {arg}} must be a parameter space, not {.obj_type_friendly {x}}.",
                i = "Build one with {.fn dcf_space} or {.fn grasp_space}."),
              class = "space", call = call)
  }
  if (!is.numeric(x$lower) || !is.numeric(x$upper) ||
      !identical(names(x$lower), names(x$upper))) {
    dcf_abort(c("{.arg {arg}} was changed after {.fn dcf_space} built it: its {.field lower} and {.field upper} are not numbers for the same parameters.",
                i = "Build it again with {.fn dcf_space}."),
              class = "space", call = call)
  }
  # The quick test first: the memory's readers check their spaces too, many times a query.
  if (space_looks_valid(x)) return(invisible(x))
  check_space_unreserved(x, call)
  rebuild <- function(s) new_space(Map(c, s$lower, s$upper), call = NULL)
  check_rebuilds(x, rebuild, "dcf_space", arg, call)
}

# A task stored by a version that took R's reserved words as names: it can be read and
# forgotten, not optimised (see space_names_valid()).
check_space_unreserved <- function(x, call) {
  nms <- names(x$lower)
  reserved <- nms[space_names_valid(nms, stored = TRUE) & !space_names_valid(nms)]
  if (length(reserved) == 0L) return(invisible(x))
  dcf_abort(c("The space's parameter{?s} {.val {reserved}} {?is/are} R's reserved word{?s}, which mlrMBO renames: no run can search {?it/them}.",
              i = "A task stored so by an older dcf can be read and forgotten ({.fn dcf_forget}); run it again as a new task with renamed parameters."),
            class = "names", call = call)
}

# What new_space() checks, vectorised; its messages are given when this fails.
space_looks_valid <- function(x) {
  nms <- names(x$lower)
  length(nms) > 0L && !anyDuplicated(nms) &&
    all(space_names_valid(nms)) &&
    all(is.finite(x$lower) & is.finite(x$upper) & x$lower < x$upper &
          is.finite(x$upper - x$lower))
}

space_names <- function(space) names(space$lower)

space_dim <- function(space) length(space$lower)

# Real values to the normalised scale. `x` is a matrix or data frame whose
# columns are the space's parameters (or a named vector).
space_to_unit <- function(space, x) {
  scale_columns(x, space, function(v, lo, up) (v - lo) / (up - lo))
}

space_to_real <- function(space, u) {
  scale_columns(u, space, function(v, lo, up) lo + v * (up - lo))
}

scale_columns <- function(x, space, f) {
  nms <- space_names(space)
  if (is.null(dim(x))) {
    return(stats::setNames(f(unname(x[nms]), space$lower, space$upper), nms))
  }
  out <- as.data.frame(x)[nms]
  for (nm in nms) out[[nm]] <- f(out[[nm]], space$lower[[nm]], space$upper[[nm]])
  out
}

#' @export
print.dcf_space <- function(x, ...) {
  cat_text("{.cls dcf_space} with {space_dim(x)} parameter{?s}:")
  df <- as.data.frame(x)
  print(df, row.names = FALSE)
  invisible(x)
}

#' @export
as.data.frame.dcf_space <- function(x, ...) {
  data.frame(parameter = space_names(x), lower = unname(x$lower), upper = unname(x$upper))
}

#' @method all.equal dcf_space
#' @export
all.equal.dcf_space <- function(target, current, ...) {
  all.equal(unclass(target), unclass(current), ...)
}
