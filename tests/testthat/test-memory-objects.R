test_memory("an object's point cloud and embedding come back exactly", {
  set.seed(2)
  points <- matrix(stats::rnorm(3 * 512), ncol = 3)
  embedding <- stats::runif(1024)
  id <- memory_objects_save(memory, "mug", points = points, embedding = embedding,
                            model = "pointnet-modelnet40-ft1", label = "cup", source = "ycb")
  got <- memory_objects_get(memory, "mug")
  expect_identical(got$object_id, id)
  expect_identical(unname(got$points), points)
  expect_identical(colnames(got$points), c("x", "y", "z"))
  expect_identical(got$embedding, embedding)
  expect_identical(got$model, "pointnet-modelnet40-ft1")
  expect_identical(got[c("name", "label", "source")],
                   list(name = "mug", label = "cup", source = "ycb"))
  expect_null(memory_objects_get(memory, "bowl"))
})

test_memory("saving an object again updates what is given and keeps the rest", {
  points <- matrix(stats::runif(30), ncol = 3)
  id <- memory_objects_save(memory, "box", points = points, label = "box")
  again <- memory_objects_save(memory, "box", embedding = c(1, 2, 3), model = "m2")
  expect_identical(again, id)
  got <- memory_objects_get(memory, "box")
  expect_identical(unname(got$points), points)
  expect_identical(got$label, "box")
  expect_identical(got$embedding, c(1, 2, 3))
  expect_gte(as.numeric(got$updated_at), as.numeric(got$created_at))

  memory_objects_save(memory, "ball")
  listed <- memory_objects_list(memory, embeddings = TRUE)
  expect_identical(listed$name, c("ball", "box"))
  expect_identical(listed$n_points, c(NA, 10L))
  expect_identical(listed$embedding, list(NULL, c(1, 2, 3)))
  expect_false("embedding" %in% names(memory_objects_list(memory)))
})

test_memory("objects with malformed point clouds or embeddings are refused", {
  expect_error(memory_objects_save(memory, "o", points = matrix(1:4, ncol = 2)),
               class = "dcf_error_argument")
  expect_error(memory_objects_save(memory, "o", points = matrix(c(1, NA, 3), ncol = 3)),
               class = "dcf_error_argument")
  expect_error(memory_objects_save(memory, "o", embedding = c(1, Inf), model = "m"),
               class = "dcf_error_argument")
  expect_error(memory_objects_save(memory, "o", embedding = c(1, 2)),
               class = "dcf_error_argument")
  expect_identical(nrow(memory_objects_list(memory)), 0L)
})

test_memory("objects with malicious names are stored as data", {
  evil <- "x'); DROP TABLE runs; --"
  memory_objects_save(memory, evil, points = diag(3), label = evil)
  expect_identical(memory_objects_get(memory, evil)$label, evil)
  expect_true(DBI::dbExistsTable(memory$con, "runs"))
})

test_memory("objects' times are the memory's clock, and a relabel changes the dashboard's signature", {
  # Saved from a host whose clock runs 10 minutes ahead.
  local({
    local_package_binding("now_seconds", function() as.numeric(Sys.time()) + 600)
    memory_objects_save(memory, "ahead", label = "a")
  })
  memory_objects_save(memory, "plain", label = "x")
  times <- as.numeric(unlist(memory_objects_list(memory)[c("created_at", "updated_at")]))
  expect_lt(diff(range(times)), 60)
  # A time an older dcf wrote from a host ahead stays in the memory: a relabel on a host
  # whose clock is right is still seen.
  db_exec(memory, "UPDATE objects SET updated_at = updated_at + 600 WHERE name = 'ahead'")
  before <- dashboard_signature(memory)
  memory_objects_save(memory, "plain", label = "y")
  expect_false(identical(dashboard_signature(memory), before))
})
