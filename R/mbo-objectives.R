# A built-in noisy test objective with the grasp planner's nine parameters,
# for examples, tests and the main demo job.

#' A noisy test objective
#'
#' A cheap stand-in for a grasping experiment: the success probability of a
#' grasp is a smooth, anisotropic bump over the normalised parameters, with a
#' weaker second mode, peaking at `peak` (below 1); one evaluation draws
#' `trials` grasps, each a success (1), a half success (0.5: grasped but
#' dropped) or a failure, and returns the percentage score, as the paper
#' scores bin-picking. Its randomness comes from R's random stream, so a seeded
#' run is reproducible.
#'
#' @param space The parameter space the objective receives values in.
#' @param optimum Location of the main mode on the normalised scale (a vector
#'   with one value per parameter). Default: a fixed point away from the
#'   centre.
#' @param trials Grasps per evaluation.
#' @param peak Success probability at the optimum.
#' @returns A [dcf_objective()] with id `"toy"`, its `optimum` (real scale) and
#'   `expected` score: a function of a named numeric vector (real scale)
#'   returning a percentage, with the per-trial outcomes as attribute
#'   `"details"` of each value.
#' @family objectives
#' @export
#' @examples
#' f <- toy_objective()
#' set.seed(1)
#' f(c(p1 = 0, p2 = 10, p3 = 50, p4 = 10, p5 = 20, p6 = 20, p7 = 150, p8 = 10, p9 = 5))
toy_objective <- function(space = grasp_space(), optimum = NULL, trials = 15, peak = 0.9) {
  check_space(space)
  d <- space_dim(space)
  optimum <- optimum %||% rep_len(c(0.7, 0.35, 0.8, 0.25, 0.6, 0.75, 0.45, 0.3, 0.65), d)
  if (!is.numeric(optimum) || length(optimum) != d || any(optimum < 0 | optimum > 1)) {
    dcf_abort("{.arg optimum} must hold {d} values in [0, 1].", class = "argument")
  }
  check_count(trials, min = 1)
  check_number(peak, min = 0, max = 1)
  widths <- rep_len(c(0.25, 0.5, 0.3, 0.6, 0.35, 0.45, 0.8, 0.4, 0.55), d)
  second <- 1 - optimum
  success <- function(x) {
    u <- unname(space_to_unit(space, x))
    p <- peak * exp(-0.5 * sum(((u - optimum) / widths)^2)) +
      0.4 * peak * exp(-0.5 * sum(((u - second) / (0.6 * widths))^2))
    min(p, peak)
  }
  objective <- function(x) {
    p <- success(x)
    outcome <- stats::runif(trials)
    # A grasp succeeds with probability p; a failed one still holds the part
    # without delivering it a third of the time.
    score <- ifelse(outcome < p, 1, ifelse(outcome < p + (1 - p) / 3, 0.5, 0))
    structure(100 * mean(score), details = list(trials = score))
  }
  # A success scores 1, one of the other outcomes in three 0.5.
  expected <- function(x) {
    p <- success(x)
    100 * (p + (1 - p) / 6)
  }
  dcf_objective(objective, space, trials = trials, id = "toy", expected = expected,
                optimum = space_to_real(space, stats::setNames(optimum, space_names(space))))
}
