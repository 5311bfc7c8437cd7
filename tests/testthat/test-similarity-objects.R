register_library <- function(memory, names) {
  lib <- dcf_library()
  for (nm in names) {
    i <- match(nm, lib$name)
    dcf_object(nm, mesh = lib$file[[i]], label = lib$label[[i]], memory = memory, seed = i)
  }
  invisible(lib)
}

test_that("dcf_object() registers a mesh: points, embedding, model and label", {
  skip_if_no_torch()
  memory <- local_memory()
  lib <- dcf_library()
  obj <- dcf_object("hammer_claw", mesh = lib$file[lib$name == "hammer_claw"],
                    label = "hammer", memory = memory, seed = 3)
  expect_s3_class(obj, "dcf_object")
  expect_equal(dim(obj$points), c(1024L, 3L))
  expect_length(obj$embedding, 1024)
  expect_equal(obj$model, pointnet_model_id())
  expect_equal(obj$label, "hammer")
  expect_equal(obj$embedding, dcf_embed(obj$points)[1, ], tolerance = 1e-6)
  stored <- memory_objects_get(memory, "hammer_claw")
  expect_equal(stored$points, obj$points, ignore_attr = TRUE)
  expect_equal(stored$embedding, obj$embedding)
  expect_equal(stored$model, obj$model)
  listed <- dcf_objects(memory)
  expect_equal(listed$name, "hammer_claw")
  expect_equal(listed$label, "hammer")
  expect_equal(listed$n_points, 1024)
  expect_match(format(obj)[[1]], "hammer_claw")
})

test_that("dcf_object() takes a point cloud and normalises it", {
  skip_if_no_torch()
  memory <- local_memory()
  pts <- dcf_sample_mesh(dcf_library()$file[[1]], seed = 1, normalize = FALSE)
  obj <- dcf_object("tube", points = pts * 10 + 1, memory = memory)
  expect_equal(obj$source, "points")
  expect_true(is.na(obj$label))
  expect_equal(max(sqrt(rowSums(obj$points^2))), 1)
  expect_equal(obj$points, dcf_normalize_points(pts), ignore_attr = TRUE)
})

test_that("dcf_object() keeps n points of a larger cloud, the ones it embeds", {
  skip_if_no_torch()
  memory <- local_memory()
  dense <- dcf_sample_mesh(dcf_library()$file[[1]], n = 2000, seed = 5)
  obj <- dcf_object("tube", points = dense, n = 600, memory = memory)
  expect_equal(nrow(obj$points), 600)
  expect_equal(dcf_objects(memory)$n_points, 600)
  expect_equal(obj$embedding, dcf_embed(obj$points, normalize = FALSE, max_points = 600)[1, ])
  expect_equal(obj$points, dcf_normalize_points(subsample_points(dense, 600)),
               ignore_attr = TRUE)
})

test_that("dcf_object() wants exactly one of mesh and points", {
  memory <- local_memory()
  expect_error(dcf_object("x", memory = memory), class = "dcf_error_argument")
  expect_error(dcf_object("x", mesh = "a.obj", points = diag(3), memory = memory),
               class = "dcf_error_argument")
  expect_error(dcf_object("x", points = diag(3), memory = "memory"),
               class = "dcf_error_argument")
  # Errors name dcf_object()'s own arguments, and a seed is checked with points too (before
  # any Python starts: these need no torch).
  expect_error(dcf_object("x", mesh = 1, memory = memory), "`mesh`", class = "dcf_error_argument")
  expect_error(dcf_object("x", mesh = " ", memory = memory), "`mesh`",
               class = "dcf_error_argument")
  for (seed in list("abc", c(1, 2), function(x) x, 1e308)) {
    expect_error(dcf_object("x", points = diag(3), seed = seed, memory = memory), "`seed`",
                 class = "dcf_error_seed")
  }
  expect_identical(nrow(dcf_objects(memory)), 0L)
})

test_that("dcf_similar() finds a target's paired reference", {
  skip_if_no_torch()
  memory <- local_memory()
  lib <- register_library(memory, c("hammer_claw", "mug_wide", "bottle_detergent",
                                    "elbow_tube_90", "hammer_mallet", "mug_tall"))
  top <- dcf_similar("hammer_mallet", memory)
  expect_named(top, c("name", "distance", "label"))
  expect_equal(top$name, "hammer_claw")
  expect_equal(top$label, "hammer")
  all <- dcf_similar("mug_tall", memory, k = 10)
  expect_equal(nrow(all), 5)
  expect_equal(all$name[[1]], "mug_wide")
  expect_false("mug_tall" %in% all$name)
  expect_true(all(diff(all$distance) >= 0))
  emb <- memory_objects_get(memory, "mug_tall")$embedding
  ref <- memory_objects_get(memory, "mug_wide")$embedding
  expect_equal(all$distance[[1]], sqrt(sum((emb - ref)^2)))
})

test_that("dcf_similar(by = 'label') puts the same label first", {
  skip_if_no_torch()
  memory <- local_memory()
  lib <- dcf_library()
  register_library(memory, c("mug_wide", "bottle_detergent"))
  # A hammer labelled "mug" on purpose: the label wins over the shape.
  dcf_object("odd", mesh = lib$file[lib$name == "hammer_slim"], label = "mug",
             memory = memory, seed = 1)
  by_label <- dcf_similar("odd", memory, k = 2, by = "label")
  expect_equal(by_label$name[[1]], "mug_wide")
  expect_equal(by_label$label[[1]], "mug")
})

test_that("dcf_similar() skips shapeless objects and re-embeds other models' embeddings", {
  skip_if_no_torch()
  memory <- local_memory()
  register_library(memory, c("hammer_claw", "hammer_slim"))
  memory_object_ensure(memory, "unknown_part")
  slim <- memory_objects_get(memory, "hammer_slim")
  memory_objects_save(memory, "old_model", points = slim$points, embedding = rep(0, 1024),
                      model = "pointnet-older")
  out <- dcf_similar("hammer_claw", memory, k = 5)
  expect_false("unknown_part" %in% out$name)
  expect_equal(out$distance[out$name == "old_model"], out$distance[out$name == "hammer_slim"],
               tolerance = 1e-6)
  expect_error(dcf_similar("unknown_part", memory), class = "dcf_error_argument")
  expect_error(dcf_similar("never_seen", memory), class = "dcf_error_argument")
  # The recomputed embedding is stored: the next query needs no network for it.
  stored <- memory_objects_get(memory, "old_model")
  expect_identical(stored$model, pointnet_model_id())
  expect_equal(stored$embedding, slim$embedding, tolerance = 1e-6)
})

test_that("a read-only memory re-embeds an old model's object without storing it", {
  skip_if_no_torch()
  url <- paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite"))
  memory <- local_memory(url)
  register_library(memory, c("hammer_claw", "hammer_slim"))
  slim <- memory_objects_get(memory, "hammer_slim")
  memory_objects_save(memory, "old_model", points = slim$points, embedding = rep(0, 1024),
                      model = "pointnet-older")
  reader <- memory_open_read_only(url)
  withr::defer(dcf_memory_close(reader))
  out <- dcf_similar("hammer_claw", reader, k = 3)
  expect_equal(out$distance[out$name == "old_model"], out$distance[out$name == "hammer_slim"],
               tolerance = 1e-6)
  expect_identical(memory_objects_get(memory, "old_model")$model, "pointnet-older")
  # An object registered again since it was read keeps its new embedding.
  expect_false(memory_objects_update_embedding(memory, "old_model", rep(1, 1024),
                                               pointnet_model_id(), from_model = "other"))
})

test_that("dcf_object() registers an object by its label alone, with no Python", {
  memory <- local_memory()
  obj <- dcf_object("iris", label = "tabular", memory = memory)
  expect_s3_class(obj, "dcf_object")
  expect_identical(obj$label, "tabular")
  expect_null(obj$points)
  expect_null(obj$embedding)
  expect_true(is.na(obj$source))
  expect_match(format(obj), "no shape: ranked by its label only", all = FALSE)
  listed <- dcf_objects(memory)
  expect_identical(listed$label, "tabular")
  expect_true(is.na(listed$n_points))
  # An object the memory met as a task's object gets its label.
  memory_object_ensure(memory, "penguins")
  expect_identical(dcf_object("penguins", label = "tabular", memory = memory)$label, "tabular")
  expect_error(dcf_object("mnist", memory = memory), "a shape or a class label",
               class = "dcf_error_argument")
  expect_false("mnist" %in% dcf_objects(memory)$name)
})

test_that("objects known by a label alone are ranked by label, by name within it", {
  memory <- local_memory()
  for (nm in c("penguins", "iris", "wine")) dcf_object(nm, label = "tabular", memory = memory)
  dcf_object("mnist", label = "images", memory = memory)
  ranked <- dcf_similar("wine", memory, k = Inf, by = "label")
  expect_identical(ranked$name, c("iris", "penguins"))
  expect_true(all(is.na(ranked$distance)))
  expect_identical(ranked$label, c("tabular", "tabular"))
  expect_error(dcf_similar("wine", memory, by = "shape"),
               "label \"tabular\" only.*by = \"label\"", class = "dcf_error_argument")
  expect_error(dcf_similar("unregistered", memory, by = "label"), class = "dcf_error_argument")
})

test_that("a label alone relabels a shape, and shapes rank before label-only objects", {
  skip_if_no_torch()
  memory <- local_memory()
  register_library(memory, c("mug_wide", "hammer_claw"))
  shape <- memory_objects_get(memory, "mug_wide")
  relabelled <- dcf_object("mug_wide", label = "cup", memory = memory)
  expect_identical(relabelled$label, "cup")
  expect_equal(relabelled$points, shape$points)
  expect_equal(memory_objects_get(memory, "mug_wide")$embedding, shape$embedding)
  dcf_object("cup_unscanned", label = "cup", memory = memory)
  lib <- dcf_library()
  dcf_object("new_cup", mesh = lib$file[lib$name == "mug_tall"], label = "cup",
             memory = memory, seed = 1)
  ranked <- dcf_similar("new_cup", memory, k = Inf, by = "label")
  expect_identical(ranked$name, c("mug_wide", "cup_unscanned", "hammer_claw"))
  expect_identical(is.na(ranked$distance), c(FALSE, TRUE, FALSE))
  expect_false("cup_unscanned" %in% dcf_similar("new_cup", memory, k = Inf)$name)
})

test_that("an object alone in the memory, or among shapeless ones, has no similar one by shape", {
  memory <- local_memory()
  memory_objects_save(memory, "only", embedding = c(1, 0, 0), model = pointnet_model_id(),
                      label = "part")
  alone <- dcf_similar("only", memory, k = Inf)
  expect_identical(nrow(alone), 0L)
  expect_named(alone, c("name", "distance", "label"))
  dcf_object("unscanned", label = "part", memory = memory)
  expect_identical(nrow(dcf_similar("only", memory, k = Inf)), 0L)
  expect_identical(dcf_similar("only", memory, k = Inf, by = "label")$name, "unscanned")
})
