# The black box as one validated object: the function and its domain (the task's space),
# with what is known about it (trials per evaluation, the object, an id, the optimum and
# the noise-free expected score). Its fields are read here only, through `$`.

#' Define an objective
#'
#' Wraps the function an optimisation tunes together with its parameter space and what is
#' known about it, so that [dcf_optimize()] and [dcf_experiment()] take their defaults from
#' it and the memory records it. The result is still a function: `f(x)` calls `fun(x)`.
#' Its fields are read with `$`: `f$space`, `f$trials`, `f$object`, `f$id`, `f$optimum`,
#' `f$expected`, and `f$fun` (the bare function).
#'
#' @param fun A function of a named numeric vector of parameters on the real scale,
#'   returning one number to maximise; it may attach an attribute `"details"` (a list)
#'   that is recorded with the evaluation.
#' @param space The task's parameter space, a [dcf_space()].
#' @param trials Trials (e.g. grasps) per evaluation, or `NA` when the notion does not
#'   apply; recorded with every run.
#' @param object Name (or file) of the object the objective is about, or `NULL`.
#' @param id A short name of the objective (e.g. `"landscape:hammer_claw"`), recorded with
#'   every run and the default task name; `NULL` leaves both to the caller.
#' @param optimum Where the objective is best, when known: a named numeric vector on the
#'   real scale, one value per parameter of `space`.
#' @param expected The noise-free expected score, when known: a function of the same
#'   vectors as `fun`.
#' @returns A `dcf_objective`: a function with class `dcf_objective`.
#' @family objectives
#' @export
#' @examples
#' space <- dcf_space(a = c(0, 1), b = c(0, 1))
#' f <- dcf_objective(function(x) -sum((x - 0.3)^2), space, id = "bowl",
#'   optimum = c(a = 0.3, b = 0.3), expected = function(x) -sum((x - 0.3)^2))
#' f
#' f(c(a = 0, b = 1))
#' f$expected(f$optimum)
dcf_objective <- function(fun, space, trials = NA, object = NULL, id = NULL, optimum = NULL,
                          expected = NULL) {
  if (is_objective(fun)) fun <- fun$fun
  if (!is.function(fun)) {
    dcf_abort("{.arg fun} must be a function, not {.obj_type_friendly {fun}}.",
              class = "objective")
  }
  check_objective_signature(fun)
  check_space(space)
  check_trials(trials)
  check_string(object, allow_null = TRUE)
  check_string(id, allow_null = TRUE)
  optimum <- check_objective_point(optimum, space)
  if (!is.null(expected) && !is.function(expected)) {
    dcf_abort("{.arg expected} must be `NULL` or a function, not {.obj_type_friendly {expected}}.",
              class = "objective")
  }
  fields <- list(fun = fun, space = space, trials = as.integer(trials), object = object,
                 id = id, optimum = optimum, expected = expected)
  structure(function(x, ...) fun(x, ...), dcf_objective = fields,
            class = c("dcf_objective", "function"))
}

is_objective <- function(x) inherits(x, "dcf_objective")

# The loop calls `fun(x)` with the point as one named vector (and `stream =` when `fun`
# names it): a function of no argument, or of one argument per parameter
# (`function(speed, force)`, a common slip), would fail every evaluation of the budget.
check_objective_signature <- function(fun, arg = "fun", call = rlang::caller_env()) {
  formals <- formals(if (is.primitive(fun)) args(fun) else fun)
  if (length(formals) == 0L) {
    dcf_abort(c("{.arg {arg}} must take the point to evaluate, a named vector; it takes no argument.",
                i = "Write {.code function(x) ...} and read {.code x[[\"speed\"]]}."),
              class = "objective", call = call)
  }
  empty <- vapply(formals, function(a) identical(a, quote(expr = )), logical(1))
  needed <- setdiff(names(formals)[-1L][empty[-1L]], c("...", "stream"))
  if (length(needed) && names(formals)[[1L]] != "...") {
    dcf_abort(c("{.arg {arg}} must take the point as one argument, a named vector of the parameters.",
                x = "It also needs {.arg {needed}}, which dcf does not pass.",
                i = "Write {.code function(x) ...} and read {.code x[[\"{needed[[1L]]}\"]]}."),
              class = "objective", call = call)
  }
  invisible(fun)
}

check_objective_point <- function(x, space, arg = rlang::caller_arg(x), class = "objective",
                                  call = rlang::caller_env()) {
  force(arg) # the argument's name, taken before `x` is reordered below
  if (is.null(x)) return(NULL)
  nms <- space_names(space)
  problem <- point_problem(x, space)
  if (!is.null(problem)) {
    dcf_abort(c("{.arg {arg}} must be a point of the space.",
                x = escape_braces(problem),
                i = "Finite values named {.field {nms}}, within its bounds."),
              class = class, call = call)
  }
  stats::setNames(as.numeric(x[nms]), nms)
}

# What keeps `x` from being a point of the space, in words (NULL: nothing): the user who
# typed the point needs the parameter and its range, not only that something is off.
point_problem <- function(x, space) {
  nms <- space_names(space)
  if (!is.numeric(x) || is.null(names(x))) {
    return(cli::format_inline("It is {.obj_type_friendly {x}}{if (is.numeric(x)) ' without names' else ''}."))
  }
  missing <- setdiff(nms, names(x))
  unknown <- setdiff(names(x), nms)
  if (length(missing) || length(unknown) || anyDuplicated(names(x))) {
    return(cli::format_inline(paste0(
      if (length(missing)) "Missing {.field {missing}}. " else "",
      if (length(unknown)) "Not parameters of the space: {.field {unknown}}. " else "",
      if (anyDuplicated(names(x))) "{.field {unique(names(x)[duplicated(names(x))])}} given twice." else ""
    )))
  }
  x <- x[nms]
  if (!all(is.finite(x))) {
    return(cli::format_inline("Not finite: {.field {nms[!is.finite(x)]}}."))
  }
  tol <- 1e-9 * (space$upper - space$lower)
  outside <- x < space$lower - tol | x > space$upper + tol
  if (!any(outside)) return(NULL)
  paste0(paste(sprintf_c("%s = %g is outside [%g, %g]", nms[outside], x[outside],
                         space$lower[outside], space$upper[outside]), collapse = "; "), ".")
}

#' @export
`$.dcf_objective` <- function(x, name) {
  fields <- attr(x, "dcf_objective", exact = TRUE)
  if (!name %in% names(fields)) {
    dcf_abort(c("A {.cls dcf_objective} has no field {.field {name}}.",
                i = "Its fields: {.field {names(fields)}}."),
              class = "objective")
  }
  fields[[name]]
}

#' @export
format.dcf_objective <- function(x, ...) {
  nms <- space_names(x$space)
  known <- c(if (!is.null(x$optimum)) "optimum", if (!is.null(x$expected)) "expected score")
  c(
    paste0("<dcf_objective>", if (!is.null(x$id)) paste0(" ", x$id) else ""),
    paste0("* space: ", length(nms), " parameter", if (length(nms) > 1L) "s" else "", " (",
           paste(nms, collapse = ", "), ")"),
    if (!is.na(x$trials)) paste0("* trials per evaluation: ", x$trials),
    if (!is.null(x$object)) paste0("* object: ", x$object),
    if (length(known)) paste0("* known: ", paste(known, collapse = " and "))
  )
}

#' @export
print.dcf_objective <- function(x, ...) {
  cli::cat_line(format(x, ...))
  invisible(x)
}

# The name of an objective given as an expression, for the task and the objective id when
# nothing else names them: a variable's name, or an inline function's code on one line. Long
# code keeps its start and a hash of the whole, so that two inline functions never share a
# name (the first line of either, "function(x) {", would).
expression_label <- function(expr, width = 60L) {
  text <- paste(trimws(deparse(expr, width.cutoff = 500L)), collapse = " ")
  if (nchar(text) <= width) return(text)
  paste0(substr(text, 1L, width - 14L), "... [", substr(rlang::hash(text), 1L, 8L), "]")
}

# What the optimiser is handed: a dcf_objective, or a bare function with its space given
# (the grasp space by default: the paper's black box).
as_objective <- function(objective, space = NULL, arg = rlang::caller_arg(objective),
                         call = rlang::caller_env()) {
  check_objective_type(objective, arg, call)
  if (is_objective(objective)) {
    if (!is.null(space)) check_objective_space(objective, space, call = call)
    return(objective)
  }
  check_objective_signature(objective, arg, call = call)
  space <- space %||% grasp_space()
  check_space(space, call = call)
  dcf_objective(objective, space)
}

# Grasps (or trials) per evaluation, or NA when unknown: a missing number, not NaN or a
# missing string.
check_trials <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  unknown <- (is.logical(x) || is.numeric(x)) && !is.object(x) && length(x) == 1L &&
    is.na(x) && !is.nan(x)
  if (!unknown) check_count(x, min = 1, arg = arg, call = call)
  invisible(x)
}

# What an objective can be, checked before what it is checked against is read.
check_objective_type <- function(objective, arg = rlang::caller_arg(objective),
                                 call = rlang::caller_env()) {
  if (!(is_objective(objective) || is.function(objective))) {
    dcf_abort(paste("{.arg {arg}} must be a function or a {.fn dcf_objective},",
                    "not {.obj_type_friendly {objective}}."),
              class = "objective", call = call)
  }
  invisible(objective)
}

# A space given beside an objective may narrow its bounds, never change its parameters.
check_objective_space <- function(objective, space, call = rlang::caller_env()) {
  check_space(space, call = call)
  if (!identical(space_names(space), space_names(objective$space))) {
    dcf_abort(c("{.arg space} must have the objective's parameters.",
                x = "The objective takes {.field {space_names(objective$space)}}.",
                x = "{.arg space} has {.field {space_names(space)}}."),
              class = "space", call = call)
  }
  # Outside its own bounds the objective is not defined: every evaluation there would fail.
  wider <- space$lower < objective$space$lower | space$upper > objective$space$upper
  if (any(wider)) {
    ids <- space_names(space)[wider]
    range <- function(s) sprintf("[%s, %s]", as.character(s$lower[ids]), as.character(s$upper[ids]))
    beyond <- stats::setNames(sprintf("%s: %s, beyond the objective's %s", ids, range(space),
                                      range(objective$space)), rep("x", length(ids)))
    dcf_abort(c("{.arg space} may narrow the objective's bounds, not widen them.", beyond),
              class = "space", call = call)
  }
  invisible(space)
}

# The noise-free score of the optimum, when the objective knows both.
objective_optimum_score <- function(objective) {
  if (!is_objective(objective) || is.null(objective$expected) || is.null(objective$optimum)) {
    return(NA_real_)
  }
  objective$expected(objective$optimum)
}
