test_that("without pybullet the objective is a classed error that says so", {
  skip_if(dcf_has_pybullet(), "pybullet is available")
  expect_error(grasp_objective(local_box_obj()), class = "dcf_error_pybullet")
  expect_snapshot(grasp_objective(local_box_obj()), error = TRUE,
                  transform = function(x) gsub("/[^ ]*python[0-9.]*", "<python>", x))
})

test_that("a part is an OBJ file or a library name", {
  obj <- local_box_obj()
  expect_equal(grasp_object_path(obj), normalizePath(obj))
  expect_error(grasp_object_path("no-such-part"), class = "dcf_error_argument")
  expect_error(grasp_object_path(3), class = "dcf_error_argument")
})

test_that("arguments are checked before the simulation starts", {
  obj <- local_box_obj()
  expect_error(grasp_objective(obj, trials = 0), class = "dcf_error_argument")
  expect_error(grasp_objective(obj, seed = 1.5), class = "dcf_error_seed")
  expect_error(grasp_objective(obj, scale = -1), class = "dcf_error_argument")
})

test_that("grasp parameters need the nine names and finite values", {
  x <- good_grasp_params()
  expect_equal(check_grasp_params(rev(x)), x)
  expect_equal(check_grasp_params(as.list(x)), x)
  expect_error(check_grasp_params(x[-3]), class = "dcf_error_names")
  expect_error(check_grasp_params(unname(x)), class = "dcf_error_names")
  x[["p4"]] <- NA
  expect_error(check_grasp_params(x), class = "dcf_error_argument")
})

test_that("fidelity settings are checked against the simulation's list", {
  expect_equal(check_fidelity(list(heap_size = 4, speed = 0.4)),
               list(heap_size = 4L, speed = 0.4))
  expect_error(check_fidelity(list(heap = 4)), class = "dcf_error_argument")
  expect_error(check_fidelity(list(4)), class = "dcf_error_argument")
  expect_error(check_fidelity(list(heap_size = -1)), class = "dcf_error_argument")
  skip_if_no_pybullet()
  expect_setequal(grasp_fidelity_names, names(dcf_py_module("binpick")$FIDELITY))
})

test_that("an evaluation scores picks and records every trial", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 3, seed = 7, heap_size = 4)
  expect_equal(f$space, grasp_space())
  expect_identical(f$trials, 3L)
  expect_match(f$id, "^grasp:")
  score <- f(good_grasp_params())
  details <- attr(score, "details")
  expect_true(score >= 0 && score <= 100)
  expect_equal(nrow(details$trials), 3)
  expect_equal(as.numeric(score), 100 * mean(details$trials$score))
  expect_true(all(details$trials$stage %in%
                    c("no grasp", "collision", "missed", "slipped", "delivered")))
  expect_equal(details$seed, 7L)
  expect_no_error(jsonlite::toJSON(details, auto_unbox = TRUE, na = "null"))
})

test_that("common random numbers: new points see the base worlds, repeats see new ones", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 1, seed = 7, heap_size = 2)
  other <- good_grasp_params()
  other[["p3"]] <- 70
  seeds <- c(attr(f(good_grasp_params()), "details")$seed, attr(f(other), "details")$seed,
             attr(f(good_grasp_params()), "details")$seed)
  expect_equal(seeds, c(7L, 7L, 8L))
  # The same point and seed give the same outcome.
  g <- grasp_objective(local_box_obj(), trials = 1, seed = 7, heap_size = 2)
  expect_equal(as.numeric(g(good_grasp_params())),
               as.numeric(f(good_grasp_params(), seed = 7)))
})

test_that("an optimisation of a few iterations runs end to end in the simulation", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 2, seed = 3, heap_size = 3)
  memory <- local_memory()
  run <- dcf_optimize(f, space = grasp_space(), task = "grasp box", object = "box",
                      budget = dcf_budget(init = 10, infill = 2, final = 2), seed = 1,
                      memory = memory)
  ev <- dcf_iterations(memory, run_id = run$run_id)
  expect_equal(nrow(ev), 14L)
  expect_true(all(ev$raw >= 0 & ev$raw <= 100))
  expect_equal(dcf_runs(memory)$status, "finished")
  # The per-trial outcomes are recorded with each evaluation.
  details <- memory_run_evaluations(memory, run$run_id)$details
  expect_equal(nrow(details[[1]]$objective$trials), 2L)
  # The final evaluations saw different worlds.
  final_seeds <- vapply(details[ev$phase == "final"], function(d) d$objective$seed, 1)
  expect_equal(length(unique(final_seeds)), 2L)
})

test_that("without common random numbers each evaluation gets the next seed", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 1, seed = 20, crn = FALSE, heap_size = 2)
  seeds <- vapply(1:2, function(i) attr(f(good_grasp_params()), "details")$seed, integer(1))
  expect_equal(seeds, c(20L, 21L))
  expect_equal(attr(f(good_grasp_params(), seed = 5), "details")$seed, 5L)
})
