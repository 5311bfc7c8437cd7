test_that("dcf_normalize_points() centres and scales into the unit sphere", {
  pts <- cbind(x = c(1, 3, 5, 7), y = c(2, 2, 2, 10), z = 0)
  out <- dcf_normalize_points(pts)
  expect_equal(colnames(out), c("x", "y", "z"))
  expect_equal(unname(colMeans(out)), c(0, 0, 0))
  expect_equal(max(sqrt(rowSums(out^2))), 1)
  expect_equal(dcf_normalize_points(as.data.frame(pts)), out)
  # Coordinates whose squares overflow are normalised as the same cloud at a usual scale.
  expect_equal(dcf_normalize_points(pts * 1e160), out)
})

test_that("point clouds are checked", {
  expect_error(dcf_normalize_points(matrix(1:4, 2)), class = "dcf_error_argument")
  expect_error(dcf_normalize_points(matrix(c(1, NA, 3), 1)), class = "dcf_error_argument")
  expect_error(dcf_normalize_points(matrix(1, 3, 3)), class = "dcf_error_argument")
  expect_error(dcf_embed(list()), class = "dcf_error_argument")
  expect_error(dcf_embed(letters), class = "dcf_error_argument")
  expect_snapshot(dcf_normalize_points("cloud"), error = TRUE)
})

test_that("dcf_sample_mesh() samples a normalised cloud, reproducibly", {
  skip_if_no_torch()
  file <- dcf_library()$file[[1]]
  a <- dcf_sample_mesh(file, n = 300, seed = 5)
  expect_equal(dim(a), c(300L, 3L))
  expect_equal(colnames(a), c("x", "y", "z"))
  expect_equal(attr(a, "seed"), 5L)
  expect_equal(unname(colMeans(a)), c(0, 0, 0), tolerance = 1e-12)
  expect_equal(max(sqrt(rowSums(a^2))), 1)
  expect_identical(dcf_sample_mesh(file, n = 300, seed = 5), a)
  expect_false(identical(dcf_sample_mesh(file, n = 300, seed = 6), a))
  raw <- dcf_sample_mesh(file, n = 300, seed = 5, normalize = FALSE)
  expect_equal(dcf_normalize_points(raw), unclass_points(a), ignore_attr = TRUE)
  withr::with_seed(1, s1 <- attr(dcf_sample_mesh(file, n = 10), "seed"))
  withr::with_seed(1, s2 <- attr(dcf_sample_mesh(file, n = 10), "seed"))
  expect_identical(s1, s2)
  expect_error(dcf_sample_mesh(tempfile(fileext = ".obj")), class = "dcf_error_argument")
  bad <- withr::local_tempfile(fileext = ".obj")
  writeLines("not a mesh", bad)
  expect_error(dcf_sample_mesh(bad), class = "dcf_error_mesh")
})

test_that("dcf_sample_mesh() reads the part as the simulation does, in any format", {
  skip_if_no_python_numpy()
  obj <- local_box_obj()
  lines <- readLines(obj)
  v <- do.call(rbind, lapply(strsplit(sub("^v ", "", grep("^v ", lines, value = TRUE)), " "),
                             as.numeric))
  f <- do.call(rbind, lapply(strsplit(sub("^f ", "", grep("^f ", lines, value = TRUE)), " "),
                             as.integer))
  stl <- withr::local_tempfile(fileext = ".stl")
  facets <- apply(f, 1, function(t) {
    c("facet normal 0 0 0", "outer loop", sprintf("vertex %.4f %.4f %.4f", v[t, 1], v[t, 2],
                                                    v[t, 3]), "endloop", "endfacet")
  })
  writeLines(c("solid box", facets, "endsolid box"), stl)
  expect_equal(dcf_sample_mesh(stl, n = 50, seed = 3), dcf_sample_mesh(obj, n = 50, seed = 3))
})

test_that("dcf_embed() gives deterministic 1024-d features", {
  skip_if_no_torch()
  lib <- dcf_library()
  clouds <- lapply(stats::setNames(lib$file[1:3], lib$name[1:3]), dcf_sample_mesh,
                   n = 1024, seed = 2)
  emb <- dcf_embed(clouds)
  expect_equal(dim(emb), c(3L, 1024L))
  expect_equal(rownames(emb), lib$name[1:3])
  expect_true(all(emb >= 0))
  one <- dcf_embed(clouds[[2]])
  expect_equal(dim(one), c(1L, 1024L))
  expect_equal(one[1, ], emb[2, ], tolerance = 1e-5)
  expect_identical(dcf_embed(clouds), emb)
  # Normalisation inside dcf_embed(): a moved and scaled cloud embeds the same.
  moved <- clouds[[1]] * 0.05 + 3
  expect_equal(dcf_embed(moved)[1, ], emb[1, ], tolerance = 1e-5)
})

test_that("dcf_embed() uses the given weights file", {
  skip_if_no_torch()
  expect_error(dcf_embed(diag(3), model = tempfile()), class = "dcf_error_argument")
  expect_error(dcf_embed(diag(3), model = tempdir()), class = "dcf_error_argument")
  expect_match(pointnet_model_id(), "^pointnet-dcf-1-[0-9a-f]{12}$")
})

test_that("weights replaced beside their training's pointnet.json get an id of their own", {
  dir <- withr::local_tempdir()
  shipped <- pointnet_model_file()
  copy <- file.path(dir, "pointnet.pt")
  file.copy(shipped, copy)
  file.copy(file.path(dirname(shipped), "pointnet.json"), dir)
  # The json describes these weights: its id.
  expect_identical(pointnet_model_id(copy), pointnet_model_id())
  # Other weights in their place, the json left as it was: the weights' own id.
  bytes <- readBin(copy, "raw", file.size(copy))
  bytes[length(bytes)] <- xor(bytes[length(bytes)], as.raw(1))
  writeBin(bytes, copy)
  Sys.setFileTime(copy, Sys.time() + 5)
  replaced <- pointnet_model_id(copy)
  expect_false(identical(replaced, pointnet_model_id()))
  expect_identical(replaced, paste0("pointnet-", substr(unname(tools::md5sum(copy)), 1, 12)))
})

test_that("weights that don't load are a classed error naming the file, not torch's", {
  skip_if_no_torch()
  garbage <- withr::local_tempfile(fileext = ".pt")
  writeBin(as.raw(c(0xde, 0xad, 0xbe, 0xef, 1:60)), garbage)
  err <- expect_error(dcf_embed(diag(3), model = garbage), class = "dcf_error_argument")
  expect_match(conditionMessage(err), "can't be loaded as PointNet weights", fixed = TRUE)
  file.create(garbage)
  expect_error(dcf_embed(diag(3), model = garbage), class = "dcf_error_argument")
})

test_that("weights from elsewhere are read without running the code a pickle may hold", {
  skip_if_no_torch()
  dir <- withr::local_tempdir()
  evil <- file.path(dir, "evil.pt")
  marker <- file.path(dir, "ran")
  reticulate::py_run_string(sprintf(paste(
    "import torch",
    "class RunsCode:",
    "    def __reduce__(self):",
    "        return (open, (%s, 'w'))",
    "torch.save({'state_dict': {}, 'n_classes': 2, 'meta': RunsCode()}, %s)", sep = "\n"),
    encodeString(marker, quote = "'"), encodeString(evil, quote = "'")))
  err <- expect_error(dcf_embed(diag(3), model = evil), class = "dcf_error_argument")
  expect_match(conditionMessage(err), "read without running code", fixed = TRUE)
  expect_false(file.exists(marker))
  # Weights saved by save_model() load, and the shipped ones too.
  saved <- file.path(dir, "mine.pt")
  pn <- dcf_py_module("pointnet")
  pn$save_model(pn$build_model(3L, seed = 1L), saved, meta = list(classes = c("a", "b", "c"), lr = 0.5))
  expect_identical(dim(dcf_embed(diag(3), model = saved)), c(1L, 1024L))
  expect_identical(jsonlite::fromJSON(pn$model_meta(saved))$lr, 0.5)
  expect_identical(dim(dcf_embed(diag(3))), c(1L, 1024L))
})

test_that("a large cloud is embedded from a fixed subsample of max_points points", {
  skip_if_no_torch()
  dense <- dcf_sample_mesh(dcf_library()$file[[1]], n = 3000, seed = 4)
  withr::local_seed(11)
  before <- .Random.seed
  emb <- dcf_embed(dense)
  # The same draw every time, R's random stream untouched.
  expect_identical(.Random.seed, before)
  expect_identical(dcf_embed(dense), emb)
  expect_equal(emb, dcf_embed(subsample_points(dense, 1024)))
  expect_equal(nrow(subsample_points(dense, 1024)), 1024)
  # Whole, the denser cloud embeds otherwise; a cloud no larger than max_points is whole.
  whole <- dcf_embed(dense, max_points = 3000)
  expect_false(isTRUE(all.equal(whole, emb)))
  expect_identical(subsample_points(dense[1:10, ], 1024), dense[1:10, ])
  expect_error(dcf_embed(dense, max_points = 0), class = "dcf_error_argument")
})

test_that("options(dcf.torch_threads) is checked, not handed to torch as it is", {
  skip_if_no_torch()
  for (bad in list("four", 0, -2, NA, 2.5, TRUE)) {
    withr::local_options(dcf.torch_threads = bad)
    expect_error(dcf_embed(diag(3)), class = "dcf_error_argument",
                 regexp = "options(dcf.torch_threads)", fixed = TRUE)
  }
})

test_that("each target of the library is nearest to its paired reference", {
  skip_if_no_torch()
  lib <- dcf_library()
  clouds <- lapply(seq_len(nrow(lib)), function(i) dcf_sample_mesh(lib$file[[i]], seed = i))
  emb <- dcf_embed(stats::setNames(clouds, lib$name))
  refs <- lib$role == "reference"
  nearest <- vapply(which(!refs), function(i) {
    rank_by_distance(emb[i, ], emb[refs, , drop = FALSE], lib$label[refs])$name
  }, character(1))
  names(nearest) <- lib$name[!refs]
  paired <- stats::setNames(lib$reference[!refs], lib$name[!refs])
  # P1 / P2 (flange_hub / ring_thick) is the paper's poor pair, allowed to differ.
  good <- setdiff(names(paired), "flange_hub")
  expect_equal(nearest[good], paired[good])
})

test_that("dcf_library() lists the 16 objects of the paper's pairing", {
  lib <- dcf_library()
  expect_equal(nrow(lib), 16)
  expect_equal(sum(lib$role == "target"), 10)
  expect_true(all(file.exists(lib$file)))
  targets <- lib[lib$role == "target", ]
  expect_true(all(targets$reference %in% lib$name[lib$role == "reference"]))
  expect_true(all(is.na(lib$reference[lib$role == "reference"])))
  pairs <- stats::setNames(lib$paper_name[match(targets$reference, lib$name)],
                           targets$paper_name)
  expect_equal(pairs[c("A", "C1", "D", "P1", "hammer_j", "m1109", "m1110", "m1111",
                       "m784", "coke")],
               c(A = "C2", C1 = "C2", D = "D'", P1 = "P2", hammer_j = "hammer_t",
                 m1109 = "hammer_t", m1110 = "hammer_t", m1111 = "hammer_t",
                 m784 = "m782", coke = "bathDet"))
})

test_that("dcf_sample_mesh() needs two points to normalise, checked before Python", {
  obj <- local_box_obj()
  expect_error(dcf_sample_mesh(obj, n = 1), class = "dcf_error_argument", "at least 2")
  expect_error(dcf_sample_mesh(obj, n = 0), class = "dcf_error_argument")
  skip_if_no_python_numpy()
  expect_equal(dim(dcf_sample_mesh(obj, n = 1, seed = 1, normalize = FALSE)), c(1L, 3L))
})

test_that("absurd coordinates are a mesh error that says so", {
  skip_if_no_python_numpy()
  huge <- withr::local_tempfile(fileext = ".obj")
  writeLines(c(sprintf("v %g %g %g", 1e160 * c(0, 1, 0, 0), 1e160 * c(0, 0, 1, 0),
                       1e160 * c(0, 0, 0, 1)), "f 1 3 2", "f 1 2 4", "f 1 4 3", "f 2 3 4"),
             huge)
  err <- expect_error(dcf_sample_mesh(huge, n = 10, seed = 1), class = "dcf_error_mesh")
  expect_match(conditionMessage(err), "coordinates as large as")
})

test_that("a mesh that can't be sampled says why as grasp_objective() does, not as Python", {
  # The reason came as the parent error, Python's: "dcf.mesh.MeshError: /x/empty.stl holds
  # no faces", "ValueError: the mesh has no surface area".
  skip_if_no_python_numpy()
  dir <- withr::local_tempdir()
  empty <- file.path(dir, "empty {1}.obj")
  writeLines("# no faces", empty)
  err <- expect_error(dcf_sample_mesh(empty, n = 10, seed = 1), class = "dcf_error_mesh")
  message <- cli::ansi_strip(conditionMessage(err))
  expect_match(message, "Can't sample points from the mesh", fixed = TRUE)
  expect_match(message, "It holds no faces.", fixed = TRUE)
  expect_no_match(message, "MeshError|Error:|Caused by")
  expect_null(err$parent)
  # The file is named once, in the first line, braces and all.
  expect_equal(lengths(regmatches(message, gregexpr("empty {1}.obj", message, fixed = TRUE))),
               1L)
  # The same sentence as the simulation's check gives grasp_objective().
  binpick_reason <- dcf_py_module("shapes")$sample_mesh_checked(normalizePath(empty), 10L, 1L)
  expect_equal(binpick_reason$problem, "It holds no faces.")
  # Coordinates whose areas underflow: no surface, said as the mesh's fault.
  flat <- file.path(dir, "tiny.obj")
  writeLines(c(sprintf("v %g %g %g", 1e-200 * c(0, 1, 0, 0), 1e-200 * c(0, 0, 1, 0),
                       1e-200 * c(0, 0, 0, 1)), "f 1 3 2", "f 1 2 4", "f 1 4 3", "f 2 3 4"),
             flat)
  err <- expect_error(dcf_object("tiny", mesh = flat, memory = local_memory(), seed = 1),
                      class = "dcf_error_mesh")
  message <- cli::ansi_strip(conditionMessage(err))
  expect_match(message, "The mesh has no surface area to sample points from.", fixed = TRUE)
  expect_no_match(message, "ValueError")
})

test_that("a malformed point cloud is refused with what is wrong with it, before Python", {
  expect_error(dcf_embed(matrix(1:4, 2)), "must have 3 columns \\(x, y, z\\); it has 2",
               class = "dcf_error_argument")
  expect_error(dcf_embed(list(matrix(runif(30), 10), matrix(1:4, 2))), "points\\[\\[2\\]\\]",
               class = "dcf_error_argument")
  expect_error(dcf_embed(matrix(numeric(), 0, 3)), "at least one point", class = "dcf_error_argument")
  memory <- local_memory()
  expect_error(dcf_object("flat", points = matrix(1, 5, 2), memory = memory), "it has 2",
               class = "dcf_error_argument")
})
