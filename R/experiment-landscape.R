# A fast, honest benchmark family for the paper's protocol: a synthetic
# nine-parameter grasp-success landscape per object of the object library.
# The real black box (the pybullet simulation, grasp_objective()) costs ~5 s
# an evaluation; the protocol needs ~10^4 evaluations.

#' Synthetic grasp-success landscape of an object
#'
#' A benchmark objective in [grasp_space()] that behaves like grasp software
#' scored in simulation, cheap enough for the paper's full protocol. It is a
#' property of the benchmark, not a model of any real planner:
#'
#' * The success probability of a grasp is multimodal and anisotropic: a main
#'   mode whose widths differ per parameter (some parameters barely matter,
#'   others are narrow), with two parameter pairs coupled by a rotation, and a
#'   weaker, narrower secondary mode elsewhere. Its best value is below 100 %
#'   and differs between objects.
#' * The main mode's location is a smooth function of the object's shape
#'   descriptors (principal extents, elongation, flatness, box fill,
#'   compactness; see the object library), so similar objects have near, but
#'   not equal, optima. An object may also carry a latent grip property that
#'   shape does not show (think surface friction): the library's poor pair
#'   gets one, so that shape similarity really is a poor guide there.
#' * One evaluation draws `trials` grasps: a success (1), a half success (0.5:
#'   grasped, then dropped) or a failure, and returns the percentage, as the
#'   paper scores bin-picking.
#'
#' The true optimum is known: the objective's fields `optimum` (real scale)
#' and `expected`, a function giving the noise-free expected score of any
#' parameter vector (real scale), for regret. The optimiser never sees them.
#'
#' @param object Name of an object of the library ([dcf_library()]), or a
#'   named numeric vector of descriptors (see Details of [dcf_library()]).
#' @param trials Grasps per evaluation.
#' @param seed `NULL` to draw the grasps from R's random stream (reproducible
#'   under a seeded run), or a whole number: each call then draws from its own
#'   stream derived from the seed and a call counter.
#' @param latent Latent grip offset (normalised scale, one value per
#'   parameter, in the space's order or named by parameter, or a single value); by
#'   default the library's.
#' @returns A [dcf_objective()] for [dcf_optimize()], with id
#'   `"landscape:<object>"` and the fields described above.
#' @family objectives
#' @export
#' @examples
#' f <- landscape_objective("hammer_claw")
#' f$expected(f$optimum)
#' set.seed(1)
#' f(f$optimum)
landscape_objective <- function(object, trials = 15, seed = NULL, latent = NULL) {
  check_count(trials, min = 1)
  check_seed(seed)
  space <- grasp_space()
  latent <- check_latent(latent, space_names(space))
  descriptors <- landscape_descriptors(object)
  latent <- latent %||% landscape_latent(object)
  land <- landscape_definition(descriptors, latent)
  calls <- 0L
  objective <- function(x) {
    u <- unname(space_to_unit(space, x))
    probs <- landscape_probabilities(land, u)
    draw <- function() stats::runif(trials)
    outcome <- if (is.null(seed)) {
      draw()
    } else {
      calls <<- calls + 1L
      withr::with_seed(seed + calls, draw(), .rng_kind = "Mersenne-Twister",
                       .rng_normal_kind = "Inversion", .rng_sample_kind = "Rejection")
    }
    score <- ifelse(outcome < probs[["success"]], 1,
                    ifelse(outcome < probs[["success"]] + probs[["half"]], 0.5, 0))
    structure(100 * mean(score), details = list(trials = score))
  }
  expected <- function(x) landscape_expected(land, unname(space_to_unit(space, x)))
  optimum <- space_to_real(space, stats::setNames(land$center, space_names(space)))
  name <- if (is.character(object)) object else NULL
  dcf_objective(objective, space, trials = trials, object = name,
                id = paste(c("landscape", name), collapse = ":"), optimum = optimum,
                expected = expected)
}

landscape_descriptor_names <- c("extent_1", "extent_2", "extent_3", "elongation", "flatness",
                                "box_fill", "compactness")

landscape_descriptors <- function(object, call = rlang::caller_env()) {
  if (is.numeric(object)) {
    missing <- setdiff(landscape_descriptor_names, names(object))
    if (length(missing)) {
      dcf_abort("{.arg object} descriptors lack {.field {missing}}.", class = "argument", call = call)
    }
    return(object[landscape_descriptor_names])
  }
  check_string(object, call = call)
  lib <- dcf_library()
  row <- lib[lib$name == object, , drop = FALSE]
  if (nrow(row) == 0L) {
    dcf_abort(c("{.val {object}} is not an object of the library.",
                i = "Known: {.val {lib$name}}."),
              class = "argument", call = call)
  }
  unlist(row[1, landscape_descriptor_names])
}

landscape_latent <- function(object) {
  if (!is.character(object)) return(0)
  lib <- dcf_library()
  value <- lib$latent_grip[lib$name == object]
  if (length(value) == 0L || is.na(value)) 0 else value
}

# The fixed maps of the benchmark: drawn once from a fixed seed so that the
# family is the same everywhere; changing them changes the benchmark.
landscape_maps <- function() {
  if (is.null(the$landscape_maps)) {
    the$landscape_maps <- withr::with_seed(20190521, .rng_kind = "Mersenne-Twister",
                                           .rng_normal_kind = "Inversion", {
      k <- length(landscape_descriptor_names)
      list(
        weights = matrix(stats::rnorm(k * 9, sd = 1.1), k, 9),
        offset = stats::rnorm(9, sd = 0.5),
        latent_direction = sign(stats::rnorm(9)) * stats::runif(9, 0.5, 1),
        second_shift = stats::runif(9, 0.25, 0.45)
      )
    })
  }
  the$landscape_maps
}

# Descriptors on comparable [0, 1]-ish scales: extents in metres on a log
# scale over the library's range (2 cm to 40 cm), the ratios as they are.
landscape_features <- function(descriptors) {
  ext <- log(pmax(descriptors[c("extent_1", "extent_2", "extent_3")], 1e-3))
  ext <- (ext - log(0.02)) / (log(0.4) - log(0.02))
  c(ext, descriptors[c("elongation", "flatness", "box_fill", "compactness")]) - 0.5
}

# A shift of the optimum on the normalised scale: a multiple of the object's grip
# direction, for all parameters at once or for each (in the space's order, or named by
# parameter in any order). Returns it unnamed, in the space's order.
check_latent <- function(latent, ids, call = rlang::caller_env()) {
  if (is.null(latent)) return(latent)
  n <- length(ids)
  ok <- is.numeric(latent) && !is.object(latent) && length(latent) %in% c(1L, n) &&
    all(is.finite(latent))
  if (!ok) {
    given <- if (is.numeric(latent) && !is.object(latent) && length(latent) > 1L) {
      sprintf("%d numbers%s", length(latent), if (all(is.finite(latent))) "" else " not all finite")
    } else {
      what_was(latent)
    }
    dcf_abort("{.arg latent} must be one finite number or {n} (one per parameter), not {given}.",
              class = "argument", call = call)
  }
  if (length(latent) == 1L || is.null(names(latent))) return(unname(latent))
  if (!setequal(names(latent), ids) || anyDuplicated(names(latent))) {
    dcf_abort(c("{.arg latent}'s names must be the parameters {.val {ids}}.",
                x = "It names {.val {names(latent)}}."),
              class = "argument", call = call)
  }
  unname(latent[ids])
}

landscape_definition <- function(descriptors, latent = 0) {
  maps <- landscape_maps()
  z <- landscape_features(descriptors)
  logistic <- function(v) 1 / (1 + exp(-v))
  shift <- latent * maps$latent_direction
  center <- 0.12 + 0.76 * logistic(drop(z %*% maps$weights) + maps$offset + 4 * shift)
  # Sensitivity per parameter: p1, p2 and p7 barely matter (wide), p3, p6 and
  # p8 are narrow; the object's shape changes the widths a little.
  base_widths <- c(1.2, 1.0, 0.32, 0.5, 0.55, 0.38, 1.4, 0.45, 0.6)
  widths <- base_widths * (0.85 + 0.3 * logistic(drop(z %*% maps$weights[, 9:1]) / 2))
  peak <- 0.78 + 0.17 * logistic(2 * sum(z * c(-0.4, 0.6, 0.8, -0.5, 0.3, 0.7, 0.5)))
  second <- ifelse(center > 0.5, center - maps$second_shift, center + maps$second_shift)
  list(center = center, widths = widths, peak = peak, second = second,
       second_widths = widths * 0.6, second_height = 0.7,
       # Couplings: opening width with grasp depth (p3, p6), margin with
       # clearance (p4, p8).
       rotations = list(c(3, 6, pi / 5), c(4, 8, -pi / 6)))
}

landscape_bump <- function(u, center, widths, rotations) {
  d <- u - center
  for (r in rotations) {
    i <- r[[1]]
    j <- r[[2]]
    a <- r[[3]]
    di <- cos(a) * d[i] - sin(a) * d[j]
    dj <- sin(a) * d[i] + cos(a) * d[j]
    d[i] <- di
    d[j] <- dj
  }
  # A heavy-tailed bump (Student-like, 3 degrees of freedom): a sharp top on
  # broad shoulders, as grasp success decays slowly away from good settings.
  (1 + sum((d / widths)^2) / 6)^-3
}

landscape_probabilities <- function(land, u) {
  main <- landscape_bump(u, land$center, land$widths, land$rotations)
  second <- land$second_height * landscape_bump(u, land$second, land$second_widths, list())
  hold <- max(main, second)
  success <- 0.02 + (land$peak - 0.02) * hold
  # Grasped but dropped: common near good grasps, rare far from them.
  half <- (1 - success) * 0.35 * max(hold, 0.2)
  c(success = success, half = half)
}

landscape_expected <- function(land, u) {
  p <- landscape_probabilities(land, u)
  100 * (p[["success"]] + 0.5 * p[["half"]])
}
