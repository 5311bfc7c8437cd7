# What the dashboard shows, read from the memory: plain data frames and plots, so that the
# app (dashboard-app.R) only lays them out, and each piece can be tested without a browser.
# Every read is one short query outside any transaction: a reader never holds a lock.

# One row per run, as an operator reads it: where each run stands and how well it does. A
# run whose owner is gone keeps its stored status "running", said with it.
dashboard_runs <- function(memory, runs = dcf_runs(memory)) {
  extra <- memory_do(memory, function() {
    list(
      best = db_get(memory, paste("SELECT run_id, MAX(raw) AS best FROM evaluations",
                                  "WHERE phase <> 'final' GROUP BY run_id")),
      pending = dashboard_pending(memory)
    )
  })
  total <- runs$budget_init + runs$budget_infill + runs$budget_final
  data.frame(
    run = runs$run_id,
    task = runs$task,
    strategy = runs$strategy,
    reference = ifelse(is.na(runs$reference), "", runs$reference),
    status = ifelse(is.na(runs$owner_gone), runs$status, paste0(runs$status, ", owner gone")),
    progress = sprintf("%d/%d", runs$n_evaluations, total),
    pending = extra$pending$iteration[match(runs$run_id, extra$pending$run_id)],
    best = extra$best$best[match(runs$run_id, extra$best$run_id)],
    final = runs$final_mean,
    started = format(runs$started_at, "%Y-%m-%d %H:%M", tz = "UTC"),
    stringsAsFactors = FALSE
  )
}

# Scores as text on their own scale, as the comparison prints them (score_formatter()): a
# fixed number of decimals would show every score of a 1e-9-scale task as 0.00, like a task
# that scores zero. `scale` is the scores that set the decimals (a task's, a run's); scores
# that are all zero get the formatter's decimals for 1 (0.00, not 14 zeros). A missing score
# is blank, as the tables show missing values.
dashboard_score_text <- function(x, scale = x, extra = 0L) {
  scale <- scale[is.finite(scale) & scale != 0]
  text <- score_formatter(if (length(scale)) scale else 1)(x, extra)
  text[is.na(x)] <- ""
  text
}

# `frame` with its score `columns` as text, each group of rows (a task's runs) on the scale
# of its own scores.
dashboard_show_scores <- function(frame, columns, group = rep(1L, nrow(frame))) {
  shown <- frame
  for (column in columns) shown[[column]] <- character(nrow(frame))
  # Rows by group in one pass (a scan per group cost tasks x runs: 4 s at 10,000 tasks).
  for (rows in split(seq_len(nrow(frame)), group)) {
    scale <- unlist(frame[rows, columns], use.names = FALSE)
    for (column in columns) {
      shown[[column]][rows] <- dashboard_score_text(frame[[column]][rows], scale)
    }
  }
  shown
}

# An experiment's comparison as its tab shows it: every score on the scale of the table
# (one objective), the spread with one more decimal, as print() of a comparison does.
dashboard_show_comparison <- function(comparison) {
  table <- comparison$table
  tests <- comparison$tests
  scale <- c(table$mean, table$worst, table$best)
  for (column in intersect(c("mean", "median", "worst", "best", "regret"), names(table))) {
    table[[column]] <- dashboard_score_text(table[[column]], scale)
  }
  table$sd <- dashboard_score_text(table$sd, scale, extra = 1L)
  for (column in intersect(c("mean_a", "mean_b"), names(tests))) {
    tests[[column]] <- dashboard_score_text(tests[[column]], scale)
  }
  # Two significant digits, as print() gives them: three decimals made a p of 0.0002 "0.000".
  if (!is.null(tests$p_value)) tests$p_value <- format_p(tests$p_value)
  list(table = table, tests = tests)
}

# Columns of text that hold numbers are aligned right, as numbers are.
dashboard_align <- function(frame, right) {
  paste(ifelse(names(frame) %in% right | vapply(frame, is.numeric, logical(1)), "r", "l"),
        collapse = "")
}

# For each run whose owner is gone (see dcf_runs()), why, and what continues it.
dashboard_owner_notes <- function(runs) {
  gone <- which(!is.na(runs$owner_gone))
  vapply(gone, function(i) {
    owner_gone_text(runs$run_id[i], runs$owner_gone[i], runs$pid[i],
                    shown_name(runs$host[i], quote = ""))
  }, character(1))
}

# Pending ask/tell points; a memory older than the proposals table has none.
dashboard_pending <- function(memory) {
  if (!DBI::dbExistsTable(memory$con, "proposals")) {
    return(data.frame(run_id = integer(), iteration = integer()))
  }
  db_get(memory, "SELECT run_id, iteration FROM proposals WHERE status = 'pending'")
}

# A cheap fingerprint of everything the dashboard shows: it changes when anything is
# written, so the app re-reads only then. Objects change in place: the sum of their update
# times changes with any save, where the latest would not while another object's time is
# later (a row an older dcf wrote by the clock of a host ahead).
dashboard_signature <- function(memory) {
  row <- memory_do(memory, function() {
    db_get(memory, paste(
      "SELECT (SELECT COUNT(*) FROM runs) AS runs,",
      "(SELECT MAX(heartbeat_at) FROM runs) AS heartbeat,",
      # A run marked failed or interrupted changes its status and end only; a resume clears it.
      "(SELECT SUM(ended_at) FROM runs) AS ended,",
      "(SELECT MAX(evaluation_id) FROM evaluations) AS evaluations,",
      "(SELECT COUNT(*) FROM results) AS results,",
      "(SELECT MAX(bounds_id) FROM bounds) AS bounds,",
      "(SELECT SUM(updated_at) FROM objects) AS objects,",
      "(SELECT COUNT(*) FROM objects) AS n_objects"
    ))
  })
  paste(unlist(row), collapse = "/")
}

# One run's evaluations by phase with its best-so-far line (as plot() of a dcf_run). A run
# that has scored one point so far (the first tell, a run just started) has no line: drawn
# through one point, ggplot says on every refresh that the group has one observation.
dashboard_run_plot <- function(memory, run_id) {
  ev <- dcf_iterations(memory, run_id = run_id)
  # The runs of its task only, when its evaluations name it: a memory's every run took 0.5 s
  # at 20,000 runs, on every refresh.
  run <- dcf_runs(memory, task = if (nrow(ev)) ev$task[[1]] else NULL)
  run <- run[run$run_id == run_id, , drop = FALSE]
  plot_evaluations(ev, run$final_mean, sprintf("Run %d: %s (%s)", run_id, plot_title_name(run$task),
                                                run$strategy))
}

# One run's evaluations, the columns an operator checks.
dashboard_evaluations <- function(memory, run_id) {
  ev <- dcf_iterations(memory, run_id = run_id)
  ids <- setdiff(names(ev), c("run_id", "task", "iteration", "phase", "score", "raw", "error",
                              "duration", "time"))
  ids <- ids[!endsWith(ids, "_unit")]
  data.frame(iteration = ev$iteration, phase = ev$phase, score = ev$score, raw = ev$raw,
             error = ifelse(is.na(ev$error), "", ev$error), ev[ids],
             time = format(ev$time, "%Y-%m-%d %H:%M:%S", tz = "UTC"), check.names = FALSE)
}

# Objects, with whether their shape is known and embedded.
dashboard_objects <- function(memory) {
  obj <- memory_objects_list(memory, embeddings = TRUE)
  data.frame(object = obj$name, label = ifelse(is.na(obj$label), "", obj$label),
             points = obj$n_points, embedded = lengths(obj$embedding) > 0L,
             model = ifelse(is.na(obj$embedding_model), "", obj$embedding_model),
             stringsAsFactors = FALSE)
}

# The `k` nearest neighbours of an object by its stored embedding, among the objects
# embedded by the same network (the dashboard never starts Python to re-embed).
dashboard_neighbours <- function(memory, name, k = 5L) {
  obj <- memory_objects_list(memory, embeddings = TRUE)
  i <- match(name, obj$name)
  empty <- data.frame(neighbour = character(), distance = numeric(), label = character())
  if (is.na(i) || is.null(obj$embedding[[i]])) return(empty)
  same <- which(lengths(obj$embedding) == length(obj$embedding[[i]]) &
                  obj$embedding_model %in% obj$embedding_model[i] & seq_len(nrow(obj)) != i)
  if (length(same) == 0L) return(empty)
  features <- do.call(rbind, obj$embedding[same])
  rownames(features) <- obj$name[same]
  ranked <- rank_by_distance(obj$embedding[[i]], features, obj$label[same], k = k)
  data.frame(neighbour = ranked$name, distance = ranked$distance,
             label = ifelse(is.na(ranked$label), "", ranked$label))
}

# An experiment's runs brought up to date from the memory (status and final scores of the
# runs that finished since it was saved), for its comparison, with a note on where the
# scores come from. Run ids repeat from one memory to the next: a run is the experiment's
# only where this memory is the one it recorded (when it recorded one) and holds a run with
# the unit's task, id and seed. Any other unit keeps the experiment's stored results.
dashboard_experiment <- function(experiment, memory) {
  units <- experiment$runs
  if (!dashboard_same_memory(experiment$memory, memory)) {
    note <- sprintf(paste("This experiment was run on %s, not on the memory this dashboard",
                          "reads: its stored results are shown."), experiment$memory)
    return(list(experiment = experiment, note = note))
  }
  runs <- dcf_runs(memory)
  key <- dashboard_run_key(units, runs)
  ran <- !is.na(units$run_id)
  found <- match(key$units, key$runs)
  found[!ran] <- NA_integer_
  known <- !is.na(found)
  experiment$runs$final_mean[known] <- runs$final_mean[found[known]]
  experiment$runs$status[known] <- runs$status[found[known]]
  missing <- sum(ran & !known)
  note <- if (missing == 0L) {
    sprintf("Scores of the experiment's %d runs, read from this memory as they finish.",
            sum(ran))
  } else {
    sprintf(paste("%d of the experiment's %d runs are not in this memory (no run with their",
                  "task, id and seed): their stored results are shown."), missing, sum(ran))
  }
  list(experiment = experiment, note = note)
}

# What identifies a run across memories, for the units and the memory's runs alike: its
# task, id and seed (an experiment saved without seeds is matched on task and id).
dashboard_run_key <- function(units, runs) {
  fields <- intersect(c("task", "run_id", "seed"), names(units))
  if (!all(c("task", "run_id") %in% fields)) {
    return(list(units = rep(NA_character_, nrow(units)), runs = character()))
  }
  paste_fields <- function(frame) do.call(paste, c(unname(as.list(frame[fields])), sep = "\r"))
  list(units = paste_fields(units), runs = paste_fields(runs))
}

# Whether the memory an experiment recorded (see new_dcf_experiment()) is `memory`. Either
# side unknown (a DBI connection, an in-memory database, an experiment saved without it)
# counts as the same: the runs' tasks, ids and seeds still have to match. A SQLite file is
# compared by its normalised path, so that another spelling of it is the same memory.
dashboard_same_memory <- function(recorded, memory) {
  here <- memory_url(memory)
  if (is.null(recorded) || identical(recorded, "<connection>") || is.null(here)) return(TRUE)
  if (identical(memory_redact_url(here), recorded)) return(TRUE)
  if (!identical(memory$dialect, "sqlite")) return(FALSE)
  spec <- tryCatch(memory_parse_url(recorded), error = function(e) NULL)
  identical(spec$dialect, "sqlite") &&
    identical(normalizePath(spec$path, mustWork = FALSE),
              normalizePath(memory$path, mustWork = FALSE))
}

dashboard_read_experiment <- function(experiment, call = rlang::caller_env()) {
  if (is.null(experiment) || inherits(experiment, "dcf_experiment")) return(experiment)
  if (is.character(experiment) && length(experiment) == 1L && file.exists(experiment)) {
    experiment <- readRDS(experiment)
  }
  if (!inherits(experiment, "dcf_experiment")) {
    dcf_abort("{.arg experiment} must be a {.fn dcf_experiment} result or the RDS file it was saved to.",
              class = "argument", call = call)
  }
  experiment
}
