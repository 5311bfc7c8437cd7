# The paper's strategies must stay exactly as the paper defines them, whatever
# is added beside them (the guarded strategy, the negative-transfer control):
# one small run of each of tl, ml and ml+tl, with fixed seeds, must give the
# very evaluations it gave before. The pins are the only place these values
# live. They were produced by pinned_paper_runs() on main before the guarded
# strategy existed (commit 90e1a24); a change that alters them on purpose (for
# example a new way to seed proposals) regenerates them with
#   dput(lapply(pinned_paper_runs(), function(r) r[c("scores", "final_unit", "bounds")]))
pinned <- list(
  tl = list(
    scores = c(40, 23.3333333333333, 56.6666666666667, 50, 33.3333333333333,
               26.6666666666667, 3.33333333333333, 23.3333333333333, 53.3333333333333, 40,
               53.3333333333333, 36.6666666666667, 53.3333333333333, 40, 26.6666666666667),
    final_unit = c(0.6125, 0.07443, 0.427663, 0.319795, 0.414457, 0.497953, 0.148847,
                   0.883254, 0.051484),
    bounds = c(rep(0, 9), rep(1, 9))
  ),
  ml = list(
    scores = c(30, 63.3333333333333, 30, 56.6666666666667, 73.3333333333333, 30,
               16.6666666666667, 23.3333333333333, 40, 43.3333333333333, 50,
               46.6666666666667, 46.6666666666667, 40, 26.6666666666667),
    final_unit = c(0.967023, 0.535244, 0.036633, 0.326935, 0.559597, 0.280214, 0.589783,
                   0.727352, 0.103575),
    bounds = c(0.442858, 0, 0, 0, 0, 0.225388, 0, 0, 0, 1, 1, 0.571901, 1, 1, 0.795064,
               1, 1, 1)
  ),
  `ml+tl` = list(
    scores = c(53.3333333333333, 60, 56.6666666666667, 53.3333333333333, 46.6666666666667,
               30, 16.6666666666667, 30, 53.3333333333333, 40, 50, 40, 33.3333333333333, 40,
               10),
    final_unit = c(0.508247, 0.656626, 0.54938, 0.111447, 0.191095, 0.656875, 0.10985,
                   0.528913, 0.433722),
    bounds = c(0.442858, 0, 0, 0, 0, 0.225388, 0, 0, 0, 1, 1, 0.571901, 1, 1, 0.795064,
               1, 1, 1)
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
