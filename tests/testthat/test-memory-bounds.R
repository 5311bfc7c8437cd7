test_memory("reduced bounds come back as saved, the latest first", {
  first <- structure(list(lower = c(p1 = 0.1, p2 = 0), upper = c(p1 = 0.8, p2 = 1 / 3),
                          reduced = c(p1 = TRUE, p2 = TRUE)), class = "dcf_bounds")
  id <- memory_bounds_save(memory, "grasp A", first, settings = list(top = 0.35, alpha = 0.15),
                           n_evaluations = 180L)
  expect_type(id, "integer")
  expect_identical(memory_bounds_load(memory, "grasp A"), first)
  second <- first
  second$lower[["p1"]] <- 0.2
  memory_bounds_save(memory, "grasp A", second, settings = list(top = 0.35, alpha = 0.15))
  expect_identical(memory_bounds_load(memory, "grasp A"), second)
  expect_null(memory_bounds_load(memory, "grasp B"))

  group <- memory_bounds_save(memory, "flat objects", first, tasks = c("grasp A", "grasp C"))
  listed <- memory_bounds_list(memory)
  expect_identical(listed$scope, c("flat objects", "grasp A", "grasp A"))
  expect_identical(listed$tasks[[1]], c("grasp A", "grasp C"))
  expect_identical(listed$n_evaluations, c(NA, NA, 180L))
  expect_identical(listed$settings[[3]], list(top = 0.35, alpha = 0.15))
  expect_identical(listed$bounds[[2]], second)
  expect_identical(memory_bounds_list(memory, "grasp A")$bounds_id[[2]], id)
})

test_memory("malformed bounds are refused", {
  expect_error(memory_bounds_save(memory, "t", 0.5), class = "dcf_error_argument")
  expect_error(memory_bounds_save(memory, "t", list(), tasks = character()),
               class = "dcf_error_argument")
  expect_error(memory_bounds_save(memory, "t", list(), n_evaluations = -1),
               class = "dcf_error_argument")
  expect_identical(nrow(memory_bounds_list(memory)), 0L)
})

test_memory("the latest bounds are the last saved, whatever the saving hosts' clocks say", {
  older <- structure(list(lower = c(p1 = 0.1), upper = c(p1 = 0.8)), class = "dcf_bounds")
  newer <- structure(list(lower = c(p1 = 0.2), upper = c(p1 = 0.7)), class = "dcf_bounds")
  # The first analysis is saved from a host whose clock runs 10 minutes ahead.
  local({
    local_package_binding("now_seconds", function() as.numeric(Sys.time()) + 600)
    memory_bounds_save(memory, "grasp A", older)
  })
  memory_bounds_save(memory, "grasp A", newer)
  expect_identical(memory_bounds_load(memory, "grasp A"), newer)
  listed <- memory_bounds_list(memory, "grasp A")
  expect_identical(unclass(listed$bounds), list(newer, older))
  expect_lt(abs(diff(as.numeric(listed$created_at))), 60)
})
