# Held-out landscape families, for the benchmarks that test the guard on families no design
# decision saw (bench/guard-heldout.R; a development check that reruns some of their runs
# with another setting sources it too): the families drawn from a seed, their objective,
# the experiment's units on them, and a runner that reads back what a memory holds.

# Descriptors as the library defines them: extents (m) in decreasing order, elongation
# 1 - e2 / e1, flatness 1 - e3 / e2, the share of the bounding box the object fills, and
# compactness.
object_descriptors <- function(extents, box_fill, compactness) {
  e <- sort(extents, decreasing = TRUE)
  c(extent_1 = e[[1]], extent_2 = e[[2]], extent_3 = e[[3]], elongation = 1 - e[[2]] / e[[1]],
    flatness = 1 - e[[3]] / e[[2]], box_fill = box_fill, compactness = compactness)
}

# `n` families drawn from `seed`, over the library's range of shapes (largest extent 5-40 cm,
# the second 20-100 % of it, the third 10-90 % of the second): a reference object and a
# target whose extents, fill and compactness differ from it by about as much as the
# library's right pairs differ. Two targets get a latent grip of 0.25-0.45 (the library's
# poor pair has 0.35). The mismatched pairing gives each target the reference of another
# family.
heldout_families <- function(n, seed, name = "heldout") {
  withr::with_seed(seed, .rng_kind = "Mersenne-Twister", .rng_normal_kind = "Inversion",
                   .rng_sample_kind = "Rejection", {
    ids <- sprintf("%s_%02d", name, seq_len(n))
    objects <- list()
    for (id in ids) {
      e1 <- exp(stats::runif(1, log(0.05), log(0.4)))
      e2_share <- stats::runif(1, 0.2, 1)
      e3_share <- stats::runif(1, 0.1, 0.9)
      extents <- e1 * c(1, e2_share, e2_share * e3_share)
      fill <- stats::runif(1, 0.1, 0.65)
      compact <- exp(stats::runif(1, log(0.01), log(0.5)))
      objects[[paste0(id, "_ref")]] <- object_descriptors(extents, fill, compact)
      objects[[paste0(id, "_target")]] <- object_descriptors(
        extents * exp(stats::rnorm(3, sd = 0.2)),
        min(0.9, max(0.05, fill + stats::rnorm(1, sd = 0.05))),
        compact * exp(stats::rnorm(1, sd = 0.25)))
    }
    targets <- paste0(ids, "_target")
    latent <- stats::setNames(numeric(n), targets)
    latent[sample.int(n, 2L)] <- stats::runif(2L, 0.25, 0.45)
    shift <- seq_len(n)
    while (any(shift == seq_len(n))) shift <- sample.int(n)
    list(name = name, seed = seed, objects = objects, latent = latent, targets = targets,
         right = stats::setNames(paste0(ids, "_ref"), targets),
         mismatched = stats::setNames(paste0(ids[shift], "_ref"), targets))
  })
}

# The families' objective by object name: a closure over their descriptors, so that it
# travels to the workers with them.
heldout_objective_of <- function(families) {
  objects <- families$objects
  latents <- families$latent
  function(object) {
    latent <- if (object %in% names(latents)) latents[[object]] else 0
    dcf::landscape_objective(objects[[object]], latent = latent)
  }
}

# The experiment's units: each target with its reference of `pairing` ("right" or
# "mismatched"), 6 runs of each of `conditions` and 6 reference runs, the target runs kept
# to replicates `reps`.
heldout_units <- function(families, pairing, conditions, reps) {
  references <- families[[pairing]]
  pairs <- data.frame(target = families$targets, reference = unname(references[families$targets]),
                      right_reference = unname(families$right[families$targets]),
                      pairing = pairing)
  u <- dcf:::experiment_units(pairs, conditions, runs = 6, reference_runs = 6,
                              name = families$name, seed = families$seed)
  u[u$rep %in% reps | u$stage == "reference", ]
}

# The same units under another condition ("raw" drops the reference), with their seeds.
heldout_as_condition <- function(units, condition) {
  units$condition[units$stage == "target"] <- condition
  if (condition == "raw") units$reference <- units$reference_task <- NA_character_
  units
}

# The reference runs of `units`, in the memory at `url` (read back when it holds them).
run_heldout_references <- function(units, url, families, budget) {
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  job <- dcf:::experiment_job(heldout_objective_of(families), budget, dcf_settings(), url,
                              families$name)
  refs <- unique(units[units$stage == "reference",
                       c("stage", "target", "rep", "seed", "task", "condition", "reference",
                         "reference_task", "pairing")])
  invisible(dcf:::experiment_run_units(refs, job, memory))
}

# The target runs of `units` with `settings`, in the memory at `url` (runs it already holds
# are read back): one row per run with its final mean and, for a guarded run, whether the
# guard trusted the reference's box in the end and whether it distrusted a box it probed.
run_heldout_units <- function(units, url, settings, families, budget) {
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  name <- families$name
  job <- dcf:::experiment_job(heldout_objective_of(families), budget, settings, url, name)
  reference_tasks <- unique(units$reference_task[!is.na(units$reference_task)])
  if (any(units$condition %in% c("ml", "ml+tl"))) {
    dcf:::experiment_reduce_bounds(reference_tasks, memory, families$seed, job)
  }
  done <- dcf:::experiment_run_units(units[units$stage == "target", ], job, memory)
  runs <- dcf_runs(memory)
  decisions <- lapply(seq_len(nrow(done)), function(i) {
    if (done$condition[i] == "auto") dcf_guard_decisions(memory, done$run_id[i])
  })
  trusted <- vapply(decisions, function(d) if (is.null(d)) NA else "trust" %in% d$action,
                    logical(1))
  box_distrusted <- vapply(decisions, function(d) {
    if (is.null(d)) NA else any(d$check == "box" & d$action == "distrust")
  }, logical(1))
  cbind(done[c("target", "condition", "pairing", "rep", "seed", "run_id")],
        final_mean = runs$final_mean[match(done$run_id, runs$run_id)], trusted = trusted,
        box_distrusted = box_distrusted)
}

# A copy of the memory at `from` (a file) into `to`, made while it holds the reference runs
# alone: a target run found there would be taken for the variant's. SQLite's backup holds
# what the write-ahead log has not yet merged. A copy that exists is kept.
copy_reference_memory <- function(from, to) {
  if (file.exists(to)) return(invisible(to))
  memory <- dcf_memory(paste0("sqlite://", from))
  stopifnot(all(grepl("_ref$", dcf_runs(memory)$task)))
  dcf_memory_close(memory)
  src <- DBI::dbConnect(RSQLite::SQLite(), from)
  dst <- DBI::dbConnect(RSQLite::SQLite(), to)
  RSQLite::sqliteCopyDatabase(src, dst)
  DBI::dbDisconnect(src)
  DBI::dbDisconnect(dst)
  invisible(to)
}
