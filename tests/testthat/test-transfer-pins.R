# The paper's strategies must stay exactly as the paper defines them, whatever
# is added beside them (the guarded strategy, the negative-transfer control):
# one small run of each of tl, ml and ml+tl, with fixed seeds, must give the
# very evaluations it gave before. The pins are the only place these values
# live. They were first produced by pinned_paper_runs() before the guarded
# strategy existed (commit 90e1a24), and regenerated once when every step's
# random state came to be derived from the run's seed and the iteration (the
# ask/tell work), with the guarded strategy merged and unused; ml and ml+tl
# once more when Algorithm 1 came to keep a tie in score at its top-35 % cut
# whole (the reference's box changed; tl did not). A change that alters them on
# purpose regenerates them with
#   dput(lapply(pinned_paper_runs(), function(r) r[c("scores", "final_unit", "bounds")]))
pinned <- list(
  tl = list(
    scores = c(26.6666666666667, 26.6666666666667, 50, 53.3333333333333, 40,
               23.3333333333333, 3.33333333333333, 23.3333333333333, 76.6666666666667, 60,
               73.3333333333333, 66.6666666666667, 53.3333333333333, 56.6666666666667,
               66.6666666666667),
    final_unit = c(0.46816, 0.470356, 0.40676, 0.455872, 0.427959, 0.490893, 0.573532,
                   0.71922, 0.51627),
    bounds = c(rep(0, 9), rep(1, 9))
  ),
  ml = list(
    scores = c(53.3333333333333, 66.6666666666667, 40, 60, 63.3333333333333,
               33.3333333333333, 36.6666666666667, 20, 30, 40, 53.3333333333333, 40, 50, 40,
               16.6666666666667),
    final_unit = c(0.643664, 0.284215, 0.248915, 0.617628, 0.485442, 0.074695, 0.684234,
                   0.520153, 0.609652),
    bounds = c(0.359108, 0, 0, 0.280466, 0.169698, 0.040997, 0.349306, 0, 0, 1, 1, 0.592186,
               0.786553, 0.669761, 0.657468, 1, 1, 1)
  ),
  `ml+tl` = list(
    scores = c(26.6666666666667, 76.6666666666667, 63.3333333333333, 66.6666666666667,
               63.3333333333333, 23.3333333333333, 16.6666666666667, 23.3333333333333,
               76.6666666666667, 60, 70, 63.3333333333333, 53.3333333333333, 53.3333333333333,
               66.6666666666667),
    final_unit = c(0.407621, 0.431316, 0.487205, 0.489817, 0.506288, 0.553454, 0.638949,
                   0.603718, 0.377945),
    bounds = c(0.359108, 0, 0, 0.280466, 0.169698, 0.040997, 0.349306, 0, 0, 1, 1, 0.592186,
               0.786553, 0.669761, 0.657468, 1, 1, 1)
  )
)

# Two raw runs of a reference, then one run of each paper strategy learning from it.
pinned_paper_runs <- function() {
  withr::local_options(dcf.verbose = FALSE)
  memory <- dcf_memory("sqlite::memory:")
  withr::defer(dcf_memory_close(memory))
  budget <- dcf_budget(init = 10, infill = 3, final = 2)
  for (s in 1:2) {
    dcf_optimize(landscape_objective("hammer_claw", seed = s), task = "pin:ref", budget = budget,
                 seed = 10 + s, memory = memory, progress = FALSE)
  }
  runs <- lapply(c(tl = "tl", ml = "ml", `ml+tl` = "ml+tl"), function(strategy) {
    run <- dcf_optimize(landscape_objective("hammer_slim", seed = 7),
                        task = paste0("pin:", strategy), strategy = strategy,
                        reference = "pin:ref", budget = budget, seed = 20190521, memory = memory,
                        progress = FALSE)
    list(scores = as.data.frame(run)$raw, final_unit = round(unname(run$final$unit), 6),
         bounds = round(unname(unlist(run$bounds)), 6), run = run)
  })
  runs
}

test_that("tl, ml and ml+tl give the pinned runs for the same seeds", {
  runs <- pinned_paper_runs()
  for (strategy in names(pinned)) {
    expect_equal(runs[[strategy]]$scores, pinned[[strategy]]$scores, tolerance = 1e-12,
                 label = paste(strategy, "scores"))
    expect_equal(runs[[strategy]]$final_unit, pinned[[strategy]]$final_unit, tolerance = 1e-6,
                 label = paste(strategy, "final point"))
    expect_equal(runs[[strategy]]$bounds, pinned[[strategy]]$bounds, tolerance = 1e-6,
                 label = paste(strategy, "search box"))
    # The paper's strategies have no guard: nothing decided during the run.
    expect_equal(nrow(runs[[strategy]]$run$guard), 0L)
  }
})
