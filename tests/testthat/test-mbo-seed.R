# A run's random state comes from its seed alone, whatever generator the session uses.

test_that("step seeds and a run don't depend on the session's random number generator", {
  withr::local_options(dcf.verbose = FALSE)
  run_of <- function() {
    run <- dcf_optimize(function(x) sum(x) + stats::runif(1), task = "seeded", seed = 3,
                        space = dcf_space(a = c(0, 1), b = c(0, 10)),
                        budget = dcf_budget(init = 4, infill = 1, final = 1),
                        memory = local_memory(), progress = FALSE)
    as.data.frame(run)[c("a", "b", "score")]
  }
  seeds <- function() c(step_seed(3, 1), step_seed(3, 2, "evaluate"), stream_seeds(3, 2))
  expected <- withr::with_seed(1, list(seeds = seeds(), run = run_of()))
  # R before 3.6 (sample.kind "Rounding"), as old scripts set it, and other kinds.
  for (kinds in list(list("Mersenne-Twister", "Inversion", "Rounding"),
                     list("Knuth-TAOCP-2002", "Box-Muller", "Rejection"))) {
    withr::local_seed(1, .rng_kind = kinds[[1]], .rng_normal_kind = kinds[[2]],
                      .rng_sample_kind = kinds[[3]])
    got <- suppressWarnings(list(seeds = seeds(), run = run_of()))
    expect_identical(got, expected)
    expect_identical(RNGkind(), unlist(kinds))
  }
})

test_that("the landscape objective's own seed gives the same draws in any session", {
  f <- landscape_objective("hammer_claw", seed = 7)
  g <- landscape_objective("hammer_claw", seed = 7)
  x <- grasp_space()$lower + 0.5 * (grasp_space()$upper - grasp_space()$lower)
  expected <- f(x)
  got <- withr::with_seed(1, g(x), .rng_kind = "Knuth-TAOCP-2002")
  expect_identical(got, expected)
})
