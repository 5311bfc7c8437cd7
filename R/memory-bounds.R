# The procedural memory's reduced bounds: what a meta-learning analysis of a task, or of a
# group of tasks, concluded, with the settings and the number of evaluations behind it.
# Each analysis adds a row; loading gives the latest of a scope.

# `task` names the scope: a task, or a group such as "flat objects". `bounds_list` is stored
# exactly (a dcf_bounds object comes back identical, class included). `tasks` are the
# tasks whose evaluations were analysed. Returns the new row's id.
memory_bounds_save <- function(memory, task, bounds_list, settings = list(),
                               n_evaluations = NA, tasks = task,
                               call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_string(task, call = call)
  if (!is.list(bounds_list)) {
    dcf_abort("{.arg bounds_list} must be a list, not {.obj_type_friendly {bounds_list}}.",
              class = "argument", call = call)
  }
  if (!(is.character(tasks) && length(tasks) > 0L && !anyNA(tasks))) {
    dcf_abort("{.arg tasks} must be the names of the tasks analysed.", class = "argument",
              call = call)
  }
  if (!(length(n_evaluations) == 1L && is.na(n_evaluations))) {
    check_count(n_evaluations, call = call)
  }
  params <- list(
    task, as.character(jsonlite::toJSON(unname(tasks))), json_pack(bounds_list),
    json_pack(settings), sql_value(n_evaluations, "integer")
  )
  memory_do(memory, transaction = TRUE, call = call, function() {
    db_insert_id(memory, paste(
      "INSERT INTO bounds (scope, tasks, payload, settings, n_evaluations, created_at)",
      "VALUES ($1, $2, $3, $4, $5,", memory_dialect(memory)$now_sql, ")"
    ), params, "bounds_id")
  })
}

# The latest bounds saved for a scope, as saved, or NULL when there are none. The latest is
# the last inserted (the highest id), not the latest time: times written by hosts whose
# clocks disagree (rows of dcf versions that wrote the host's time) don't order the saves.
memory_bounds_load <- function(memory, task, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_string(task, call = call)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT payload FROM bounds WHERE scope = $1",
      "ORDER BY bounds_id DESC LIMIT 1"
    ), list(task))
  })
  if (nrow(row) == 0L) return(NULL)
  json_unpack(row$payload)
}

# Every analysis saved (for one scope, or all), newest (last inserted) first, with list
# columns `tasks`, `settings` and `bounds`.
memory_bounds_list <- function(memory, task = NULL, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_string(task, allow_null = TRUE, call = call)
  where <- if (is.null(task)) "" else "WHERE scope = $1"
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT bounds_id, scope, tasks, n_evaluations, created_at, settings, payload",
      "FROM bounds", where, "ORDER BY bounds_id DESC"
    ), if (is.null(task)) NULL else list(task))
  })
  data.frame(
    bounds_id = as.integer(rows$bounds_id),
    scope = as.character(rows$scope),
    tasks = I(lapply(rows$tasks, function(t) as.character(unlist(json_parse(t))))),
    n_evaluations = as.integer(rows$n_evaluations),
    created_at = as_time(rows$created_at),
    settings = I(lapply(rows$settings, json_unpack)),
    bounds = I(lapply(rows$payload, json_unpack))
  )
}
