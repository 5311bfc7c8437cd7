test_that("mlrMBO finds dcf's CMA-ES optimiser even when dcf is not attached", {
  # The lookup mlrMBO does: match.fun() called two frames deep inside its own
  # namespace (getInfillOptFunction() from proposePointsByInfillOptimization()).
  frames <- new.env(parent = asNamespace("mlrMBO"))
  local(envir = frames, {
    inner <- function() match.fun("dcf_infill_cmaes")
    outer <- function() inner()
  })
  outer <- frames$outer
  if (is.null(get0("dcf_infill_cmaes", envir = globalenv()))) {
    # dcf attached by library() exports no such name: without help, no luck.
    expect_error(outer(), "dcf_infill_cmaes")
  }
  local({
    local_infill_optimizer()
    expect_identical(outer(), dcf_infill_cmaes)
  })
  expect_false("dcf:infill" %in% search())
})

test_that("CMA-ES proposes a point with a better criterion than random search", {
  withr::local_seed(3)
  local_infill_optimizer()
  local_quiet_mlr()
  space <- dcf_space(a = c(0, 1), b = c(0, 1), c = c(0, 1))
  s <- dcf_settings()
  control <- mbo_control(s)
  control$minimize <- FALSE
  ps <- mbo_param_set(space, unit_box(space))
  learner <- mbo_learner(control, ps, s)
  design <- as.data.frame(lhs::maximinLHS(8, 3))
  names(design) <- c("a", "b", "c")
  design[[mbo_score_name]] <- 100 * exp(-rowSums((design[1:3] - 0.6)^2) * 4) + stats::rnorm(8)
  state <- mlrMBO::initSMBO(ps, design, learner, control, minimize = FALSE, noisy = TRUE,
                            show.info = FALSE)
  prop <- propose_point(state)
  expect_equal(prop$details$proposal, "infill_eqi")
  expect_true(all(prop$x >= 0 & prop$x <= 1))

  # Compare with the same criterion at 500 random points of the box.
  random <- as.data.frame(matrix(stats::runif(1500), ncol = 3, dimnames = list(NULL, names(prop$x))))
  crit <- control$infill.crit$fun
  model <- mlr::train(learner, mlr::makeRegrTask(data = design, target = mbo_score_name))
  at <- function(points) {
    crit(points, list(model), control, ps, list(design), 1L, NULL)
  }
  expect_lte(at(as.data.frame(as.list(prop$x))), min(at(random)) + 1e-6)
})

test_that("the criterion transform keeps the order and stays positive", {
  expect_equal(criterion_scale(c(10, 30, NA)), 20)
  expect_equal(criterion_scale(5), 1e-8)
  crit <- c(-3, -1, 0)
  f <- exp(crit / criterion_scale(c(0, 100)))
  expect_true(all(f > 0))
  expect_equal(order(f), order(crit))
})

test_that("a criterion undefined everywhere proposes a random point, with why, and the run goes on", {
  # Scores around 1e104 overflow the surrogate's variances: EQI is NaN at every candidate,
  # and cma_es stopped the run with "argument is of length zero".
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 2, final = 1, transfer = 0)
  huge <- function(x) 1e104 * (1 - sum((x - 0.3)^2))
  memory <- local_memory()
  run <- dcf_optimize(huge, space = space, task = "huge", budget = budget, seed = 1,
                      memory = memory, progress = FALSE)
  expect_identical(dcf_runs(memory)$status, "finished")
  infill <- dcf_iterations(memory, details = TRUE)
  infill <- infill[infill$phase == "infill", ]
  expect_identical(nrow(infill), 2L)
  for (d in infill$details) {
    expect_match(d$warnings, "no finite value anywhere", all = FALSE)
    expect_identical(d$proposal, "random_criterion")
  }
  # Ask/tell, which proposes through the same optimiser, finishes its run too.
  for (i in seq_len(6)) {
    p <- dcf_ask("huge cell", space = space, budget = budget, seed = 1, memory = memory)
    dcf_tell(p, score = huge(p$parameters), memory = memory)
  }
  expect_identical(dcf_runs(memory)$status, c("finished", "finished"))
})
