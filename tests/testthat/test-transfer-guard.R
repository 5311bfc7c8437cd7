# The guarded strategy "auto": its initial design, its checks, and the record
# of what it decided.

# Two short raw runs of a reference task, for the auto runs to learn from.
local_reference_memory <- function(env = parent.frame()) {
  withr::local_options(dcf.verbose = FALSE, .local_envir = env)
  memory <- local_memory(env = env)
  budget <- dcf_budget(init = 10, infill = 2, final = 1)
  for (s in 1:2) {
    dcf_optimize(landscape_objective("hammer_claw", seed = s), task = "g:ref", budget = budget,
                 seed = s, memory = memory, progress = FALSE)
  }
  memory
}

# A run's state as the guard sees it: the transferred points evaluated first
# with scores `transferred`, then design points with scores `others`, all at
# 0.4 on the normalised scale unless `units` (named by iteration) says
# otherwise; the reduced box and the reference's scores.
guard_context <- function(transferred, others = numeric(), reference_scores = c(70, 70, 70),
                          reduced = list(lower = rep(0.2, 9), upper = rep(0.6, 9)),
                          units = NULL, settings = dcf_settings()) {
  space <- grasp_space()
  ids <- space_names(space)
  ctx <- new.env(parent = emptyenv())
  ctx$space <- space
  names(reduced$lower) <- names(reduced$upper) <- ids
  ctx$plan <- list(ids = ids, guard = c(guard_settings(settings), list(
    reduced = reduced, reference_scores = reference_scores)))
  ctx$search <- new.env(parent = emptyenv())
  scores <- c(transferred, others)
  ctx$records <- lapply(seq_along(scores), function(i) {
    unit <- if (is.null(units[[as.character(i)]])) rep(0.4, 9) else units[[as.character(i)]]
    # A failed evaluation (NA) is scored 0 for the surrogate.
    list(phase = if (i <= length(transferred)) "transfer" else "init", raw = scores[i],
         score = if (is.na(scores[i])) 0 else scores[i], unit = stats::setNames(unit, ids))
  })
  ctx
}

# guard_context() with a probe of the box: the design's points after the transferred ones,
# and what the reference's model predicts for them.
probe_context <- function(transferred, others = numeric(), predicted = rep(60, 7), ...) {
  ctx <- guard_context(transferred, others, ...)
  n <- length(predicted)
  ctx$plan$guard$probe_unit <- matrix(0.4, n, 9, dimnames = list(NULL, ctx$plan$ids))
  ctx$plan$guard$probe_reference <- predicted
  ctx
}

test_that("with a probe, the screen sends the design into the box at a lower share", {
  # 75 % of the reference score: below the 80 % that trusts at once, above the screen's 50 %.
  ctx <- probe_context(c(70, 60, 50), reference_scores = c(80, 80, 80))
  decided <- guard_trust_check(ctx)$guard
  expect_identical(decided$check, "trust")
  expect_identical(decided$action, "probe")
  expect_true(ctx$guard_probing)
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
  expect_match(decided$text, "screened: .*kept 75 %.*at least 50 %; the rest of the design probes the box of the reference's top evaluations, for the box check$")
  # Below the screen: the whole space at once, as without a probe.
  ctx <- probe_context(c(30, 40, 35), reference_scores = c(80, 80, 80))
  decided <- guard_trust_check(ctx)$guard
  expect_identical(decided$action, "distrust")
  expect_match(decided$text, "kept 44 %.*less than 50 %")
  expect_false(isTRUE(ctx$guard_probing))
  expect_equal(ctx$search$box, unit_box(ctx$space))
  expect_null(guard_box_check(ctx))
})

test_that("the box check weighs every design point against what the reference gives it", {
  # Transferred points at 75 % of their reference score, the probe at 100 % of the
  # predictions: 10 points, 645 against 730, 88 %: the box is trusted.
  probed <- function(others, predicted = rep(60, 7), ...) {
    ctx <- probe_context(c(70, 60, 50), others, predicted, reference_scores = c(80, 80, 80), ...)
    guard_trust_check(ctx)
    ctx
  }
  ctx <- probed(rep(60, 7))
  decided <- guard_box_check(ctx)$guard
  expect_identical(c(decided$check, decided$action), c("box", "trust"))
  expect_identical(decided$after, 10L)
  expect_equal(decided$evidence$kept_share, (180 + 420) / (240 + 420))
  expect_equal(decided$evidence$points, 10L)
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
  expect_match(decided$text, "box trusted: its 10 design points kept 91 %")
  # Once only.
  expect_null(guard_box_check(ctx))
  # A probe that scores half its predictions loses the box: the infill searches everywhere.
  ctx <- probed(rep(30, 7))
  decided <- guard_box_check(ctx)$guard
  expect_identical(decided$action, "distrust")
  expect_equal(decided$evidence$kept_share, (180 + 210) / (240 + 420))
  expect_equal(ctx$search$box, unit_box(ctx$space))
  expect_match(decided$text, "kept 59 %.*less than 80 %; infill in the whole space")
  # Failed evaluations say nothing of the box.
  ctx <- probed(c(NA, NA, rep(60, 5)))
  decided <- guard_box_check(ctx)$guard
  expect_equal(decided$evidence$points, 8L)
  expect_equal(decided$evidence$kept_share, (180 + 300) / (240 + 300))
  # Measured from the baseline: from 40, the design's mean 53 keeps half of the 26 points
  # that the reference gives it above 40 (the transferred points pass the screen at 50 %).
  ctx <- probe_context(c(70, 60, 50), rep(50, 7), reference_scores = c(80, 80, 80))
  ctx$plan$guard$baseline <- 40
  guard_trust_check(ctx)
  expect_true(ctx$guard_probing)
  decided <- guard_box_check(ctx)$guard
  expect_equal(decided$evidence$kept_share, (53 - 40) / (66 - 40))
  expect_identical(decided$action, "distrust")
  # A context that holds more evaluations replays the check: the box, no decision.
  ctx <- probed(rep(30, 7))
  ctx$records[[11]] <- list(phase = "infill", raw = 50, score = 50, unit = ctx$records[[1]]$unit)
  expect_null(guard_box_check(ctx))
  expect_equal(ctx$search$box, unit_box(ctx$space))
})

test_that("the trust check keeps the reduced box when the transferred points hold", {
  ctx <- guard_context(c(70, 60, 65))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "trust")
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
  expect_equal(decided$guard$evidence$kept_share, 65 / 70)
  expect_true(decided$guard$evidence$incumbent_in_box)
  expect_equal(decided$guard$after, 3L)
  expect_match(decided$guard$text, "trusted.*kept 93 %")
  # Stored with the next evaluation, and read back from there.
  read <- guard_decisions(c(3L, 4L), list(NULL, decided))
  expect_equal(read$iteration, 4L)
  expect_equal(read$action, "trust")
  # A context that holds more evaluations replays the check: the box it chose, no decision.
  ctx$records[[4]] <- list(phase = "init", raw = 50, score = 50, unit = ctx$records[[1]]$unit)
  ctx$search$box <- unit_box(ctx$space)
  expect_null(guard_trust_check(ctx))
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
})

test_that("the trust check searches the whole space when the transfer does not hold", {
  # The reference's best points score a third of what they scored there.
  ctx <- guard_context(c(30, 20, 25), reference_scores = c(80, 80, 80))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_equal(ctx$search$box, unit_box(ctx$space))
  expect_match(decided$guard$text, "kept 31 %")
  # 75 % is below the 80 % the guard asks for.
  ctx <- guard_context(c(70, 60, 50), reference_scores = c(80, 80, 80))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_match(decided$guard$text, "kept 75 %.*less than 80 %")
  # No scored transferred point: no evidence for the reference.
  ctx <- guard_context(c(NA, NA, NA))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_match(decided$guard$text, "no transferred point was scored")
  # Scores that are not above zero (a negated cost) have no share: distrusted, whatever
  # the ratio would say (here -12 / -10 would "keep" 120 %).
  ctx <- guard_context(c(-12, -11, -13), reference_scores = c(-10, -10, -10))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_true(is.na(decided$guard$evidence$kept_share))
  expect_match(decided$guard$text, "scored -10 on the reference \\(their mean\\), not above zero")
  expect_match(decided$guard$text, 'guard_baseline = "reference"', fixed = TRUE)
  expect_equal(ctx$search$box, unit_box(ctx$space))
})

test_that("the trust check measures the share from the baseline", {
  with_baseline <- function(ctx, baseline, source = "setting") {
    ctx$plan$guard$baseline <- baseline
    ctx$plan$guard$baseline_source <- source
    ctx
  }
  # 50 here, 70 on the reference, 30 for a worthless point: the points kept half of what
  # made them better than a worthless one, though 71 % of their raw score.
  decided <- guard_trust_check(with_baseline(guard_context(c(45, 55, 50)), 30))$guard
  expect_equal(decided$evidence$kept_share, 0.5)
  expect_equal(decided$evidence$baseline, 30)
  expect_equal(decided$action, "distrust")
  expect_match(decided$text,
               "kept 50 % of their reference score above 30 \\(50.0 vs 70.0\\), less than 80 %")
  # The share and the decision do not depend on the objective's offset or unit: the same
  # runs scored by s -> 2 s - 300, a cost negated (every score below zero).
  map <- function(s) 2 * s - 300
  for (here in list(c(45, 55, 50), c(66, 68, 67))) {
    plain <- guard_trust_check(with_baseline(guard_context(here), 30))$guard
    mapped <- guard_trust_check(with_baseline(
      guard_context(map(here), reference_scores = map(c(70, 70, 70))), map(30)))$guard
    expect_equal(mapped$evidence$kept_share, plain$evidence$kept_share)
    expect_identical(mapped$action, plain$action)
  }
  expect_identical(mapped$action, "trust")
  # Reference points that scored no better than the baseline keep no share.
  decided <- guard_trust_check(with_baseline(
    guard_context(c(20, 20, 20), reference_scores = c(25, 25, 25)), 30))$guard
  expect_equal(decided$action, "distrust")
  expect_true(is.na(decided$evidence$kept_share))
  expect_match(decided$text, "scored 25 on the reference \\(their mean\\), not above 30, so")
  # The reference's median initial score is named as such.
  decided <- guard_trust_check(with_baseline(guard_context(c(66, 68, 67)), 30,
                                             "reference"))$guard
  expect_match(decided$text,
               "kept 92 % of their reference score above the reference's median initial score \\(30\\)")
})

test_that("a trusted box is stretched to hold the best transferred point", {
  ctx <- guard_context(c(70, 85, 65), units = list("2" = c(0.9, 0.1, rep(0.4, 7))))
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "trust")
  expect_false(decided$guard$evidence$incumbent_in_box)
  expect_match(decided$guard$text, "stretched to hold the best of them \\(85.0\\)")
  box <- ctx$search$box
  # Past the point by 5 % of the box's width (0.4), on the two faces it lies beyond only.
  expect_equal(unname(box$upper), c(0.92, rep(0.6, 8)))
  expect_equal(unname(box$lower), c(0.2, 0.08, rep(0.2, 7)))
  expect_true(in_box(ctx$records[[2]]$unit, box))
  # Clipped to the space.
  stretched <- stretch_box(ctx$plan$guard$reduced, stats::setNames(c(1, 0, rep(0.4, 7)),
                                                                    ctx$plan$ids), 0.05)
  expect_equal(unname(c(stretched$upper[1], stretched$lower[2])), c(1, 0))
  # A transferred point whose evaluation failed is left out of the share, and its
  # reference score with it.
  ctx <- guard_context(c(70, NA, 65), reference_scores = c(70, 10, 70))
  expect_equal(guard_trust_check(ctx)$guard$evidence$kept_share, 67.5 / 70)
  # So is a point without a score on the reference.
  ctx <- guard_context(c(70, 10, 65), reference_scores = c(70, NA, 70))
  expect_equal(guard_trust_check(ctx)$guard$evidence$kept_share, 67.5 / 70)
})

test_that("a reference run without final evaluations lends its prediction as its score", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  for (s in 1:2) {
    dcf_optimize(landscape_objective("hammer_claw", seed = s), task = "n:ref", seed = s,
                 budget = dcf_budget(init = 10, infill = 1, final = 0), memory = memory,
                 progress = FALSE)
  }
  best <- dcf_best_params(memory, "n:ref")
  expect_true(all(is.na(best$final_mean)))
  run <- dcf_optimize(landscape_objective("hammer_slim", seed = 3), task = "n:auto",
                      strategy = "auto", reference = "n:ref", seed = 3, memory = memory,
                      budget = dcf_budget(init = 10, infill = 1, final = 1), progress = FALSE)
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_equal(plan$guard$reference_scores, best$predicted)
  runs <- dcf_runs(memory)
  expect_identical(runs$status[runs$run_id == run$run_id], "finished")
  expect_match(run$guard$text[1], sprintf("vs %.1f\\)", mean(best$predicted)))
})

# A trusted run after `infill` infill evaluations, the third the best, on p2's lower face
# (within 0.001 of it) and p3's upper face of the reduced box, and on p1's lower face, the
# space's.
face_context <- function(settings = dcf_settings(), infill = 5) {
  ctx <- guard_context(c(70, 60, 65), others = c(30, 20, 40, 35, 10, 25, 20),
                       reduced = list(lower = c(0, rep(0.2, 8)), upper = rep(0.6, 9)),
                       settings = settings)
  ctx$search$box <- ctx$plan$guard$reduced  # trusted
  for (i in seq_len(infill)) {
    unit <- stats::setNames(rep(0.4, 9), ctx$plan$ids)
    if (i == 3) unit[c("p1", "p2", "p3")] <- c(0, 0.201, 0.6)
    score <- 50 + 40 * (i == 3)
    ctx$records[[length(ctx$records) + 1L]] <- list(phase = "infill", raw = score, score = score,
                                                    unit = unit)
  }
  ctx
}

test_that("the face check widens the faces of the box that the incumbent sits on", {
  ctx <- face_context()
  decided <- guard_face_check(ctx)
  expect_equal(decided$guard$action, "widen")
  expect_setequal(decided$guard$evidence$faces, c("p2 lower", "p3 upper"))
  box <- ctx$search$box
  expect_equal(unname(box$lower[c("p1", "p2", "p3")]), c(0, 0, 0.2))  # 0.2 - 0.4, clipped
  expect_equal(unname(box$upper[c("p2", "p3")]), c(0.6, 1))
  # p1's lower face is the space's own: nothing to widen there. Nothing is due
  # again until the next checkpoint.
  expect_null(guard_face_check(ctx))
  expect_equal(ctx$guard_done, 5L)
})

test_that("a face is widened by the box's width, within the space", {
  # A box of width 0.2 in the middle of the space: its faces move by 0.2, unclipped.
  ctx <- guard_context(c(70, 60, 65), others = c(30, 20, 40, 35, 10, 25, 20),
                       reduced = list(lower = rep(0.5, 9), upper = rep(0.7, 9)))
  ctx$search$box <- ctx$plan$guard$reduced
  unit <- stats::setNames(rep(0.6, 9), ctx$plan$ids)
  unit[c("p2", "p3")] <- c(0.5005, 0.7)
  ctx$records[[length(ctx$records) + 1L]] <- list(phase = "infill", raw = 90, score = 90,
                                                  unit = unit)
  for (i in 2:5) {
    ctx$records[[length(ctx$records) + 1L]] <- list(phase = "infill", raw = 50, score = 50,
                                                    unit = stats::setNames(rep(0.6, 9), ctx$plan$ids))
  }
  decided <- guard_face_check(ctx)
  expect_setequal(decided$guard$evidence$faces, c("p2 lower", "p3 upper"))
  expect_equal(unname(ctx$search$box$lower[c("p2", "p3")]), c(0.3, 0.5))
  expect_equal(unname(ctx$search$box$upper[c("p2", "p3")]), c(0.7, 0.9))
})

test_that("the face check follows the guard's settings", {
  # No checkpoints: no check, the box stays.
  ctx <- face_context(dcf_settings(guard_checkpoints = NULL))
  expect_null(guard_face_check(ctx))
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
  # A check after 3 infill evaluations, when the incumbent arrived, and a face tolerance of
  # 0: p2's point, 0.001 inside its lower face, is no longer on it.
  ctx <- face_context(dcf_settings(guard_checkpoints = 3, guard_face_tolerance = 0), infill = 3)
  decided <- guard_face_check(ctx)
  expect_equal(decided$guard$after, 10L + 3L)
  expect_identical(decided$guard$evidence$faces, "p3 upper")
  expect_equal(unname(ctx$search$box$lower[["p2"]]), 0.2)
  # Checked after 2, before the incumbent arrived: nothing to widen.
  ctx <- face_context(dcf_settings(guard_checkpoints = 2), infill = 2)
  expect_null(guard_face_check(ctx))
  expect_equal(ctx$guard_done, 2L)
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
})

# The normalised unit cube points that a design's Latin hypercube drew, given the box it
# was scaled into: the same for two runs with one seed, whatever their boxes.
unit_lhs <- function(points, box) {
  sweep(sweep(points, 2, box$lower), 2, box$upper - box$lower, `/`)
}

design_units <- function(run, phase) {
  ev <- as.data.frame(run)
  unname(as.matrix(ev[ev$phase == phase, paste0(space_names(grasp_space()), "_unit")]))
}

test_that("a trusted auto run evaluates the transferred points first, then ML+TL's design", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 6, final = 1)
  # The reference's own task, another noise stream: its best points hold. With Algorithm
  # 1's box and all of the probe in it, a trusted run searches where ML+TL does.
  claw <- function() landscape_objective("hammer_claw", seed = 3)
  run <- dcf_optimize(claw(), task = "g:tgt", strategy = "auto", reference = "g:ref",
                      budget = budget, seed = 4, memory = memory, progress = FALSE,
                      settings = dcf_settings(guard_box = "reduced", guard_probe_outside = 0))
  mltl <- dcf_optimize(claw(), task = "g:mltl", strategy = "ml+tl", reference = "g:ref",
                       budget = budget, seed = 4, memory = memory, progress = FALSE)
  ev <- as.data.frame(run)
  ids <- space_names(grasp_space())
  best <- dcf_best_params(memory, "g:ref", n = 3)
  n_tr <- nrow(best)
  expect_equal(n_tr, 2L)  # one per reference run
  expect_equal(ev$phase[1:10], c(rep("transfer", n_tr), rep("init", 10 - n_tr)))
  expect_equal(unname(design_units(run, "transfer")),
               unname(as.matrix(best[paste0(ids, "_unit")])), tolerance = 1e-9)
  # Screened, then trusted once the probe of the box held, each decision stored with the
  # first evaluation it shaped.
  expect_equal(run$guard$check[1:2], c("trust", "box"))
  expect_equal(run$guard$action[1:2], c("probe", "trust"))
  expect_equal(run$guard$after[1:2], c(n_tr, 10L))
  expect_equal(run$guard$iteration[1:2], c(n_tr + 1L, 11L))
  expect_match(run$guard$text[2], "box trusted: its 10 design points kept")
  stored <- memory_run_evaluations(memory, run$run_id)$details[[n_tr + 1L]]$guard
  expect_equal(stored$text, run$guard$text[1])
  expect_equal(dcf_guard_decisions(memory, run$run_id), run$guard)
  expect_equal(nrow(dcf_guard_decisions(memory, mltl$run_id)), 0L)
  # The Latin hypercube is ML+TL's, the probe of the reduced box; the infill proposals
  # come from the box the guard chose (the reduced box, stretched to hold the best
  # transferred point if that lay outside it).
  stored <- memory_bounds_load(memory, "g:ref")
  reduced <- box_between_spaces(bounds_to_box(stored), stored$space, grasp_space())
  box <- memory_run_evaluations(memory, run$run_id)$details[[n_tr + 1L]]$guard$box
  box <- list(lower = unlist(box$lower)[ids], upper = unlist(box$upper)[ids])
  expect_true(all(box$lower <= reduced$lower + 1e-12 & box$upper >= reduced$upper - 1e-12))
  expect_equal(design_units(run, "init"), design_units(mltl, "init"), tolerance = 1e-9)
  expect_true(all(apply(design_units(run, "infill"), 1, in_box, box = box)))
  out <- utils::capture.output(print(summary(run)))
  expect_true(any(grepl("Guard decisions", out)))
  expect_true(any(grepl(paste0("after evaluation ", n_tr), out)))
  # What the run recorded lets a resume rebuild the guard.
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_equal(plan$guard$reduced, reduced, tolerance = 1e-9)
  expect_equal(plan$guard$reference_scores, best$final_mean)
  expect_equal(unname(plan$guard$probe_unit), design_units(run, "init"), tolerance = 1e-12)
  expect_length(plan$guard$probe_reference, 10L - n_tr)
  expect_true(is.function(plan$hooks$design))
})

# An auto run on the claw, the reference's own object (another noise stream), from g:ref.
claw_auto_run <- function(memory, task, settings, infill) {
  dcf_optimize(landscape_objective("hammer_claw", seed = 3), task = task, strategy = "auto",
               reference = "g:ref", budget = dcf_budget(init = 10, infill = infill, final = 1),
               seed = 4, memory = memory, progress = FALSE, settings = settings)
}

test_that("guard_screen_share = NULL judges the reference on its transferred points alone", {
  memory <- local_reference_memory()
  run <- claw_auto_run(memory, "g:alone", dcf_settings(guard_screen_share = NULL), infill = 6)
  expect_identical(run$guard$check[1], "trust")
  expect_identical(run$guard$action[1], "trust")
  expect_false("box" %in% run$guard$check)
  expect_match(run$guard$text[1], "^reference trusted: the transferred points kept")
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_null(plan$guard$screen_share)
  expect_false(guard_probes(plan$guard))
})

test_that("the probe draws its last guard_probe_outside points in the whole space", {
  memory <- local_reference_memory()
  run <- claw_auto_run(memory, "g:outside", dcf_settings(), infill = 2)
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  ids <- plan$ids
  # 2 transferred points, so 8 probe points: 5 in the box, then 3 in the whole space, drawn
  # in that order with the run's seed, evaluated as the design, and all predicted.
  expected <- with_step_seed(4, 0L, rbind(latin_hypercube_in_box(5, plan$guard$reduced, ids),
                                          latin_hypercube_in_box(3, unit_box(grasp_space()), ids)))
  expect_equal(unname(plan$guard$probe_unit), unname(expected), tolerance = 1e-12)
  expect_equal(design_units(run, "init"), unname(expected), tolerance = 1e-12)
  expect_length(plan$guard$probe_reference, 8L)
  expect_true(all(apply(expected[1:5, ], 1, in_box, box = plan$guard$reduced)))
  expect_identical(run$guard$check[1:2], c("trust", "box"))
  expect_match(run$guard$text[2], "its 10 design points")
  # At most all but one of them: one probe point stays in the box.
  few <- claw_auto_run(memory, "g:all-out", dcf_settings(guard_probe_outside = 20), infill = 2)
  probe <- plan_from_record(memory_run_info(memory, few$run_id))$guard$probe_unit
  inside <- with_step_seed(4, 0L, latin_hypercube_in_box(1, plan$guard$reduced, ids))
  expect_equal(unname(probe[1, , drop = FALSE]), unname(inside), tolerance = 1e-12)
})

test_that("a distrusted auto run is the TL run of the same seed", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 6, final = 1)
  # A task where everything, the reference's best points included, scores a fifth of what
  # it scores on the reference. Noise-free: a noisy objective's noise depends on the
  # iteration, and auto evaluates the design in another order.
  claw <- landscape_objective("hammer_claw")
  flipped <- function() dcf_objective(function(x) claw$expected(x) / 5, space = grasp_space(),
                                      id = "claw / 5")
  run <- dcf_optimize(flipped(), task = "g:tgt", strategy = "auto", reference = "g:ref",
                      budget = budget, seed = 4, memory = memory, progress = FALSE)
  tl <- dcf_optimize(flipped(), task = "g:tl", strategy = "tl", reference = "g:ref",
                     budget = budget, seed = 4, memory = memory, progress = FALSE)
  expect_equal(run$guard$action, "distrust")
  expect_match(run$guard$text[1], "kept 31 %.*less than 50 %")
  # The same points and scores as TL's, the transferred ones first.
  for (phase in c("transfer", "init", "infill")) {
    expect_equal(design_units(run, phase), design_units(tl, phase), tolerance = 1e-12)
  }
  expect_equal(run$final$final_mean, tl$final$final_mean)
  expect_true(is.finite(run$final$final_mean))
})

test_that("the guard's checks come from the run's settings, and a resume keeps them", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 6, final = 1)
  # The points keep a fifth of their reference score: distrusted by default (above), trusted
  # by a guard that asks for 15 %, which then checks no faces.
  claw <- landscape_objective("hammer_claw")
  flipped <- dcf_objective(function(x) claw$expected(x) / 5, space = grasp_space(),
                           id = "claw / 5")
  lenient <- dcf_settings(guard_keep_share = 0.15, guard_screen_share = 0.15,
                          guard_checkpoints = NULL)
  run <- dcf_optimize(flipped, task = "g:lenient", strategy = "auto", reference = "g:ref",
                      budget = budget, seed = 4, memory = memory, progress = FALSE,
                      settings = lenient)
  expect_identical(run$guard$action, c("probe", "trust"))
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_equal(plan$guard$keep_share, 0.15)
  expect_equal(plan$guard$screen_share, 0.15)
  # Screened at 15 % but judged on the box at 80 %: the probe loses the box.
  screened <- dcf_optimize(flipped, task = "g:screened", strategy = "auto", reference = "g:ref",
                           budget = budget, seed = 4, memory = memory, progress = FALSE,
                           settings = dcf_settings(guard_screen_share = 0.15))
  expect_identical(screened$guard$check, c("trust", "box"))
  expect_identical(screened$guard$action, c("probe", "distrust"))
  expect_match(screened$guard$text[2], "less than 80 %; infill in the whole space")
  expect_identical(plan$guard$checkpoints, integer())
  # A resume rebuilds the guard from what the run recorded, not from today's defaults.
  checked <- dcf_optimize(flipped, task = "g:checked", strategy = "auto", reference = "g:ref",
                          budget = budget, seed = 4, memory = memory, progress = FALSE,
                          settings = dcf_settings(guard_keep_share = 0.15,
                                                  guard_checkpoints = c(2, 4)))
  expect_identical(plan_from_record(memory_run_info(memory, checked$run_id))$guard$checkpoints,
                   c(2L, 4L))
})

test_that("after a distrusted box, guard_spread fills the space before the surrogate proposes", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 4, final = 1)
  ids <- space_names(grasp_space())
  # Screened at 15 %, judged on the box at 80 %: the box is probed and distrusted.
  claw <- landscape_objective("hammer_claw")
  flipped <- dcf_objective(function(x) claw$expected(x) / 5, space = grasp_space(),
                           id = "claw / 5")
  spread <- dcf_settings(guard_screen_share = 0.15, guard_spread = 2)
  run <- dcf_optimize(flipped, task = "g:spread", strategy = "auto", reference = "g:ref",
                      budget = budget, seed = 4, memory = memory, progress = FALSE,
                      settings = spread)
  expect_identical(run$guard$action, c("probe", "distrust"))
  expect_match(run$guard$text[2], "infill in the whole space, its first 2 points spread over it")
  ev <- memory_run_evaluations(memory, run$run_id)
  infill <- which(ev$phase == "infill")
  proposals <- vapply(ev$details[infill], function(d) as.character(d$proposal), character(1))
  expect_identical(proposals[1:2], c("spread", "spread"))
  expect_false(any(proposals[3:4] == "spread"))
  # Each spread point lies as far from the points evaluated before it as recorded, farther
  # than almost any point of the space does.
  units <- as.matrix(as.data.frame(run)[paste0(ids, "_unit")])
  nearest_to <- function(x, seen) min(sqrt(colSums((t(seen) - x)^2)))
  typical <- withr::with_seed(1, stats::quantile(apply(matrix(stats::runif(9 * 500), 500), 1,
                                                       nearest_to, seen = units[1:10, ]), 0.9))
  for (i in infill[1:2]) {
    nearest <- nearest_to(units[i, ], units[seq_len(i - 1L), , drop = FALSE])
    expect_equal(ev$details[[i]]$nearest, nearest, tolerance = 1e-9)
    expect_gt(nearest, typical)
  }
  # The same run without the spread differs from its first infill point on, not before.
  plain <- dcf_optimize(flipped, task = "g:plain", strategy = "auto", reference = "g:ref",
                        budget = budget, seed = 4, memory = memory, progress = FALSE,
                        settings = dcf_settings(guard_screen_share = 0.15))
  plain_units <- as.matrix(as.data.frame(plain)[paste0(ids, "_unit")])
  expect_equal(plain_units[1:10, ], units[1:10, ], tolerance = 1e-12)
  expect_false(isTRUE(all.equal(plain_units[11, ], units[11, ])))
  expect_match(guard_settings_text(spread), "spreads its first 2 infill points")
  expect_equal(plan_from_record(memory_run_info(memory, run$run_id))$guard$spread, 2L)

  # Driven by ask/tell, the run proposes the same spread points.
  scores <- as.data.frame(run)$raw
  repeat {
    p <- dcf_ask("g:spread-asked", strategy = "auto", reference = "g:ref", space = grasp_space(),
                 budget = budget, seed = 4, memory = memory, settings = spread)
    status <- dcf_tell(p, score = scores[p$iteration], memory = memory)
    if (status$status == "finished") break
  }
  asked <- dcf_iterations(memory, run_id = status$run_id)
  expect_equal(as.matrix(asked[paste0(ids, "_unit")]), units, tolerance = 1e-12,
               ignore_attr = TRUE)

  # A trusted box spreads nothing: the run is the one without the setting.
  lenient <- function(spread) {
    dcf_settings(guard_keep_share = 0.15, guard_screen_share = 0.15, guard_spread = spread)
  }
  trusted <- lapply(c(0, 2), function(k) {
    dcf_optimize(flipped, task = paste0("g:trusted", k), strategy = "auto",
                 reference = "g:ref", budget = budget, seed = 4, memory = memory,
                 progress = FALSE, settings = lenient(k))
  })
  expect_identical(trusted[[2]]$guard$action, c("probe", "trust"))
  expect_equal(as.data.frame(trusted[[2]])[paste0(ids, "_unit")],
               as.data.frame(trusted[[1]])[paste0(ids, "_unit")], tolerance = 1e-12)
})

# A trusted run searched the box `expected` of guard_box `source` (stretched to the best
# transferred point at most): the box recorded with the trust decision holds it and the
# initial design but its last `outside` points (the probe's exploration insurance), a resume
# rebuilds the guard on it, and Algorithm 1's bounds of `reference` were not needed, so not
# reduced. Returns the recorded box.
expect_guard_searched <- function(run, memory, reference, expected, source,
                                  outside = dcf_settings()$guard_probe_outside) {
  ids <- names(expected$lower)
  plan <- plan_from_record(memory_run_info(memory, run$run_id))
  expect_equal(plan$guard$reduced, expected, tolerance = 1e-9)
  expect_identical(plan$guard$box, source)
  expect_null(memory_bounds_load(memory, reference))
  box <- memory_run_evaluations(memory, run$run_id)$details[[run$guard$iteration[1]]]$guard$box
  box <- list(lower = unlist(box$lower)[ids], upper = unlist(box$upper)[ids])
  init <- design_units(run, "init")
  inside <- seq_len(nrow(init) - min(outside, nrow(init) - 1L))
  expect_true(all(apply(init[inside, , drop = FALSE], 1, in_box, box = box)))
  expect_true(all(box$lower <= expected$lower + 1e-12 & box$upper >= expected$upper - 1e-12))
  box
}

test_that("guard_box = \"incumbents\" trusts the box of the reference runs' best evaluations", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 4, final = 1)
  ids <- space_names(grasp_space())
  # The box of the best measured evaluation of each of the 2 reference runs, by hand.
  it <- dcf_iterations(memory, task = "g:ref")
  it <- it[it$phase != "final", ]
  best <- do.call(rbind, lapply(split(it, it$run_id), function(x) x[which.max(x$raw), ]))
  unit <- as.matrix(best[paste0(ids, "_unit")])
  lower <- apply(unit, 2, min)
  upper <- apply(unit, 2, max)
  pad <- pmax(0, 0.01 - (upper - lower)) / 2
  expected <- list(lower = stats::setNames(pmax(0, lower - pad), ids),
                   upper = stats::setNames(pmin(1, upper + pad), ids))
  ref <- resolve_reference(memory, "g:tgt", "g:ref", strategy = "auto")
  expect_equal(reference_incumbents_box(memory, ref, grasp_space()), expected, tolerance = 1e-12)
  settings <- dcf_settings(guard_box = "incumbents")
  run <- dcf_optimize(landscape_objective("hammer_claw", seed = 3), task = "g:tgt",
                      strategy = "auto", reference = "g:ref", budget = budget, seed = 4,
                      memory = memory, progress = FALSE, settings = settings)
  expect_identical(run$guard$action[1:2], c("probe", "trust"))
  expect_match(run$guard$text[1], "box of the reference runs' best evaluations")
  expect_guard_searched(run, memory, "g:ref", expected, "incumbents")
  expect_match(paste(utils::capture.output(print(settings)), collapse = " "),
               "box of the reference runs' best evaluations")

  # One finished reference run gives a point, not a box: refused before any evaluation.
  dcf_optimize(landscape_objective("hammer_claw", seed = 1), task = "g:one",
               budget = dcf_budget(init = 10, infill = 2, final = 1), seed = 1,
               memory = memory, progress = FALSE)
  calls <- 0
  counted <- dcf_objective(function(x) { calls <<- calls + 1; 50 }, space = grasp_space())
  expect_error(dcf_optimize(counted, task = "g:refused", strategy = "auto", reference = "g:one",
                            budget = budget, seed = 4, memory = memory, progress = FALSE,
                            settings = settings),
               class = "dcf_error_reference")
  expect_identical(calls, 0)
  expect_error(dcf_settings(guard_box = "perrone"), class = "dcf_error_argument")
})

test_that("the default guard_box, \"top\", trusts the spread of the reference's top evaluations", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  for (s in 1:2) {
    dcf_optimize(landscape_objective("hammer_claw", seed = s), task = "t:ref",
                 budget = dcf_budget(init = 10, infill = 10, final = 1), seed = s,
                 memory = memory, progress = FALSE)
  }
  ids <- space_names(grasp_space())
  # The top 35 % of the 40 measured evaluations (14, and any tied with the 14th), their mean
  # plus or minus one standard deviation per parameter, by hand.
  it <- dcf_iterations(memory, task = "t:ref")
  it <- it[it$phase != "final", ]
  top <- as.matrix(it[it$raw >= sort(it$raw, decreasing = TRUE)[14], paste0(ids, "_unit")])
  centre <- colMeans(top)
  spread <- apply(top, 2, stats::sd)
  expected <- list(lower = stats::setNames(pmax(centre - spread, 0), ids),
                   upper = stats::setNames(pmin(centre + spread, 1), ids))
  ref <- resolve_reference(memory, "t:tgt", "t:ref", strategy = "auto")
  expect_equal(reference_top_box(memory, ref, grasp_space()), expected, tolerance = 1e-12)
  expect_identical(dcf_settings()$guard_box, "top")
  budget <- dcf_budget(init = 10, infill = 4, final = 1)
  # (Short reference runs: their best points are little better than a typical one.)
  expect_warning(
    run <- dcf_optimize(landscape_objective("hammer_claw", seed = 3), task = "t:tgt",
                        strategy = "auto", reference = "t:ref", budget = budget, seed = 4,
                        memory = memory, progress = FALSE),
    class = "dcf_warning_guard_blind")
  expect_identical(run$guard$action[1:2], c("probe", "trust"))
  expect_match(run$guard$text[1], "box of the reference's top evaluations")
  box <- expect_guard_searched(run, memory, "t:ref", expected, "top")
  expect_true(any(box$upper - box$lower < 1 - 1e-9))

  # Fewer than 10 top evaluations make no box, as Algorithm 1 reduces nothing from them: a
  # trusted reference's box is then the whole space, and the run's notes say why.
  dcf_optimize(landscape_objective("hammer_claw", seed = 1), task = "t:short",
               budget = dcf_budget(init = 10, infill = 2, final = 1), seed = 1,
               memory = memory, progress = FALSE)
  short <- resolve_reference(memory, "t:tgt", "t:short", strategy = "auto")
  withr::local_options(dcf.verbose = TRUE)
  msg <- expect_message(whole <- reference_top_box(memory, short, grasp_space()), "t:short",
                        class = "dcf_message_bounds_too_few")
  # It reduces no bounds (none are stored), and says what it does instead.
  expect_match(conditionMessage(msg), "box is the whole space", fixed = TRUE)
  expect_no_match(conditionMessage(msg), "reduce the bounds", fixed = TRUE)
  expect_equal(whole[c("lower", "upper")], unit_box(grasp_space()))
  short_it <- dcf_iterations(memory, task = "t:short")
  short_it <- short_it$raw[short_it$phase != "final"]
  kept <- sum(short_it >= sort(short_it, decreasing = TRUE)[5])  # the top 35 % of 12, ties too
  expect_match(attr(whole, "note"), sprintf("too few for a box (%d, 10 needed)", kept),
               fixed = TRUE)
  withr::local_options(dcf.verbose = FALSE)
  expect_warning(
    run <- dcf_optimize(landscape_objective("hammer_claw", seed = 3), task = "t:tgt2",
                        strategy = "auto", reference = "t:short", budget = budget, seed = 4,
                        memory = memory, progress = FALSE),
    class = "dcf_warning_guard_blind")
  expect_true(any(grepl("too few for a box", run$notes)))
})

test_that("the spread of the top evaluations keeps a searchable box on a face, and none outside", {
  # p1's top evaluations all sit on its lower face: 1 % of the width there, not a refusal.
  unit <- cbind(p1 = rep(0, 4), p2 = c(0.2, 0.4, 0.6, 0.8))
  box <- spread_box(unit)
  expect_equal(box$lower, c(p1 = 0, p2 = 0.5 - stats::sd(unit[, "p2"])))
  expect_equal(box$upper, c(p1 = 0.005, p2 = 0.5 + stats::sd(unit[, "p2"])))
  # Evaluations of a wider reference space, all beyond this task's upper bound.
  expect_error(spread_box(cbind(p1 = c(1.5, 1.6, 1.7), p2 = c(0.2, 0.5, 0.8))),
               "no room for p1", class = "dcf_error_reference")
})

# Two short raw runs of a reference task "<prefix>:ref" on `objective()`, noise-free.
local_reference_runs <- function(objective, prefix, memory) {
  budget <- dcf_budget(init = 10, infill = 2, final = 1)
  for (s in 1:2) {
    dcf_optimize(objective(), task = paste0(prefix, ":ref"), budget = budget, seed = s,
                 memory = memory, progress = FALSE)
  }
}

test_that("a negated cost's right reference is trusted when the share starts at a typical point", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  claw <- landscape_objective("hammer_claw")
  # The claw's failure rate, a cost to minimise, negated: every score is 0 or below.
  cost <- function() dcf_objective(function(x) claw$expected(x) - 100, space = grasp_space(),
                                   id = "-(claw failures)")
  local_reference_runs(cost, "c", memory)
  budget <- dcf_budget(init = 10, infill = 2, final = 1)
  # The target is the reference's own objective: its best points keep all their score.
  auto <- function(task, settings = dcf_settings()) {
    dcf_optimize(cost(), task = task, strategy = "auto", reference = "c:ref", budget = budget,
                 seed = 3, memory = memory, progress = FALSE, settings = settings)
  }
  # From 0 the share is undefined, which the run says before it evaluates anything.
  expect_warning(plain <- auto("c:zero"), class = "dcf_warning_guard_foregone")
  expect_identical(plain$guard$action, "distrust")
  expect_match(plain$guard$text, "not above zero.*guard_baseline")
  typical <- auto("c:typical", dcf_settings(guard_baseline = "reference"))
  expect_identical(typical$guard$action[1:2], c("probe", "trust"))
  expect_match(typical$guard$text[1],
               "kept 100 % of their reference score above the reference's median initial score")
  # The baseline is resolved once, at the start, and recorded for a resume.
  init <- dcf_iterations(memory, task = "c:ref")
  plan <- plan_from_record(memory_run_info(memory, typical$run_id))
  expect_equal(plan$guard$baseline, stats::median(init$raw[init$phase == "init"]))
  expect_identical(plan$guard$baseline_source, "reference")
  expect_lt(plan$guard$baseline, 0)
  expect_equal(plan_from_record(memory_run_info(memory, plain$run_id))$guard$baseline, 0)
})

test_that("an offset hides a wrong reference from a share of the score, not from the baseline", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  claw <- landscape_objective("hammer_claw")
  # Scores 1000 points above the claw's; on the target everything gains a fifth of that.
  offset <- function() dcf_objective(function(x) 1000 + claw$expected(x), space = grasp_space(),
                                     id = "claw + 1000")
  local_reference_runs(offset, "o", memory)
  wrong <- dcf_objective(function(x) 1000 + claw$expected(x) / 5, space = grasp_space(),
                         id = "claw / 5 + 1000")
  budget <- dcf_budget(init = 10, infill = 2, final = 1)
  auto <- function(task, settings = dcf_settings()) {
    dcf_optimize(wrong, task = task, strategy = "auto", reference = "o:ref", budget = budget,
                 seed = 3, memory = memory, progress = FALSE, settings = settings)
  }
  # From 0, the points keep over 90 % of their score: trusted, and the user hears, before any
  # evaluation, that a typical point would be trusted too.
  expect_warning(zero <- auto("o:zero"), "typical point of the reference",
                 class = "dcf_warning_guard_blind")
  expect_identical(zero$guard$action[1:2], c("probe", "trust"))
  # From a typical point's score they keep none of their gain: distrusted.
  typical <- auto("o:typical", dcf_settings(guard_baseline = "reference"))
  expect_identical(typical$guard$action, "distrust")
  expect_match(typical$guard$text, "kept -[0-9]+ % of their reference score above")
})

test_that("a reference without an initial design to take the baseline from is refused", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_reference_memory()
  # A reference whose only run stopped after its transferred points (an auto run evaluates
  # them first), on the first point of its initial design, which failed.
  slim <- landscape_objective("hammer_slim", seed = 1)
  n <- 0
  unplugged <- function(x) {
    n <<- n + 1
    if (n == 3) stop("robot unplugged") else slim(x)
  }
  expect_error(dcf_optimize(unplugged, task = "g:cut", strategy = "auto", reference = "g:ref",
                            budget = dcf_budget(init = 10, infill = 1, final = 1), seed = 1,
                            memory = memory, progress = FALSE, on_error = "stop",
                            objective_id = slim$id),
               class = "dcf_error_evaluation")
  cut <- dcf_iterations(memory, task = "g:cut")
  expect_false(any(is.finite(cut$raw[cut$phase == "init"])))
  n_runs <- nrow(dcf_runs(memory))
  expect_error(dcf_optimize(landscape_objective("hammer_slim", seed = 2), task = "g:auto",
                            strategy = "auto", reference = "g:cut",
                            settings = dcf_settings(guard_baseline = "reference"),
                            memory = memory, progress = FALSE),
               class = "dcf_error_reference")
  expect_equal(nrow(dcf_runs(memory)), n_runs)
})

# An uninterrupted auto run, and the same run stopped by a failed evaluation `stop_at` (the
# same robot behind a flaky plug: the same objective, as the run records it), then resumed.
whole_and_resumed_auto_runs <- function(memory, budget, stop_at) {
  slim <- function() landscape_objective("hammer_slim", seed = 3)
  whole <- dcf_optimize(slim(), task = "g:whole", strategy = "auto", reference = "g:ref",
                        budget = budget, seed = 9, memory = memory, progress = FALSE)
  n <- 0
  g <- slim()
  unplugged <- function(x) {
    n <<- n + 1
    if (n == stop_at) stop("robot unplugged") else g(x)
  }
  expect_error(dcf_optimize(unplugged, task = "g:cut", strategy = "auto", reference = "g:ref",
                            budget = budget, seed = 9, memory = memory, progress = FALSE,
                            on_error = "stop", objective_id = g$id),
               class = "dcf_error_evaluation")
  cut_id <- max(dcf_runs(memory)$run_id)
  list(whole = whole, cut_id = cut_id, resumed = dcf_resume(cut_id, slim(), memory = memory))
}

test_that("a resumed auto run replays the decisions taken before it stopped", {
  memory <- local_reference_memory()
  runs <- whole_and_resumed_auto_runs(memory, dcf_budget(init = 10, infill = 7, final = 1),
                                      stop_at = 17)
  whole <- runs$whole
  resumed <- runs$resumed
  # Evaluation 17 failed in the cut run: the decisions taken on the 16 before it are the
  # uninterrupted run's, each once, in the resumed run and in the memory.
  before <- function(d) d[d$after <= 16, ]
  expect_true(nrow(before(whole$guard)) >= 1L)
  expect_equal(before(resumed$guard), before(whole$guard), ignore_attr = "row.names")
  expect_equal(resumed$guard, dcf_guard_decisions(memory, runs$cut_id))
  expect_equal(anyDuplicated(resumed$guard[c("check", "after")]), 0L)
  expect_equal(nrow(as.data.frame(resumed)), nrow(as.data.frame(whole)))
  out <- utils::capture.output(print(summary(resumed)))
  expect_true(any(grepl("Guard decisions", out)))
  expect_true(any(grepl(paste(paste0("after evaluation ", whole$guard$after[1], ":"),
                              whole$guard$text[1]), out, fixed = TRUE)))
})

test_that("a resume at a decision records it once", {
  memory <- local_reference_memory()
  # 2 transferred points: the screen goes with evaluation 3, the box check with evaluation
  # 11, the first of the infill. The run stops when the evaluation that carries one fails,
  # or the next one; the resume rebuilds the design and the guard from the evaluations
  # recorded, and replays the decisions without storing them again.
  for (stop_at in c(3, 4, 11, 12)) {
    runs <- whole_and_resumed_auto_runs(memory, dcf_budget(init = 10, infill = 6, final = 1),
                                        stop_at = stop_at)
    resumed <- runs$resumed
    check <- if (stop_at <= 4) "trust" else "box"
    expect_equal(resumed$guard$iteration[resumed$guard$check == check],
                 if (check == "trust") 3L else 11L)
    decided <- seq_len(if (check == "trust") 1L else 2L)
    expect_equal(resumed$guard[decided, ], runs$whole$guard[decided, ],
                 ignore_attr = "row.names")
    expect_equal(resumed$guard, dcf_guard_decisions(memory, runs$cut_id))
    expect_equal(anyDuplicated(resumed$guard[c("check", "after")]), 0L)
    units <- paste0(space_names(grasp_space()), "_unit")
    ok <- function(run) {
      ev <- as.data.frame(run)
      ev[!is.na(ev$score), c("phase", units)]
    }
    # The resumed run draws the whole run's design.
    expect_equal(ok(resumed)[ok(resumed)$phase == "init", ],
                 ok(runs$whole)[ok(runs$whole)$phase == "init", ], ignore_attr = "row.names",
                 tolerance = 1e-12)
  }
})

test_that("an auto run driven by ask/tell records the decisions dcf_optimize() makes, once", {
  memory <- local_reference_memory()
  budget <- dcf_budget(init = 10, infill = 6, final = 1)
  f <- landscape_objective("hammer_slim", seed = 3)
  whole <- dcf_optimize(f, task = "g:whole", strategy = "auto", reference = "g:ref",
                        budget = budget, seed = 9, memory = memory, progress = FALSE)
  scores <- as.data.frame(whole)$raw
  repeat {
    p <- dcf_ask("g:asked", strategy = "auto", reference = "g:ref", space = grasp_space(),
                 budget = budget, seed = 9, memory = memory)
    status <- dcf_tell(p, score = scores[p$iteration], memory = memory)
    if (status$status == "finished") break
  }
  # Each ask rebuilds the run from the memory and replays the guard's checks: the same points.
  units <- paste0(space_names(grasp_space()), "_unit")
  asked <- dcf_iterations(memory, run_id = status$run_id)
  expect_equal(asked[units], as.data.frame(whole)[units], tolerance = 1e-12)
  expect_equal(status$guard, whole$guard)
  expect_equal(dcf_guard_decisions(memory, status$run_id), whole$guard)
  expect_true(any(grepl(paste("guard, after evaluation", whole$guard$after[1]), format(status),
                        fixed = TRUE)))
})

test_that("a decision names the whole space when the reference's box could not be drawn", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  f <- function(x) 100 - 200 * sum((x - c(0.3, 0.6))^2)
  # One short reference run: too few top evaluations for a box.
  dcf_optimize(f, space = space, task = "thin ref", seed = 1, memory = memory,
               budget = dcf_budget(init = 3, infill = 0, final = 1))
  run <- suppressWarnings(dcf_optimize(f, space = space, task = "thin tgt", strategy = "auto",
                                       reference = "thin ref", seed = 5, memory = memory,
                                       budget = dcf_budget(init = 8, infill = 3, final = 2)))
  text <- dcf_guard_decisions(memory, run$run_id)$text
  expect_match(text[[1]], "in the whole space \\(the reference's box could not be drawn\\)")
  expect_no_match(text[[1]], "box of the reference's top evaluations")
})

test_that("probe points outside the reference's space are not judged by its model's guesses", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  same <- function(x) 100 - 10 * (x[["a"]] - 2)^2 - (x[["b"]] + 3)^2
  narrow <- dcf_space(a = c(0, 4), b = c(-5, 5))
  for (s in 1:2) {
    dcf_optimize(same, space = narrow, task = "ref", seed = s, memory = memory,
                 budget = dcf_budget(init = 5, infill = 8, final = 1))
  }
  # The target's space holds the reference's whole space and more.
  wide <- dcf_space(a = c(-4, 8), b = c(-10, 10))
  ref <- resolve_reference(memory, "target", "ref")
  unit <- rbind(c(a = 0.5, b = 0.4), c(a = 0.05, b = 0.95))
  predicted <- reference_predictions(memory, ref, wide, unit, "matern3_2", seed = 1)$values
  expect_true(is.finite(predicted[[1]]))
  expect_true(is.na(predicted[[2]]))
  box <- reference_space_box(ref, wide)
  expect_equal(unname(box$lower), c(1 / 3, 0.25))
  expect_equal(unname(box$upper), c(2 / 3, 0.75))
  for (s in 11:12) {
    run <- dcf_optimize(same, space = wide, task = "target", strategy = "auto", reference = "ref",
                        seed = s, memory = memory,
                        budget = dcf_budget(init = 6, infill = 1, final = 1))
    box_check <- run$guard[run$guard$check == "box", ]
    expect_identical(box_check$action, "trust")
  }
})

test_that("a reference whose scores are all alike is noted as such, without DiceKriging's words", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 5, infill = 3, final = 1, transfer = 2)
  for (s in 1:2) {
    dcf_optimize(function(x) 40, space = space, task = "flat", budget = budget, seed = s,
                 memory = memory)
  }
  expect_no_warning(run <- dcf_optimize(function(x) 40 - sum((x - 0.3)^2), space = space,
                                        task = "target", strategy = "auto", reference = "flat",
                                        budget = budget, seed = 1, memory = memory))
  expect_match(run$notes, "every score of the reference ties \\(40\\)", all = FALSE)
  # Where its transferred points came from, as tl and ml+tl runs say.
  expect_match(run$notes, "^transfer points from flat: the optimised points of runs 1, 2$",
               all = FALSE)
  expect_false(any(grepl("L-BFGS-B|could be fitted", run$notes)))
})

test_that("decisions give scores too small for one decimal with three significant digits", {
  expect_identical(guard_num(73.25), "73.2")
  expect_identical(guard_num(0.5), "0.5")
  expect_identical(guard_num(0), "0.0")
  expect_identical(guard_num(9.989e-08), "9.99e-08")
  expect_identical(guard_num(-0.00123), "-0.00123")
  expect_identical(guard_num(NA_real_), "NA")
  expect_identical(guard_scores_text(9.9e-08, 1e-07, 0, 0.8), "9.9e-08 vs 1e-07")
})

test_that("a decision shows a share with the digits that keep it on its side of the threshold", {
  # 49.96 % against 50 %: "kept 50 % (50.0 vs 100.0), less than 50 %" read as a contradiction.
  ctx <- guard_context(c(49.96, 49.96, 49.96), reference_scores = c(100, 100, 100),
                       settings = dcf_settings(guard_keep_share = 0.5))
  decided <- guard_trust_check(ctx)$guard
  expect_identical(decided$action, "distrust")
  expect_match(decided$text, "kept 49.96 % .*\\(49.96 vs 100.00\\), less than 50 %")
  expect_identical(guard_pct(0.4996, 0.5), "49.96")
  expect_identical(guard_pct(0.4375, 0.5), "44")
  expect_identical(guard_pct(0.8249, 0.825), "82")
  expect_identical(guard_pct(0.8251, 0.825), "83")
  # At the threshold, or just above it, "at least" holds as shown.
  expect_identical(guard_pct(0.50004, 0.5), "50")
  expect_identical(guard_pct(0.5, 0.5), "50")
  expect_identical(guard_pct(0.82499, 0.825), "82")
  expect_identical(guard_pct(0.824999, 0.825), "82")
  # A threshold as it was set.
  expect_identical(guard_pct(0.825), "82.5")
  expect_identical(guard_pct(0.5), "50")
  # The scores a share was measured from are not rounded across the threshold either.
  ctx <- guard_context(c(82.49, 82.49, 82.49), reference_scores = c(100, 100, 100),
                       settings = dcf_settings(guard_keep_share = 0.825))
  expect_match(guard_trust_check(ctx)$guard$text,
               "kept 82 % .*\\(82.49 vs 100.00\\), less than 82.5 %")
  expect_identical(guard_scores_text(70, 80, 0, 0.8), "70.0 vs 80.0")
  expect_identical(guard_scores_text(NA, 80, 0, 0.8), "NA vs 80.0")
  # From a baseline of -40: 20 of 40 points above it is half, not 49.96 % of 100.
  expect_identical(guard_scores_text(-20.01, 0, -40, 0.5), "-20.01 vs 0.00")
})

test_that("the trust check compares each transferred point with its own score on the reference", {
  # Two reference runs of one seed end at one point: it is transferred once, and the scores
  # the check expects are those of the points transferred, in their order, no more.
  memory <- local_memory()
  f <- dcf_objective(function(x) 100 - 100 * sum((x - 0.3)^2), dcf_space(a = c(0, 1), b = c(0, 1)),
                     id = "bowl")
  budget <- dcf_budget(init = 5, infill = 1, final = 1)
  for (seed in c(1, 1, 2)) {
    dcf_optimize(f, task = "bowl:ref", budget = budget, seed = seed, memory = memory,
                 progress = FALSE)
  }
  best <- dcf_best_params(memory, "bowl:ref", n = 3)
  ref <- resolve_reference(memory, "bowl:tgt", "bowl:ref", strategy = "auto")
  withr::local_options(dcf.verbose = FALSE)
  plan <- suppressWarnings(plan_strategy("auto", ref, f$space, budget, memory, dcf_settings(),
                                          seed = 3))
  expect_identical(nrow(plan$transfer_unit), 2L)
  transferred <- plan$transfer_unit
  scores <- plan$guard$reference_scores
  expect_length(scores, 2L)
  # Each expected score is the reference's score of the very point transferred.
  for (i in 1:2) {
    row <- which(abs(best$a - space_to_real(f$space, transferred[i, ])[["a"]]) < 1e-9 &
                   abs(best$b - space_to_real(f$space, transferred[i, ])[["b"]]) < 1e-9)[[1]]
    expect_equal(scores[[i]], best$final_mean[[row]])
  }
})
