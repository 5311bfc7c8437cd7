test_memory("a task is created once and keeps its id", {
  space <- grasp_space()
  id <- memory_task_ensure(memory, "grasp A", space, object = "A")
  expect_type(id, "integer")
  expect_identical(memory_task_ensure(memory, "grasp A", space), id)
  expect_identical(memory_task_ensure(memory, "grasp A", space, object = "A"), id)
  found <- memory_task_get(memory, "grasp A")
  expect_identical(found$object, "A")
  expect_equal(found$space, space)
  expect_identical(found$space$lower, space$lower)
  expect_null(memory_task_get(memory, "grasp B"))
  expect_identical(memory_tasks(memory)$task, "grasp A")
  expect_identical(memory_tasks(memory)$n_params, 9L)
})

test_memory("a task's space and object can't change", {
  space <- dcf_space(speed = c(0.1, 2), force = c(5, 40))
  memory_task_ensure(memory, "push", space, object = "box")
  moved <- dcf_space(speed = c(0.1, 2), force = c(5, 41))
  expect_error(memory_task_ensure(memory, "push", moved), class = "dcf_error_space")
  swapped <- dcf_space(force = c(5, 40), speed = c(0.1, 2))
  expect_error(memory_task_ensure(memory, "push", swapped), class = "dcf_error_space")
  expect_error(memory_task_ensure(memory, "push", space, object = "ball"),
               "Its object is \"box\"", class = "dcf_error_memory")
  # A refusal leaves nothing behind: neither the object named with the wrong space nor the
  # other object (a typo would stay in the memory as a shapeless object).
  expect_error(memory_task_ensure(memory, "push", moved, object = "crate"),
               class = "dcf_error_space")
  expect_identical(dcf_objects(memory)$name, "box")
  # A task created without its object gets it later.
  memory_task_ensure(memory, "lift", space)
  memory_task_ensure(memory, "lift", space, object = "ball")
  expect_identical(memory_task_get(memory, "lift")$object, "ball")
})

test_memory("parameter names that clash with the readers' columns are refused", {
  expect_error(memory_task_ensure(memory, "t", dcf_space(score = c(0, 1))),
               class = "dcf_error_names")
  expect_error(memory_task_ensure(memory, "t", dcf_space(a = c(0, 1), a_unit = c(0, 1))),
               class = "dcf_error_names")
  # A column of a run's as.data.frame().
  expect_error(memory_task_ensure(memory, "t", dcf_space(proposal = c(0, 1), b = c(0, 1))),
               class = "dcf_error_names")
  expect_null(memory_task_get(memory, "t"))
})

test_memory("malicious task and object names are stored as data", {
  evil <- "x'); DROP TABLE runs; --"
  evil2 <- "Robert\"; DELETE FROM tasks; -- $1 ? :name \\ é"
  space <- dcf_space(a = c(0, 1))
  memory_task_ensure(memory, evil, space, object = evil2)
  memory_task_ensure(memory, evil2, space, object = evil)
  expect_identical(memory_task_get(memory, evil)$object, evil2)
  expect_identical(memory_task_get(memory, evil2)$object, evil)
  expect_true(DBI::dbExistsTable(memory$con, "runs"))
  expect_setequal(memory_tasks(memory)$task, c(evil, evil2))
})

test_memory("task names of up to 500 characters are stored, longer ones refused before any write", {
  longest <- strrep("\U0001F916", 500) # 2000 bytes: still under PostgreSQL's index limit
  id <- memory_task_ensure(memory, longest, dcf_space(a = c(0, 1)))
  expect_identical(memory_task_get(memory, longest)$task_id, id)
  expect_error(memory_task_ensure(memory, paste0(longest, "x"), dcf_space(a = c(0, 1))),
               "at most 500 characters, not 501", class = "dcf_error_argument")
  expect_identical(nrow(memory_tasks(memory)), 1L)
})

test_memory("a task an older dcf stored with a reserved word as a parameter name is read and forgotten, never run", {
  # dcf before 0.2 took `NA` as a name: the task was stored, and its runs died after their
  # initial design. Made here by renaming a parameter in the stored space.
  withr::local_options(dcf.verbose = FALSE)
  space <- dcf_space(x = c(0, 1), NAx = c(0, 1))
  calls <- 0
  f <- function(p) { calls <<- calls + 1; -sum((p - 0.4)^2) }
  expect_error(dcf_optimize(function(p) if (calls >= 3) stop("died") else f(p), space = space,
                            task = "legacy", budget = dcf_budget(init = 5, infill = 1, final = 1),
                            seed = 1, memory = memory, on_error = "stop", progress = FALSE),
               class = "dcf_error_evaluation")
  DBI::dbExecute(memory$con, "UPDATE tasks SET space = REPLACE(space, '\"NAx\"', '\"NA\"')")
  run <- dcf_runs(memory, task = "legacy")$run_id
  calls <- 0
  expect_identical(names(memory_task_get(memory, "legacy")$space$lower), c("x", "NA"))
  expect_identical(nrow(dcf_iterations(memory, task = "legacy")), 4L)
  expect_identical(dcf_status(run, memory)$run_id, run)
  expect_error(dcf_resume(run, f, memory = memory), "reserved word", class = "dcf_error_names")
  expect_error(dcf_ask("legacy", memory = memory), "reserved word", class = "dcf_error_names")
  expect_identical(calls, 0)
  expect_identical(nrow(dcf_iterations(memory, task = "legacy")), 4L)
  # Another task still picks its references and runs.
  dcf_optimize(f, space = space, task = "fresh", budget = dcf_budget(init = 3, infill = 1, final = 1),
               seed = 2, memory = memory, progress = FALSE)
  expect_true(all(c("legacy", "fresh") %in% memory_tasks(memory)$task))
  suppressMessages(dcf_forget(memory, "legacy", force = TRUE))
  expect_identical(memory_tasks(memory)$task, "fresh")
})
