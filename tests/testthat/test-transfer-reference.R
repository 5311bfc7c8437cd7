# What the guard learns of a reference beyond its best points: a model of its scores.

test_that("the reference's model follows its scores, seeded, and says when it cannot be fitted", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  dcf_optimize(landscape_objective("hammer_claw", seed = 1), task = "r:ref",
               budget = dcf_budget(init = 10, infill = 10, final = 2), seed = 1,
               memory = memory, progress = FALSE)
  ref <- resolve_reference(memory, "r:tgt", "r:ref", strategy = "auto")
  space <- grasp_space()
  ids <- space_names(space)
  it <- dcf_iterations(memory, task = "r:ref")
  it <- it[it$phase != "final", ]
  unit <- as.matrix(it[paste0(ids, "_unit")])
  colnames(unit) <- ids
  predicted <- reference_predictions(memory, ref, space, unit, "matern3_2", seed = 1)
  expect_length(predicted$values, 20L)
  # A nugget smooths the noise of 15 grasps: the model follows the scores, not exactly.
  expect_gt(stats::cor(predicted$values, it$raw), 0.5)
  # The same seed, the same model; a reference with more evaluations than `max_points` is
  # fitted on a subsample, another model.
  expect_identical(reference_predictions(memory, ref, space, unit, "matern3_2", seed = 1),
                   predicted)
  sub <- reference_predictions(memory, ref, space, unit, "matern3_2", seed = 1, max_points = 12)
  expect_length(sub$values, 20L)
  expect_false(isTRUE(all.equal(sub$values, predicted$values)))
  # No model: too few evaluations, or a fit that fails; a note says which.
  few <- reference_predictions(memory, ref, space, unit, "matern3_2", seed = 1, min_points = 21)
  expect_null(few$values)
  expect_match(few$note, "too few evaluations for a model of its scores \\(20, 21 needed\\)")
  utils::capture.output(  # km() lists its kernels before it fails
    failed <- reference_predictions(memory, ref, space, unit, "no such kernel", seed = 1))
  expect_null(failed$values)
  expect_match(failed$note, "no model of the reference's scores could be fitted")
})

test_that("an auto run without a model of its reference decides on its transferred points", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  f <- function() dcf_objective(function(x) 50 + 20 * x[["a"]] - 10 * x[["b"]], space = space)
  # 5 evaluations: too few for a model of the reference's scores.
  dcf_optimize(f(), task = "r:ref", budget = dcf_budget(init = 3, infill = 2, final = 1),
               seed = 1, memory = memory, progress = FALSE)
  run <- dcf_optimize(f(), task = "r:tgt", strategy = "auto", reference = "r:ref",
                      budget = dcf_budget(init = 3, infill = 2, final = 1, transfer = 1),
                      seed = 4, memory = memory, progress = FALSE,
                      settings = dcf_settings(guard_baseline = "reference"))
  # The reference's own objective: its best point keeps its score, trusted at once.
  expect_identical(run$guard$check, "trust")
  expect_identical(run$guard$action, "trust")
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_null(plan$guard$probe_unit)
  expect_false(guard_probes(plan$guard))
  expect_true(any(grepl("too few evaluations for a model of its scores \\(5, 10 needed\\)",
                        plan$notes)))
})
