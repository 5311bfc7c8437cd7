# The semantic memory's tasks: a named task ("grasp object O", or anything else) with the
# parameter space that fixes the normalised scale of all its evaluations.

# Columns the readers (and a run's as.data.frame()) put beside the parameters; a parameter
# can't take one of these names.
memory_reserved_columns <- c(
  "run_id", "task", "iteration", "phase", "score", "raw", "error", "duration", "time",
  "details", "predicted", "final_mean", "evaluation_id", "proposal"
)

# Creates the task when it is new and returns its id. An existing task keeps its space: a
# different space would make its stored normalised values mean something else, so it is
# refused. `object` names an object of the semantic memory, created empty when unknown.
memory_task_ensure <- function(memory, task, space, object = NULL,
                               call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_task_name(task, call = call)
  check_space(space, call = call)
  check_string(object, allow_null = TRUE, call = call)
  memory_check_space_names(space, call)
  space_json <- memory_space_json(space)
  # The checks abort inside the transaction: a refused run leaves nothing behind, not even
  # the object it named (a typo would stay in the memory as a shapeless object).
  row <- memory_do(memory, transaction = TRUE, call = call, function() {
    object_id <- if (is.null(object)) NA_integer_ else memory_object_ensure(memory, object)
    db_exec(memory, paste(
      "INSERT INTO tasks (name, object_id, space, created_at) VALUES ($1, $2, $3,",
      memory_dialect(memory)$now_sql, ") ON CONFLICT (name) DO NOTHING"
    ), list(task, object_id, space_json))
    row <- db_get(memory, "SELECT task_id, object_id, space FROM tasks WHERE name = $1",
                  list(task))
    check_task_space(row, task, space, call)
    if (!is.na(object_id) && is.na(row$object_id)) {
      db_exec(memory, "UPDATE tasks SET object_id = $1 WHERE task_id = $2",
              list(object_id, row$task_id))
      row$object_id <- object_id
    }
    if (!is.na(object_id) && row$object_id != object_id) {
      check_task_object(memory, row, task, object, call)
    }
    row
  })
  as.integer(row$task_id)
}

check_task_space <- function(row, task, space, call) {
  if (isTRUE(all.equal(memory_space_parse(row$space), space, tolerance = 0))) return()
  dcf_abort(c("Task {.val {task}} is in the memory with another parameter space.",
              i = "A task's space can't change: its stored evaluations are normalised on it.",
              i = "Use another task name, or forget the task with {.fn dcf_forget}."),
            class = "space", call = call)
}

check_task_object <- function(memory, row, task, object, call) {
  has <- db_get(memory, "SELECT name FROM objects WHERE object_id = $1",
                list(row$object_id))$name
  dcf_abort(c("Task {.val {task}} is in the memory with another object than {.val {object}}.",
              i = "Its object is {.val {has}}: a task is about one object. Give that one, or use another task name."),
            class = "memory", call = call)
}

memory_check_space_names <- function(space, call) {
  nms <- space_names(space)
  bad <- nms[nms %in% memory_reserved_columns]
  if (length(bad) > 0L) {
    dcf_abort(c("The memory can't store parameters named {.val {bad}}.",
                i = "These names are taken by the columns of {.fn dcf_iterations}."),
              class = "names", call = call)
  }
  clash <- nms[nms %in% paste0(nms, "_unit")]
  if (length(clash) > 0L) {
    dcf_abort(c("The memory can't store parameters named {.val {clash}}.",
                i = "{.fn dcf_iterations} names a parameter's normalised column {.code <name>_unit}, and {.val {sub('_unit$', '', clash)}} is a parameter too."),
              class = "names", call = call)
  }
  taken <- nms[nms %in% mbo_reserved_names]
  if (length(taken) > 0L) {
    dcf_abort(c("Parameters can't be named {.val {taken}}.",
                i = "mlrMBO's optimisation path keeps its own columns under these names."),
              class = "names", call = call)
  }
}

memory_space_json <- function(space) {
  paste0('{"names":', jsonlite::toJSON(unname(space_names(space))),
         ',"lower":', json_numbers(unname(space$lower)),
         ',"upper":', json_numbers(unname(space$upper)), "}")
}

memory_space_parse <- function(txt) {
  s <- json_parse(txt, simplifyVector = TRUE)
  pairs <- Map(function(lo, up) c(lo, up), as.double(s$lower), as.double(s$upper))
  new_space(stats::setNames(pairs, s$names), call = NULL, stored = TRUE)
}

# The task's row (task_id, name, object, space) or NULL when the memory doesn't know it.
memory_task_get <- function(memory, task, call = rlang::caller_env()) {
  row <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT t.task_id, t.name, o.name AS object, t.space FROM tasks t",
      "LEFT JOIN objects o ON o.object_id = t.object_id WHERE t.name = $1"
    ), list(task))
  })
  if (nrow(row) == 0L) return(NULL)
  list(task_id = as.integer(row$task_id), name = row$name, object = row$object,
       space = memory_space_parse(row$space))
}

# Like memory_task_get(), for readers that need the task to exist.
memory_task_require <- function(memory, task, call = rlang::caller_env()) {
  found <- memory_task_get(memory, task, call = call)
  if (is.null(found)) {
    dcf_abort("Task {.val {task}} is not in the memory.", class = "memory", call = call)
  }
  found
}

# All tasks, with their object and number of parameters.
memory_tasks <- function(memory, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT t.task_id, t.name AS task, o.name AS object, t.space, t.created_at FROM tasks t",
      "LEFT JOIN objects o ON o.object_id = t.object_id ORDER BY t.name"
    ))
  })
  rows$n_params <- vapply(rows$space, function(s) space_dim(memory_space_parse(s)), 1L)
  rows$created_at <- as_time(rows$created_at)
  rows$space <- NULL
  rows
}
