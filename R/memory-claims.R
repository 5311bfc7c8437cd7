# Claims on the units of work of an experiment, so that any number of processes or machines
# sharing one memory split the units and none runs a unit twice. A claim is a row keyed by the
# unit: inserting it is atomic; its owner renews its heartbeat while it works and marks it
# done at the end; a claim whose owner is provably gone is taken over by compare-and-set on
# the token. The rules are in ARCHITECTURE.md.

# The key of the unit that reduces a task's bounds (a run's unit is keyed by its experiment,
# experiment_unit_key()).
claim_bounds_key <- function(task) paste("bounds", task, sep = "|")

# Claims the unit `key` for this process. Returns the claim's token, or NULL when the unit is
# held by an owner that may be alive. Of several processes claiming one unit, exactly one
# gets a token. A claim marked done is taken again: the caller claims units it found
# unfinished, and checks again once it holds the claim.
memory_claim_unit <- function(memory, experiment, key, stale_after = stale_after_default,
                              call = rlang::caller_env()) {
  check_memory(memory, call = call)
  owner <- memory_new_owner()
  memory_do(memory, transaction = TRUE, call = call, function() {
    now <- db_now(memory)
    inserted <- db_exec(memory, paste(
      "INSERT INTO claims (unit_key, experiment, status, owner_token, host, pid, owner_started,",
      "claimed_at, heartbeat_at) VALUES ($1, $2, 'claimed', $3, $4, $5, $6, $7, $8)",
      "ON CONFLICT (unit_key) DO NOTHING"
    ), list(key, experiment, owner$token, owner$host, owner$pid, sql_value(owner$started),
            now, now))
    if (inserted == 1L) return(owner$token)
    row <- db_get(memory, paste("SELECT status, owner_token,", owner_columns(memory),
                                "FROM claims WHERE unit_key = $1"), list(key))
    if (row$status == "claimed" && is.na(owner_gone_reason(row, stale_after))) {
      return(NULL)
    }
    taken <- db_exec(memory, paste(
      "UPDATE claims SET status = 'claimed', owner_token = $1, host = $2, pid = $3,",
      "owner_started = $4, claimed_at = $5, heartbeat_at = $5, takeovers = takeovers + 1",
      "WHERE unit_key = $6 AND status = $7 AND owner_token = $8 AND heartbeat_at = $9"
    ), list(owner$token, owner$host, owner$pid, sql_value(owner$started), now, key,
            row$status, row$owner_token, row$heartbeat_at))
    if (taken == 1L) owner$token else NULL
  })
}

# The owner renews its claim; FALSE when another process has taken the unit over.
memory_claim_renew <- function(memory, key, token, call = rlang::caller_env()) {
  n <- memory_do(memory, call = call, function() {
    db_exec(memory, paste("UPDATE claims SET heartbeat_at =", memory_dialect(memory)$now_sql,
                          "WHERE unit_key = $1 AND status = 'claimed' AND owner_token = $2"),
            list(key, token))
  })
  n == 1L
}

# The owner marks its unit done (with the run that did it, if any).
memory_claim_done <- function(memory, key, token, run_id = NA_integer_,
                              call = rlang::caller_env()) {
  n <- memory_do(memory, transaction = TRUE, call = call, function() {
    db_exec(memory, paste("UPDATE claims SET status = 'done', heartbeat_at =",
                          memory_dialect(memory)$now_sql, ", run_id = $1",
                          "WHERE unit_key = $2 AND owner_token = $3"),
            list(sql_value(as.integer(run_id), "integer"), key, token))
  })
  n == 1L
}

# The owner gives its unit up unfinished (its run failed, or was interrupted): any process
# may claim it again at once.
memory_claim_release <- function(memory, key, token, call = rlang::caller_env()) {
  memory_do(memory, transaction = TRUE, call = call, function() {
    db_exec(memory, "DELETE FROM claims WHERE unit_key = $1 AND owner_token = $2",
            list(key, token))
  })
  invisible(TRUE)
}

# The claims of an experiment, one row per claimed unit.
memory_claims <- function(memory, experiment, call = rlang::caller_env()) {
  memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT unit_key, status, host, pid, claimed_at, heartbeat_at, run_id,",
                         "takeovers FROM claims WHERE experiment = $1 ORDER BY unit_key"),
           list(experiment))
  })
}
