# The paper's Bayesian optimisation configuration, built on mlrMBO: the
# settings object users can inspect and change, and the mlrMBO learner and
# control derived from it.

#' Settings of the Bayesian optimisation module
#'
#' The defaults are the paper's: a kriging surrogate with a Matern 3/2 kernel
#' and an estimated nugget for the noise (mlr's `regr.km` through
#' DiceKriging, hyperparameters fitted by `rgenoud`), the expected quantile
#' improvement criterion with \eqn{\beta = 0.65}, maximised by CMA-ES from the
#' package \pkg{cmaes}, and the final point chosen as the best *predicted*
#' one over all visited points.
#'
#' mlrMBO's EQI uses \eqn{\tau = \sqrt{nugget}}, a standard deviation, where
#' Picheny et al. use the noise variance; dcf wraps mlrMBO faithfully and keeps
#' its formula.
#'
#' @param eqi_beta Quantile level of the EQI criterion, in \[0.5, 1\]: high
#'   values favour repeating promising points, low values exploration. The
#'   criterion is mlrMBO's, as in the paper. Its quantile's spread,
#'   \eqn{\sqrt{\tau s^2 / (\tau + s^2)}}, takes the noise's standard deviation
#'   \eqn{\tau} where Picheny et al. (2013) take its variance \eqn{\tau^2}, so the
#'   points it proposes depend on the scores' unit: one task scored as a fraction
#'   and as a percentage searches differently from one seed. The paper's scores,
#'   and dcf's shipped results, are percentages.
#' @param kernel Covariance kernel of the kriging model (`covtype` of
#'   [DiceKriging::km()]).
#' @param cmaes_maxit Iterations of each CMA-ES run on the criterion. The
#'   package default, \eqn{100 d^2}, is far more than a criterion needs.
#' @param cmaes_lambda Population size of CMA-ES. The criterion is evaluated
#'   for a whole population at once, and each call to the surrogate's
#'   prediction has a fixed cost, so a larger population with fewer
#'   iterations finds as good a point for a fraction of the time (on a
#'   nine-parameter EQI: 40 x 40 matched or beat the default 10 x 100 at a
#'   third of the time).
#' @param cmaes_restarts Number of CMA-ES runs per proposal: the first starts
#'   from the best observed point, the others from random points.
#' @param cmaes_sigma Initial step size of CMA-ES as a share of the search
#'   box's mean width.
#' @param impute How a failed evaluation is scored so the run can go on:
#'   `"worst"` (the worst score seen so far in the run, or `impute_empty` if
#'   there is none yet) or a number.
#' @param impute_empty Score recorded for a failure before any success; 0
#'   suits percentages. Under `"worst"`, once a point has scored, the surrogate
#'   counts such failures as the worst score instead, so a value above the real
#'   scores (0 for a negated cost) does not draw the search back to them.
#' @param guard_keep_share,guard_screen_share,guard_baseline,guard_checkpoints,guard_face_tolerance
#'   The checks of the guarded strategy `"auto"` of [dcf_optimize()] (other
#'   strategies ignore them). Its transferred points are evaluated first: if
#'   they keep less than `guard_screen_share` of the score they had on the
#'   reference (in \[0, 1\]), the reference is distrusted at once. Otherwise
#'   the rest of the initial design probes the reference's box, and the box is
#'   trusted for the infill when the whole design keeps at least
#'   `guard_keep_share` of what the reference gives its points: their scores
#'   there for the transferred points, and for the others the predictions of a
#'   kriging model of the reference's evaluations. Ten points spread over the
#'   box say more than the three best ones: on the landscape protocol a right
#'   reference whose best points keep 79 % of their score is trusted in 93 % of
#'   draws rather than 42 %, and a wrong box shows in all of its points
#'   (`bench/guard-evidence.R`). A reference with too few evaluations for that
#'   model (fewer than 10) is judged on its transferred points alone, at
#'   `guard_keep_share`, and so is every reference with `guard_screen_share =
#'   NULL`, the guard before the probe (which `data-raw/binpick-guard.R`
#'   names, to reproduce its shipped runs). Shares are measured from
#'   `guard_baseline`, the score of a worthless point: points keep
#'   \eqn{(t - b) / (r - b)} for a mean score \eqn{t} here, \eqn{r} on the
#'   reference and baseline \eqn{b}. The default 0 suits a success rate,
#'   where nothing working scores 0; a share of 0 then trusts a reference
#'   whose points scored above zero there unless they score below zero here.
#'   For an objective with no natural zero (a negated cost, a score
#'   with an offset), give the worthless score, or `"reference"`: the median
#'   score of the reference runs' initial designs, what a typical point of the
#'   space scores there, which makes the check indifferent to the objective's
#'   offset and unit. With the default, a reference whose points scored 0 or
#'   less is always distrusted. After each of `guard_checkpoints` infill
#'   evaluations (whole numbers of at least 1; `NULL` for none) the incumbent
#'   is checked against the faces of the trusted box, and a face it sits on,
#'   within `guard_face_tolerance` of the box's width (in \[0, 0.5\]), is
#'   widened. The defaults suit a score whose noise is that of 15 grasps; a
#'   noisier objective loses more of a right reference's score to noise and
#'   wants a lower share. `bench/guard-settings.R` measures other values on
#'   the landscape protocol.
#' @param guard_box The box a trusted reference gives the guarded strategy:
#'   `"top"` (the default), per parameter the mean of the reference's top
#'   evaluations (the best 35 %, as Algorithm 1 keeps them,
#'   [dcf_top_iterations()], pooled over its runs) plus or minus one standard
#'   deviation; `"reduced"`, the reference's bounds reduced by Algorithm 1 (the
#'   paper's meta-learning, [dcf_reduce_bounds()]); or `"incumbents"`, the
#'   smallest box holding the best evaluation of each of the reference's
#'   finished runs, the learned search space of Perrone et al. (NeurIPS 2019),
#'   which needs at least 2 such runs. One noisy evaluation says little, and
#'   each run's best is its luckiest; the mean of many good evaluations locates
#'   the reference's optimum better, and their spread says how far to trust it.
#'   With fewer than 10 top evaluations `"top"`, like Algorithm 1, reduces
#'   nothing: the trusted box is the whole space, and the run's notes say so.
#'   On the landscape protocol, with right references and the same seeds, the
#'   guard before the box probe ended at 72.3 % with the top box, 71.0 with the
#'   incumbents' and 69.8 with the reduced one (`bench/guard-box.R`,
#'   `bench/guard-paired.R`; with the probe and the top box, 73.7 %); the
#'   top box searched without the guard beats Perrone's box searched the same
#'   way on 9 of 10 objects (`bench/top-box.R`). With mismatched references
#'   the three are level. See the README, "When the reference is wrong".
#' @param guard_probe_outside How many of the guard's probe points (the
#'   initial design's points after the transferred ones) are drawn in the whole
#'   space rather than in the reference's box, at most all but one: exploration
#'   insurance for a box that passes the screen and then fails the box check,
#'   whose infill otherwise starts from a design spent in a wrong box. They
#'   count in the box check with the reference model's predictions, like the
#'   others. The default, 3 of the protocol's 7, was measured against 0 (all
#'   of the probe in the box) on the landscape protocol's seeds: see the
#'   README, "When the reference is wrong", for the figures. 0 probes with all
#'   of them.
#' @param guard_spread After a box check that distrusts the reference's box,
#'   how many of the infill's iterations spread points over the whole space
#'   (each the point of a Latin hypercube of candidates farthest from every
#'   evaluated point) before the surrogate proposes: the design spent most of
#'   its points in the distrusted box, so the surrogate has seen little of the
#'   rest. They count in the infill's budget. 0 (the default) leaves the whole
#'   infill to the surrogate: on held-out families of the landscape benchmark
#'   (`bench/guard-heldout.R`, seed 20261225) 3 ended 0.6 points lower than 0
#'   with right references and with mismatched ones, and 2.6 lower over the 28
#'   runs whose box was distrusted. See the README, "When the reference is
#'   wrong".
#' @param similarity How a run given no `reference` picks one ([dcf_optimize()],
#'   [dcf_ask()]): among the known objects with a finished task on the run's
#'   parameters, the most similar to the run's `object` by `"shape"` (the
#'   distance of PointNet embeddings, the paper's visual similarity module), or by
#'   `"label"` (the objects of the same class label first, the paper's
#'   alternative, each group by shape, objects known by a label alone after those
#'   with a shape, or by name for an object known by its label alone; see
#'   [dcf_similar()]). A person's choice is `reference =` itself.
#' @returns A `dcf_settings` object.
#' @family optimisation
#' @export
#' @examples
#' dcf_settings()
#' dcf_settings(eqi_beta = 0.8)
#' dcf_settings(guard_keep_share = 0.7, guard_checkpoints = NULL)
#' # A cost to minimise, negated: the share is measured from a typical point's score.
#' dcf_settings(guard_baseline = "reference")
#' # A trusted reference's box: Algorithm 1's reduced bounds, as ML+TL searches.
#' dcf_settings(guard_box = "reduced")
#' # The reference of a run given none: the task of an object of the same class label.
#' dcf_settings(similarity = "label")
dcf_settings <- function(eqi_beta = 0.65, kernel = "matern3_2", cmaes_maxit = 40,
                         cmaes_lambda = 40, cmaes_restarts = 2, cmaes_sigma = 0.3,
                         impute = "worst", impute_empty = 0, guard_keep_share = 0.8,
                         guard_screen_share = 0.5, guard_baseline = 0,
                         guard_checkpoints = c(5, 10, 15), guard_face_tolerance = 0.05,
                         guard_box = "top", guard_probe_outside = 3, guard_spread = 0,
                         similarity = "shape") {
  check_number(eqi_beta, min = 0.5, max = 1)
  kernel <- arg_match_dcf(kernel, c("matern3_2", "matern5_2", "gauss", "exp", "powexp"))
  check_count(cmaes_maxit, min = 1)
  check_count(cmaes_lambda, min = 4)
  check_count(cmaes_restarts, min = 1)
  check_number(cmaes_sigma, min = 1e-6, max = 1)
  check_number_or_word(impute, "worst")
  check_number(impute_empty, finite = TRUE)
  check_number(guard_keep_share, min = 0, max = 1)
  check_number(guard_screen_share, min = 0, max = 1, allow_null = TRUE)
  check_number_or_word(guard_baseline, "reference")
  guard_checkpoints <- check_checkpoints(guard_checkpoints)
  check_number(guard_face_tolerance, min = 0, max = 0.5)
  guard_box <- arg_match_dcf(guard_box, c("top", "reduced", "incumbents"))
  check_count(guard_probe_outside, min = 0)
  check_count(guard_spread, min = 0)
  similarity <- arg_match_dcf(similarity, c("shape", "label"))
  structure(
    list(eqi_beta = eqi_beta, kernel = kernel, cmaes_maxit = as.integer(cmaes_maxit),
         cmaes_lambda = as.integer(cmaes_lambda),
         cmaes_restarts = as.integer(cmaes_restarts), cmaes_sigma = cmaes_sigma,
         impute = impute, impute_empty = impute_empty, guard_keep_share = guard_keep_share,
         guard_screen_share = guard_screen_share, guard_baseline = guard_baseline,
         guard_checkpoints = guard_checkpoints, guard_face_tolerance = guard_face_tolerance,
         guard_box = guard_box,
         guard_probe_outside = as.integer(guard_probe_outside),
         guard_spread = as.integer(guard_spread), similarity = similarity),
    class = "dcf_settings"
  )
}

# Infill counts after which the guard checks the box's faces: distinct whole numbers of at
# least 1, in order; none for NULL or an empty vector.
check_checkpoints <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  if (is.null(x) || (is.numeric(x) && length(x) == 0L)) return(integer())
  problem <- if (!is.numeric(x)) {
    paste("not", what_was(x))
  } else if (any(is.na(x) | !is.finite(x))) {
    "not finite"
  } else if (any(x != round(x))) {
    sprintf("not whole: %s", format(x[x != round(x)][[1L]]))
  } else if (any(x < 1 | x > .Machine$integer.max)) {
    sprintf("out of range: %s", format(x[x < 1 | x > .Machine$integer.max][[1L]]))
  } else if (anyDuplicated(x)) {
    sprintf("repeated: %s", format(x[duplicated(x)][[1L]]))
  }
  if (!is.null(problem)) {
    dcf_abort("{.arg {arg}} must be `NULL` or distinct whole numbers of at least 1; {problem}.",
              class = "argument", call = call)
  }
  sort(as.integer(x))
}

#' @export
print.dcf_settings <- function(x, ...) {
  cat_text("{.cls dcf_settings}")
  cat_bullets(c(
    "*" = "surrogate: kriging (regr.km), kernel {x$kernel}, nugget estimated, jitter",
    "*" = "infill: EQI, beta = {x$eqi_beta}",
    "*" = "criterion optimiser: cmaes::cma_es, {x$cmaes_restarts} run{?s} of at most {x$cmaes_maxit} iterations of {x$cmaes_lambda} candidates",
    "*" = "final point: best predicted over all visited points",
    "*" = "failed evaluations scored: {x$impute}",
    "*" = "reference, when none is named: the task of the most similar object by {x$similarity %||% 'shape'}",
    "*" = guard_settings_text(x)
  ))
  invisible(x)
}

check_settings <- function(settings, call = rlang::caller_env()) {
  if (!inherits(settings, "dcf_settings")) {
    dcf_abort("{.arg settings} must be built by {.fn dcf_settings}, not {.obj_type_friendly {settings}}.",
              class = "argument", call = call)
  }
  fields <- intersect(names(settings), names(formals(dcf_settings)))
  check_rebuilds(settings, function(s) do.call(dcf_settings, unclass(s)[fields]),
                 "dcf_settings", "settings", call)
}

# The unit box the optimiser searches (normalised scale; a sub-box under `ml`).
mbo_param_set <- function(space, box) {
  params <- lapply(space_names(space), function(id) {
    ParamHelpers::makeNumericParam(id, lower = box$lower[[id]], upper = box$upper[[id]])
  })
  ParamHelpers::makeParamSet(params = params)
}

# The surrogate's target column (mlrMBO's default "y" is a common parameter name) and the
# columns ParamHelpers' optimisation path adds to every point: no parameter may take them.
mbo_score_name <- "dcf_score"
mbo_reserved_names <- c(mbo_score_name, "dob", "eol", "error.message", "exec.time", "extra")

mbo_control <- function(settings) {
  control <- mlrMBO::makeMBOControl(
    y.name = mbo_score_name,
    final.method = "best.predicted",
    # mlrMBO's step-by-step mode refuses final evaluations (issue #498): the
    # loop runs them itself.
    final.evals = 0L,
    on.surrogate.error = "warn"
  )
  control <- mlrMBO::setMBOControlInfill(
    control,
    crit = mlrMBO::makeMBOInfillCritEQI(eqi.beta = settings$eqi_beta),
    # A built-in name that setMBOControlInfill() accepts; replaced just below.
    opt = "focussearch",
    filter.proposed.points = FALSE
  )
  # mlrMBO has no way to register an infill optimiser: it resolves the name
  # stored here with match.fun(); see local_infill_optimizer(). No later call
  # to setMBOControlInfill() may follow, since it would reset this name.
  control$infill.opt <- infill_optimizer_name
  control$infill.crit$fun <- failure_tolerant_criterion(scaled_eqi(settings$eqi_beta))
  control$dcf.cmaes <- settings[c("cmaes_maxit", "cmaes_lambda", "cmaes_restarts", "cmaes_sigma")]
  control
}

# EQI with mlrMBO's cut-off on the predictive spread (below it the criterion is 0) taken
# relative to the scores: mlrMBO's is an absolute 1e-6, under which every point of a task
# scored in micro-units falls, blinding the search. Scores that spread over 1 or more keep
# mlrMBO's 1e-6, the paper's criterion; smaller ones scale it down.
scaled_eqi <- function(eqi_beta) {
  function(points, models, control, par.set, designs, iter, progress, attributes = FALSE) {
    y <- designs[[1L]][[control$y.name]]
    crit <- mlrMBO::makeMBOInfillCritEQI(eqi.beta = eqi_beta,
                                         se.threshold = eqi_se_threshold(y))$fun
    crit(points, models, control, par.set, designs, iter, progress, attributes)
  }
}

eqi_se_threshold <- function(y) {
  y <- y[is.finite(y)]
  spread <- if (length(y) > 1L) diff(range(y)) else 0
  if (spread > 0 && spread < 1) max(1e-6 * spread, 1e-20) else 1e-6
}

# updateSMBO() evaluates the criterion at the new point with the current model
# even when that model failed to fit (e.g. all scores equal), and mlrMBO's EQI
# then crashes on mlr's FailureModel. proposePoints() has already fallen back
# to a random point in that case; the criterion value is simply unknown.
failure_tolerant_criterion <- function(crit) {
  force(crit)
  function(points, models, control, par.set, designs, iter, progress, attributes = FALSE) {
    if (inherits(models[[1L]], "FailureModel")) return(rep(NA_real_, nrow(points)))
    crit(points, models, control, par.set, designs, iter, progress, attributes)
  }
}

mbo_learner <- function(control, param_set, settings) {
  fun <- smoof::makeSingleObjectiveFunction(
    name = "dcf objective", fn = function(x) NA_real_, par.set = param_set,
    noisy = TRUE, minimize = FALSE
  )
  # For a noisy objective makeMBOLearner() gives regr.km with the nugget
  # estimated and jitter = TRUE, without which a nugget km reproduces the
  # training y and "best predicted" collapses to "best observed".
  learner <- mlrMBO::makeMBOLearner(control, fun, config = list(show.learner.output = FALSE))
  # km's own `control` clashes with makeMBOLearner()'s argument of that name.
  mlr::setHyperPars(learner, covtype = settings$kernel, control = list(trace = FALSE))
}

# What a run records of its configuration: enough to rebuild it and to see
# what was really used.
mbo_settings_record <- function(settings, control, learner) {
  pars <- mlr::getHyperPars(learner)
  list(
    surrogate = learner$id,
    covtype = pars$covtype,
    nugget_estim = isTRUE(pars$nugget.estim),
    jitter = isTRUE(pars$jitter),
    optim_method = pars$optim.method,
    infill_crit = mlrMBO::getMBOInfillCritId(control$infill.crit),
    eqi_beta = mlrMBO::getMBOInfillCritParam(control$infill.crit, "eqi.beta"),
    infill_opt = control$infill.opt,
    cmaes = control$dcf.cmaes,
    final_method = control$final.method,
    impute = settings$impute,
    impute_empty = settings$impute_empty,
    dcf_settings = unclass(settings)
  )
}
