# The episodic memory as the optimisation loop writes it: a run is started, each evaluation
# is committed the moment it ends (one transaction each), and the run is finished, failed
# or interrupted. What a resume needs is read back by memory_run_info() and
# memory_run_evaluations(). The contract is in ARCHITECTURE.md.

memory_phases <- c("init", "transfer", "infill", "final")

# Records a new run, status "running", owned by this process (the memory object holds the
# token), and returns its integer id. Creates the task (and its object) when the memory
# doesn't know it yet.
memory_run_start <- function(memory, info, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  info <- memory_check_run_info(info, call)
  now <- memory_do(memory, call = call, function() db_now(memory))
  versions <- memory_versions()
  owner <- memory_new_owner()
  params <- list(
    NA_integer_, info$strategy, sql_value(info$reference), now, now,
    sql_value(as.integer(info$seed), "integer"), info$budget$init, info$budget$infill,
    info$budget$final, info$budget$transfer, sql_value(as.integer(info$trials), "integer"),
    sql_value(info$objective), json_pack(as.character(info$notes)), json_pack(info$bounds),
    json_pack(info$transfer), json_pack(info$settings), versions[["dcf"]],
    versions[["mlrMBO"]], owner$host, owner$pid, owner$token, sql_value(owner$started)
  )
  sql <- paste(
    "INSERT INTO runs (task_id, strategy, reference_task, status, started_at, heartbeat_at,",
    "seed, budget_init, budget_infill, budget_final, budget_transfer, trials, objective,",
    "notes, bounds, transfer, settings, dcf_version, mlrmbo_version, host, pid, owner_token,",
    "owner_started) VALUES ($1, $2, $3, 'running', $4, $5, $6, $7, $8, $9, $10, $11, $12,",
    "$13, $14, $15, $16, $17, $18, $19, $20, $21, $22)"
  )
  # A lost COMMIT may have started the run: the owner token, new for every start, finds it.
  started <- NULL
  done <- function() {
    started <<- memory_run_owned_by(memory, owner$token)
    !is.null(started)
  }
  task_id <- NA_integer_
  insert <- function() {
    task_id <<- memory_task_ensure(memory, info$task, info$space, info$object, call = call)
    params[[1]] <- task_id
    memory_do(memory, transaction = TRUE, done = done, call = call, function() {
      db_insert_id(memory, sql, params, "run_id")
    }) %||% started
  }
  # A dcf_forget() of the task between its ensure and the insert leaves the run no task (a
  # foreign key violation): the forget came first, so the task is made again for this run.
  run_id <- tryCatch(insert(), dcf_error_memory_query = function(e) {
    if (!memory_task_vanished(memory, task_id, call)) stop(e)
    insert()
  })
  memory$spaces[[as.character(run_id)]] <- info$space
  memory_hold_token(memory, run_id, owner$token)
  run_id
}

# Told by the task's row, not by the driver's message, which is in the server's language.
memory_task_vanished <- function(memory, task_id, call) {
  if (is.na(task_id)) return(FALSE)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, "SELECT 1 FROM tasks WHERE task_id = $1", list(task_id))
  })
  nrow(row) == 0L
}

# The run an owner token holds, or NULL: each start and each claim draws a new token.
memory_run_owned_by <- function(memory, token) {
  row <- db_get(memory, "SELECT run_id FROM runs WHERE owner_token = $1", list(token))
  if (nrow(row)) as.integer(row$run_id[[1]])
}

memory_check_run_info <- function(info, call) {
  if (!is.list(info)) {
    dcf_abort("{.arg info} must be a list, not {.obj_type_friendly {info}}.",
              class = "argument", call = call)
  }
  check_string(info$task, arg = "info$task", call = call)
  check_space(info$space, arg = "info$space", call = call)
  check_string(info$object, arg = "info$object", allow_null = TRUE, call = call)
  check_string(info$strategy, arg = "info$strategy", call = call)
  check_string(info$reference, arg = "info$reference", allow_null = TRUE, call = call)
  check_string(info$objective, arg = "info$objective", allow_null = TRUE, call = call)
  if (!(is.null(info$notes) || is.character(info$notes))) {
    dcf_abort("{.arg info$notes} must be `NULL` or a character vector.", class = "argument",
              call = call)
  }
  if (!(length(info$seed) == 1L && is.na(info$seed))) {
    check_seed(info$seed, arg = "info$seed", call = call)
  }
  if (!inherits(info$budget, "dcf_budget")) {
    dcf_abort("{.arg info$budget} must be built by {.fn dcf_budget}.", class = "budget",
              call = call)
  }
  if (!(is.null(info$trials) || (length(info$trials) == 1L && is.na(info$trials)))) {
    check_count(info$trials, min = 1, arg = "info$trials", call = call)
  }
  info$bounds <- memory_check_bounds(info$bounds, info$space, call)
  info$transfer <- memory_check_transfer(info$transfer, info$space, call)
  if (is.null(info$settings)) info$settings <- list()
  if (!is.list(info$settings)) {
    dcf_abort("{.arg info$settings} must be a list.", class = "argument", call = call)
  }
  info
}

# The run's search box on the task's normalised scale; NULL means all of [0, 1].
memory_check_bounds <- function(bounds, space, call) {
  nms <- space_names(space)
  d <- length(nms)
  if (is.null(bounds)) bounds <- list(lower = rep(0, d), upper = rep(1, d))
  lower <- bounds$lower
  upper <- bounds$upper
  ok <- is.list(bounds) && is.numeric(lower) && is.numeric(upper) &&
    length(lower) == d && length(upper) == d && all(is.finite(c(lower, upper))) &&
    all(lower >= 0 & upper <= 1 & lower < upper)
  if (ok && !is.null(names(lower))) ok <- setequal(names(lower), nms)
  if (ok && !is.null(names(upper))) ok <- setequal(names(upper), nms)
  if (!ok) {
    dcf_abort(c(paste("{.arg info$bounds} must be a list of {.field lower} and {.field upper},",
                      "the normalised search box."),
                i = "Each holds {d} number{?s} in [0, 1], one per parameter, lower below upper."),
              class = "bounds", call = call)
  }
  name_vector <- function(v) {
    stats::setNames(as.double(v), if (is.null(names(v))) nms else names(v))[nms]
  }
  list(lower = name_vector(lower), upper = name_vector(upper))
}

memory_check_transfer <- function(transfer, space, call) {
  nms <- space_names(space)
  if (is.null(transfer)) {
    transfer <- as.data.frame(stats::setNames(rep(list(numeric()), length(nms)), nms))
  }
  if (!is.data.frame(transfer) || !all(nms %in% names(transfer))) {
    dcf_abort(paste("{.arg info$transfer} must be a data frame with a column per parameter",
                    "({.field {nms}})."),
              class = "argument", call = call)
  }
  transfer
}

memory_versions <- function() {
  version <- function(pkg) {
    tryCatch(as.character(utils::packageVersion(pkg)), error = function(e) NA_character_)
  }
  c(dcf = version("dcf"), mlrMBO = version("mlrMBO"))
}

# The task space a run's evaluations are stored on, cached per memory.
memory_run_space <- function(memory, run_id, call = rlang::caller_env()) {
  key <- as.character(run_id)
  space <- memory$spaces[[key]]
  if (!is.null(space)) return(space)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT t.space FROM runs r JOIN tasks t ON t.task_id = r.task_id",
                         "WHERE r.run_id = $1"), list(run_id))
  })
  if (nrow(row) == 0L) memory_abort_no_run(run_id, call)
  memory$spaces[[key]] <- memory_space_parse(row$space)
  memory$spaces[[key]]
}

# `live`: the run was this process's, running, when it went: another process forgot its
# task (dcf_forget(force = TRUE)). The condition's field `run_missing` lets the run's own
# clean-up know there is nothing left to mark.
memory_abort_no_run <- function(run_id, call, live = FALSE) {
  message <- if (live) {
    c("Run {run_id} is no longer in the memory: another process forgot its task ({.fn dcf_forget}) while it ran.",
      i = "Its last evaluation was not recorded, and there is nothing to resume: start a new run.")
  } else {
    "Run {run_id} is not in the memory."
  }
  dcf_abort(message, class = "memory", run_id = run_id, run_missing = TRUE, call = call)
}

# Commits one evaluation, and the run's heartbeat, in one transaction. The heartbeat's
# UPDATE checks the owner's token and locks the run's row: writers of one run are
# serialised, a recorded iteration is refused, never doubled, and a process that lost the
# run writes nothing.
memory_record_evaluation <- function(memory, run_id, ev,
                                     token = memory_held_token(memory, run_id),
                                     call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  space <- memory_run_space(memory, run_id, call)
  row <- memory_evaluation_row(ev, space, call)
  exists <- function() memory_evaluation_exists(memory, run_id, row$iteration)
  memory_do(memory, transaction = TRUE, done = exists, call = call, function() {
    now <- memory_touch_running(memory, run_id, token, call)
    if (exists()) {
      dcf_abort("Iteration {row$iteration} of run {run_id} is already in the memory.",
                class = "memory_duplicate", run_id = run_id, iteration = row$iteration,
                call = call)
    }
    row$time <- memory_clock_time(row$time, now)
    memory_insert_evaluation(memory, run_id, row)
  })
  invisible(run_id)
}

# An evaluation's start, `time` by this host's clock, on the memory's clock (`now`, the
# memory's time of the write): the memory's time less the evaluation's age by this host's
# clock, in which the two clocks' difference cancels out. Readers put evaluations beside
# the run's start and heartbeats (dcf_iterations(), the dashboard, a resume's records) and
# ask/tell stores the ask's time by the memory's clock (memory_proposal_add()): by the
# writer's clock, a host 10 minutes behind would record evaluations before its run began.
memory_clock_time <- function(time, now) now - (now_seconds() - time)

# The INSERT of a checked evaluation row (memory_evaluation_row()), inside the caller's
# transaction.
memory_insert_evaluation <- function(memory, run_id, row) {
  db_exec(memory, paste(
    "INSERT INTO evaluations (run_id, iteration, phase, unit_params, real_params, score, raw,",
    "error, duration, evaluated_at, details)",
    "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11)"
  ), c(list(run_id), unname(row)))
}

memory_evaluation_row <- function(ev, space, call) {
  if (!is.list(ev)) {
    dcf_abort("{.arg ev} must be a list, not {.obj_type_friendly {ev}}.", class = "argument",
              call = call)
  }
  check_count(ev$iteration, min = 1, arg = "ev$iteration", call = call)
  if (!(is.character(ev$phase) && length(ev$phase) == 1L && ev$phase %in% memory_phases)) {
    dcf_abort("{.arg ev$phase} must be one of {.or {.val {memory_phases}}}.",
              class = "argument", call = call)
  }
  time <- if (is.null(ev$time)) now_seconds() else as.numeric(ev$time)
  list(
    iteration = as.integer(ev$iteration),
    phase = ev$phase,
    unit = json_numbers(memory_check_point(ev$unit, space, "ev$unit", call)),
    real = json_numbers(memory_check_point(ev$real, space, "ev$real", call)),
    score = memory_check_scalar(ev$score, "ev$score", call),
    raw = memory_check_scalar(ev$raw, "ev$raw", call),
    error = memory_check_text(ev$error, "ev$error", call),
    duration = memory_check_scalar(ev$duration, "ev$duration", call),
    time = memory_check_scalar(time, "ev$time", call),
    details = if (is.null(ev$details)) NA_character_ else json_pack(ev$details)
  )
}

# A point: finite numbers named by the space's parameters, in the space's order.
memory_check_point <- function(x, space, arg, call) {
  nms <- space_names(space)
  ok <- is.numeric(x) && length(x) == length(nms) && all(is.finite(x)) &&
    (is.null(names(x)) || setequal(names(x), nms))
  if (!ok) {
    dcf_abort("{.arg {arg}} must hold {length(nms)} finite number{?s} named {.field {nms}}.",
              class = "argument", call = call)
  }
  if (is.null(names(x))) unname(as.double(x)) else unname(as.double(x[nms]))
}

memory_check_scalar <- function(x, arg, call) {
  if (is.null(x) || identical(x, NA)) return(NA_real_)
  if (!(is.numeric(x) && length(x) == 1L)) {
    dcf_abort("{.arg {arg}} must be a number or {.code NA}, not {.obj_type_friendly {x}}.",
              class = "argument", call = call)
  }
  as.double(x)
}

memory_check_text <- function(x, arg, call) {
  if (is.null(x) || identical(x, NA) || identical(x, NA_character_)) return(NA_character_)
  if (inherits(x, "condition")) x <- conditionMessage(x)
  if (!(is.character(x) && length(x) == 1L)) {
    dcf_abort("{.arg {arg}} must be a string or {.code NA}, not {.obj_type_friendly {x}}.",
              class = "argument", call = call)
  }
  x
}

memory_evaluation_exists <- function(memory, run_id, iteration) {
  nrow(db_get(memory, "SELECT 1 FROM evaluations WHERE run_id = $1 AND iteration = $2",
              list(run_id, iteration))) > 0L
}

# Updates the heartbeat of a running run, in one statement that checks the owner's token,
# and returns it: the memory's clock now. No row updated: the run is unknown, no longer
# running, or another process owns it now.
memory_touch_running <- function(memory, run_id, token, call) {
  # The memory's clock in the statement itself: this is the first statement of every
  # evaluation's write, where a query more for the time would be a round trip more.
  row <- db_get(memory, paste("UPDATE runs SET heartbeat_at =", memory_dialect(memory)$now_sql,
                              "WHERE run_id = $1 AND status = 'running' AND owner_token = $2",
                              "RETURNING heartbeat_at"),
                list(run_id, sql_token(token)))
  if (nrow(row) == 0L) memory_abort_not_owner(memory, run_id, token, call)
  as.numeric(row$heartbeat_at[[1]])
}

# A token as the SQL compares it: a run without owner has none, which no token equals.
sql_token <- function(token) if (length(token) == 0L || is.na(token)) "" else token

memory_abort_not_owner <- function(memory, run_id, token, call) {
  row <- db_get(memory, paste("SELECT status, owner_token,", owner_columns(memory),
                              "FROM runs WHERE run_id = $1"), list(run_id))
  if (nrow(row) == 0L) memory_abort_no_run(run_id, call, live = nzchar(sql_token(token)))
  if (!identical(row$owner_token, token)) memory_abort_busy(run_id, row, lost = TRUE, call)
  dcf_abort("Run {run_id} is {.val {row$status}}, not {.val running}.", class = "memory",
            call = call)
}

# The run belongs to another process: the condition names it (fields `run_id`, `owner`).
memory_abort_busy <- function(run_id, row, lost = FALSE, call = rlang::caller_env(),
                              stale_after = NULL) {
  owner <- owner_describe(row)
  msg <- if (lost) {
    c("This process no longer owns run {run_id}: another process took it over.",
      i = "Its owner now: {owner}.", i = "Nothing more was written; the run's status is kept.")
  } else {
    c("Run {run_id} belongs to a live process ({owner}).",
      i = paste("A run is resumed only when its owner is gone: dead, or silent for",
                "{.arg stale_after} seconds; {.code force = TRUE} takes it anyway."),
      i = busy_until_text(row, stale_after))
  }
  dcf_abort(msg, class = "run_busy", run_id = run_id,
            owner = list(host = row$host, pid = row$pid, heartbeat_at = row$heartbeat_at),
            call = call)
}

# When a resume will find a silent owner gone: a process on another host can't be looked
# up, so a user whose robot's session died there learns how long to wait.
busy_until_text <- function(row, stale_after) {
  if (is.null(stale_after)) return(NULL)
  left <- stale_after - (row$now - as.numeric(row$heartbeat_at))
  sprintf("With stale_after = %.0f s, it can be resumed in about %.0f s if its owner stays silent.",
          stale_after, max(left, 0))
}

# For evaluations that take long: tells readers the run's process is alive. Fails with
# dcf_error_run_busy when another process took the run over.
memory_run_heartbeat <- function(memory, run_id, token = memory_held_token(memory, run_id),
                                 call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  memory_do(memory, transaction = TRUE, call = call, function() {
    memory_touch_running(memory, run_id, token, call)
  })
  invisible(run_id)
}

# Stores the run's optimised parameter set in the procedural memory and marks it finished.
memory_run_finish <- function(memory, run_id, result, token = memory_held_token(memory, run_id),
                              call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  space <- memory_run_space(memory, run_id, call)
  if (!is.list(result)) {
    dcf_abort("{.arg result} must be a list.", class = "argument", call = call)
  }
  params <- list(
    run_id,
    json_numbers(memory_check_point(result$unit, space, "result$unit", call)),
    json_numbers(memory_check_point(result$real, space, "result$real", call)),
    memory_check_scalar(result$predicted, "result$predicted", call),
    memory_check_scalar(result$final_mean, "result$final_mean", call)
  )
  # The end by the memory's clock, as the start and the heartbeats (see db_now()).
  now_sql <- memory_dialect(memory)$now_sql
  # What the run noted up to its end (e.g. a final model that failed to fit).
  notes <- if (is.null(result$notes)) NA_character_ else json_pack(as.character(result$notes))
  done <- function() identical(memory_run_status_of(memory, run_id), "finished")
  memory_do(memory, transaction = TRUE, done = done, call = call, function() {
    memory_touch_running(memory, run_id, token, call)
    db_exec(memory, paste(
      "INSERT INTO results (run_id, unit_params, real_params, predicted, final_mean,",
      "created_at) VALUES ($1, $2, $3, $4, $5,", now_sql, ") ON CONFLICT (run_id) DO UPDATE SET",
      "unit_params = excluded.unit_params, real_params = excluded.real_params,",
      "predicted = excluded.predicted, final_mean = excluded.final_mean,",
      "created_at = excluded.created_at"
    ), params)
    db_exec(memory, paste("UPDATE runs SET status = 'finished', ended_at =", now_sql, ",",
                          "error = NULL, notes = COALESCE($1, notes) WHERE run_id = $2 AND",
                          "status = 'running' AND owner_token = $3"),
            list(notes, run_id, sql_token(token)))
  })
  invisible(run_id)
}

memory_run_status_of <- function(memory, run_id) {
  db_get(memory, "SELECT status FROM runs WHERE run_id = $1", list(run_id))$status
}

# The owner marks its run failed or interrupted (with the error): one conditional statement,
# so a process that lost the run, or a finished run, is never changed. Returns TRUE when the
# status was set; a run this process doesn't own is a dcf_error_run_busy.
memory_run_release <- function(memory, run_id, status, error = NA,
                               token = memory_held_token(memory, run_id),
                               call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  allowed <- c("failed", "interrupted")
  if (!(is.character(status) && length(status) == 1L && status %in% allowed)) {
    dcf_abort("{.arg status} must be one of {.or {.val {allowed}}}.", class = "argument",
              call = call)
  }
  error <- memory_check_text(error, "error", call)
  memory_do(memory, transaction = TRUE, call = call, function() {
    # The end by the memory's clock, as the start and the heartbeats (see db_now()).
    n <- db_exec(memory, paste(
      "UPDATE runs SET status = $1, ended_at =", memory_dialect(memory)$now_sql, ", error = $2",
      "WHERE run_id = $3 AND status = 'running' AND owner_token = $4"
    ), list(status, error, run_id, sql_token(token)))
    if (n == 0L) {
      row <- db_get(memory, paste("SELECT status, owner_token,", owner_columns(memory),
                                  "FROM runs WHERE run_id = $1"), list(run_id))
      if (nrow(row) == 0L) memory_abort_no_run(run_id, call)
      if (identical(row$status, "finished")) {
        dcf_abort("Run {run_id} is finished; its status can't change.", class = "memory",
                  call = call)
      }
      if (!identical(row$owner_token, token)) memory_abort_busy(run_id, row, lost = TRUE, call)
    }
  })
  invisible(run_id)
}

# Takes a run over for this process, e.g. to resume it: only when its owner let it go
# (failed, interrupted) or is provably gone (see owner_gone_reason()), or with `force`.
# Atomic: the UPDATE sets the new owner only if the run's status, token and heartbeat are
# still those judged, so of two processes taking one run, one wins and the other gets a
# dcf_error_run_busy. Returns the new token (held by the memory object) invisibly.
memory_run_claim <- function(memory, run_id, stale_after = stale_after_default, force = FALSE,
                             call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  check_number(stale_after, min = 0, call = call)
  check_flag(force, call = call)
  run_id <- as.integer(run_id)
  owner <- memory_new_owner()
  # A lost COMMIT may have taken the run: it then holds this claim's token.
  done <- function() identical(memory_run_owned_by(memory, owner$token), run_id)
  memory_do(memory, transaction = TRUE, done = done, call = call, function() {
    row <- db_get(memory, paste("SELECT status, owner_token,", owner_columns(memory),
                                "FROM runs WHERE run_id = $1"), list(run_id))
    if (nrow(row) == 0L) memory_abort_no_run(run_id, call)
    if (identical(row$status, "finished")) {
      dcf_abort("Run {run_id} is finished; it can't be taken over.", class = "memory",
                call = call)
    }
    free <- force || row$status != "running" || !is.na(owner_gone_reason(row, stale_after))
    if (!free) memory_abort_busy(run_id, row, stale_after = stale_after, call = call)
    n <- db_exec(memory, paste(
      "UPDATE runs SET status = 'running', ended_at = NULL, error = NULL, heartbeat_at = $1,",
      "host = $2, pid = $3, owner_started = $4, owner_token = $5",
      "WHERE run_id = $6 AND status = $7 AND COALESCE(owner_token, '') = $8",
      "AND heartbeat_at = $9"
    ), list(row$now, owner$host, owner$pid, sql_value(owner$started), owner$token,
            run_id, row$status, sql_token(row$owner_token), row$heartbeat_at))
    if (n == 0L) {
      now <- db_get(memory, paste("SELECT status, owner_token,", owner_columns(memory),
                                  "FROM runs WHERE run_id = $1"), list(run_id))
      memory_abort_busy(run_id, now, call = call)
    }
  })
  memory_hold_token(memory, run_id, owner$token)
  invisible(owner$token)
}

# Everything about a run that dcf_resume() needs to continue it, as a list.
memory_run_info <- function(memory, run_id, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT r.*, t.name AS task, t.space, o.name AS object, res.unit_params,",
      "res.real_params, res.predicted, res.final_mean,",
      "(SELECT COUNT(*) FROM evaluations e WHERE e.run_id = r.run_id) AS n_evaluations,",
      "(SELECT MAX(iteration) FROM evaluations e WHERE e.run_id = r.run_id) AS last_iteration",
      "FROM runs r JOIN tasks t ON t.task_id = r.task_id",
      "LEFT JOIN objects o ON o.object_id = t.object_id",
      "LEFT JOIN results res ON res.run_id = r.run_id WHERE r.run_id = $1"
    ), list(run_id))
  })
  if (nrow(row) == 0L) memory_abort_no_run(run_id, call)
  space <- memory_space_parse(row$space)
  result <- NULL
  if (!is.na(row$unit_params)) {
    nms <- space_names(space)
    result <- list(
      unit = stats::setNames(json_parse_numbers(row$unit_params), nms),
      real = stats::setNames(json_parse_numbers(row$real_params), nms),
      predicted = row$predicted, final_mean = row$final_mean
    )
  }
  list(
    run_id = as.integer(row$run_id), task = row$task, task_id = as.integer(row$task_id),
    object = memory_na_null(row$object), space = space, strategy = row$strategy,
    reference = memory_na_null(row$reference_task), status = row$status,
    error = row$error, seed = row$seed,
    budget = structure(list(init = row$budget_init, infill = row$budget_infill,
                            final = row$budget_final, transfer = row$budget_transfer),
                       class = "dcf_budget"),
    bounds = json_unpack(row$bounds), transfer = json_unpack(row$transfer),
    settings = json_unpack(row$settings), trials = row$trials,
    objective = memory_na_null(row$objective),
    notes = if (is.na(row$notes)) NULL else json_unpack(row$notes),
    started_at = as_time(row$started_at), ended_at = as_time(row$ended_at),
    heartbeat_at = as_time(row$heartbeat_at), host = row$host, pid = row$pid,
    owner_started = row$owner_started,
    dcf_version = row$dcf_version, mlrmbo_version = row$mlrmbo_version,
    n_evaluations = as.integer(row$n_evaluations),
    last_iteration = if (is.na(row$last_iteration)) 0L else as.integer(row$last_iteration),
    result = result
  )
}

memory_na_null <- function(x) if (is.na(x)) NULL else x

# The run's evaluations in iteration order, with the columns of dcf_iterations() and
# `details` (a list column).
memory_run_evaluations <- function(memory, run_id, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  check_count(run_id, min = 1, call = call)
  run_id <- as.integer(run_id)
  space <- memory_run_space(memory, run_id, call)
  memory_iterations_query(memory, run_id, details = TRUE, space = space, call = call)
}

# Run `run_id`'s owner (run_id, status and owner_columns()) with `owner_gone`, why it is
# gone (see memory_runs_owner_gone()) or NA: what dcf status tells of one run.
memory_run_owner <- function(memory, run_id, stale_after = stale_after_default,
                             call = rlang::caller_env()) {
  memory_do(memory, call = call, function() {
    row <- db_get(memory, paste("SELECT run_id, status,", owner_columns(memory),
                                "FROM runs WHERE run_id = $1"), list(as.integer(run_id)))
    if (nrow(row) == 0L) memory_abort_no_run(run_id, call)
    row$owner_gone <- memory_runs_owner_gone(memory, row, stale_after)
    as.list(row)
  })
}

# Why the owner of each of `rows` (runs with run_id, status and owner_columns()) is gone
# (owner_gone_reason()), NA where the run isn't running or its owner may be alive. A run
# driven by ask/tell has no process to lose: it waits for its next tell, never resumed.
# Inside memory_do().
memory_runs_owner_gone <- function(memory, rows, stale_after = stale_after_default) {
  gone <- rep(NA_character_, nrow(rows))
  running <- which(rows$status == "running")
  if (length(running) == 0L) return(gone)
  # A memory older than the proposals table (opened read-only, never migrated) has none.
  asked <- if (DBI::dbExistsTable(memory$con, "proposals")) {
    db_get(memory, "SELECT DISTINCT run_id FROM proposals")$run_id
  }
  for (i in running[!rows$run_id[running] %in% asked]) {
    gone[[i]] <- owner_gone_reason(as.list(rows[i, , drop = FALSE]), stale_after)
  }
  gone
}
