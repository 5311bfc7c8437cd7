test_that("without pybullet the objective is a classed error that says so", {
  skip_if(dcf_has_pybullet(), "pybullet is available")
  expect_error(grasp_objective(local_box_obj()), class = "dcf_error_pybullet")
  expect_snapshot(grasp_objective(local_box_obj()), error = TRUE,
                  transform = function(x) gsub("/[^ ]*python[0-9.]*", "<python>", x))
})

test_that("the no-pybullet hint names what chose the interpreter", {
  # RETICULATE_PYTHON overrides options(dcf.python = ): pointing the option elsewhere
  # would change nothing while the variable is set.
  withr::local_envvar(RETICULATE_PYTHON = "/usr/bin/python3")
  expect_error(abort_no_pybullet(), "RETICULATE_PYTHON", class = "dcf_error_pybullet")
  withr::local_envvar(RETICULATE_PYTHON = NA)
  err <- expect_error(abort_no_pybullet(), class = "dcf_error_pybullet")
  expect_match(conditionMessage(err), "dcf.python", fixed = TRUE)
  expect_no_match(conditionMessage(err), "RETICULATE_PYTHON", fixed = TRUE)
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
  # No time at all would fail every evaluation as a timeout.
  expect_error(grasp_objective(obj, timeout = 0), "`timeout` must be a number above 0",
               class = "dcf_error_argument")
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

test_that("grasp parameters outside grasp_space() are refused, naming them and their range", {
  x <- good_grasp_params()
  problem <- function(...) {
    err <- expect_error(check_grasp_params(replace(x, ...)), class = "dcf_error_argument")
    cli::ansi_strip(conditionMessage(err))
  }
  expect_match(problem("p9", -1), "p9 = -1 is outside [1, 10]", fixed = TRUE)
  expect_match(problem("p3", 500), "p3 = 500 is outside [16, 100]", fixed = TRUE)
  expect_match(problem("p6", 0), "p6 = 0 is outside [5, 40]", fixed = TRUE)
  # The bounds themselves, and extra names, are fine.
  expect_equal(check_grasp_params(c(x, extra = 1)), x)
  expect_equal(check_grasp_params(replace(x, c("p9", "p3"), c(1, 100))),
               replace(x, c("p9", "p3"), c(1, 100)))
})

test_that("an objective called outside grasp_space() simulates nothing", {
  script <- local_standin_worker()
  f <- grasp_objective(local_box_obj(), trials = 1, seed = 1)
  expect_error(f(replace(good_grasp_params(), "p9", -1)), class = "dcf_error_argument",
               "p9 = -1 is outside")
  expect_equal(standin_evaluations(script), 0L)
  expect_true(is.finite(f(good_grasp_params())))
})

test_that("fidelity settings are checked against the simulation's list", {
  expect_equal(check_fidelity(list(heap_size = 4, speed = 0.4)),
               list(heap_size = 4L, speed = 0.4))
  expect_error(check_fidelity(list(heap = 4)), class = "dcf_error_argument")
  expect_error(check_fidelity(list(4)), class = "dcf_error_argument")
  expect_error(check_fidelity(list(heap_size = -1)), class = "dcf_error_argument")
})

test_that("the R and Python sides check fidelity settings by the same rules", {
  skip_if_no_python_numpy()
  binpick <- dcf_py_module("binpick")
  expect_setequal(grasp_fidelity_names, names(binpick$FIDELITY))
  python <- lapply(binpick$FIDELITY_RULES, function(rule) {
    switch(rule[[1]], count = list(count = rule[[2]]), positive = list(positive = TRUE),
           min = list(min = rule[[2]]))
  })
  expect_equal(python[grasp_fidelity_names], grasp_fidelity_rules)
})

test_that("fidelity settings that make no simulation are refused before the mesh is read", {
  # Each was accepted (>= 0, whole or not): an empty bin scored 0 in every evaluation, a
  # step of 0 failed every evaluation, and image_size = 0 was blamed on the mesh.
  bad <- list(heap_size = 0, heap_size = 2.5, solver_iterations = 0, image_size = 0,
              image_size = 90.5, settle_steps = 0, vhacd_resolution = 0,
              vhacd_max_vertices = 3, time_step = 0, settle_time_step = 0, speed = 0,
              speed = Inf, time_step = NA_real_, cell = -0.001, vhacd_concavity = -1,
              heap_size = "8")
  for (i in seq_along(bad)) {
    setting <- bad[i]
    expect_error(check_fidelity(setting), class = "dcf_error_argument",
                 regexp = names(setting), info = names(setting))
  }
  expect_error(check_fidelity(list(time_step = 0)), "must be a finite number above 0",
               class = "dcf_error_argument")
  expect_error(check_fidelity(list(heap_size = 2.5)), "must be a whole number of at least 1",
               class = "dcf_error_argument")
  # 0 means something for these two: a cell as fine as a camera pixel, no concavity.
  expect_equal(check_fidelity(list(cell = 0, vhacd_concavity = 0)),
               list(cell = 0, vhacd_concavity = 0))
  expect_equal(check_fidelity(list(vhacd_max_vertices = 4, settle_steps = 1)),
               list(vhacd_max_vertices = 4L, settle_steps = 1L))
  # Before the worker is asked anything (no Python needed): no evaluation, no world.
  local_package_binding("grasp_worker_call", function(...) stop("the worker was called"))
  expect_error(grasp_objective(local_box_obj(), trials = 1, seed = 1, heap_size = 0),
               class = "dcf_error_argument", "heap_size")
  expect_error(grasp_snapshot(local_box_obj(), good_grasp_params(), tempfile(fileext = ".png"),
                              speed = 0),
               class = "dcf_error_argument", "speed")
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
  expect_equal(details$seed, grasp_heap_seed(7L, 1L))
  expect_equal(details$stream, c(seed = 7L, index = 1L))
  expect_no_error(jsonlite::toJSON(details, auto_unbox = TRUE, na = "null"))
})

test_that("common random numbers in the simulation: a new point sees the first heap", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 1, seed = 7, heap_size = 2, crn = TRUE)
  other <- good_grasp_params()
  other[["p3"]] <- 70
  seeds <- c(attr(f(good_grasp_params()), "details")$seed, attr(f(other), "details")$seed,
             attr(f(good_grasp_params()), "details")$seed)
  expect_equal(seeds, vapply(c(1L, 1L, 2L), grasp_heap_seed, integer(1), seed = 7L))
  # The same point and heap give the same outcome, in a new objective too.
  g <- grasp_objective(local_box_obj(), trials = 1, seed = 7, heap_size = 2, crn = TRUE)
  expect_equal(as.numeric(g(good_grasp_params())),
               as.numeric(f(good_grasp_params(), seed = seeds[[1]])))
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

test_that("by default each evaluation in the simulation is a new heap", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  f <- grasp_objective(local_box_obj(), trials = 1, seed = 20, heap_size = 2)
  seeds <- vapply(1:2, function(i) attr(f(good_grasp_params()), "details")$seed, integer(1))
  expect_equal(seeds, vapply(1:2, grasp_heap_seed, integer(1), seed = 20L))
  expect_equal(attr(f(good_grasp_params(), seed = 5), "details")$seed, 5L)
})

test_that("a real part file is checked and decomposed before any evaluation", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  # A box written as modelling tools do (quads, texture and normal indices), in millimetres.
  obj <- withr::local_tempfile(fileext = ".obj")
  writeLines(c("o box", "v -30 -17.5 -12.5", "v 30 -17.5 -12.5", "v 30 17.5 -12.5",
               "v -30 17.5 -12.5", "v -30 -17.5 12.5", "v 30 -17.5 12.5", "v 30 17.5 12.5",
               "v -30 17.5 12.5", "vt 0 0", "vt 1 0", "vt 1 1", "vn 0 0 1",
               "f 1/1/1 4/2/1 3/3/1 2/1/1", "f 5/1/1 6/2/1 7/3/1 8/1/1",
               "f -8/1 -7/2 -3/3 -4/1", "f 2//1 3//1 7//1 6//1", "f 3 4 8 7", "f 4 1 5 8"),
             obj)
  expect_message(f <- grasp_objective(obj, trials = 1, seed = 1, heap_size = 2),
                 class = "dcf_message", "in millimetres")
  part <- attr(f, "part")
  expect_equal(part$scale, 1e-3)
  expect_equal(unlist(part$extent), c(0.06, 0.035, 0.025), tolerance = 1e-9)
  expect_gte(part$n_hulls, 1L)
  expect_true(is.finite(f(good_grasp_params())))
})

test_that("a part in millimetres or rescaled by scale = \"auto\" is reported once", {
  local_checked_part(checked_part("millimetres", 1e-3, c(60, 35, 25)))
  obj <- local_box_obj()
  expect_message(grasp_objective(obj), class = "dcf_message",
                 "in millimetres.*60 x 35 x 25 is simulated as 60 x 35 x 25 mm \\(scale 0.001\\)")
  expect_no_message(grasp_objective(obj))
})

test_that("two files of the same geometry are each reported, once", {
  # The stand-in gives both the same cleaned mesh, as the worker does for equal geometry.
  local_checked_part(checked_part("millimetres", 1e-3, c(60, 35, 25),
                                  repairs = "Its faces were wound inward (inside out)"))
  for (obj in c(local_box_obj(), local_box_obj())) {
    msgs <- testthat::capture_messages(grasp_objective(obj))
    expect_length(grep("Repaired the faces", msgs), 1L)
    expect_length(grep("in millimetres", msgs), 1L)
    expect_no_message(grasp_objective(obj))
  }
})

test_that("an extent of 10 to 40 read as millimetres may be centimetres: the message says", {
  local_checked_part(checked_part("millimetres", 1e-3, c(15, 7.5, 6)))
  expect_message(grasp_objective(local_box_obj()), class = "dcf_message",
                 "in centimetres, give `scale = 0.01`")
})

test_that("a rescaled part's message gives the file's extent, the scale and the size", {
  local_checked_part(checked_part("rescaled", 0.08 / 600, c(600, 300, 240)))
  msg <- expect_message(grasp_objective(local_box_obj()), class = "dcf_message")
  expect_match(conditionMessage(msg), "Rescaled")
  expect_match(conditionMessage(msg), "600 x 300 x 240")
  expect_match(conditionMessage(msg), "80 x 40 x 32 mm \\(scale 0.000133\\)")
})

test_that("a part in metres, or at a given scale, needs no word", {
  local_checked_part(checked_part("metres"))
  expect_no_message(grasp_objective(local_box_obj()))
})

test_that("turned faces are reported, and the messages obey dcf.verbose", {
  local_checked_part(checked_part(repairs = "Its faces were wound inward (inside out)"))
  withr::with_options(list(dcf.verbose = FALSE),
                      expect_no_message(grasp_objective(local_box_obj())))
  expect_message(grasp_objective(local_box_obj()), class = "dcf_message",
                 "Repaired the faces")
})

test_that("a part the cell can't hold or see is a mesh error with its size", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  expect_error(grasp_objective(local_box_obj(0.001, 0.0006, 0.0004), scale = 1),
               class = "dcf_error_mesh", "1 x 0.6 x 0.4 mm.*too small")
  expect_error(grasp_objective(local_box_obj(0.5, 0.3, 0.2), scale = 1),
               class = "dcf_error_mesh", "500 x 300 x 200 mm.*too large")
})

test_that("a part that shows the planner no region it takes is refused, with a scale to try", {
  # What binpick.check_part answers for an 11 mm tube (view_problem): the objective is never
  # made, so no evaluation is spent on a part every trial of which would score 0.
  problem <- paste(
    "At 11 x 11 x 5.5 mm (after scaling) no resting pose shows",
    "the planner a candidate region of at least 120 mm^2, the least its area threshold (p7)",
    "allows: the largest of 118 views of one part in the bin is 44 mm^2 of the 2 mm height",
    "map, once edges are cut away, under half of it: not even two parts touching would make",
    "one, so every trial would be turned down as too small."
  )
  hint <- paste("Give scale = 0.31 or more: at 18.6 x 18.6 x 9.3 mm one part shows a large",
                "enough region.")
  local_checked_part(checked_part(file_extent = c(0.011, 0.011, 0.0055)), problem = problem,
                     hint = hint)
  err <- expect_error(grasp_objective(local_box_obj()), class = "dcf_error_mesh")
  expect_match(conditionMessage(err), "not even two parts touching", fixed = TRUE)
  expect_match(conditionMessage(err), "Give scale = 0.31 or more", fixed = TRUE)
  expect_snapshot(grasp_objective(local_box_obj()), error = TRUE,
                  transform = function(x) gsub("'[^']*\\.obj'|`[^`]*\\.obj`", "<obj>", x))
})

test_that("a part the planner sees only where parts touch is a warning, with a scale to try", {
  # What binpick.check_part answers for a 10 mm ring: such parts scored a few per cent at
  # most in real evaluations, so they are simulated, but the user is told.
  warning <- paste(
    "At 10 x 10 x 2.55 mm (after scaling) no resting pose shows the planner a candidate",
    "region of at least 120 mm^2, the least its area threshold (p7) allows: the largest of 43",
    "views of one part in the bin is 84 mm^2 of the 2 mm height map, once edges are cut away:",
    "only parts touching or lying on one another make one, so most trials will be turned down",
    "as too small and score 0."
  )
  hint <- paste("Give scale = 0.14 or more: at 13.2 x 13.2 x 3.36 mm one part shows a large",
                "enough region.")
  local_checked_part(checked_part(file_extent = c(0.01, 0.01, 0.00255)), warning = warning,
                     hint = hint)
  expect_warning(f <- grasp_objective(local_box_obj()), class = "dcf_warning_part_small",
                 "Give scale = 0.14 or more")
  expect_s3_class(f, "dcf_objective")
  expect_snapshot(invisible(grasp_objective(local_box_obj())),
                  transform = function(x) gsub("'[^']*\\.obj'|`[^`]*\\.obj`", "<obj>", x))
})

test_that("a part whose collision shape fills its holes is a warning with the setting to raise", {
  # What binpick.check_part answers for a torus whose hulls fill its hole at every resolution
  # tried (binpick.decompose).
  found <- paste("Its collision shape (one convex hull at vhacd_resolution = 1.6e+06) holds",
                 "1.24 times its volume, over the 1.2 that a decomposition may: holes and",
                 "pockets are solid in the simulation, though the camera sees them")
  part <- utils::modifyList(checked_part(), list(hull_fill = 1.24, vhacd_resolution = 1600000L))
  local_checked_part(part, hulls_warning = found)
  w <- expect_warning(f <- grasp_objective(local_box_obj()), class = "dcf_warning_part_hulls")
  expect_match(conditionMessage(w), "1.24 times its volume", fixed = TRUE)
  expect_match(conditionMessage(w), "vhacd_resolution = 6.4e+06", fixed = TRUE)
  expect_s3_class(f, "dcf_objective")
  expect_equal(attr(f, "part")$hull_fill, 1.24)
  expect_snapshot(invisible(grasp_objective(local_box_obj())),
                  transform = function(x) gsub("'[^']*\\.obj'|`[^`]*\\.obj`", "<obj>", x))
})

test_that("a part whose hulls hold little more than it is simulated without a word", {
  part <- utils::modifyList(checked_part(), list(hull_fill = 1.05, vhacd_resolution = 100000L))
  local_checked_part(part, hulls_warning = NULL)
  expect_no_warning(grasp_objective(local_box_obj()))
})

test_that("a file of several bodies apart is a warning naming how many", {
  found <- paste("It holds 2 separate bodies, pieces that neither touch nor nest (their",
                 "bounding boxes are apart): the simulation moves them together, as one rigid",
                 "part, and a grasp on one carries the others")
  local_checked_part(utils::modifyList(checked_part(), list(bodies = 2L)),
                     bodies_warning = found)
  w <- expect_warning(f <- grasp_objective(local_box_obj()), class = "dcf_warning_part_bodies")
  expect_match(conditionMessage(w), "2 separate bodies", fixed = TRUE)
  expect_s3_class(f, "dcf_objective")
})

test_that("a part wider than the jaws open in every direction is warned of, with a scale", {
  # What binpick.check_part answers for a 150 mm cube (width_warning).
  wide <- list(
    warning = paste("At 150 x 150 x 150 mm (after scaling) it is 152 mm across at its",
                    "narrowest, wider than the gripper's jaws open (100 mm, p3's largest): no",
                    "grasp can close on it, whichever way it lies, and every trial would score 0"),
    hint = "Give scale = 0.59 or less: at 88.6 x 88.6 x 88.6 mm it is 90 mm across at its narrowest."
  )
  local_checked_part(checked_part(file_extent = c(0.15, 0.15, 0.15)), width_warning = wide)
  w <- expect_warning(f <- grasp_objective(local_box_obj()), class = "dcf_warning_part_wide")
  expect_match(conditionMessage(w), "Every trial on .* will score 0")
  expect_match(conditionMessage(w), "152 mm across at its narrowest", fixed = TRUE)
  expect_match(conditionMessage(w), "Give scale = 0.59 or less", fixed = TRUE)
  expect_s3_class(f, "dcf_objective")
})

test_that("a real 150 mm cube is warned of as too wide; a 60 mm thick slab is not", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  expect_warning(grasp_objective(local_box_obj(0.15, 0.15, 0.15)),
                 class = "dcf_warning_part_wide", "wider than the gripper's jaws open")
  expect_no_warning(grasp_objective(local_box_obj(0.15, 0.15, 0.06)))
})

test_that("a real file of two cubes apart is warned of; one of two touching is not", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  cube <- readLines(local_box_obj(0.03, 0.03, 0.03))
  shifted <- function(dx) {
    c(vapply(strsplit(grep("^v ", cube, value = TRUE), " "), function(w) {
      sprintf("v %.4f %s %s", as.numeric(w[[2]]) + dx, w[[3]], w[[4]])
    }, ""), vapply(strsplit(grep("^f ", cube, value = TRUE), " "), function(w) {
      paste("f", paste(as.integer(w[-1]) + 8L, collapse = " "))
    }, ""))
  }
  apart <- withr::local_tempfile(fileext = ".obj")
  writeLines(c(cube, shifted(0.1)), apart)
  expect_warning(grasp_objective(apart), class = "dcf_warning_part_bodies", "2 separate")
  touching <- withr::local_tempfile(fileext = ".obj")
  writeLines(c(cube, shifted(0.03)), touching)
  expect_no_warning(grasp_objective(touching))
})

test_that("a shipped part shrunk to 11 mm is refused by the real check", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  # hammer_claw scaled to 11 mm: a handle about 1 mm thick.
  expect_error(grasp_objective("hammer_claw", scale = 0.011 / 0.308), class = "dcf_error_mesh",
               "not even two parts touching")
})

test_that("an inside-out part is turned outward and simulated as the outward one", {
  skip_if_no_pybullet()
  withr::local_options(dcf.cache_dir = withr::local_tempdir())
  good <- grasp_objective(local_box_obj(), trials = 2, seed = 3, heap_size = 3)
  expect_message(bad <- grasp_objective(local_box_obj(inside_out = TRUE), trials = 2,
                                        seed = 3, heap_size = 3),
                 class = "dcf_message", "wound inward")
  expect_equal(attr(bad, "part")[c("clean", "mass", "com", "extent")],
               attr(good, "part")[c("clean", "mass", "com", "extent")])
  expect_length(attr(good, "part")$repairs, 0L)
  x <- good_grasp_params()
  expect_equal(as.numeric(bad(x, seed = 11)), as.numeric(good(x, seed = 11)))
})

test_that("a full disk of the cache is the cache's error, naming it, not the mesh's", {
  local_checked_part(NULL, cache_full = "/some/cache/vhacd")
  err <- expect_error(grasp_objective(local_box_obj()), class = "dcf_error_cache_full")
  expect_false(inherits(err, "dcf_error_mesh"))
  message <- cli::ansi_strip(conditionMessage(err))
  expect_match(message, "No space left on the disk of the simulation's cache directory")
  expect_match(message, "/some/cache/vhacd", fixed = TRUE)
})

test_that("the pybullet probe runs in a process of its own, never in R's", {
  skip_if_no_python_numpy()
  code <- paste(dcf_load_code(), "; probed <- dcf_has_pybullet();",
                "cat(is.logical(probed), reticulate::py_available(initialize = FALSE))")
  said <- callr::r(function(code) utils::capture.output(eval(parse(text = code))), list(code))
  expect_identical(utils::tail(said, 1), "TRUE FALSE")
  expect_false(pybullet_probe(file.path(tempdir(), "no-python")))
})

test_that("the k-th heap of a seed is the same in every process and version", {
  # Shipped protocols and resumed runs rely on it: a change would give every evaluation of
  # a seeded grasp objective other heaps than its recorded ones.
  expect_identical(grasp_heap_seed(7L, 1L), 2123666545L)
  expect_identical(grasp_heap_seed(7L, 2L), 854151856L)
  expect_identical(grasp_heap_seed(20190521L, 3L), 417415655L)
  withr::local_seed(1)
  before <- .Random.seed
  grasp_heap_seed(7L, 5L)
  expect_identical(.Random.seed, before)
})
