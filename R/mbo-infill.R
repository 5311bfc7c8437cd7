# The infill criterion optimiser: CMA-ES from the CRAN package cmaes, as the
# paper uses. mlrMBO's own opt = "cmaes" calls a different package (cmaesr),
# so dcf plugs in a custom optimiser.

infill_optimizer_name <- "dcf_infill_cmaes"

# Called by mlrMBO's proposePoints() with mlrMBO's infill optimiser signature.
# `infill.crit` is minimised (mlrMBO negates EQI); returns a one-row data frame.
dcf_infill_cmaes <- function(infill.crit, models, control, par.set, opt.path, designs,
                             iter, ...) {
  ids <- ParamHelpers::getParamIds(par.set, repeated = TRUE, with.nr = TRUE)
  lower <- ParamHelpers::getLower(par.set)
  upper <- ParamHelpers::getUpper(par.set)
  # A strategy may propose from a narrower box than the surrogate's domain.
  box <- control$dcf.search$box
  if (!is.null(box)) {
    lower <- pmax(lower, box$lower[ids])
    upper <- pmin(upper, box$upper[ids])
  }
  cfg <- control$dcf.cmaes
  scale <- criterion_scale(designs[[1L]][[control$y.name]])

  crit <- function(x) {
    newdata <- as.data.frame(t(x))
    colnames(newdata) <- ids
    infill.crit(newdata, models, control, par.set, designs, iter, ...)
  }
  # cma_es multiplies the fitness of out-of-box candidates by a penalty >= 1,
  # which ranks them *better* when the fitness is negative (EQI is negated).
  # A positive, monotone transform of the criterion keeps the order and makes
  # the penalty work; the scale keeps exp() away from underflow.
  # A criterion that is NaN or infinite wherever it is asked (the surrogate's variances
  # overflow on scores of about 1e100 and more) ranks nothing, and cma_es stops on it: such
  # a value counts as no improvement (EQI's worst, 0), and if no candidate had a finite one
  # the iteration takes a random point, as after a surrogate that failed to fit.
  defined <- FALSE
  fitness <- function(x) {
    value <- crit(x)
    finite <- is.finite(value)
    defined <<- defined || any(finite)
    value[!finite] <- 0
    exp(value / scale)
  }

  starts <- c(list(pmin(pmax(best_observed_point(opt.path, ids), lower), upper)),
              lapply(seq_len(cfg$cmaes_restarts - 1L), function(i) stats::runif(length(ids), lower, upper)))
  best <- NULL
  for (start in starts) {
    res <- cmaes::cma_es(
      start, fitness, lower = lower, upper = upper,
      control = list(maxit = cfg$cmaes_maxit, lambda = cfg$cmaes_lambda, vectorized = TRUE,
                     sigma = cfg$cmaes_sigma * mean(upper - lower))
    )
    if (!is.null(res$par) && is.finite(res$value) && (is.null(best) || res$value < best$value)) {
      best <- res
    }
  }
  if (!defined) {
    size <- format(max(abs(designs[[1L]][[control$y.name]]), na.rm = TRUE), digits = 3)
    dcf_warn("The infill criterion has no finite value anywhere (scores of {size} overflow the surrogate's variances): a random point is proposed.",
             class = "criterion_undefined")
    best <- NULL
  }
  x <- if (is.null(best)) stats::runif(length(ids), lower, upper) else best$par
  x <- pmin(pmax(x, lower), upper)
  stats::setNames(as.data.frame(t(x)), ids)
}

criterion_scale <- function(y) {
  y <- y[is.finite(y)]
  s <- if (length(y) > 1L) diff(range(y)) else 0
  max(s, 1e-8)
}

best_observed_point <- function(opt.path, ids) {
  best <- ParamHelpers::getOptPathBestIndex(opt.path, ties = "first")
  unlist(ParamHelpers::getOptPathX(opt.path)[best, ids, drop = FALSE])
}

# mlrMBO resolves `control$infill.opt` with match.fun() from its own frame:
# the lookup ends on the search path, where dcf's namespace is not when dcf is
# used as dcf::dcf_optimize(). For the duration of the caller's frame dcf puts
# one small environment holding the optimiser on the search path, and takes it
# away again, unless the name already resolves to dcf's optimiser.
local_infill_optimizer <- function(frame = parent.frame()) {
  found <- get0(infill_optimizer_name, envir = globalenv(), mode = "function")
  if (identical(found, dcf_infill_cmaes)) return(invisible(FALSE))
  env_name <- "dcf:infill"
  if (!env_name %in% search()) {
    env <- attach(NULL, pos = length(search()), name = env_name, warn.conflicts = FALSE)
    assign(infill_optimizer_name, dcf_infill_cmaes, envir = env)
    withr::defer(detach(env_name, character.only = TRUE), envir = frame)
  }
  invisible(TRUE)
}
