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

# A run's state as the guard sees it after its initial design: records with
# these scores, the design's roles, the reduced box and the reference's scores.
guard_context <- function(scores, roles, reference_scores = c(80, 80, 80),
                          reduced = list(lower = rep(0.2, 9), upper = rep(0.6, 9))) {
  space <- grasp_space()
  ids <- space_names(space)
  ctx <- new.env(parent = emptyenv())
  ctx$space <- space
  names(reduced$lower) <- names(reduced$upper) <- ids
  ctx$plan <- list(ids = ids, guard = c(guard_defaults, list(
    reduced = reduced, reference_scores = reference_scores)))
  ctx$search <- new.env(parent = emptyenv())
  ctx$search$box <- reduced
  ctx$guard_roles <- roles
  ctx$records <- lapply(seq_along(scores), function(i) {
    list(phase = if (roles[i] == "transfer") "transfer" else "init", score = scores[i],
         unit = stats::setNames(rep(0.4, 9), ids))
  })
  ctx
}

design_roles <- c(rep("box", 4), rep("insurance", 3), rep("transfer", 3))

test_that("the trust check keeps the reduced box when the target agrees with the reference", {
  ctx <- guard_context(c(30, 20, 40, 35, 10, 25, 20, 70, 60, 65), design_roles)
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "trust")
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
  expect_equal(decided$guard$evidence$kept_share, 65 / 80)
  expect_equal(decided$guard$after, 10L)
  expect_match(decided$guard$text, "trusted")
  # Stored with the next evaluation, and read back from there.
  read <- guard_decisions(c(10L, 11L), list(NULL, decided))
  expect_equal(read$iteration, 11L)
  expect_equal(read$action, "trust")
  # A context that holds more evaluations replays the check: the box it chose, no decision.
  ctx$records[[11]] <- list(phase = "infill", score = 50, unit = ctx$records[[1]]$unit)
  ctx$search$box <- unit_box(ctx$space)
  expect_null(guard_trust_check(ctx))
  expect_equal(ctx$search$box, ctx$plan$guard$reduced)
})

test_that("the trust check searches the whole space when the transfer does not hold", {
  # The reference's best points score a third of what they scored there.
  ctx <- guard_context(c(30, 20, 40, 35, 10, 25, 20, 30, 20, 25), design_roles)
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_equal(ctx$search$box, unit_box(ctx$space))
  expect_match(decided$guard$text, "kept 31 %")
  # The best insurance point beats everything in the reduced box.
  ctx <- guard_context(c(30, 20, 40, 35, 10, 85, 20, 70, 60, 65), design_roles)
  decided <- guard_trust_check(ctx)
  expect_equal(decided$guard$action, "distrust")
  expect_match(decided$guard$text, "insurance point \\(85.0\\) beat")
})

test_that("the face check widens the faces of the box that the incumbent sits on", {
  ctx <- guard_context(c(30, 20, 40, 35, 10, 25, 20, 70, 60, 65), design_roles,
                       reduced = list(lower = c(0, rep(0.2, 8)), upper = rep(0.6, 9)))
  ids <- ctx$plan$ids
  # Five infill evaluations; the best one on p2's lower face and p3's upper face.
  for (i in 1:5) {
    unit <- stats::setNames(rep(0.4, 9), ids)
    if (i == 3) unit[c("p1", "p2", "p3")] <- c(0, 0.201, 0.6)
    ctx$records[[length(ctx$records) + 1L]] <- list(phase = "infill", score = 50 + 40 * (i == 3),
                                                    unit = unit)
  }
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

test_that("an auto run designs, checks and records its decisions with the run", {
  memory <- local_reference_memory()
  run <- dcf_optimize(landscape_objective("hammer_slim", seed = 3), task = "g:tgt",
                      strategy = "auto", reference = "g:ref",
                      budget = dcf_budget(init = 10, infill = 6, final = 1), seed = 4,
                      memory = memory, progress = FALSE)
  ev <- as.data.frame(run)
  units <- as.matrix(ev[ev$phase != "final", paste0(space_names(grasp_space()), "_unit")])
  stored <- memory_bounds_load(memory, "g:ref")
  reduced <- box_between_spaces(bounds_to_box(stored), stored$space, grasp_space())
  inside <- function(u) all(u >= reduced$lower - 1e-9 & u <= reduced$upper + 1e-9)
  # Latin hypercube points in the reduced box, 3 in the whole space, then the
  # reference's best points as they are (one per reference run: 2 here).
  best <- dcf_best_params(memory, "g:ref", n = 3)
  n_tr <- nrow(best)
  expect_equal(n_tr, 2L)
  n_in <- 10 - n_tr - 3
  expect_true(all(apply(units[seq_len(n_in), ], 1, inside)))
  expect_equal(ev$phase[1:10], c(rep("init", 10 - n_tr), rep("transfer", n_tr)))
  expect_equal(unname(units[(10 - n_tr + 1):10, ]),
               unname(as.matrix(best[paste0(space_names(grasp_space()), "_unit")])),
               tolerance = 1e-9)
  # The trust decision, in the run and in the memory with evaluation 11.
  expect_equal(run$guard$check[1], "trust")
  expect_equal(run$guard$after[1], 10L)
  stored <- memory_run_evaluations(memory, run$run_id)$details[[11]]$guard
  expect_equal(stored$action, run$guard$action[1])
  expect_equal(stored$text, run$guard$text[1])
  read <- dcf_guard_decisions(memory, run$run_id)
  expect_equal(read, run$guard)
  expect_equal(read$iteration[1], 11L)
  expect_equal(nrow(dcf_guard_decisions(memory, 1L)), 0L)
  # Infill proposals come from the box the guard chose.
  box <- if (run$guard$action[1] == "trust") reduced else unit_box(grasp_space())
  expect_true(inside(units[11, ]) || run$guard$action[1] == "distrust")
  expect_true(all(units[11, ] >= box$lower - 1e-9 & units[11, ] <= box$upper + 1e-9))
  out <- utils::capture.output(print(summary(run)))
  expect_true(any(grepl("Guard decisions", out)))
  expect_true(any(grepl("after evaluation 10", out)))
  # What the run recorded lets a resume rebuild the guard.
  info <- memory_run_info(memory, run$run_id)
  plan <- plan_from_record(info)
  expect_equal(plan$guard$reduced, reduced, tolerance = 1e-9)
  expect_equal(plan$guard$reference_scores, best$final_mean)
  expect_true(is.function(plan$hooks$after_design))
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
  expect_true(any(grepl(paste("after evaluation 10:", whole$guard$text[1]), out, fixed = TRUE)))
})

test_that("a resume before the first infill proposal records the trust decision once", {
  memory <- local_reference_memory()
  runs <- whole_and_resumed_auto_runs(memory, dcf_budget(init = 10, infill = 6, final = 1),
                                      stop_at = 12)
  resumed <- runs$resumed
  # The trust decision went with evaluation 11 before the stop; the resume, which rebuilt the
  # guard from evaluation 13 on, replays it without storing it again.
  expect_equal(resumed$guard$iteration[resumed$guard$check == "trust"], 11L)
  expect_equal(resumed$guard[1, ], runs$whole$guard[1, ])
  expect_equal(resumed$guard, dcf_guard_decisions(memory, runs$cut_id))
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
  expect_true(any(grepl("guard, after evaluation 10", format(status), fixed = TRUE)))
})
