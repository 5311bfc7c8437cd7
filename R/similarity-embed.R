# Point clouds and their PointNet embeddings: surface sampling of OBJ meshes,
# normalisation, and the 1024-d global features that the similarity module compares.

#' Sample a point cloud from a mesh file
#'
#' Draws `n` points uniformly over the surface of a mesh file (Wavefront OBJ, STL or PLY,
#' read by the same reader as the simulation of [grasp_objective()]): a triangle is
#' chosen with probability proportional to its area, then a uniform point inside it.
#' Uses Python with numpy (not torch).
#'
#' @param file Path to a mesh file: OBJ, STL (binary or ASCII) or PLY.
#' @param n Number of points; PointNet in dcf works with 1024. At least 2 when
#'   `normalize` is `TRUE`.
#' @param seed Seed of the sampling. `NULL` draws one from R's random stream; the seed
#'   used is returned as the attribute `"seed"`, so the sample can be replayed.
#' @param normalize Centre the cloud on its mean and scale it into the unit sphere
#'   (see [dcf_normalize_points()]).
#' @returns A numeric matrix with `n` rows and columns `x`, `y`, `z`, with attribute
#'   `"seed"`.
#' @family similarity
#' @export
#' @examplesIf dcf_has_torch()
#' obj <- dcf_library()$file[[1]]
#' pts <- dcf_sample_mesh(obj, n = 256, seed = 1)
#' dim(pts)
dcf_sample_mesh <- function(file, n = 1024, seed = NULL, normalize = TRUE) {
  check_string(file)
  check_count(n, min = 1)
  check_seed(seed)
  check_flag(normalize)
  check_normalizable_count(n, normalize)
  if (!file.exists(file)) {
    dcf_abort("Mesh file {.file {file}} does not exist.", class = "argument")
  }
  if (is.null(seed)) seed <- draw_seed()
  shapes <- dcf_py_module("shapes")
  sampled <- tryCatch(
    shapes$sample_mesh_checked(normalizePath(file), as.integer(n), as.integer(seed), normalize),
    error = function(e) {
      # Python failing to start or import (dcf_error_python) is not a bad mesh. One
      # handler: a second one for it would be nested inside this one, which would catch
      # it again.
      if (inherits(e, "dcf_error")) stop(e)
      dcf_abort("Can't sample points from the mesh {.file {file}}.", class = "mesh",
                parent = e)
    }
  )
  # Why the mesh can't be used comes as grasp_objective()'s check gives it, a sentence that
  # doesn't name the file (the message does), interpolated as a value: a path may hold braces.
  if (!is.null(sampled$problem)) {
    dcf_abort(c("Can't sample points from the mesh {.file {file}}.", x = "{sampled$problem}"),
              class = "mesh")
  }
  pts <- as_point_matrix(sampled$points)
  attr(pts, "seed") <- as.integer(seed)
  pts
}

# One point can't be scaled into the unit sphere: a bad `n`, not a bad mesh.
check_normalizable_count <- function(n, normalize, call = rlang::caller_env()) {
  if (normalize && n < 2) {
    dcf_abort(c("{.arg n} must be at least 2 when {.arg normalize} is `TRUE`, not {n}.",
                i = "A single point can't be scaled into the unit sphere."),
              class = "argument", call = call)
  }
  invisible(n)
}

#' Normalise a point cloud
#'
#' Centres the points on their mean and scales them so that the farthest point lies on
#' the unit sphere, as PointNet expects.
#'
#' @param points A numeric matrix (or data frame) with three columns: x, y, z, taken by
#'   name when they are named x, y and z (in any order), else by position.
#' @returns The normalised matrix, columns `x`, `y`, `z`.
#' @family similarity
#' @export
#' @examples
#' dcf_normalize_points(matrix(runif(30), ncol = 3))
dcf_normalize_points <- function(points) {
  points <- check_points(points)
  centred <- sweep(points, 2, colMeans(points))
  radius <- max(sqrt(rowSums(centred^2)))
  # Coordinates of 1e154 or more overflow when squared (every point then came out at 0):
  # scaled down first, they are normalised alike.
  if (is.infinite(radius)) {
    centred <- centred / max(abs(centred))
    radius <- max(sqrt(rowSums(centred^2)))
  }
  if (!(radius > 0)) {
    dcf_abort("{.arg points} must not all be the same point.", class = "argument")
  }
  as_point_matrix(centred / radius)
}

#' Embed point clouds with PointNet
#'
#' Computes the 1024-d global feature of each point cloud with the PointNet network
#' shipped with dcf (pre-trained on procedural CAD-like shape families and fine-tuned on
#' the reference objects of [dcf_library()]). The network runs in evaluation
#' mode, so a cloud's embedding is deterministic and does not depend on the other clouds
#' of the call. Similar shapes have close embeddings (Euclidean distance).
#'
#' The network was trained with clouds turned about the z axis, as parts lie in a bin, yet
#' an embedding still depends on the turn: a library part turned 90 degrees about z lies 2
#' to 19 from itself unturned (resampling it moves it 0.4 to 3.9), as far as from a sibling
#' of its family, so with all 16 library parts known, 9 of them turned 90 degrees find
#' themselves first and 7 a sibling. Families stay apart: turned 0, 45 or 90 degrees, each
#' of the library's 10 targets finds its right reference among the 6. Register parts as
#' they were exported, not turned, so that siblings compare alike. Which axis is up
#' matters more: export every part with z up, as the library's are; the same part
#' exported with y up lies 11 to 66 apart from itself, farther than from most right
#' references (2 to 44), and 5 of the library's 10 targets then find a wrong one.
#'
#' A cloud of more than `max_points` points is embedded from `max_points` of them, drawn
#' without replacement by a fixed draw (the same cloud always gives the same embedding, and
#' R's random stream is left alone). PointNet's features are maxima over the points, so a
#' denser cloud of a part lies farther from it: 20,000 points of a library part embedded
#' whole lie 1 to 11 from its 1,024-point cloud, and 0.5 to 5.4 subsampled, about as far
#' as a resample. The cost grows with the points too (a million took 6 minutes and 9 GB).
#'
#' Needs Python with numpy and torch and dcf's PointNet weights ([dcf_has_torch()]);
#' otherwise fails with an error of class `dcf_error_python` that says what to do. The
#' option `dcf.torch_threads` (a whole number of at least 1) sets the number of CPU
#' threads torch uses; unset, torch's own setting is left alone.
#'
#' @param points An N x 3 numeric matrix, or a list of them (N may differ between
#'   clouds).
#' @param normalize Normalise each cloud first ([dcf_normalize_points()]); leave `TRUE`
#'   unless the clouds are already normalised.
#' @param model Path to PointNet weights saved by `dcf.pointnet.save_model()`; `NULL`
#'   uses the network shipped with dcf.
#' @param max_points The most points of a cloud that go through the network; PointNet was
#'   trained on clouds of 1024 points.
#' @returns A numeric matrix with one row per cloud (named after the list's names) and
#'   1024 columns.
#' @family similarity
#' @export
#' @examplesIf dcf_has_torch()
#' lib <- dcf_library()
#' clouds <- lapply(lib$file[1:2], dcf_sample_mesh, seed = 1)
#' emb <- dcf_embed(clouds)
#' dim(emb)
#' dist(emb)
dcf_embed <- function(points, normalize = TRUE, model = NULL, max_points = 1024) {
  clouds <- if (is.list(points) && !is.data.frame(points)) points else list(points)
  if (length(clouds) == 0L) {
    dcf_abort("{.arg points} must hold at least one point cloud.", class = "argument")
  }
  check_flag(normalize)
  check_count(max_points, min = 1)
  clouds <- stats::setNames(lapply(seq_along(clouds), function(i) {
    arg <- if (length(clouds) > 1L) sprintf("points[[%d]]", i) else "points"
    subsample_points(check_points(clouds[[i]], arg = arg), max_points)
  }), names(clouds))
  if (normalize) clouds <- lapply(clouds, dcf_normalize_points)
  model <- pointnet_model_file(model)
  pn <- dcf_py_module("pointnet")
  set_torch_threads(pn)
  pointnet_check_weights(pn, model)
  emb <- pn$embed(model, unname(lapply(clouds, unclass)))
  emb <- matrix(as.numeric(emb), nrow = length(clouds))
  rownames(emb) <- names(clouds)
  emb
}

# `n` of the cloud's points, by a fixed draw that leaves R's random stream alone (rows kept
# in their order), or the whole cloud when it has no more.
subsample_points <- function(points, n) {
  if (nrow(points) <= n) return(points)
  keep <- withr::with_seed(1L, sort(sample.int(nrow(points), n)),
                           .rng_kind = "Mersenne-Twister", .rng_normal_kind = "Inversion",
                           .rng_sample_kind = "Rejection")
  points[keep, , drop = FALSE]
}

# The weights file and a stable identifier of the model, stored with each embedding so
# that embeddings of different networks are never compared.
pointnet_model_file <- function(model = NULL, call = rlang::caller_env()) {
  if (is.null(model)) {
    file <- system.file("extdata", "pointnet", "pointnet.pt", package = "dcf")
    if (!nzchar(file)) {
      dcf_abort(c("dcf's PointNet weights ({.file extdata/pointnet/pointnet.pt}) are missing from its installation.",
                  i = "Reinstall dcf, or give {.arg model}: weights saved by {.code dcf.pointnet.save_model()}."),
                class = "python", call = call)
    }
    return(file)
  }
  check_string(model, call = call)
  if (!file.exists(model) || dir.exists(model)) {
    dcf_abort("PointNet weights {.file {model}} do not exist (or are a folder).",
              class = "argument", call = call)
  }
  normalizePath(model)
}

# Loads the weights (cached by Python for the session): a file that isn't PointNet
# weights, or damaged ones, is a classed error naming it, not torch's unpickling error.
pointnet_check_weights <- function(pn, model, call = rlang::caller_env()) {
  tryCatch(pn$model_meta(model), error = function(e) {
    shipped <- identical(model, system.file("extdata", "pointnet", "pointnet.pt", package = "dcf"))
    if (shipped) {
      dcf_abort(c("dcf's PointNet weights {.file {model}} can't be loaded: the file is damaged.",
                  i = "Reinstall dcf."),
                class = "python", call = call, parent = e)
    }
    dcf_abort(c("{.file {model}} can't be loaded as PointNet weights.",
                i = "Give weights saved by {.code dcf.pointnet.save_model()}.",
                i = paste("Weights other than dcf's own are read without running code (torch's",
                          "weights-only loading): a file that holds more than tensors, numbers and",
                          "text, or saved by the {.code save_model()} of dcf 0.1.0, is refused.")),
              class = "argument", call = call, parent = e)
  })
  invisible(model)
}

# The id stored with every embedding: the one its training wrote beside the weights
# (pointnet.json) while that file describes these weights (its SHA-256 is theirs), else one
# from the weights' own digest. Weights replaced beside an old pointnet.json would otherwise
# pass for the old ones, and embeddings of two networks be compared. Ids are kept per
# file, size and time: the shipped weights are 7 MB to digest.
pointnet_model_id <- function(model = NULL) {
  file <- pointnet_model_file(model)
  info <- file.info(file)
  key <- paste(file, info$size, as.numeric(info$mtime))
  if (!identical(the$pointnet_id_key, key)) {
    the$pointnet_id <- pointnet_model_id_of(file)
    the$pointnet_id_key <- key
  }
  the$pointnet_id
}

pointnet_model_id_of <- function(file) {
  digest <- digest::digest(file = file, algo = "sha256")
  meta <- file.path(dirname(file), sub("\\.pt$", ".json", basename(file)))
  if (file.exists(meta)) {
    described <- jsonlite::read_json(meta)
    id <- described$model_id
    if (identical(described$sha256, digest) && is.character(id) && length(id) == 1L) return(id)
  }
  paste0("pointnet-", substr(unname(tools::md5sum(file)), 1, 12))
}

set_torch_threads <- function(pn) {
  threads <- getOption("dcf.torch_threads")
  if (is.null(threads) || identical(the$torch_threads, threads)) return(invisible())
  check_count(threads, min = 1, arg = "options(dcf.torch_threads)")
  pn$set_threads(as.integer(threads))
  the$torch_threads <- threads
}


as_point_matrix <- function(x) {
  x <- matrix(as.numeric(x), ncol = 3L)
  colnames(x) <- c("x", "y", "z")
  x
}
