test_that("the learner is a Matern 3/2 kriging model with nugget, jitter and standard errors", {
  s <- dcf_settings()
  control <- mbo_control(s)
  learner <- mbo_learner(control, mbo_param_set(grasp_space(), unit_box(grasp_space())), s)
  pars <- mlr::getHyperPars(learner)
  expect_equal(learner$id, "regr.km")
  expect_equal(learner$predict.type, "se")
  expect_equal(pars$covtype, "matern3_2")
  expect_true(pars$nugget.estim)
  expect_true(pars$jitter)
  expect_equal(pars$optim.method, "gen")
  expect_false(pars$control$trace)
})

test_that("the nugget model smooths noisy scores instead of reproducing them", {
  # Without jitter a nugget km returns the training y at design points, and
  # "best predicted" would collapse to "best observed".
  withr::local_seed(1)
  s <- dcf_settings()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  learner <- mbo_learner(mbo_control(s), mbo_param_set(space, unit_box(space)), s)
  x <- data.frame(a = stats::runif(30), b = stats::runif(30))
  x$y <- 50 + 20 * sin(3 * x$a) + stats::rnorm(30, sd = 10)
  model <- mlr::train(learner, mlr::makeRegrTask(data = x, target = "y"))
  pred <- stats::predict(model, newdata = x[c("a", "b")])$data$response
  expect_gt(model$learner.model@covariance@nugget, 1)
  expect_gt(mean(abs(pred - x$y)), 2)
})

test_that("the control uses EQI with beta 0.65, dcf's CMA-ES and best.predicted", {
  control <- mbo_control(dcf_settings())
  expect_equal(mlrMBO::getMBOInfillCritId(control$infill.crit), "eqi")
  expect_equal(mlrMBO::getMBOInfillCritParam(control$infill.crit, "eqi.beta"), 0.65)
  expect_equal(control$infill.opt, "dcf_infill_cmaes")
  expect_equal(control$final.method, "best.predicted")
  expect_equal(control$final.evals, 0L)
  expect_equal(control$on.surrogate.error, "warn")
  expect_equal(control$dcf.cmaes$cmaes_maxit, 40L)
  expect_equal(control$dcf.cmaes$cmaes_lambda, 40L)
})

test_that("settings are validated", {
  expect_error(dcf_settings(eqi_beta = 0.4), class = "dcf_error_argument")
  expect_error(dcf_settings(kernel = "linear"), class = "dcf_error_argument")
  expect_error(dcf_settings(impute = "best"), class = "dcf_error_argument")
  # An infinite imputation would reach the surrogate, which refuses it after the design.
  expect_error(dcf_settings(impute_empty = Inf), "finite number, not Inf", class = "dcf_error_argument")
  expect_error(dcf_settings(impute_empty = -Inf), class = "dcf_error_argument")
  expect_error(dcf_optimize(sum, settings = list()), class = "dcf_error_argument")
  expect_snapshot(print(dcf_settings()))
})

test_that("the guard's checks are validated and read back as a run records them", {
  expect_error(dcf_settings(guard_keep_share = 1.2), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_keep_share = NA), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_screen_share = -0.1), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_screen_share = "half"), class = "dcf_error_argument")
  # The message names what is wrong with a number, not "not a number".
  expect_error(dcf_settings(guard_checkpoints = 0), "out of range: 0",
               class = "dcf_error_argument")
  expect_error(dcf_settings(guard_checkpoints = c(5, 5)), "repeated: 5",
               class = "dcf_error_argument")
  expect_error(dcf_settings(guard_checkpoints = 2.5), "not whole: 2.5",
               class = "dcf_error_argument")
  expect_error(dcf_settings(guard_checkpoints = "5"), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_face_tolerance = 0.6), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_baseline = "median"), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_baseline = NA_real_), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_baseline = c(0, 1)), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_baseline = Inf), class = "dcf_error_argument")
  expect_identical(dcf_settings()$guard_baseline, 0)
  expect_identical(dcf_settings()$guard_checkpoints, c(5L, 10L, 15L))
  expect_identical(dcf_settings(guard_checkpoints = c(12, 4))$guard_checkpoints, c(4L, 12L))
  expect_identical(dcf_settings(guard_checkpoints = NULL)$guard_checkpoints, integer())
  expect_snapshot(print(dcf_settings(guard_keep_share = 0.7, guard_checkpoints = NULL)))
  expect_snapshot(print(dcf_settings(guard_baseline = "reference")))
  expect_match(guard_settings_text(dcf_settings(guard_baseline = -40)),
               "keep 50 % of their score above -40 with the rest of the design \\(3 of its points in the whole space\\), trusts it when the design keeps 80 %,")
  expect_match(guard_settings_text(dcf_settings(guard_screen_share = 0.6, guard_keep_share = 0.7)),
               "keep 60 % .* keeps 70 %")
  expect_identical(dcf_settings()$guard_screen_share, 0.5)
  expect_identical(dcf_settings()$guard_probe_outside, 3L)
  expect_match(guard_settings_text(dcf_settings()),
               "rest of the design \\(3 of its points in the whole space\\)")
  expect_no_match(guard_settings_text(dcf_settings(guard_probe_outside = 0)), "whole space\\)")
  expect_error(dcf_settings(guard_probe_outside = -1), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_probe_outside = 1.5), class = "dcf_error_argument")
  expect_identical(dcf_settings()$guard_spread, 0L)
  expect_no_match(guard_settings_text(dcf_settings()), "spreads")
  expect_error(dcf_settings(guard_spread = -1), class = "dcf_error_argument")
  expect_error(dcf_settings(guard_spread = "3"), class = "dcf_error_argument")
  expect_match(guard_settings_text(dcf_settings(guard_screen_share = NULL)),
               "trusts a reference whose points keep 80 % of their score, faces")
  # A share shows as it was set: 0.825 read "82 %".
  out <- paste(utils::capture.output(print(dcf_settings(guard_keep_share = 0.825))),
               collapse = " ")
  expect_match(out, "trusts it when the design keeps 82.5 %", fixed = TRUE)
  shares <- dcf_settings(guard_screen_share = 0.333, guard_keep_share = 0.9)
  expect_match(guard_settings_text(shares), "keep 33.3 % .* keeps 90 %")
  # A run's settings go to the memory as JSON and are read back for a resume.
  for (baseline in list(0, -12.5, "reference")) {
    settings <- dcf_settings(guard_keep_share = 0.5, guard_checkpoints = NULL,
                             guard_baseline = baseline,
                             guard_screen_share = if (is.numeric(baseline)) 0.3)
    recorded <- json_unpack(json_pack(list(dcf_settings = unclass(settings))))
    expect_identical(resumed_settings(recorded), settings)
  }
})

test_that("settings edited after dcf_settings() built them are checked before any evaluation", {
  calls <- 0
  f <- function(x) {
    calls <<- calls + 1
    sum(x)
  }
  settings <- dcf_settings()
  settings$cmaes_lambda <- 1
  expect_error(dcf_optimize(f, space = dcf_space(a = c(0, 1), b = c(0, 1)), memory = NULL,
                            budget = dcf_budget(init = 3, infill = 1, final = 1),
                            settings = settings, seed = 1),
               "changed after", class = "dcf_error_argument")
  expect_identical(calls, 0)
  settings <- dcf_settings(guard_screen_share = NULL, guard_checkpoints = NULL,
                           guard_baseline = "reference")
  expect_no_error(check_settings(settings))
})

test_that("EQI's cut-off on the predictive spread follows scores smaller than 1", {
  expect_identical(eqi_se_threshold(c(0, 73.3, 100)), 1e-6)
  expect_identical(eqi_se_threshold(c(5, 5, 5)), 1e-6)
  expect_identical(eqi_se_threshold(c(3, NA)), 1e-6)
  expect_equal(eqi_se_threshold(c(1e-6, 3e-6, NA)), 2e-12)
  # A landscape scored in micro-units is searched as in units: mlrMBO's absolute 1e-6 made
  # EQI 0 everywhere, and the infill wandered (final points at 0.76-0.95 of the optimum).
  space <- dcf_space(x = c(-1, 1), y = c(-1, 1))
  base <- function(x) 1 - (x[["x"]] - 0.3)^2 - 2 * (x[["y"]] + 0.4)^2
  for (seed in c(1, 4)) {
    run <- dcf_optimize(function(x) 1e-6 * base(x), space = space, seed = seed, memory = NULL,
                        budget = dcf_budget(init = 5, infill = 6, final = 1))
    expect_gt(base(run$final$real), 0.98)
  }
})

test_that("eqi_beta reaches the criterion: another quantile proposes another infill point", {
  # On a noisy objective (a kriging model with a nugget) EQI's quantile level moves the
  # criterion's optimum; the same seed and design, so only eqi_beta differs.
  budget <- dcf_budget(init = 10, infill = 1, final = 1)
  infill_point <- function(beta) {
    # A new objective each time: its seeded grasps follow its own call counter.
    f <- landscape_objective("hammer_claw", seed = 1)
    run <- dcf_optimize(f, budget = budget, seed = 1, memory = NULL, progress = FALSE,
                        settings = dcf_settings(eqi_beta = beta))
    ev <- run$evaluations
    unlist(ev[ev$phase == "infill", grep("_unit$", names(ev))])
  }
  paper <- infill_point(0.65)
  expect_identical(infill_point(0.65), paper)
  expect_gt(max(abs(infill_point(0.95) - paper)), 1e-3)
})
