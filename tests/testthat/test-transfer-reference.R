# What a strategy learns of its reference: Algorithm 1's bounds, kept current with the
# reference's evaluations, and what the guard learns beyond its best points (a model of
# its scores).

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

test_that("the reference's model does not depend on the order its runs were stored in", {
  withr::local_options(dcf.verbose = FALSE)
  # The same two runs, stored first-to-last in one memory and last-to-first in the other
  # (as two workers may start them).
  store <- function(seeds) {
    memory <- local_memory(env = parent.frame(2))
    for (seed in seeds) {
      dcf_optimize(landscape_objective("hammer_claw"), task = "r:ref", seed = seed,
                   budget = dcf_budget(init = 10, infill = 1, final = 1), memory = memory,
                   progress = FALSE)
    }
    memory
  }
  forward <- store(1:2)
  backward <- store(2:1)
  space <- grasp_space()
  unit <- matrix(seq(0.1, 0.9, length.out = 27), 3, dimnames = list(NULL, space_names(space)))
  predict_on <- function(memory, ...) {
    ref <- resolve_reference(memory, "r:tgt", "r:ref", strategy = "auto")
    reference_predictions(memory, ref, space, unit, "matern3_2", seed = 1, ...)$values
  }
  expect_identical(predict_on(backward), predict_on(forward))
  expect_identical(predict_on(backward, max_points = 15), predict_on(forward, max_points = 15))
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

test_that("stored bounds that reduced nothing are noted, and reduced again once the reference grows", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 4), b = c(-5, 5))
  f <- function(x) 100 - 10 * (x[["a"]] - 2)^2 - (x[["b"]] + 3)^2
  grow <- function(seed, init = 10) {
    dcf_optimize(f, space = space, task = "young", seed = seed, memory = memory,
                 budget = dcf_budget(init = init, infill = 0, final = 0), progress = FALSE)
  }
  ml <- function(task, seed) {
    dcf_optimize(f, space = space, task = task, strategy = "ml", reference = "young",
                 seed = seed, memory = memory, progress = FALSE,
                 budget = dcf_budget(init = 3, infill = 0, final = 0))
  }
  grow(1, init = 13)
  # 13 evaluations keep 5: Algorithm 1 reduces nothing, and the note says so; the messages
  # don't say "reduced" after "the bounds are kept".
  said <- character()
  heard <- function(m) {
    said <<- c(said, conditionMessage(m))
    invokeRestart("muffleMessage")
  }
  withr::with_options(list(dcf.verbose = TRUE), expect_warning(
    withCallingHandlers(first <- ml("t1", 1), message = heard),
    "too few", class = "dcf_warning_reference_empty"))
  expect_match(said, "Analysed the bounds of \"young\" for this run", all = FALSE)
  expect_false(any(grepl("Reduced the bounds", said)))
  expect_identical(memory_bounds_load(memory, "young")$parameters$decision, c("too_few", "too_few"))
  expect_identical(first$notes, paste(
    "bounds of young: nothing reduced on the fly from 13 evaluations (too few: 5 kept, 10",
    "needed): the reduced box is the whole space"))
  # The reference unchanged: the stored bounds serve, and the run says what they are.
  expect_warning(again <- ml("t2", 2), class = "dcf_warning_reference_empty")
  expect_identical(nrow(memory_bounds_list(memory, "young")), 1L)
  expect_match(again$notes, "bounds of young: nothing reduced from 13 evaluations, as stored (too few",
               fixed = TRUE)
  # The reference grown: reduced again, with the settings the stored ones were reduced with.
  dcf_reduce_bounds("young", memory, top = 0.5, seed = 1)
  for (s in 2:3) grow(s)
  grown <- ml("t3", 3)
  stored <- memory_bounds_list(memory, "young")
  expect_identical(nrow(stored), 3L)
  latest <- stored$bounds[[1]]
  expect_identical(latest$counts[["analysed"]], 33L)
  expect_identical(latest$settings$top, 0.5)
  expect_identical(latest$settings$seed, 3L)
  expect_equal(grown$bounds, bounds_to_box(latest))
  expect_match(grown$notes, "again on the fly from 33 evaluations (the stored ones analysed 13)",
               fixed = TRUE)
  # Current again: the next run reuses them, and notes which it searched, since a later
  # analysis of the reference replaces them.
  reused <- ml("t4", 4)
  expect_identical(nrow(memory_bounds_list(memory, "young")), 3L)
  expect_true("bounds of young reduced from 33 evaluations, as stored" %in% reused$notes)
  expect_identical(memory_run_info(memory, reused$run_id)$notes, reused$notes)
})

test_that("a group's bounds kept after a member was forgotten are used as stored, and noted", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 4), b = c(-5, 5))
  f <- function(x) 100 - 10 * (x[["a"]] - 1)^2 - (x[["b"]] + 3)^2
  budget <- dcf_budget(init = 10, infill = 4, final = 1, transfer = 2)
  for (seed in 1:2) for (task in c("R", "S")) {
    dcf_optimize(f, space = space, task = task, budget = budget, seed = seed, memory = memory,
                 progress = FALSE)
  }
  group <- dcf_reduce_bounds(c("R", "S"), memory, seed = 1)
  dcf_forget(memory, "R")
  small <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 2)
  for (strategy in c("ml", "ml+tl")) {
    run <- dcf_optimize(f, space = space, task = paste("T", strategy), strategy = strategy,
                        reference = "R + S", budget = small, seed = 5, memory = memory,
                        progress = FALSE)
    expect_equal(run$bounds, bounds_to_box(group))
    expect_true(any(grepl("bounds of R + S used as stored: R, forgotten since", run$notes,
                          fixed = TRUE)))
  }
  # Nothing was reduced again without R's evaluations.
  expect_identical(nrow(memory_bounds_list(memory, "R + S")), 1L)
  p <- dcf_ask("T ask", strategy = "ml", reference = "R + S", space = space, budget = small,
               seed = 5, memory = memory)
  expect_identical(p$iteration, 1L)
})

test_that("a reference with no evaluation yet lends nothing, as one whose evaluations all failed", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1)
  suppressWarnings(dcf_optimize(function(x) NA, space = space, task = "all failed", seed = 1,
                                budget = budget, memory = memory, progress = FALSE))
  dcf_ask("pending", space = space, budget = budget, seed = 1, memory = memory)
  f <- function(x) 100 - 100 * sum((x - 0.3)^2)
  run_from <- function(reference, strategy, settings = dcf_settings()) {
    warned <- character()
    run <- withCallingHandlers(
      dcf_optimize(f, space = space, task = paste("from", reference, strategy, settings$guard_box),
                   strategy = strategy, reference = reference, seed = 2, budget = budget,
                   memory = memory, settings = settings, progress = FALSE),
      dcf_warning_reference_empty = function(w) {
        warned <<- conditionMessage(w)
        invokeRestart("muffleWarning")
      })
    list(run = run, warned = warned)
  }
  for (strategy in c("ml", "ml+tl", "auto")) {
    for (settings in list(dcf_settings(), dcf_settings(guard_box = "reduced"))) {
      failed <- run_from("all failed", strategy, settings)
      pending <- run_from("pending", strategy, settings)
      expect_identical(pending$run$bounds, failed$run$bounds)
      expect_identical(pending$run$final, failed$run$final)
      expect_identical(sub("pending", "all failed", pending$run$notes), failed$run$notes)
      expect_identical(length(pending$warned), as.integer(strategy != "auto"))
      if (strategy != "auto") expect_match(pending$warned, "no scored evaluation to reduce bounds")
    }
  }
  # Asked for by name, bounds of a task with nothing evaluated are still refused.
  expect_error(dcf_reduce_bounds("pending", memory), "holds no evaluation",
               class = "dcf_error_reference")
})

test_that("a reference with parameters this task lacks lends without them, and the run notes it", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  wide <- dcf_space(a = c(0, 10), b = c(0, 10), c = c(0, 10), d = c(0, 10))
  f <- function(x) 100 * exp(-sum((x - 3)^2) / 8)
  for (seed in 1:2) {
    dcf_optimize(f, space = wide, task = "abcd", seed = seed, memory = memory,
                 budget = dcf_budget(init = 12, infill = 2, final = 1), progress = FALSE)
  }
  dcf_reduce_bounds("abcd", memory, seed = 1)
  run_from <- function(space, strategy) {
    dcf_optimize(f, space = space, task = paste(names(space$lower), collapse = "", strategy),
                 strategy = strategy, reference = "abcd", seed = 1, memory = memory,
                 budget = dcf_budget(init = 5, infill = 0, final = 0, transfer = 2),
                 progress = FALSE)
  }
  abc <- dcf_space(a = c(0, 10), b = c(0, 10), c = c(0, 10))
  ab <- dcf_space(a = c(0, 10), b = c(0, 10))
  lent <- c(tl = "its points are", ml = "its box is", `ml+tl` = "its points and box are",
            auto = "its points, box, and evaluations are")
  for (strategy in names(lent)) {
    run <- run_from(abc, strategy)
    expect_identical(run$notes[[1]], paste0(
      "reference abcd's parameter d is not in this task: ", lent[[strategy]], " used without it"))
  }
  expect_identical(run_from(ab, "tl")$notes[[1]], paste(
    "reference abcd's parameters c, d are not in this task: its points are used without them"))
  # What it lends is the reference's own, projected: its best points' a and b.
  tl <- run_from(ab, "tl")
  best <- dcf_best_params(memory, "abcd", n = 2)
  expect_equal(unname(as.matrix(tl$transfer[c("a", "b")])), unname(as.matrix(best[c("a", "b")])))
  # A reference of the task's own parameters lends without a note.
  expect_false(any(grepl("not in this task", run_from(wide, "ml+tl")$notes)))
})
