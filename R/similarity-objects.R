# Objects in the semantic memory: registering a shape (point cloud, embedding, label) or a
# class label alone, listing what the memory knows, and finding the known objects most
# similar to one. Storage is the memory's job (memory_objects_save/get/list in
# R/memory-objects.R).

#' Register an object in the semantic memory
#'
#' Samples `n` points uniformly by area over the surface of a mesh (or takes a point
#' cloud), normalises them (centre, unit sphere), computes their PointNet embedding and
#' stores the cloud, the embedding, the id of the network and the label in the memory.
#' Registering a name again replaces its shape; a `NULL` label keeps the stored one.
#'
#' An object can also be known by its class `label` alone, with neither `mesh` nor
#' `points`: the paper's alternative of a label given by a person, for tasks whose
#' "object" has no shape to scan (a kind of dataset a model is tuned on, a family of
#' controllers) or before a part is scanned. [dcf_similar()] ranks such objects by label
#' only (`by = "label"`, [dcf_settings()]`(similarity = "label")` for a run), and no
#' Python is needed. Giving only a label for an object that has a shape relabels it and
#' keeps the shape.
#'
#' @param name The object's unique name, for instance `"hammer_claw"`.
#' @param mesh Path to a mesh file (OBJ, STL or PLY, see [dcf_sample_mesh()]), exported with
#'   z up as the library's parts are (see [dcf_embed()]: which axis is up changes the
#'   embedding). Give `mesh`, `points`, or neither for an object known by its `label`
#'   alone.
#' @param points An N x 3 numeric matrix or data frame (x, y, z: by name when its columns
#'   are named x, y and z in any order, else by position).
#' @param label An optional class label, such as `"hammer"`; [dcf_similar()] can rank
#'   objects of the same label first. Required when there is no `mesh` nor `points`.
#' @param memory A memory from [dcf_memory()].
#' @param n Number of points sampled from `mesh`, and the most points kept of `points`
#'   (a larger cloud is subsampled by a fixed draw, as [dcf_embed()] does: the stored cloud
#'   is the one embedded).
#' @param seed Seed of the sampling from `mesh` (see [dcf_sample_mesh()]); the stored
#'   points make the embedding reproducible whatever the seed.
#' @returns A `dcf_object`: a list with `name`, `label`, `source` (the mesh file or
#'   `"points"`), `points` (the normalised cloud), `embedding` (1024 numbers) and `model`
#'   (the network's id), invisibly. An object known by its label alone has `NULL` points
#'   and embedding, and `NA` source and model.
#' @family similarity
#' @export
#' @examplesIf dcf_has_torch()
#' memory <- dcf_memory("sqlite::memory:")
#' lib <- dcf_library()
#' for (i in seq_len(3)) {
#'   dcf_object(lib$name[[i]], mesh = lib$file[[i]], label = lib$label[[i]],
#'              memory = memory, seed = 1)
#' }
#' dcf_objects(memory)
#' dcf_similar(lib$name[[1]], memory)
#' dcf_memory_close(memory)
#' @examples
#' # Objects with no shape, known by a class label: datasets a model is tuned on.
#' memory <- dcf_memory("sqlite::memory:")
#' dcf_object("iris", label = "tabular", memory = memory)
#' dcf_object("penguins", label = "tabular", memory = memory)
#' dcf_similar("penguins", memory, by = "label")
#' dcf_memory_close(memory)
dcf_object <- function(name, mesh = NULL, points = NULL, label = NULL, memory,
                       n = 1024, seed = NULL) {
  check_string(name)
  check_string(label, allow_null = TRUE)
  check_memory(memory)
  # Checked here, not only by dcf_sample_mesh(): its errors would name its own `file`, and
  # a seed given with points (where it draws nothing) would go unchecked.
  check_string(mesh, allow_null = TRUE)
  check_seed(seed)
  if (!is.null(mesh) && !is.null(points)) {
    dcf_abort("Give one of {.arg mesh} (a mesh file) and {.arg points} (a matrix), not both.",
              class = "argument")
  }
  if (is.null(mesh) && is.null(points)) {
    return(invisible(register_label_only(name, label, memory)))
  }
  if (!is.null(mesh)) {
    points <- dcf_sample_mesh(mesh, n = n, seed = seed)
    source <- normalizePath(mesh)
  } else {
    check_count(n, min = 2)
    points <- dcf_normalize_points(subsample_points(check_points(points), n))
    source <- "points"
  }
  embedding <- dcf_embed(points, normalize = FALSE, max_points = nrow(points))[1, ]
  model <- pointnet_model_id()
  memory_objects_save(memory, name, points = unclass_points(points), embedding = embedding,
                      model = model, label = label, source = source)
  stored <- memory_objects_get(memory, name)
  obj <- new_dcf_object(name, stored$label, source, unclass_points(points), embedding, model)
  invisible(obj)
}

# An object known by its class label alone, or a new label for a known one: the memory
# keeps the shape it may have (memory_objects_save() leaves what it is not given).
register_label_only <- function(name, label, memory, call = rlang::caller_env()) {
  if (is.null(label)) {
    dcf_abort(c("Give the object {.val {name}} a shape or a class label.",
                i = "A shape: {.arg mesh} (a mesh file) or {.arg points} (a matrix); a label alone: {.arg label}, for example {.code label = \"mug\"}."),
              class = "argument", call = call)
  }
  memory_objects_save(memory, name, label = label, call = call)
  stored <- memory_objects_get(memory, name, call = call)
  new_dcf_object(name, stored$label, stored$source, stored$points, stored$embedding,
                 stored$model)
}

new_dcf_object <- function(name, label, source, points, embedding, model) {
  label <- if (is.null(label) || (length(label) == 1L && is.na(label))) NA_character_
           else label
  structure(list(name = name, label = label, source = source %||% NA_character_,
                 points = points, embedding = embedding, model = model),
            class = "dcf_object")
}

unclass_points <- function(points) {
  attr(points, "seed") <- NULL
  points
}

#' @export
format.dcf_object <- function(x, ...) {
  label <- if (is.na(x$label)) "no label" else paste0("label \"", x$label, "\"")
  header <- sprintf("<dcf_object> %s (%s)", x$name, label)
  if (is.null(x$points)) {
    return(c(header, "  no shape: ranked by its label only (dcf_similar(by = \"label\"))"))
  }
  c(header,
    sprintf("  %d points, %d-d embedding from %s", nrow(x$points), length(x$embedding),
            x$model),
    sprintf("  source: %s", x$source))
}

#' @export
print.dcf_object <- function(x, ...) {
  cli::cat_line(format(x, ...))
  invisible(x)
}

#' List the objects the memory knows
#'
#' @inheritParams dcf_object
#' @returns A data frame with one row per object, ordered by name: `name`, `label`,
#'   `source`, `n_points`, `embedding_model` and the creation and update times. Objects
#'   that tasks refer to but that were never registered, and objects known by a label
#'   alone, have no points nor embedding.
#' @family similarity
#' @export
#' @examplesIf dcf_has_torch()
#' memory <- dcf_memory("sqlite::memory:")
#' dcf_object("cube", points = as.matrix(expand.grid(x = 0:1, y = 0:1, z = 0:1)),
#'            label = "box", memory = memory)
#' dcf_objects(memory)
#' dcf_memory_close(memory)
dcf_objects <- function(memory) {
  check_memory(memory)
  objects <- memory_objects_list(memory)
  objects[setdiff(names(objects), "object_id")]
}

#' Find the known objects most similar to one
#'
#' Ranks the other objects of the memory by the Euclidean distance between their
#' PointNet global features and those of `object` (the paper's visual similarity:
#' the smaller the distance, the more similar), or puts the objects sharing its label
#' first (`by = "label"`, the paper's alternative of a class label given by a person).
#' Embeddings made by another network than the current one are recomputed from the
#' stored points. Objects without a shape (known by a label alone, see [dcf_object()])
#' can be ranked by label only: with `by = "label"`, those of the query's label come after
#' the ones with a shape, in the order of their names; elsewhere they are left out. A query
#' known by its label alone has no distance to any object: with `by = "label"`, the objects
#' of its label come in the order of their names, with a shape or not.
#'
#' @param object The name of a registered object.
#' @inheritParams dcf_object
#' @param k How many objects to return (fewer when the memory knows fewer);
#'   `Inf` ranks them all.
#' @param by `"shape"` ranks by distance only; `"label"` ranks the objects with the
#'   same label first, each group by distance.
#' @returns A data frame of at most `k` rows, most similar first: `name`, `distance`
#'   (Euclidean distance of global features; `NA` where either object has no shape) and
#'   `label`. Objects at the same distance (the same shape, registered twice) are in the
#'   order of their names (in byte order, whatever the session's locale), so the ranking
#'   is the same in every memory and session; a reference chosen by similarity says when
#'   it won such a tie.
#' @family similarity
#' @export
#' @examplesIf dcf_has_torch()
#' memory <- dcf_memory("sqlite::memory:")
#' lib <- dcf_library()
#' refs <- lib[lib$role == "reference", ]
#' for (i in seq_len(nrow(refs))) {
#'   dcf_object(refs$name[[i]], mesh = refs$file[[i]], label = refs$label[[i]],
#'              memory = memory, seed = 1)
#' }
#' dcf_object("hammer_mallet", mesh = lib$file[lib$name == "hammer_mallet"],
#'            label = "hammer", memory = memory, seed = 1)
#' dcf_similar("hammer_mallet", memory, k = 3)
#' dcf_memory_close(memory)
dcf_similar <- function(object, memory, k = 1, by = c("shape", "label")) {
  check_string(object)
  check_memory(memory)
  if (!identical(k, Inf)) check_count(k, min = 1)
  by <- arg_match_dcf(by)
  query <- similar_query(memory, object, by)
  known <- memory_objects_list(memory, embeddings = TRUE)
  known <- known[known$name != object, , drop = FALSE]
  rank_by_distance(query$feature, candidate_features(memory, known, query$feature),
                   known$label, by = by, k = k, query_label = query$label)
}

# What the query object is compared by: its current embedding (NULL when it has no shape)
# and its label. An object with neither can't be compared, nor one with a label alone by
# shape.
similar_query <- function(memory, object, by, call = rlang::caller_env()) {
  query <- memory_objects_get(memory, object, call = call)
  label <- if (is.null(query$label)) NA_character_ else query$label
  shaped <- !is.null(query) && !(is.null(query$points) && is.null(query$embedding))
  if (!shaped && (is.na(label) || by == "shape")) {
    hint <- if (is.na(label)) {
      c(i = "Register it first with {.fn dcf_object}: a mesh, a point cloud or a class label.")
    } else {
      c(i = "It has the label {.val {label}} only: rank it by label with {.code by = \"label\"} ({.code dcf_settings(similarity = \"label\")} in a run, {.code --similarity label} on the command line), or name the reference.")
    }
    dcf_abort(c("The memory knows no shape for the object {.val {object}}.", hint),
              class = "argument", call = call)
  }
  if (!shaped) return(list(feature = NULL, label = label))
  model <- pointnet_model_id()
  known <- data.frame(name = object, embedding_model = query$model, stringsAsFactors = FALSE)
  list(feature = current_embeddings(memory, known, model, list(query$embedding))[[1]],
       label = label)
}

# One row of features per known object, in their order: the current embedding, or NA for an
# object without a shape. A query without a shape needs no embedding (nor Python).
candidate_features <- function(memory, known, query, call = rlang::caller_env()) {
  n <- nrow(known)
  if (is.null(query)) return(matrix(NA_real_, n, 1L, dimnames = list(known$name, NULL)))
  d <- length(query)
  features <- current_embeddings(memory, known, pointnet_model_id())
  other <- lengths(features) > 0L & lengths(features) != d
  if (any(other)) {
    dcf_abort("The query has {d} features, the object{?s} {.val {known$name[other]}} {length(features[other][[1]])}.",
              class = "argument", call = call)
  }
  features[lengths(features) == 0L] <- list(rep(NA_real_, d))
  matrix(as.numeric(unlist(features)), n, d, byrow = TRUE, dimnames = list(known$name, NULL))
}

# Embeddings by the current network: the stored ones when they come from it, otherwise
# recomputed from the stored points (NULL for objects without points) and stored, so that
# after an upgrade of the network only the first query pays for them (every query did: 8 s
# with 40 objects).
current_embeddings <- function(memory, known, model, embeddings = known$embedding) {
  lapply(seq_len(nrow(known)), function(i) {
    e <- embeddings[[i]]
    if (!is.null(e) && identical(known$embedding_model[[i]], model)) return(e)
    points <- memory_objects_get(memory, known$name[[i]])$points
    if (is.null(points)) return(NULL)
    e <- dcf_embed(points, normalize = FALSE, max_points = nrow(points))[1, ]
    remember_embedding(memory, known$name[[i]], e, model, known$embedding_model[[i]])
    e
  })
}

# A recomputed embedding is a cache: a memory opened read-only (the dashboard), or one that
# can't take the write now, still answers the query, and the next query recomputes it.
remember_embedding <- function(memory, name, embedding, model, from_model) {
  if (isTRUE(memory$read_only)) return(invisible(FALSE))
  stored <- tryCatch(memory_objects_update_embedding(memory, name, embedding, model, from_model),
                     dcf_error_memory = function(e) FALSE)
  invisible(stored)
}

