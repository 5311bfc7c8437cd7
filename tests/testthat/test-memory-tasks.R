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
