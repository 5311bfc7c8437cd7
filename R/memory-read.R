# Reading the memory back as data frames: runs, iterations, the procedural memory's best
# parameter sets, the best iterations that meta-learning analyses; and forgetting a task.

#' Runs in the memory
#'
#' One row per optimisation run of the episodic memory, with its outcome from the
#' procedural memory.
#'
#' @param memory A memory opened by [dcf_memory()].
#' @param task A task name, or `NULL` for all tasks. A task the memory doesn't know is an
#'   error.
#' @returns A data frame, one row per run in start order, with columns `run_id`, `task`,
#'   `object`, `strategy`, `reference` (the task knowledge was taken from), `status`
#'   (`"running"`, `"finished"`, `"failed"` or `"interrupted"`), `error`, `seed`,
#'   `started_at`, `ended_at`, `heartbeat_at` (UTC times by the memory's clock: the PostgreSQL
#'   server's; for SQLite, the machine's that writes), `budget_init`, `budget_infill`,
#'   `budget_final`, `budget_transfer`, `trials` (trials per evaluation), `objective` (the
#'   id of the [dcf_objective()] optimised, `NA` when it had none), `n_evaluations`,
#'   `predicted` and `final_mean` (of the optimised point, for finished runs), `host`,
#'   `pid`, `dcf_version`, `mlrmbo_version` and `owner_gone`: for a run still marked
#'   `"running"` whose process is gone, why (`"its process is gone"` on this host, or
#'   `"it has been silent for N s"`, after the 600 s [dcf_resume()] waits by default), else
#'   `NA`. Such a run keeps its status until [dcf_resume()] continues it; a run driven by
#'   [dcf_ask()] and [dcf_tell()] has no process to lose and is never `owner_gone`.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' dcf_runs(memory)
#' dcf_memory_close(memory)
dcf_runs <- function(memory, task = NULL) {
  check_memory(memory)
  check_string(task, allow_null = TRUE)
  where <- ""
  params <- list()
  if (!is.null(task)) {
    where <- "WHERE r.task_id = $1"
    params <- list(memory_task_require(memory, task)$task_id)
  }
  rows <- memory_do(memory, function() {
    rows <- db_get(memory, paste(
      "SELECT r.run_id, t.name AS task, o.name AS object, r.strategy,",
      "r.reference_task AS reference, r.status, r.error, r.seed, r.started_at, r.ended_at,",
      "r.heartbeat_at, r.budget_init, r.budget_infill, r.budget_final, r.budget_transfer,",
      "r.trials, r.objective, (SELECT COUNT(*) FROM evaluations e WHERE e.run_id = r.run_id)",
      "AS n_evaluations, res.predicted, res.final_mean, r.host, r.pid, r.dcf_version,",
      "r.mlrmbo_version, r.owner_started, ", memory_dialect(memory)$now_sql, "AS now",
      "FROM runs r JOIN tasks t ON t.task_id = r.task_id",
      "LEFT JOIN objects o ON o.object_id = t.object_id",
      "LEFT JOIN results res ON res.run_id = r.run_id", where, "ORDER BY r.run_id"
    ), params)
    rows$owner_gone <- memory_runs_owner_gone(memory, rows)
    rows[setdiff(names(rows), c("owner_started", "now"))]
  })
  for (col in c("started_at", "ended_at", "heartbeat_at")) rows[[col]] <- as_time(rows[[col]])
  for (col in c("run_id", "seed", "trials", "n_evaluations", "pid")) {
    rows[[col]] <- as.integer(rows[[col]])
  }
  rows
}

#' Iterations in the memory
#'
#' Every evaluation of the episodic memory, on both scales.
#'
#' Parameters appear twice: under their own name on the real scale (what the objective
#' received) and as `<name>_unit` on the normalised scale, relative to the task's parameter
#' space (what the optimiser and meta-learning work on). When the rows span tasks with
#' different parameters, a parameter a task doesn't have is `NA`.
#'
#' @inheritParams dcf_runs
#' @param run_id Run ids, or `NULL` for all runs. Ids not in the memory are left out; none
#'   in it is an error of class `dcf_error_memory`, as a mistyped id would read as a run
#'   with no evaluations.
#' @param task A task name, or `NULL` for all tasks.
#' @param details Also return each evaluation's details: what the objective attached to its
#'   score (a simulation's per-trial outcomes), what a cell told with [dcf_tell()] or
#'   [dcf_abandon()], and how the point was proposed.
#' @returns A data frame ordered by run and iteration, with columns `run_id`, `task`,
#'   `iteration` (1-based over the run), `phase` (`"init"`, `"transfer"`, `"infill"` or
#'   `"final"`), the parameters on the real scale, the parameters on the normalised scale
#'   (`<name>_unit`), `score` (the score the optimiser used, imputed when the objective
#'   failed), `raw` (what the objective returned, `NA` when it failed), `error`, `duration`
#'   (seconds) and `time` (the evaluation's start in UTC, by the memory's clock); with
#'   `details = TRUE`, a list column `details` too (`NULL`
#'   where there are none).
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' dcf_iterations(memory)
#' dcf_memory_close(memory)
dcf_iterations <- function(memory, run_id = NULL, task = NULL, details = FALSE) {
  check_memory(memory)
  check_string(task, allow_null = TRUE)
  check_flag(details)
  # Run ids are integers: a larger number would become NA (with a warning) and match nothing.
  if (!is.null(run_id) && !(is.numeric(run_id) && length(run_id) > 0L &&
                              all(!is.na(run_id) & run_id == round(run_id)) &&
                              all(abs(run_id) <= .Machine$integer.max))) {
    dcf_abort(paste("{.arg run_id} must be `NULL` or whole numbers of at most",
                    "{(.Machine$integer.max)}, not {what_was(run_id)}."),
              class = "argument")
  }
  runs <- if (is.null(run_id)) NULL else unique(as.integer(run_id))
  # A mistyped run id would read as a run with no evaluations. (Of a list, the ids in the
  # memory are read: a caller may pass candidates.)
  if (length(runs)) memory_require_some_run(memory, runs)
  found <- NULL
  if (!is.null(task)) {
    found <- memory_task_require(memory, task)
    task_runs <- memory_do(memory, function() memory_task_runs(memory, found$task_id))
    runs <- if (is.null(runs)) task_runs else intersect(runs, task_runs)
  }
  memory_iterations_query(memory, runs, space = found$space, details = details)
}

memory_require_some_run <- function(memory, run_ids, call = rlang::caller_env()) {
  known <- memory_do(memory, call = call, function() {
    db_get(memory, paste("SELECT run_id FROM runs WHERE", sql_in(memory, "run_id"), "LIMIT 1"),
           list(sql_ids(memory, run_ids)))
  })
  if (nrow(known) == 0L) {
    if (length(run_ids) == 1L) {
      dcf_abort("Run {run_ids} is not in the memory.", class = "memory", call = call)
    }
    shown <- paste(utils::head(run_ids, 5L), collapse = ", ")
    more <- if (length(run_ids) > 5L) sprintf(" and %d more", length(run_ids) - 5L) else ""
    dcf_abort("None of the runs {shown}{more} is in the memory.", class = "memory", call = call)
  }
}

# A task's run ids. Readers filter evaluations by this explicit list rather than by a join
# on runs: PostgreSQL then uses the run_id index even before its statistics catch up with a
# bulk import (the join was planned as a sequential scan, 100 times slower at 10^5 rows).
# Inside memory_do().
memory_task_runs <- function(memory, task_id) {
  as.integer(db_get(memory, "SELECT run_id FROM runs WHERE task_id = $1 ORDER BY run_id",
                    list(task_id))$run_id)
}

# "`column` is one of the ids bound at placeholder $`k`", the ids bound as one parameter,
# sql_ids(): any number fits one statement (SQLite takes 32766 parameters at most, and
# RPostgres loses its synchronisation with the server from 32767 on), and both dialects
# still read the list through the column's index.
sql_in <- function(memory, column, k = 1L) {
  memory_dialect(memory)$in_ids(column, paste0("$", k))
}

# The parameter of sql_in() for `ids`.
sql_ids <- function(memory, ids) memory_dialect(memory)$ids_value(as.integer(ids))

# The shared query of the iteration readers: evaluations of the runs `runs` (NULL for all)
# that meet the conditions `where` (SQL on evaluations, whose placeholders, numbered after
# those of `runs`, take `where_params`). Evaluations are
# read alone and their runs' tasks apart: joined in one query, PostgreSQL without fresh
# statistics planned sequential scans of runs and tasks (90 ms instead of 1 at 10^6 rows).
memory_iterations_query <- function(memory, runs = NULL, where = character(),
                                    order = "run_id, iteration", limit = NULL,
                                    details = FALSE, space = NULL, where_params = list(),
                                    call = rlang::caller_env()) {
  rows <- memory_evaluation_rows(memory, runs, where, order, limit, details, where_params,
                                 call)
  task_sql <- paste(
    "SELECT r.run_id, t.name AS task, t.space FROM runs r JOIN tasks t ON t.task_id = r.task_id",
    if (!is.null(runs)) paste("WHERE", sql_in(memory, "r.run_id")) else ""
  )
  tasks <- memory_do(memory, call = call, function() {
    db_get(memory, task_sql, if (!is.null(runs)) list(sql_ids(memory, runs)))
  })
  m <- match(rows$run_id, tasks$run_id)
  rows$task <- tasks$task[m]
  rows$space <- tasks$space[m]
  memory_iterations_frame(rows, details = details, space = space)
}

# The evaluation rows of memory_iterations_query(), in one query.
memory_evaluation_rows <- function(memory, runs, where, order, limit, details, where_params,
                                   call) {
  # `where` numbers its own placeholders after the one of `runs`.
  params <- c(if (!is.null(runs)) list(sql_ids(memory, runs)), where_params)
  if (!is.null(runs)) where <- c(sql_in(memory, "run_id"), where)
  sql <- paste(
    "SELECT run_id, iteration, phase, unit_params, real_params, score, raw, error, duration,",
    "evaluated_at", if (details) ", details" else "", "FROM evaluations",
    if (length(where) > 0L) paste("WHERE", paste(where, collapse = " AND ")) else "",
    "ORDER BY", order
  )
  if (!is.null(limit)) {
    sql <- paste0(sql, " LIMIT $", length(params) + 1L)
    params <- c(params, list(as.integer(limit)))
  }
  memory_do(memory, call = call, function() db_get(memory, sql, params))
}

# Query rows to the readers' data frame. Parameters are parsed once per distinct space
# (not per task or row): a memory of many tasks on one space parses in one call. `space`
# gives the parameter columns even when there are no rows.
memory_iterations_frame <- function(rows, details = FALSE, space = NULL) {
  n <- nrow(rows)
  groups <- split(seq_len(n), rows$space)
  spaces <- lapply(names(groups), memory_space_parse)
  nms <- unique(as.character(c(if (!is.null(space)) space_names(space),
                               unlist(lapply(spaces, space_names)))))
  real <- matrix(NA_real_, n, length(nms), dimnames = list(NULL, nms))
  unit <- real
  for (g in seq_along(groups)) {
    idx <- groups[[g]]
    cols <- space_names(spaces[[g]])
    real[idx, cols] <- json_parse_rows(rows$real_params[idx], length(cols))
    unit[idx, cols] <- json_parse_rows(rows$unit_params[idx], length(cols))
  }
  colnames(unit) <- paste0(nms, rep("_unit", length(nms)))
  out <- data.frame(run_id = as.integer(rows$run_id), task = as.character(rows$task),
                    iteration = as.integer(rows$iteration), phase = as.character(rows$phase))
  out <- cbind(out, as.data.frame(real), as.data.frame(unit))
  out$score <- as.double(rows$score)
  out$raw <- as.double(rows$raw)
  out$error <- as.character(rows$error)
  out$duration <- as.double(rows$duration)
  out$time <- as_time(rows$evaluated_at)
  if (details) out$details <- lapply(rows$details, json_unpack)
  out
}

#' Best optimised parameter sets of a task
#'
#' The procedural memory's optimised parameter sets of the task's finished runs, one per
#' run, best first: by the mean score of the final evaluations, then by the score the
#' surrogate model predicted. Transfer learning starts a similar task from these. A run
#' that has neither (every evaluation failed) is left out: its point was never measured.
#'
#' @inheritParams dcf_runs
#' @param task A task name.
#' @param n How many sets, from as many distinct runs.
#' @returns A data frame of at most `n` rows with columns `run_id`, `task`, the parameters
#'   on the real scale, on the normalised scale (`<name>_unit`), `predicted` and
#'   `final_mean`.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' info <- list(task = "demo", space = dcf_space(x = c(0, 10)), strategy = "raw",
#'              budget = dcf_budget(init = 2, infill = 0, final = 1, transfer = 0))
#' run <- dcf:::memory_run_start(memory, info)
#' dcf:::memory_run_finish(memory, run, list(unit = c(x = 0.5), real = c(x = 5),
#'                                           predicted = 0.9, final_mean = 0.8))
#' dcf_best_params(memory, "demo")
#' dcf_memory_close(memory)
dcf_best_params <- function(memory, task, n = 3) {
  check_memory(memory)
  check_string(task)
  check_count(n, min = 1)
  found <- memory_task_require(memory, task)
  rows <- memory_do(memory, function() {
    runs <- as.integer(db_get(memory, paste(
      "SELECT run_id FROM runs WHERE task_id = $1 AND status = 'finished'"
    ), list(found$task_id))$run_id)
    db_get(memory, paste(
      "SELECT run_id, unit_params, real_params, predicted, final_mean FROM results",
      # A run that measured nothing (every evaluation failed, so no model and no final
      # mean) has a point that is only its first design point: nothing to transfer.
      "WHERE", sql_in(memory, "run_id"),
      "AND (final_mean IS NOT NULL OR predicted IS NOT NULL)",
      "ORDER BY final_mean DESC NULLS LAST, predicted DESC NULLS LAST, run_id",
      "LIMIT $2"
    ), list(sql_ids(memory, runs), as.integer(n)))
  })
  nms <- space_names(found$space)
  real <- json_parse_rows(rows$real_params, length(nms))
  unit <- json_parse_rows(rows$unit_params, length(nms))
  colnames(real) <- nms
  colnames(unit) <- paste0(nms, rep("_unit", length(nms)))
  out <- data.frame(run_id = as.integer(rows$run_id), task = rep(task, nrow(rows)))
  out <- cbind(out, as.data.frame(real), as.data.frame(unit))
  out$predicted <- as.double(rows$predicted)
  out$final_mean <- as.double(rows$final_mean)
  out
}

#' Best iterations of a task
#'
#' The top share of a task's optimisation iterations by score, over all its runs: exactly
#' the evaluations that the meta-learning analysis of the paper (its top 35 %,
#' [dcf_reduce_bounds()] on this task with the same `top`) keeps and tests. The `final`
#' re-evaluations of the chosen point are left out, since they would count one point many
#' times, and so are failed evaluations, whose imputed score says nothing of their point.
#'
#' @inheritParams dcf_best_params
#' @param top The share of iterations to keep, in (0, 1]. The number kept is rounded up:
#'   `ceiling(top * n)` of `n` iterations (with a tolerance of 1e-9, so 35 % of 20 is 7),
#'   so at least one; the rule of [dcf_reduce_bounds()].
#' @returns A data frame with the columns of [dcf_iterations()], best score first (ties in
#'   run and iteration order), among the evaluations that scored: a failed evaluation's
#'   imputed score says nothing of its point. Iterations that tie in score with the last one kept are kept
#'   too, as [dcf_reduce_bounds()] keeps them, so more than `ceiling(top * n)` rows can
#'   come back.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' info <- list(task = "demo", space = dcf_space(x = c(0, 10)), strategy = "raw",
#'              budget = dcf_budget(init = 2, infill = 0, final = 0, transfer = 0))
#' run <- dcf:::memory_run_start(memory, info)
#' for (i in 1:4) {
#'   dcf:::memory_record_evaluation(memory, run, list(
#'     iteration = i, phase = "init", unit = c(x = i / 5), real = c(x = 2 * i),
#'     score = i))
#' }
#' dcf_top_iterations(memory, "demo", top = 0.5)
#' dcf_memory_close(memory)
dcf_top_iterations <- function(memory, task, top = 0.35) {
  check_memory(memory)
  check_string(task)
  check_number(top, min = 0, max = 1, above_min = TRUE)
  found <- memory_task_require(memory, task)
  runs <- memory_do(memory, function() memory_task_runs(memory, found$task_id))
  # What the evaluations measured: a failed one's score is imputed (for the surrogate),
  # which says nothing of its point and may even rank it first (0 for a negated cost).
  where <- c("phase <> 'final'", "raw IS NOT NULL")
  analysed <- paste(c(sql_in(memory, "run_id"), where), collapse = " AND ")
  ids <- sql_ids(memory, runs)
  n <- memory_do(memory, function() {
    db_get(memory, paste("SELECT COUNT(*) AS n FROM evaluations WHERE", analysed),
           list(ids))$n
  })
  keep <- top_count(n, top)
  if (keep == 0L) {
    return(memory_iterations_query(memory, runs, where, limit = 0L, space = found$space))
  }
  # The score at the cut, then every iteration scoring as well: a whole tie, as
  # dcf_reduce_bounds() keeps it (top_rows()).
  cut <- memory_do(memory, function() {
    db_get(memory, paste("SELECT raw FROM evaluations WHERE", analysed,
                         "ORDER BY raw DESC LIMIT 1 OFFSET $2"),
           list(ids, keep - 1L))$raw
  })
  memory_iterations_query(memory, runs, c(where, "raw >= $2"),
                          order = "raw DESC, run_id, iteration", space = found$space,
                          where_params = list(cut))
}

#' Forget a task
#'
#' Deletes everything the memory learnt about a task: its runs and their evaluations, their
#' optimised parameter sets, the reduced bounds stored for the task, and the task itself.
#' Its object stays in the semantic memory, since other tasks may share it. Reduced bounds
#' of a group of tasks that includes it are kept too: a run that names the group as its
#' reference uses them as stored (they can't be reduced again without the task's
#' evaluations, and the run notes it), and learns its points from the group's other tasks.
#' An experiment's claims on the task's
#' units go with them, so the experiment run again runs them anew.
#'
#' A SQLite memory's file keeps the pages it freed, for its next rows; to give them back to
#' the disk, run `DBI::dbExecute(memory$con, "VACUUM")` while no other process uses the
#' memory (it rewrites the whole file). PostgreSQL reuses them through its autovacuum.
#'
#' A task with a run that a live process is still carrying out is not forgotten: that
#' process would lose every evaluation it made, and stop at its next one. Nor is a task
#' with an ask/tell point out for evaluation ([dcf_ask()] without its [dcf_tell()] or
#' [dcf_abandon()] yet), whatever became of the process that asked: the cell's score
#' would have no run to go to.
#'
#' @inheritParams dcf_best_params
#' @param force Forget the task even while a live process runs one of its runs, or a point
#'   is out for evaluation (that run
#'   then stops with `dcf_error_memory` at its next write).
#' @returns A list with the numbers of `runs` and `evaluations` forgotten, invisibly.
#' @family memory
#' @export
#' @examples
#' memory <- dcf_memory("sqlite::memory:")
#' info <- list(task = "demo", space = dcf_space(x = c(0, 10)), strategy = "raw",
#'              budget = dcf_budget(init = 2, infill = 0, final = 0, transfer = 0))
#' run <- dcf:::memory_run_start(memory, info)
#' dcf_forget(memory, "demo")
#' dcf_memory_close(memory)
dcf_forget <- function(memory, task, force = FALSE) {
  check_memory(memory)
  check_string(task)
  check_flag(force)
  task_id <- memory_task_require(memory, task)$task_id
  counts <- memory_do(memory, transaction = TRUE, function() {
    # The task's row locked first: a run started after the check below would be deleted
    # with the others (PostgreSQL's statements see what commits between them). Its start
    # waits for this forget, then makes the task again (memory_run_start()). SQLite's write
    # transaction already holds the whole memory.
    db_get(memory, paste0("SELECT task_id FROM tasks WHERE task_id = $1",
                          memory_dialect(memory)$lock_rows), list(task_id))
    if (!force) check_task_runs_unowned(memory, task, task_id)
    runs <- memory_task_runs(memory, task_id)
    in_runs <- sql_in(memory, "run_id")
    ids <- list(sql_ids(memory, runs))
    n_evaluations <- db_exec(memory, paste("DELETE FROM evaluations WHERE", in_runs), ids)
    db_exec(memory, paste("DELETE FROM results WHERE", in_runs), ids)
    db_exec(memory, paste("DELETE FROM proposals WHERE", in_runs), ids)
    # An experiment's claims on the task's units (its runs, its bounds reduction): done,
    # they would name runs that are gone; the experiment run again makes them anew.
    db_exec(memory, paste("DELETE FROM claims WHERE", in_runs), ids)
    db_exec(memory, "DELETE FROM claims WHERE unit_key = $1", list(claim_bounds_key(task)))
    n_runs <- db_exec(memory, "DELETE FROM runs WHERE task_id = $1", list(task_id))
    db_exec(memory, "DELETE FROM bounds WHERE scope = $1", list(task))
    db_exec(memory, "DELETE FROM tasks WHERE task_id = $1", list(task_id))
    list(runs = as.integer(n_runs), evaluations = as.integer(n_evaluations))
  })
  memory$spaces <- list()
  dcf_inform(paste("Forgot task {.val {task}}: {counts$runs} run{?s},",
                   "{counts$evaluations} evaluation{?s}."))
  invisible(counts)
}

# A task whose run another live process is carrying out (see owner_gone_reason()) is not the
# caller's to delete: dcf_error_run_busy, naming the owner. This process's own runs are its
# own to forget: none of them is under way while it calls.
check_task_runs_unowned <- function(memory, task, task_id, call = rlang::caller_env()) {
  running <- db_get(memory, paste("SELECT run_id,", owner_columns(memory),
                                  "FROM runs WHERE task_id = $1 AND status = 'running'"),
                    list(task_id))
  for (i in seq_len(nrow(running))) {
    row <- running[i, , drop = FALSE]
    own <- owner_is_this_process(row)
    if (!own && is.na(owner_gone_reason(row, stale_after = stale_after_default))) {
      dcf_abort(c("Task {.val {task}} has a run in progress: run {row$run_id}, by a live process ({owner_describe(row)}).",
                  i = "Forget it once that run has ended, or with {.code force = TRUE}."),
                class = "run_busy", run_id = row$run_id,
                owner = list(host = row$host, pid = row$pid, heartbeat_at = row$heartbeat_at),
                call = call)
    }
  }
  # An ask/tell run's point out on a cell is in progress whatever became of the process
  # that asked for it (a command line's is gone at once): its score is still to be told.
  out <- db_get(memory, paste(
    "SELECT p.run_id, p.iteration, p.asked_host, p.asked_pid FROM proposals p",
    "JOIN runs r ON r.run_id = p.run_id",
    "WHERE r.task_id = $1 AND r.status = 'running' AND p.status = 'pending'",
    "ORDER BY p.run_id LIMIT 1"
  ), list(task_id))
  if (nrow(out)) {
    dcf_abort(c("Task {.val {task}} has a point out for evaluation: iteration {out$iteration} of run {out$run_id}, asked by {out$asked_host} (pid {out$asked_pid}).",
                i = "Forget it once that point is told or abandoned ({.fn dcf_abandon}), or with {.code force = TRUE}."),
              class = "run_busy", run_id = out$run_id,
              owner = list(host = out$asked_host, pid = out$asked_pid, heartbeat_at = NA),
              call = call)
  }
  invisible()
}
