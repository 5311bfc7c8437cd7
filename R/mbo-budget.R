# The evaluation budget of one optimisation run, by phase.

#' Budget of an optimisation run
#'
#' The paper's budget is 10 initial points (of which 3 transferred under the
#' `tl` strategies), 20 infill iterations and 10 final evaluations of the
#' chosen point.
#'
#' @param init Number of initial design points, transferred ones included.
#'   The kriging model needs more points than parameters, so it must be at
#'   least the number of parameters plus one.
#' @param infill Number of infill (Bayesian optimisation) iterations.
#' @param final Number of evaluations of the final point; their mean is the
#'   run's final performance. Zero skips them.
#' @param transfer How many of the initial points are taken from the reference
#'   task's optimised parameters under the `tl`, `ml+tl` and `auto` strategies:
#'   3, the paper's, or fewer than `init` when that is 3 or less.
#' @returns A `dcf_budget` object.
#' @family optimisation
#' @export
#' @examples
#' dcf_budget()
#' dcf_budget(init = 12, infill = 40)
dcf_budget <- function(init = 10, infill = 20, final = 10, transfer = min(3, init - 1)) {
  check_count(init, min = 2)
  check_count(infill, min = 0)
  check_count(final, min = 0)
  check_count(transfer, min = 0)
  if (transfer >= init) {
    dcf_abort("{.arg transfer} ({transfer}) must be smaller than {.arg init} ({init}).",
              class = "budget")
  }
  structure(
    list(init = as.integer(init), infill = as.integer(infill),
         final = as.integer(final), transfer = as.integer(transfer)),
    class = "dcf_budget"
  )
}

# A budget, and one the space's kriging model can start from (space NULL: not known yet,
# the budget alone is checked).
check_budget <- function(budget, space, call = rlang::caller_env()) {
  if (!inherits(budget, "dcf_budget")) {
    dcf_abort(c("{.arg budget} must be built by {.fn dcf_budget}, not {.obj_type_friendly {budget}}."),
              class = "budget", call = call)
  }
  check_rebuilds(budget, function(b) do.call(dcf_budget, unclass(b)[budget_fields]),
                 "dcf_budget", "budget", call)
  if (is.null(space)) return(invisible(budget))
  d <- space_dim(space)
  if (budget$init < d + 1L) {
    dcf_abort(c("{d} parameter{?s} need{?s/} at least {d + 1} initial points.",
                x = "The budget has {budget$init} ({.code dcf_budget(init = )}).",
                i = "The kriging model needs more points than dimensions."),
              class = "budget", call = call)
  }
  invisible(budget)
}

budget_fields <- c("init", "infill", "final", "transfer")

budget_total <- function(budget) budget$init + budget$infill + budget$final

#' @export
print.dcf_budget <- function(x, ...) {
  cat_text("{.cls dcf_budget}: {x$init} initial ({x$transfer} transferred under TL, ML+TL and Auto), ",
          "{x$infill} infill, {x$final} final evaluation{?s}.")
  invisible(x)
}
