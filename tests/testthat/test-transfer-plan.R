# End to end: knowledge of a task whose optimum sits in a corner of the space
# reduces its bounds toward that corner; new runs on a shifted variant use
# them (ml), its optimised sets (tl), or both.

corner <- c(0.9, 0.1, 0.85, 0.15, 0.9, 0.1, 0.8, 0.2, 0.9)
shifted <- pmin(pmax(corner + c(-0.05, 0.05, -0.05, 0.05, -0.05, 0.05, -0.05, 0.05, -0.05), 0), 1)

known_memory <- local({
  cached <- NULL
  function() {
    if (is.null(cached)) {
      cached <<- dcf_memory("sqlite::memory:")
      for (seed in 1:3) {
        dcf_optimize(toy_objective(optimum = corner), task = "corner", seed = seed,
                     memory = cached, budget = dcf_budget(init = 10, infill = 12, final = 1))
      }
    }
    cached
  }
})

test_that("bounds of a corner optimum are reduced toward the corner", {
  memory <- known_memory()
  b <- dcf_reduce_bounds("corner", memory, seed = 1)
  box <- bounds_to_box(b)
  reduced <- box$lower > 0 | box$upper < 1
  expect_gte(sum(reduced), 5)
  # Every reduced parameter keeps its corner value inside its new bounds.
  inside <- corner >= box$lower - 0.05 & corner <= box$upper + 0.05
  expect_true(all(inside[reduced]))
  # Reduced toward the corner: a high corner's parameter is not cut from above alone
  # ("reduce_upper"), a low one's not from below alone ("raise_lower"); "both" trims the
  # tails of the best values on either side (the Wilcoxon test saw no lean). The toy
  # objective hardly depends on some parameters, so the best iterations of a few short runs
  # may lean the other way on one of them (p7 with today's seeds); Algorithm 1 follows the
  # data there, and at most one parameter may.
  decision <- b$parameters$decision[match(names(box$lower), b$parameters$parameter)]
  high <- corner > 0.5
  away <- (high & decision == "reduce_upper") | (!high & decision == "raise_lower")
  expect_lte(sum(away), 1)
  expect_s3_class(memory_bounds_load(memory, "corner"), "dcf_bounds")
})

test_that("an ml run searches inside the reference's reduced bounds", {
  memory <- known_memory()
  run <- dcf_optimize(toy_objective(optimum = shifted), task = "shifted", strategy = "ml",
                      reference = "corner", seed = 4, memory = memory,
                      budget = dcf_budget(init = 10, infill = 2, final = 1))
  stored <- bounds_to_box(memory_bounds_load(memory, "corner"))
  expect_equal(run$bounds, stored)
  ev <- as.data.frame(run)
  for (id in names(stored$lower)) {
    u <- ev[[paste0(id, "_unit")]]
    expect_true(all(u >= stored$lower[[id]] - 1e-12 & u <= stored$upper[[id]] + 1e-12))
  }
  info <- memory_run_info(memory, run$run_id)
  expect_equal(info$strategy, "ml")
  expect_equal(info$reference, "corner")
  expect_equal(unlist(info$bounds$lower), stored$lower)
  # Parameters are still reported on the task's real scale.
  expect_equal(ev$p7, 30 + ev$p7_unit * 270)
})

test_that("a tl run ends its initial design with the reference's best sets", {
  memory <- known_memory()
  best <- dcf_best_params(memory, "corner", n = 3)
  run <- dcf_optimize(toy_objective(optimum = shifted), task = "shifted tl", strategy = "tl",
                      reference = "corner", seed = 5, memory = memory,
                      budget = dcf_budget(init = 10, infill = 1, final = 1))
  ev <- as.data.frame(run)
  expect_equal(ev$phase[1:10], rep(c("init", "transfer"), c(7, 3)))
  ids <- space_names(grasp_space())
  expect_equal(unname(as.matrix(ev[8:10, ids])), unname(as.matrix(best[ids])))
  expect_equal(nrow(memory_run_info(memory, run$run_id)$transfer), 3L)
  # The run says which of the reference's runs lent them, as the memory keeps it.
  source <- sprintf("transfer points from corner: the optimised points of runs %s",
                    paste(best$run_id, collapse = ", "))
  expect_true(source %in% run$notes)
  expect_true(source %in% memory_run_info(memory, run$run_id)$notes)
})

test_that("ml+tl clamps transferred points into the reduced bounds", {
  memory <- known_memory()
  run <- dcf_optimize(toy_objective(optimum = shifted), task = "shifted mltl",
                      strategy = "ml+tl", reference = "corner", seed = 6, memory = memory,
                      budget = dcf_budget(init = 10, infill = 1, final = 1))
  ev <- as.data.frame(run)
  tr <- ev[ev$phase == "transfer", ]
  expect_equal(nrow(tr), 3L)
  # A resume rebuilds the very plan the run started with, from the memory alone.
  info <- memory_run_info(memory, run$run_id)
  plan <- plan_from_record(info)
  expect_equal(plan$box, run$bounds)
  expect_equal(plan$transfer_unit, as.matrix(space_to_unit(run$space, run$transfer)),
               ignore_attr = TRUE)
  expect_identical(plan$reference, "corner")
  expect_identical(plan$notes, run$notes)
  expect_identical(info$notes, run$notes)
  for (id in names(run$bounds$lower)) {
    u <- tr[[paste0(id, "_unit")]]
    expect_true(all(u >= run$bounds$lower[[id]] - 1e-12 & u <= run$bounds$upper[[id]] + 1e-12))
  }
})

test_that("strategies without knowledge fail with classed errors before evaluating", {
  memory <- local_memory()
  obj <- counting_objective()
  expect_error(dcf_optimize(obj$f, task = "new", strategy = "tl", reference = "nothing",
                            memory = memory), class = "dcf_error_reference")
  expect_error(dcf_optimize(obj$f, task = "new", strategy = "ml", memory = memory),
               class = "dcf_error_reference")
  expect_error(dcf_optimize(obj$f, task = "new", strategy = "ml", reference = "new",
                            memory = memory), class = "dcf_error_reference")
  expect_equal(obj$calls(), 0)
})

test_that("strategies are components: ml+tl is the box of ml and the transfer of tl", {
  expect_identical(strategy_components[["ml+tl"]],
                   union(strategy_components[["ml"]], strategy_components[["tl"]]))
  expect_identical(names(strategy_components), dcf_strategies)
  space <- dcf_space(a = c(0, 10), b = c(0, 1))
  plan <- new_plan(space)
  expect_identical(plan$box, list(lower = c(a = 0, b = 0), upper = c(a = 1, b = 1)))
  expect_identical(dim(plan$transfer_unit), c(0L, 2L))
  expect_identical(new_plan(space, transfer_unit = data.frame(b = 0.5, a = 0.25))$transfer_unit,
                   matrix(c(0.25, 0.5), 1, dimnames = list(NULL, c("a", "b"))))
})

test_that("boxes move between spaces through real values", {
  from <- dcf_space(a = c(0, 10), b = c(0, 1))
  to <- dcf_space(a = c(0, 20), b = c(0, 1))
  box <- box_between_spaces(list(lower = c(a = 0.5, b = 0), upper = c(a = 1, b = 0.5)), from, to)
  expect_equal(box$lower, c(a = 0.25, b = 0))
  expect_equal(box$upper, c(a = 0.5, b = 0.5))
  # A reference box beyond this space's bound clips to a face: no width is left to search.
  narrow <- dcf_space(a = c(0, 5), b = c(0, 1))
  expect_error(box_between_spaces(list(lower = c(a = 0.8, b = 0), upper = c(a = 1, b = 1)),
                                  from, narrow),
               "leave no room for .*a", class = "dcf_error_reference")
})

test_that("dcf_top_iterations() gives the evaluations Algorithm 1 keeps, by one rule", {
  memory <- known_memory()
  ids <- space_names(grasp_space())
  top <- dcf_top_iterations(memory, "corner", top = 0.35)
  kept <- reduce_bounds_unit(bounds_history(memory, "corner")$evaluations, seed = 1,
                             params = ids)$kept
  expect_identical(unname(as.matrix(top[paste0(ids, "_unit")])), unname(as.matrix(kept[ids])))
  # One rule for the top share: 35 % of 20 is 7, a hair above 5 % of 20 is 2.
  expect_identical(top_count(20L, 0.35), 7L)
  expect_identical(top_count(20L, 0.0500000001), 2L)
})

test_that("the similar object's task is the reference when none is named", {
  memory <- local_memory()
  model <- pointnet_model_id()
  memory_objects_save(memory, "hammer", embedding = c(1, 0, 0), model = model)
  memory_objects_save(memory, "mallet", embedding = c(0.9, 0.1, 0), model = model)
  memory_objects_save(memory, "mug", embedding = c(0, 0, 1), model = model)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 1)
  for (o in c("mug", "mallet")) {
    dcf_optimize(function(x) sum(x), space = space, task = paste("grasp", o), object = o,
                 budget = budget, seed = 1, memory = memory)
  }
  ref <- resolve_reference(memory, "grasp hammer", object = "hammer")
  expect_identical(ref[c("name", "kind", "tasks")],
                   list(name = "grasp mallet", kind = "similar", tasks = "grasp mallet"))
  run <- dcf_optimize(function(x) sum(x), space = space, task = "grasp hammer",
                      object = "hammer", strategy = "tl", budget = budget, seed = 2,
                      memory = memory)
  expect_identical(run$reference, "grasp mallet")
  best <- dcf_best_params(memory, "grasp mallet", n = 1)
  expect_equal(unlist(run$transfer[1, c("a", "b")]), unlist(best[1, c("a", "b")]))
})

test_that("the similar object's task must have the target's parameters; else the next is taken", {
  memory <- local_memory()
  model <- pointnet_model_id()
  memory_objects_save(memory, "hammer", embedding = c(1, 0, 0), model = model)
  memory_objects_save(memory, "mallet", embedding = c(0.9, 0.1, 0), model = model)
  memory_objects_save(memory, "mug", embedding = c(0, 1, 0), model = model)
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 1)
  # The nearest object's task searched other parameters: it can lend nothing to (a, b).
  dcf_optimize(function(x) sum(x), space = dcf_space(p = c(0, 1), q = c(0, 1)),
               task = "grasp mallet", object = "mallet", budget = budget, seed = 1,
               memory = memory)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  dcf_optimize(function(x) sum(x), space = space, task = "grasp mug", object = "mug",
               budget = budget, seed = 1, memory = memory)
  expect_message(ref <- resolve_reference(memory, "grasp hammer", object = "hammer",
                                          space = space),
                 "\"grasp mug\".*on these parameters")
  expect_identical(ref$name, "grasp mug")
  run <- dcf_optimize(function(x) sum(x), space = space, task = "grasp hammer",
                      object = "hammer", strategy = "auto", budget = budget, seed = 2,
                      memory = memory)
  expect_identical(run$reference, "grasp mug")
  # Without a task on these parameters, no reference, before any evaluation.
  expect_error(dcf_optimize(function(x) sum(x), space = dcf_space(u = c(0, 1), v = c(0, 1)),
                            task = "grasp hammer u", object = "hammer", strategy = "tl",
                            budget = budget, seed = 2, memory = memory),
               "on its parameters", class = "dcf_error_reference")
  expect_false("grasp hammer u" %in% dcf_runs(memory)$task)
})

test_that("a reference chosen among objects at the same distance says it won a tie", {
  memory <- local_memory()
  model <- pointnet_model_id()
  memory_objects_save(memory, "hammer", embedding = c(1, 0, 0), model = model)
  memory_objects_save(memory, "zeta", embedding = c(0.9, 0.1, 0), model = model)
  memory_objects_save(memory, "alpha", embedding = c(0.9, 0.1, 0), model = model)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 1)
  for (o in c("zeta", "alpha")) {
    dcf_optimize(function(x) sum(x), space = space, task = paste("grasp", o), object = o,
                 budget = budget, seed = 1, memory = memory)
  }
  expect_message(ref <- resolve_reference(memory, "grasp hammer", object = "hammer"),
                 "ties with \"zeta\"")
  expect_identical(ref$name, "grasp alpha")
})

test_that("dcf_settings(similarity = 'label') picks the reference of an object of the same label", {
  memory <- local_memory()
  model <- pointnet_model_id()
  memory_objects_save(memory, "new mug", embedding = c(1, 0, 0), model = model, label = "mug")
  # The nearest shape is a bottle; the mug is farther.
  memory_objects_save(memory, "bottle", embedding = c(0.9, 0, 0), model = model, label = "bottle")
  memory_objects_save(memory, "old mug", embedding = c(0, 1, 0), model = model, label = "mug")
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 0, final = 1, transfer = 1)
  for (o in c("bottle", "old mug")) {
    dcf_optimize(function(x) sum(x), space = space, task = paste("grasp", o), object = o,
                 budget = budget, seed = 1, memory = memory, progress = FALSE)
  }
  by_shape <- dcf_optimize(function(x) sum(x), space = space, task = "grasp new mug",
                           object = "new mug", strategy = "tl", budget = budget, seed = 2,
                           memory = memory, progress = FALSE)
  expect_identical(by_shape$reference, "grasp bottle")
  expect_message(
    by_label <- dcf_optimize(function(x) sum(x), space = space, task = "grasp new mug 2",
                             object = "new mug", strategy = "tl", budget = budget, seed = 2,
                             memory = memory, progress = FALSE,
                             settings = dcf_settings(similarity = "label")),
    "\"grasp old mug\".*labelled mug like new mug, the most similar of them")
  expect_identical(by_label$reference, "grasp old mug")
  # No object of its label has a task to lend: the nearest shape, and the user hears why.
  memory_objects_save(memory, "new cup", embedding = c(1, 0, 0), model = model, label = "cup")
  expect_message(ref <- resolve_reference(memory, "grasp new cup", object = "new cup",
                                          space = space, by = "label"),
                 "no object labelled cup has a task: the most similar by shape")
  expect_identical(ref$name, "grasp new mug")
  expect_error(dcf_settings(similarity = "colour"), class = "dcf_error_argument")
})

test_that("a group scope of reduced bounds is a reference of ml and tl", {
  memory <- known_memory()
  dcf_optimize(toy_objective(optimum = corner), task = "corner twin", seed = 9,
               memory = memory, budget = dcf_budget(init = 10, infill = 12, final = 1))
  group <- dcf_reduce_bounds(c("corner twin", "corner"), memory, seed = 1)
  expect_identical(group$task, c("corner twin", "corner"))
  scope <- "corner + corner twin"
  ref <- resolve_reference(memory, "shifted group", scope)
  expect_identical(ref$kind, "group")
  expect_setequal(ref$tasks, c("corner", "corner twin"))
  n_bounds <- nrow(memory_bounds_list(memory))
  # Planning only reads the memory.
  plan <- plan_strategy("ml+tl", ref, grasp_space(), dcf_budget(), memory, dcf_settings())
  expect_identical(nrow(memory_bounds_list(memory)), n_bounds)
  expect_equal(plan$box, bounds_to_box(group))
  run <- dcf_optimize(toy_objective(optimum = shifted), task = "shifted group",
                      strategy = "ml+tl", reference = scope, seed = 6, memory = memory,
                      budget = dcf_budget(init = 10, infill = 1, final = 1))
  expect_identical(run$reference, scope)
  expect_equal(run$bounds, bounds_to_box(group))
  expect_identical(nrow(run$transfer), 3L)
  # Transferred sets are the group's best, pooled over its tasks.
  pooled <- rbind(dcf_best_params(memory, "corner", n = 3),
                  dcf_best_params(memory, "corner twin", n = 3))
  best <- reference_best_params(memory, ref, n = 3)
  expect_identical(best$final_mean, sort(pooled$final_mean, decreasing = TRUE)[1:3])
})

test_that("an ml run whose reference has no bounds reduces them in a recorded step", {
  memory <- known_memory()
  expect_null(memory_bounds_load(memory, "corner twin"))
  run <- dcf_optimize(toy_objective(optimum = shifted), task = "shifted twin",
                      strategy = "ml", reference = "corner twin", seed = 7, memory = memory,
                      budget = dcf_budget(init = 10, infill = 1, final = 1))
  expect_s3_class(memory_bounds_load(memory, "corner twin"), "dcf_bounds")
  expect_match(run$notes, "bounds of corner twin reduced on the fly", all = FALSE)
  expect_identical(memory_run_info(memory, run$run_id)$notes, run$notes)
})

test_that("a reference given to a raw run is ignored, and the user hears so", {
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 0, final = 0)
  withr::local_options(dcf.verbose = FALSE)
  expect_warning(run <- dcf_optimize(function(x) sum(x), space = space, task = "plain",
                                     reference = "elsewhere", budget = budget, seed = 1,
                                     memory = memory, progress = FALSE),
                 class = "dcf_warning_reference_ignored")
  expect_null(run$reference)
  expect_identical(dcf_runs(memory)$reference, NA_character_)
})

test_that("a reference that lends nothing is said, before any evaluation", {
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  withr::local_options(dcf.verbose = FALSE)
  suppressWarnings(dcf_optimize(function(x) stop("driver not loaded"), space = space,
                                task = "dead", seed = 1, memory = memory, progress = FALSE,
                                budget = dcf_budget(init = 3, infill = 0, final = 0)))
  calls <- 0
  counted <- function(x) { calls <<- calls + 1; sum(x) }
  budget <- dcf_budget(init = 4, infill = 0, final = 0, transfer = 1)
  for (strategy in c("tl", "ml", "ml+tl")) {
    calls <- 0
    at <- NA
    withCallingHandlers(
      dcf_optimize(counted, space = space, task = paste("from dead", strategy),
                   strategy = strategy, reference = "dead", budget = budget, seed = 2,
                   memory = memory, progress = FALSE),
      dcf_warning_reference_empty = function(w) {
        at <<- calls
        expect_match(conditionMessage(w), "holds nothing")
        invokeRestart("muffleWarning")
      })
    expect_identical(at, 0)
  }
  # A reference with a measured point lends it: no such warning.
  dcf_optimize(counted, space = space, task = "alive", seed = 1, memory = memory,
               progress = FALSE, budget = dcf_budget(init = 3, infill = 0, final = 1))
  expect_no_warning(dcf_optimize(counted, space = space, task = "from alive", strategy = "tl",
                                 reference = "alive", budget = budget, seed = 2,
                                 memory = memory, progress = FALSE),
                    class = "dcf_warning_reference_empty")
  expect_match(conditionMessage(expect_warning(
    dcf_optimize(counted, space = space, task = "from alive ml", strategy = "ml",
                 reference = "alive", budget = budget, seed = 2, memory = memory,
                 progress = FALSE),
    class = "dcf_warning_reference_empty")), "too few for Algorithm 1")
})

test_that("a strategy that transfers points needs a budget that transfers some", {
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  withr::local_options(dcf.verbose = FALSE)
  dcf_optimize(function(x) sum(x), space = space, task = "ref", seed = 1, memory = memory,
               budget = dcf_budget(init = 4, infill = 1, final = 1), progress = FALSE)
  none <- dcf_budget(init = 4, infill = 1, final = 1, transfer = 0)
  calls <- 0
  counted <- function(x) { calls <<- calls + 1; sum(x) }
  for (strategy in c("tl", "ml+tl", "auto")) {
    expect_error(dcf_optimize(counted, space = space, task = "t", strategy = strategy,
                              reference = "ref", budget = none, memory = memory),
                 "transfers none", class = "dcf_error_budget")
  }
  expect_identical(calls, 0)
})

test_that("a task whose object has a label alone takes its reference by label", {
  memory <- local_memory()
  for (nm in c("adult", "iris", "penguins", "wine", "zoo")) {
    dcf_object(nm, label = "tabular", memory = memory)
  }
  dcf_object("mnist", label = "images", memory = memory)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  budget <- dcf_budget(init = 4, infill = 0, final = 1, transfer = 1)
  for (o in c("mnist", "wine", "penguins")) {
    dcf_optimize(function(x) sum(x), space = space, task = paste("tune", o), object = o,
                 budget = budget, seed = 1, memory = memory, progress = FALSE)
  }
  # A tabular task on other parameters, which can't lend to this one.
  dcf_optimize(function(x) sum(x), space = dcf_space(c = c(0, 1), d = c(0, 1)),
               task = "tune zoo", object = "zoo", budget = budget, seed = 1, memory = memory,
               progress = FALSE)
  by_label <- dcf_settings(similarity = "label")
  messages <- character()
  run <- withCallingHandlers(
    dcf_optimize(function(x) sum(x), space = space, task = "tune iris", object = "iris",
                 strategy = "tl", budget = budget, seed = 2, memory = memory,
                 progress = FALSE, settings = by_label),
    message = function(m) {
      messages <<- c(messages, conditionMessage(m))
      invokeRestart("muffleMessage")
    })
  # Of the two tabular tasks that can lend, the first by name; the images task is never a
  # candidate, and only wine, which could have lent too, is said to tie (adult has no task,
  # zoo's task other parameters).
  expect_identical(run$reference, "tune penguins")
  expect_match(messages, "labelled tabular like iris \\(no shape to compare\\) with finished",
               all = FALSE)
  tie <- grep("ties with", messages, value = TRUE)
  expect_length(tie, 1L)
  expect_match(tie, "\"penguins\" ties with \"wine\" with the same label and no shape")
  # By shape there is nothing to compare: refused before any evaluation.
  n <- nrow(dcf_runs(memory))
  expect_error(dcf_optimize(function(x) stop("evaluated"), space = space, task = "tune iris 2",
                            object = "iris", strategy = "tl", budget = budget,
                            memory = memory, progress = FALSE),
               "by = \"label\"", class = "dcf_error_argument")
  expect_identical(nrow(dcf_runs(memory)), n)
  # A label no task of the memory has: no reference, said so.
  dcf_object("speech", label = "audio", memory = memory)
  expect_error(resolve_reference(memory, "tune speech", object = "speech", space = space,
                                 by = "label"),
               class = "dcf_error_reference")
})
