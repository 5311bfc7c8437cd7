# The memory's side of ask/tell: the points a run driven from outside was asked for, kept
# in `proposals` (inst/sql/004-pending.sql) until they are told or abandoned. A told point
# becomes an ordinary evaluation in the same transaction, so such a run reads back like any
# other. Every write goes through memory_proposal_claim(): the one place where the rules of
# who may write to a run apply.

# Checks, inside a transaction, that this process may write to the run now (it is running)
# and touches its heartbeat; an error otherwise. An ask/tell run belongs to no process:
# whoever asks or tells drives it, one transaction at a time (the proposals table makes a
# repeated ask idempotent), so the writer adopts the run's token and then writes under the
# same owner check as every other write. A run taken over by dcf_resume() (forced) gets a
# new token, and a process that adopted the old one is refused from then on.
memory_proposal_claim <- function(memory, run_id, call) {
  memory_touch_running(memory, run_id, memory_proposal_token(memory, run_id), call)
}

# The run's token as this process holds it, adopted from the run's row the first time.
# Inside memory_do().
memory_proposal_token <- function(memory, run_id) {
  token <- memory_held_token(memory, run_id)
  if (!is.na(token)) return(token)
  stored <- db_get(memory, "SELECT owner_token FROM runs WHERE run_id = $1", list(run_id))
  memory_hold_token(memory, run_id, if (nrow(stored) == 1L) stored$owner_token else NA_character_)
}

# Finishes an ask/tell run (memory_run_finish()) under its adopted token, as every ask/tell
# write is made: the process that tells the last point finishes it, or, when that one
# stopped first, the next process that asks. Two of them can meet there: the second finds
# the run finished, which is what it came to do.
memory_proposal_finish <- function(memory, run_id, result, call = rlang::caller_env()) {
  token <- memory_do(memory, call = call, function() memory_proposal_token(memory, run_id))
  tryCatch(memory_run_finish(memory, run_id, result, token = token, call = call),
           dcf_error = function(e) {
             status <- memory_do(memory, call = call, function() {
               memory_run_status_of(memory, run_id)
             })
             if (!identical(status, "finished")) stop(e)
           })
  invisible(run_id)
}

# Records `proposal` (a list: iteration, phase, unit, real, predicted, predicted_se,
# details) as pending and returns the row stored for its iteration: the new one, or the one
# another process stored first (the proposals of one state are the same).
memory_proposal_add <- function(memory, run_id, proposal, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  run_id <- as.integer(run_id)
  space <- memory_run_space(memory, run_id, call)
  params <- list(
    run_id, as.integer(proposal$iteration), proposal$phase,
    json_numbers(memory_check_point(proposal$unit, space, "proposal$unit", call)),
    json_numbers(memory_check_point(proposal$real, space, "proposal$real", call)),
    memory_check_scalar(proposal$predicted, "proposal$predicted", call),
    memory_check_scalar(proposal$predicted_se, "proposal$predicted_se", call),
    if (is.null(proposal$details)) NA_character_ else json_pack(proposal$details),
    memory_host(), Sys.getpid()
  )
  memory_do(memory, transaction = TRUE, call = call, function() {
    memory_proposal_claim(memory, run_id, call)
    if (memory_evaluation_exists(memory, run_id, proposal$iteration)) {
      dcf_abort("Iteration {proposal$iteration} of run {run_id} is already in the memory.",
                class = "proposal_told", call = call)
    }
    if (is.null(memory_proposal_row(memory, run_id, proposal$iteration))) {
      # The memory's clock, as for heartbeats: the cell's controller that tells may run
      # on another host, with another clock, and the evaluation's duration spans both.
      db_exec(memory, paste(
        "INSERT INTO proposals (run_id, iteration, phase, unit_params, real_params, predicted,",
        "predicted_se, details, status, asked_at, asked_host, asked_pid)",
        "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, 'pending',", memory_dialect(memory)$now_sql,
        ", $9, $10)"
      ), params)
    }
  })
  memory_proposal_get(memory, run_id, proposal$iteration, call = call)
}

memory_proposal_row <- function(memory, run_id, iteration) {
  row <- db_get(memory, "SELECT * FROM proposals WHERE run_id = $1 AND iteration = $2",
                list(as.integer(run_id), as.integer(iteration)))
  if (nrow(row) == 0L) NULL else row
}

# The proposal of one iteration as a list, or NULL when the run was never asked for it.
memory_proposal_get <- function(memory, run_id, iteration, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  row <- memory_do(memory, call = call, function() memory_proposal_row(memory, run_id, iteration))
  if (is.null(row)) return(NULL)
  memory_proposal_parse(row, memory_run_space(memory, run_id, call))
}

# The run's pending proposal (at most one), or NULL.
memory_proposal_pending <- function(memory, run_id, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  row <- memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT * FROM proposals WHERE run_id = $1 AND status = 'pending'",
                         "ORDER BY iteration LIMIT 1"), list(as.integer(run_id)))
  })
  if (nrow(row) == 0L) return(NULL)
  memory_proposal_parse(row, memory_run_space(memory, run_id, call))
}

memory_proposal_parse <- function(row, space) {
  nms <- space_names(space)
  list(
    run_id = as.integer(row$run_id), iteration = as.integer(row$iteration), phase = row$phase,
    unit = stats::setNames(json_parse_numbers(row$unit_params), nms),
    real = stats::setNames(json_parse_numbers(row$real_params), nms),
    predicted = row$predicted, predicted_se = row$predicted_se,
    details = if (is.na(row$details)) NULL else json_unpack(row$details),
    status = row$status, asked_at = as_time(row$asked_at), asked_host = row$asked_host,
    asked_pid = as.integer(row$asked_pid), closed_at = as_time(row$closed_at)
  )
}

# Closes the pending proposal of `ev$iteration` as told or abandoned and records `ev` as the
# run's evaluation, in one transaction: both happen or neither does.
memory_proposal_close <- function(memory, run_id, ev, status = c("told", "abandoned"),
                                  call = rlang::caller_env()) {
  status <- match.arg(status)
  check_memory(memory, call = call)
  run_id <- as.integer(run_id)
  space <- memory_run_space(memory, run_id, call)
  row <- memory_evaluation_row(ev, space, call)
  done <- function() memory_evaluation_exists(memory, run_id, row$iteration)
  memory_do(memory, transaction = TRUE, done = done, call = call, function() {
    memory_proposal_claim(memory, run_id, call)
    n <- db_exec(memory, paste(
      "UPDATE proposals SET status = $1, closed_at =", memory_dialect(memory)$now_sql,
      "WHERE run_id = $2 AND iteration = $3 AND status = 'pending'"
    ), list(status, run_id, row$iteration))
    if (n == 0L || done()) {
      dcf_abort("Iteration {row$iteration} of run {run_id} was told meanwhile.",
                class = "proposal_told", call = call)
    }
    memory_insert_evaluation(memory, run_id, row)
  })
  invisible(run_id)
}

# The latest run of `task` that is driven by ask/tell (it has proposals) and still running.
memory_proposal_open_run <- function(memory, task, call = rlang::caller_env()) {
  check_memory(memory, call = call)
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste(
      "SELECT r.run_id FROM runs r JOIN tasks t ON t.task_id = r.task_id",
      "WHERE t.name = $1 AND r.status = 'running'",
      "AND EXISTS (SELECT 1 FROM proposals p WHERE p.run_id = r.run_id)",
      "ORDER BY r.run_id DESC LIMIT 1"
    ), list(task))
  })
  if (nrow(rows) == 0L) NULL else as.integer(rows$run_id)
}

# Ids of the runs driven by ask/tell, among `run_ids`.
memory_proposal_runs <- function(memory, run_ids, call = rlang::caller_env()) {
  if (length(run_ids) == 0L) return(integer())
  rows <- memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT DISTINCT run_id FROM proposals WHERE",
                         sql_in(memory, "run_id")), list(sql_ids(memory, run_ids)))
  })
  as.integer(rows$run_id)
}
