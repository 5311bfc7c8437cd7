# The semantic memory's objects: a unique name, an optional class label and source, a
# point cloud (N x 3) and a shape embedding with the id of the model that produced it.
# Generic on purpose: dcf_object() and the similarity search are built on these.

# Creates or updates an object; arguments left NULL keep what the memory holds. Returns
# the object's id.
memory_objects_save <- function(memory, name, points = NULL, embedding = NULL, model = NULL,
                                label = NULL, source = NULL, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_string(name, call = call)
  check_string(label, allow_null = TRUE, call = call)
  check_string(source, allow_null = TRUE, call = call)
  points <- memory_check_points(points, call)
  embedding <- memory_check_embedding(embedding, model, call)
  params <- list(
    name, sql_value(label), sql_value(source),
    if (is.null(points)) NA_character_ else json_array(json_rows(points)),
    if (is.null(points)) NA_integer_ else nrow(points),
    if (is.null(embedding)) NA_character_ else json_numbers(embedding),
    sql_value(model)
  )
  # Times by the memory's clock (see db_now()), whatever this host's says.
  now <- memory_dialect(memory)$now_sql
  sql <- paste(
    "INSERT INTO objects (name, label, source, points, n_points, embedding, embedding_model,",
    "created_at, updated_at) VALUES ($1, $2, $3, $4, $5, $6, $7,", now, ",", now, ")",
    "ON CONFLICT (name) DO UPDATE SET",
    "label = COALESCE(excluded.label, objects.label),",
    "source = COALESCE(excluded.source, objects.source),",
    "points = COALESCE(excluded.points, objects.points),",
    "n_points = COALESCE(excluded.n_points, objects.n_points),",
    "embedding = COALESCE(excluded.embedding, objects.embedding),",
    "embedding_model = COALESCE(excluded.embedding_model, objects.embedding_model),",
    "updated_at = excluded.updated_at"
  )
  memory_do(memory, transaction = TRUE, call = call, function() {
    db_insert_id(memory, sql, params, "object_id")
  })
}

# Replaces an object's embedding by one of the current network, unless the object changed
# since it was read (re-registered: its embedding is then already current). Returns whether
# a row was updated.
memory_objects_update_embedding <- function(memory, name, embedding, model, from_model) {
  now <- memory_dialect(memory)$now_sql
  sql <- paste(
    "UPDATE objects SET embedding = $1, embedding_model = $2, updated_at =", now,
    "WHERE name = $3 AND (embedding_model = $4 OR (embedding_model IS NULL AND $4 IS NULL))"
  )
  params <- list(json_numbers(embedding), model, name, sql_value(from_model))
  memory_do(memory, transaction = TRUE, function() db_exec(memory, sql, params)) > 0L
}

memory_check_points <- function(points, call) {
  if (is.null(points)) return(NULL)
  check_points(points, arg = "points", call = call)
}

memory_check_embedding <- function(embedding, model, call) {
  if (is.null(embedding)) return(NULL)
  if (!(is.numeric(embedding) && length(embedding) > 0L && all(is.finite(embedding)))) {
    dcf_abort("{.arg embedding} must be a vector of finite numbers.", class = "argument",
              call = call)
  }
  check_string(model, call = call)
  as.double(embedding)
}

# An object that an unknown name refers to (a task of a new object): a name only.
memory_object_ensure <- function(memory, name) {
  now <- memory_dialect(memory)$now_sql
  db_exec(memory, paste(
    "INSERT INTO objects (name, created_at, updated_at) VALUES ($1,", now, ",", now, ")",
    "ON CONFLICT (name) DO NOTHING"
  ), list(name))
  as.integer(db_get(memory, "SELECT object_id FROM objects WHERE name = $1", list(name))[[1]])
}

# All objects, by name; `embeddings = TRUE` adds their embeddings as a list column.
memory_objects_list <- function(memory, embeddings = FALSE, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  cols <- paste("object_id, name, label, source, n_points, embedding_model, created_at,",
                "updated_at", if (embeddings) ", embedding")
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT", cols, "FROM objects ORDER BY name"))
  })
  rows$created_at <- as_time(rows$created_at)
  rows$updated_at <- as_time(rows$updated_at)
  if (embeddings) {
    rows$embedding <- lapply(rows$embedding, function(e) {
      if (is.na(e)) NULL else json_parse_numbers(e)
    })
  }
  rows
}

# One object as a list (points: an N x 3 matrix with columns x, y, z), or NULL when the
# memory doesn't know it.
memory_objects_get <- function(memory, name, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_string(name, call = call)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, "SELECT * FROM objects WHERE name = $1", list(name))
  })
  if (nrow(row) == 0L) return(NULL)
  points <- NULL
  if (!is.na(row$points)) {
    points <- matrix(json_parse_numbers(row$points), ncol = 3L, byrow = TRUE,
                     dimnames = list(NULL, c("x", "y", "z")))
  }
  list(
    object_id = as.integer(row$object_id), name = row$name, label = row$label,
    source = row$source, points = points,
    embedding = if (is.na(row$embedding)) NULL else json_parse_numbers(row$embedding),
    model = row$embedding_model,
    created_at = as_time(row$created_at), updated_at = as_time(row$updated_at)
  )
}
