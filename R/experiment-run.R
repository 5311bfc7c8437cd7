# dcf_experiment(): the paper's protocol. Reference objects are optimised
# first (their runs fill the memory and give the reduced bounds), then every
# target x condition x run. Each run is a unit of work with its own stored
# seed, so the protocol can run in parallel, be stopped, and be resumed.

#' Run the paper's experimental protocol
#'
#' For each reference object, `reference_runs` raw runs build the knowledge
#' (episodic and procedural memory) and its bounds are reduced (Algorithm 1).
#' Then each target is optimised `runs` times under each condition, learning
#' from its reference.
#'
#' Every run is a unit with its own seed, derived from `seed` through
#' L'Ecuyer-CMRG streams in a fixed unit order and stored with the run, so
#' results do not depend on the order or the worker that ran them. Units run
#' through [future.apply::future_lapply()] when that package is installed:
#' the user picks the plan (`future::plan(multisession, workers = 2)`); each
#' worker opens its own connection to `memory`, which must then be a file or a
#' server, not `sqlite::memory:`. Re-running the same call skips finished runs
#' and resumes interrupted ones. Progress is reported through progressr when it
#' is installed (wrap the call in `progressr::with_progress()`).
#'
#' Several processes, on one machine or many, may run the same call on one
#' shared memory (PostgreSQL): each unit (a run, or a reference's bounds
#' reduction) is claimed in the memory before it runs, so the processes split
#' the units and none runs twice. A process that finds every remaining unit
#' claimed by others waits for them; a claim whose owner is gone (its process
#' died on this host, or it has been silent for `stale_after` seconds) is
#' taken over, and its run resumed. Every call returns the whole protocol. See
#' `vignette("shared-memory")` for a cluster of machines.
#'
#' @param targets Names of the objects to learn (e.g. from [dcf_library()]).
#' @param references Names of the known objects. Unnamed: each target's
#'   reference is its most similar one by shape ([dcf_similar()]; needs the
#'   objects registered with [dcf_object()]). Named by target: the pairing
#'   given by a person (the paper's human-in-the-loop variant). Or
#'   `"mismatched"`, the negative-transfer control for targets of
#'   [dcf_library()]: each target learns from a reference object of another
#'   family than its own and its right reference's, drawn from `seed`. The
#'   runs keep the seeds they have with the library's right pairing (the
#'   reference runs are the same ones), so the control differs from the
#'   protocol in the reference only; raw runs, which need no reference, are
#'   shared.
#' @param conditions Strategies to compare, a subset of `"raw"`, `"tl"`,
#'   `"ml"`, `"ml+tl"` and `"auto"` (see [dcf_optimize()]).
#' @param runs Independent runs per target and condition.
#' @param objective A function of an object name returning the objective to
#'   optimise for that object (a [dcf_objective()], whose space every run
#'   searches), e.g. [landscape_objective()] or [grasp_objective()].
#' @param budget A [dcf_budget()] for every run.
#' @param memory A [dcf_memory()].
#' @param seed A whole number: the experiment's seed.
#' @param name A name for the experiment: task names are
#'   `"<name>:<object>"`, so experiments with different objectives can share a
#'   memory.
#' @param reference_runs Raw runs per reference object.
#' @param reps Which of the `runs` replicates of each target and condition to
#'   run and report (by default all of them). A subset keeps the seeds the
#'   replicates have in the whole protocol, so a protocol can be run, or
#'   reported, replicate by replicate.
#' @param settings [dcf_settings()] for every run.
#' @param stale_after Seconds without a heartbeat after which another process
#'   takes over a unit (and its run); see [dcf_heartbeat()] for objectives
#'   whose evaluations take longer.
#' @returns A `dcf_experiment` object: the settings and a data frame `runs`
#'   with one row per unit (`stage`, `"reference"` for the runs that fill the
#'   memory and `"target"` for the compared ones; `target`, `reference`,
#'   `condition`, `rep`, `pairing` (`"right"` or `"mismatched"` for a target's
#'   runs, `NA` for a reference's), `task`, `reference_task` (the task whose
#'   memory a target run learns from), `seed`, `run_id`, `status`, `final_mean`,
#'   and, when the objective knows its optimum, `final_expected` (the
#'   noise-free score of the final point), `optimum` and `regret`), and `convergence`, the
#'   best score so far per evaluation of each target run (`NA` until the run
#'   has a score). See [dcf_compare()].
#' @family experiment
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' ex <- dcf_experiment(targets = "hammer_claw", references = c(hammer_claw = "hammer_mallet"),
#'   conditions = c("raw", "tl"), runs = 1, reference_runs = 2,
#'   budget = dcf_budget(init = 10, infill = 2, final = 2), memory = memory, seed = 1)
#' ex$runs
#' }
dcf_experiment <- function(targets, references, conditions = c("raw", "tl", "ml", "ml+tl"),
                           runs = 6, objective = landscape_objective, budget = dcf_budget(),
                           memory = dcf_memory(), seed = 1, name = "dcf",
                           reference_runs = runs, settings = dcf_settings(),
                           stale_after = 600, reps = seq_len(runs)) {
  check_strings(targets)
  if (anyDuplicated(targets)) {
    # Each target's runs already are `runs` replicates; a repeated name would run them twice.
    dcf_abort(c("{.arg targets} must be distinct.",
                x = "{.val {unique(targets[duplicated(targets)])}} {?is/are} repeated."),
              class = "argument")
  }
  check_strings(references)
  if (!is.character(conditions) || length(conditions) == 0L) {
    dcf_abort("{.arg conditions} must name strategies among {.val {dcf_strategies}}, not {what_was(conditions)}.",
              class = "strategy")
  }
  bad <- setdiff(conditions, dcf_strategies)
  if (length(bad)) {
    dcf_abort("{.arg conditions} must be among {.val {dcf_strategies}}; not {.val {bad}}.",
              class = "strategy")
  }
  check_count(runs, min = 1)
  check_count(reference_runs, min = 1)
  if (!is.numeric(reps) || length(reps) == 0L || anyNA(reps) || any(reps != round(reps)) ||
      any(reps < 1 | reps > runs)) {
    dcf_abort("{.arg reps} must be replicates among 1 to {runs}.", class = "argument")
  }
  if (!is.function(objective)) {
    dcf_abort("{.arg objective} must be a function of an object name.", class = "objective")
  }
  check_memory(memory)
  check_count(seed, min = 0)
  check_string(name)
  check_settings(settings)
  check_number(stale_after, min = 0)

  pairs <- experiment_pairs(targets, references, memory, seed)
  check_budget(budget, experiment_space(objective, unique(c(pairs$reference, pairs$target))))
  for (condition in conditions) check_strategy_budget(condition, budget)
  units <- experiment_units(pairs, conditions, runs, reference_runs, name, seed)
  units <- units[units$stage == "reference" | units$rep %in% reps, , drop = FALSE]
  url <- experiment_memory_url(memory)
  job <- experiment_job(objective, budget, settings, url, name, stale_after)

  dcf_inform("Experiment {.val {name}}: {sum(units$stage == 'reference')} reference run{?s}, then {sum(units$stage == 'target')} target run{?s}.")
  ref_units <- units[units$stage == "reference", , drop = FALSE]
  done_ref <- experiment_run_units(ref_units, job, memory)
  experiment_reduce_bounds(unique(ref_units$task), memory, seed, job)
  tgt_units <- units[units$stage == "target", , drop = FALSE]
  done_tgt <- experiment_run_units(tgt_units, job, memory)

  new_dcf_experiment(name, pairs, conditions, runs, reference_runs, budget, seed,
                     rbind(done_ref, done_tgt), memory, objective)
}

experiment_task <- function(name, object) paste0(name, ":", object)

# The space every run searches: the objective's, as the factory builds it for each object
# of the protocol. Every object's is built here, before any run: a factory that fails for
# one object (an unknown name, a mesh the simulator can't use) would otherwise stop the
# experiment after the runs before it had been spent.
experiment_space <- function(objective, objects, call = rlang::caller_env()) {
  spaces <- lapply(objects, function(object) {
    # One handler: a dcf_error handler beside it would re-raise into this one.
    built <- tryCatch(objective(object), error = function(e) {
      if (inherits(e, "dcf_error")) stop(e)
      dcf_abort("{.arg objective} fails for the object {.val {object}}.", class = "objective",
                parent = e, call = call)
    })
    as_objective(built, arg = sprintf("objective(\"%s\")", object), call = call)$space
  })
  differs <- !vapply(spaces, identical, logical(1), spaces[[1]])
  if (any(differs)) {
    dcf_abort(c("{.arg objective} must give every object the same space.",
                x = "{.val {objects[differs]}} differ{?s/} from {.val {objects[[1]]}}."),
              class = "space", call = call)
  }
  spaces[[1]]
}

# Each target's reference: given (named `references`) or the most similar
# reference object by shape.
experiment_pairs <- function(targets, references, memory, seed, call = rlang::caller_env()) {
  if (identical(references, "mismatched")) return(mismatched_pairs(targets, seed, call = call))
  if (!is.null(names(references)) && all(nzchar(names(references)))) {
    missing <- setdiff(targets, names(references))
    if (length(missing)) {
      dcf_abort("{.arg references} names no reference for {.val {missing}}.", class = "reference",
                call = call)
    }
    return(check_pairs_distinct(data.frame(target = targets,
                                           reference = unname(references[targets])), call))
  }
  ref <- vapply(targets, function(t) {
    ranked <- dcf_similar(t, memory, k = Inf)
    ranked <- ranked[ranked$name %in% references, , drop = FALSE]
    if (nrow(ranked) == 0L) {
      dcf_abort("No reference object is registered to compare {.val {t}} with.", class = "reference",
                call = call)
    }
    ranked$name[[1]]
  }, character(1))
  check_pairs_distinct(data.frame(target = targets, reference = unname(ref)), call)
}

# A named pairing's target learns from another object (similarity and the mismatched
# pairing never pair one with itself): its own name as its reference would record the
# reference runs under the target's task, and every transfer strategy would refuse it after
# the reference runs had been spent.
check_pairs_distinct <- function(pairs, call) {
  own <- pairs$target[pairs$target == pairs$reference]
  if (length(own)) {
    dcf_abort(c("A target can't be its own reference.",
                x = "{.arg references} pairs {.val {own}} with {cli::qty(length(own))}{?itself/themselves}."),
              class = "reference", call = call)
  }
  # A target that is another's reference (q -> r -> t) would record its target runs, of
  # every condition, under the task its reference runs are in: t would learn from whichever
  # of them had finished, not from r's reference runs alone.
  both <- intersect(pairs$target, pairs$reference)
  if (length(both)) {
    dcf_abort(c("An object can't be both a target and a reference of the experiment.",
                x = "{.val {both}} {cli::qty(length(both))}{?is a target and a reference/are targets and references}: its target runs would be learnt from as reference knowledge.",
                i = "Run the chain as two experiments, or give the reference object another name."),
              class = "reference", call = call)
  }
  pairs
}

# The units of work in a fixed order, each with its seed from its own
# L'Ecuyer-CMRG stream. The streams follow one fixed layout whatever is asked
# for: the reference runs of the right pairing's references, then target x
# paper strategy x run, then target x strategy x run for the strategies
# beyond the paper, then the reference runs of any other reference that a
# mismatched pairing needs. A unit's seed therefore depends neither on the
# other conditions asked for nor on the pairing: the paper's protocol keeps
# its seeds, and a strategy or a control can be added to a finished experiment.
experiment_units <- function(pairs, conditions, runs, reference_runs, name, seed) {
  right <- unique(pairs$right_reference %||% pairs$reference)
  refs <- c(right, setdiff(unique(pairs$reference), right))
  ref_units <- expand.grid(rep = seq_len(reference_runs), object = refs, stringsAsFactors = FALSE)
  ref_units <- data.frame(stage = "reference", target = ref_units$object, reference = NA_character_,
                          condition = "raw", rep = ref_units$rep, pairing = NA_character_)
  n_right <- reference_runs * length(right)
  layout <- list(paper_strategies, setdiff(dcf_strategies, paper_strategies))
  blocks <- lapply(layout, function(strategies) {
    expand.grid(rep = seq_len(runs), condition = strategies, target = pairs$target,
                stringsAsFactors = FALSE)
  })
  grid <- do.call(rbind, blocks)
  grid$stream <- n_right + seq_len(nrow(grid))
  ref_streams <- c(seq_len(n_right), n_right + nrow(grid) + seq_len(nrow(ref_units) - n_right))
  grid <- grid[grid$condition %in% conditions, , drop = FALSE]
  grid <- grid[order(match(grid$target, pairs$target), match(grid$condition, conditions),
                     grid$rep), , drop = FALSE]
  at <- match(grid$target, pairs$target)
  tgt_units <- data.frame(stage = "target", target = grid$target,
                          reference = pairs$reference[at], condition = grid$condition,
                          rep = grid$rep, pairing = pairs$pairing[at] %||% "right")
  units <- rbind(ref_units, tgt_units)
  units$task <- experiment_task(name, units$target)
  units$reference_task <- ifelse(is.na(units$reference), NA_character_,
                                 experiment_task(name, units$reference))
  seeds <- stream_seeds(seed, nrow(ref_units) + nrow(do.call(rbind, blocks)))
  units$seed <- seeds[c(ref_streams, grid$stream)]
  rownames(units) <- NULL
  units
}

# Whole-number seeds from consecutive L'Ecuyer-CMRG streams: stream i gives
# unit i its seed, whatever runs first.
stream_seeds <- function(seed, n) {
  withr::with_preserve_seed({
    # Every kind named, as step_seed() does: sample.int() follows the sample kind.
    withr::with_seed(seed, .rng_kind = "L'Ecuyer-CMRG", .rng_normal_kind = "Inversion",
                     .rng_sample_kind = "Rejection", {
      stream <- .Random.seed
      vapply(seq_len(n), function(i) {
        stream <<- parallel::nextRNGStream(stream)
        assign(".Random.seed", stream, envir = globalenv())
        sample.int(.Machine$integer.max, 1L)
      }, integer(1))
    })
  })
}

experiment_memory_url <- function(memory) {
  url <- memory_url(memory)
  if (is.null(url) || identical(url, "sqlite::memory:")) {
    if (experiment_parallel()) {
      dcf_abort(c("Parallel workers can't share an in-memory SQLite memory.",
                  i = "Use a SQLite file or PostgreSQL, or a sequential plan."),
                class = "memory")
    }
    return(NULL)
  }
  url
}

experiment_parallel <- function() {
  requireNamespace("future", quietly = TRUE) && future::nbrOfWorkers() > 1L
}

# Runs the units not finished yet, as many as this process can claim, and waits for those
# that other processes hold; returns one row per unit with its run.
experiment_run_units <- function(units, job, memory, call = rlang::caller_env()) {
  if (nrow(units) == 0L) return(cbind(units, run_id = integer(), status = character()))
  repeat {
    existing <- with_memory_retry(function() experiment_existing(units, memory))
    todo <- which(existing$status != "finished" | is.na(existing$status))
    if (length(todo) == 0L) break
    # Replicate by replicate, so that a protocol stopped early has runs of every
    # target and condition (seeds are per unit: the order changes no result).
    todo <- todo[order(units$rep[todo])]
    unit_list <- lapply(todo, function(i) as.list(units[i, ]))
    results <- experiment_map(unit_list, job, memory, call = call)
    if (!any(vapply(results, function(r) isTRUE(r$ran), logical(1)))) experiment_wait()
  }
  cbind(units, existing)
}

# Units held by other processes: look again in a while.
experiment_wait <- function() Sys.sleep(getOption("dcf.experiment.poll", 2))

# The claim of a unit, unique across experiments (task names hold the experiment's name).
# A unit of the negative-transfer control has the seed of the same unit with the right
# reference: its reference tells the two apart.
experiment_unit_key <- function(unit) {
  key <- paste("run", unit$task, unit$condition, unit$seed, sep = "|")
  if (identical(unit$pairing, "mismatched")) key <- paste(key, unit$reference_task, sep = "|")
  key
}

# The run of each unit already in the memory (same task, strategy and seed, and, for a
# strategy that learns, the same reference: the negative-transfer control reuses the seeds
# of the right pairing). A failure to read is an error: read as "nothing done", it would
# run every unit again.
experiment_existing <- function(units, memory) {
  runs <- dcf_runs(memory)
  out <- data.frame(run_id = rep(NA_integer_, nrow(units)), status = NA_character_)
  if (nrow(runs) == 0L) return(out)
  for (i in seq_len(nrow(units))) {
    learns <- units$condition[i] != "raw" && !is.na(units$reference_task[i])
    same_reference <- if (learns) runs$reference %in% units$reference_task[i] else TRUE
    hit <- runs[runs$task == units$task[i] & runs$strategy == units$condition[i] &
                  runs$seed == units$seed[i] & same_reference, , drop = FALSE]
    if (nrow(hit)) {
      best <- hit[order(hit$status != "finished", -hit$run_id), , drop = FALSE][1, ]
      out$run_id[i] <- best$run_id
      out$status[i] <- best$status
    }
  }
  out
}

# What every unit of an experiment shares, for whichever process runs it (data-raw scripts
# that run chosen units build it here too, so they claim units as dcf_experiment() does).
experiment_job <- function(objective, budget, settings, url, name,
                           stale_after = stale_after_default) {
  list(objective = objective, budget = budget, settings = settings, url = url, name = name,
       stale_after = stale_after)
}

experiment_map <- function(unit_list, job, memory, call = rlang::caller_env()) {
  progress <- if (requireNamespace("progressr", quietly = TRUE)) {
    progressr::progressor(steps = length(unit_list))
  } else {
    function(...) NULL
  }
  worker <- function(unit) {
    on.exit(progress(sprintf("%s %s #%d", unit$target, unit$condition, unit$rep)), add = TRUE)
    experiment_run_unit(unit, job, memory)
  }
  if (!is.null(job$url) && requireNamespace("future.apply", quietly = TRUE)) {
    # One unit a future: workers take the units in order, replicate by replicate.
    tryCatch(experiment_future_lapply(unit_list, worker),
             FutureError = function(e) abort_experiment_worker(e, call))
  } else {
    lapply(unit_list, worker)
  }
}

experiment_future_lapply <- function(unit_list, worker) {
  # Each unit runs from its own seed (stream_seeds()); future's streams, drawn from the
  # caller's, are only for its own checks, and the caller's stream is left as it was.
  withr::with_preserve_seed(
    future.apply::future_lapply(unit_list, worker, future.seed = TRUE, future.packages = "dcf",
                                future.chunk.size = 1L)
  )
}

# A worker of the user's plan died (killed, out of memory): future says so in its own words,
# which speak of exportable references. Every unit is claimed in the memory, so the same
# call again runs what is left, and leaves the units other workers still run to them.
abort_experiment_worker <- function(e, call) {
  dcf_abort(c("A parallel worker of the experiment died before its unit ended.",
              i = "The units that ended are in the memory; the same call again runs the others (a unit still running in another worker is left to it).",
              i = "The plan's report: {conditionMessage(e)}"),
            class = "worker", parent = e, call = call)
}

# One unit, in whatever process runs it: a fresh connection when the memory has a URL (a
# connection can't travel to another process). The unit runs only under its claim, renewed
# with the run's heartbeat; looked up again once claimed, it is resumed when a process that
# is gone left it unfinished. Returns `ran = FALSE` when another process holds the unit.
experiment_run_unit <- function(unit, job, memory) {
  if (!is.null(job$url)) {
    memory <- dcf_memory(job$url)
    on.exit(dcf_memory_close(memory), add = TRUE)
  }
  key <- experiment_unit_key(unit)
  token <- experiment_claim(memory, job, key)
  if (is.null(token)) return(list(run_id = NA_integer_, ran = FALSE))
  done <- FALSE
  on.exit(if (!done) try(memory_claim_release(memory, key, token), silent = TRUE),
          add = TRUE, after = FALSE)
  existing <- with_memory_retry(function() experiment_existing(as.data.frame(unit), memory))
  run_id <- existing$run_id
  if (!identical(existing$status, "finished")) {
    run_id <- experiment_run_claimed(unit, job, memory, key, token, run_id)
  }
  memory_claim_done(memory, key, token, run_id)
  done <- TRUE
  list(run_id = as.integer(run_id), ran = TRUE)
}

experiment_claim <- function(memory, job, key) {
  with_memory_retry(function() memory_claim_unit(memory, job$name, key, job$stale_after))
}

experiment_run_claimed <- function(unit, job, memory, key, token, run_id) {
  local_beat_hook(every = min(10, job$stale_after / 4), function() {
    if (!memory_claim_renew(memory, key, token)) {
      dcf_abort("Another process took unit {.val {key}} over.", class = "run_busy")
    }
  })
  objective <- job$objective(unit$target)
  withr::local_options(dcf.verbose = FALSE)
  run <- if (!is.na(run_id)) {
    dcf_resume(run_id, objective, memory = memory, progress = FALSE,
               stale_after = job$stale_after)
  } else {
    # A raw unit keeps its target's pairing (for the tables), but learns from no reference.
    learns <- unit$condition != "raw" && !is.na(unit$reference_task)
    dcf_optimize(objective, task = unit$task, object = unit$target,
                 strategy = unit$condition, reference = if (learns) unit$reference_task,
                 budget = job$budget, seed = unit$seed, progress = FALSE, memory = memory,
                 settings = job$settings)
  }
  run$run_id
}

# Each reference's bounds are reduced once, by whichever process claims it; the others wait
# for the bounds to be stored.
experiment_reduce_bounds <- function(tasks, memory, seed, job) {
  for (task in tasks) {
    key <- claim_bounds_key(task)
    repeat {
      if (!is.null(with_memory_retry(function() memory_bounds_load(memory, task)))) break
      token <- experiment_claim(memory, job, key)
      if (is.null(token)) {
        experiment_wait()
        next
      }
      ok <- FALSE
      tryCatch({
        if (is.null(memory_bounds_load(memory, task))) dcf_reduce_bounds(task, memory, seed = seed)
        memory_claim_done(memory, key, token)
        ok <- TRUE
      }, finally = if (!ok) try(memory_claim_release(memory, key, token), silent = TRUE))
    }
  }
}
