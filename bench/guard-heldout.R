# The guarded strategy on landscape families that no design decision saw.
#
# Every setting of the guard was chosen on the landscape protocol's 10 targets (data-raw/
# negative-transfer.R, bench/guard-settings.R), so its figures there are the figures it was
# tuned on. This benchmark draws 10 new families of the same benchmark (landscape_objective()
# with descriptors of its own: a reference object and a target near it), two of whose
# targets carry a latent grip that shape does not show, as the library's poor pair does,
# and runs on them what the issue measures: the guard with the right references and with
# mismatched ones (each target with another family's reference), and Raw, ML+TL, Perrone's
# box and the guard's top box searched without the guard (bench/perrone.R, bench/top-box.R)
# with the guarded runs' seeds. The guard runs twice, with the default face checks and
# without (dcf_settings(guard_checkpoints = NULL)).
#
# Decided before it ran (bench/guard-settings.R found "no face checks" +0.3 on both
# pairings of the protocol, not significant, and above Perrone's box at p = 0.014 where the
# default is at 0.053): without face checks becomes the default only if, on these families,
# it ends no lower than the default with the right references and with the mismatched ones
# (mean over the 10 targets).
#
#   Rscript bench/guard-heldout.R [folder] [workers] [reps]
#
# Memories in `folder` (default /tmp/dcf-guard-heldout): one for the reference runs and the
# default guard's conditions, a copy of it with the reference runs for the variant.
# Resumable: run it again. Results: bench/results/guard-heldout.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
folder <- if (length(args) >= 1) args[[1]] else "/tmp/dcf-guard-heldout"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
reps <- if (length(args) >= 3) eval(parse(text = args[[3]])) else 1:6
dir.create(folder, showWarnings = FALSE, recursive = TRUE)
future::plan(future::multisession, workers = workers)
started <- Sys.time()
name <- "heldout"
seed <- 20261224
budget <- dcf_budget(init = 10, infill = 20, final = 10, transfer = 3)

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
heldout_families <- function(n, seed) {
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
    list(objects = objects, latent = latent, targets = targets,
         right = stats::setNames(paste0(ids, "_ref"), targets),
         mismatched = stats::setNames(paste0(ids[shift], "_ref"), targets))
  })
}
families <- heldout_families(10, seed)
# A closure over the families, so that it travels to the workers with them.
heldout_objective <- local({
  objects <- families$objects
  latents <- families$latent
  function(object) {
    latent <- if (object %in% names(latents)) latents[[object]] else 0
    dcf::landscape_objective(objects[[object]], latent = latent)
  }
})

knowledge <- file.path(folder, "default.sqlite")
variant_path <- file.path(folder, "no-face-checks.sqlite")
units_of <- function(references, pairing, conditions) {
  pairs <- data.frame(target = families$targets, reference = unname(references[families$targets]),
                      right_reference = unname(families$right[families$targets]),
                      pairing = pairing)
  u <- dcf:::experiment_units(pairs, conditions, runs = 6, reference_runs = 6, name = name,
                              seed = seed)
  u[u$rep %in% reps | u$stage == "reference", ]
}
run_units <- function(units, url, settings) {
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  job <- dcf:::experiment_job(heldout_objective, budget, settings, url, name)
  reference_tasks <- unique(units$reference_task[!is.na(units$reference_task)])
  if (any(units$condition %in% c("ml", "ml+tl"))) {
    dcf:::experiment_reduce_bounds(reference_tasks, memory, seed, job)
  }
  done <- dcf:::experiment_run_units(units[units$stage == "target", ], job, memory)
  runs <- dcf_runs(memory)
  trusted <- vapply(seq_len(nrow(done)), function(i) {
    if (done$condition[i] != "auto") return(NA)
    "trust" %in% dcf_guard_decisions(memory, done$run_id[i])$action
  }, logical(1))
  cbind(done[c("target", "condition", "pairing", "rep", "seed", "run_id")],
        final_mean = runs$final_mean[match(done$run_id, runs$run_id)], trusted = trusted)
}

# The reference runs, in the first memory; the variant's memory starts as a copy of it.
right_units <- units_of(families$right, "right", "auto")
wrong_units <- units_of(families$mismatched, "mismatched", "auto")
# Raw and ML+TL run with the guarded runs' seeds, as bench/guard-paired.R does: on this
# family a run's seed moves its score by as much as a strategy does (the right and the
# mismatched guarded runs of a target and replicate share theirs).
as_condition <- function(units, condition) {
  units$condition[units$stage == "target"] <- condition
  if (condition == "raw") units$reference <- units$reference_task <- NA_character_
  units
}
url <- paste0("sqlite://", knowledge)
invisible(local({
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  job <- dcf:::experiment_job(heldout_objective, budget, dcf_settings(), url, name)
  refs <- unique(rbind(right_units, wrong_units)[c("stage", "target", "rep", "seed", "task",
                                                   "condition", "reference", "reference_task",
                                                   "pairing")])
  dcf:::experiment_run_units(refs[refs$stage == "reference", ], job, memory)
}))
# Copied with SQLite's backup, which holds what the write-ahead log has not yet merged, and
# only while the first memory holds the reference runs alone: a target run found there would
# be taken for the variant's.
if (!file.exists(variant_path)) {
  memory <- dcf_memory(url)
  stopifnot(all(grepl("_ref$", dcf_runs(memory)$task)))
  dcf_memory_close(memory)
  from <- DBI::dbConnect(RSQLite::SQLite(), knowledge)
  to <- DBI::dbConnect(RSQLite::SQLite(), variant_path)
  RSQLite::sqliteCopyDatabase(from, to)
  DBI::dbDisconnect(from)
  DBI::dbDisconnect(to)
}
message(format(Sys.time()), ": reference runs done")

default <- rbind(run_units(right_units, url, dcf_settings()),
                 run_units(wrong_units, url, dcf_settings()),
                 run_units(as_condition(right_units, "ml+tl"), url, dcf_settings()),
                 run_units(as_condition(right_units, "raw"), url, dcf_settings()))
default$method <- ifelse(default$condition == "auto",
                         paste0("auto, ", default$pairing), default$condition)
message(format(Sys.time()), ": default conditions done")
guarded <- function(units) units[units$stage == "target" & units$condition == "auto", ]
variant <- rbind(run_units(guarded(right_units), paste0("sqlite://", variant_path),
                           dcf_settings(guard_checkpoints = NULL)),
                 run_units(guarded(wrong_units), paste0("sqlite://", variant_path),
                           dcf_settings(guard_checkpoints = NULL)))
variant$method <- paste0("auto no face checks, ", variant$pairing)
message(format(Sys.time()), ": variant done")

# Perrone's box from the reference's 6 runs, searched with the guarded right runs' seeds.
source("bench/perrone.R")
space <- grasp_space()
memory <- dcf_memory(url)
runs <- dcf_runs(memory)
perrone_boxes <- lapply(stats::setNames(nm = unique(families$right)), function(ref) {
  ids <- runs$run_id[runs$task == paste0(name, ":", ref) & runs$status == "finished"]
  stopifnot(length(ids) == 6L)
  perrone_box_of(lapply(ids, function(id) {
    it <- dcf_iterations(memory, run_id = id)
    it$score <- it$raw
    it
  }), space)
})
# The guard's top box, searched without the guard in the same way (bench/top-box.R).
top_boxes <- lapply(stats::setNames(nm = unique(families$right)), function(ref) {
  top_box_of(memory, paste0(name, ":", ref), space)
})
auto_right <- guarded(right_units)
box_runs <- function(boxes, method) {
  do.call(rbind, future.apply::future_lapply(seq_len(nrow(auto_right)), function(k) {
    u <- auto_right[k, ]
    box <- boxes[[families$right[[u$target]]]]
    final <- box_search_final(heldout_objective(u$target), box, u$seed, budget$final)
    data.frame(target = u$target, condition = method, pairing = "right", rep = u$rep,
               seed = u$seed, run_id = NA_integer_, final_mean = final, trusted = NA,
               method = paste0(method, ", right"))
  }, future.seed = TRUE, future.packages = "dcf", future.chunk.size = 1L))
}

results <- rbind(default, variant, box_runs(perrone_boxes, "perrone"),
                 box_runs(top_boxes, "top box"))
stopifnot(!anyNA(results$final_mean))
per_object <- tapply(results$final_mean, list(results$target, results$method), mean)
rownames(per_object) <- sub(paste0("^", name, "_"), "", rownames(per_object))
source("bench/paired.R")
tests <- rbind(
  paired_over_objects(per_object, "auto, right", "ml+tl", "two.sided"),
  paired_over_objects(per_object, "auto, right", "perrone, right", "greater"),
  paired_over_objects(per_object, "auto, right", "raw", "greater"),
  paired_over_objects(per_object, "auto, mismatched", "raw", "less"),
  paired_over_objects(per_object, "auto, mismatched", "raw", "two.sided"),
  paired_over_objects(per_object, "ml+tl", "perrone, right", "two.sided"),
  paired_over_objects(per_object, "auto no face checks, right", "auto, right", "two.sided"),
  paired_over_objects(per_object, "auto no face checks, mismatched", "auto, mismatched",
                      "two.sided"),
  paired_over_objects(per_object, "auto no face checks, right", "perrone, right", "greater"),
  paired_over_objects(per_object, "top box, right", "perrone, right", "greater"),
  paired_over_objects(per_object, "top box, right", "auto, right", "two.sided")
)
elapsed <- difftime(Sys.time(), started, units = "mins")
latent <- families$latent[families$latent > 0]
short <- function(x) sub(paste0("^", name, "_"), "", x)
# How often the guard trusted the reference's box: all targets, and the latent-grip ones.
trust_counts <- function(method) {
  x <- results[results$method == method, ]
  poor <- x$target %in% names(latent)
  sprintf("%s: %d of %d runs (latent-grip targets: %d of %d)", method, sum(x$trusted),
          nrow(x), sum(x$trusted[poor]), sum(poor))
}
write_paired_results(
  results, per_object, tests, "bench/results/guard-heldout",
  "The guarded strategy on 10 held-out landscape families (bench/guard-heldout.R)",
  sprintf("10 families drawn from seed %d (targets %s carry a latent grip of %s), 6 runs per target and method (replicates %s); Raw, ML+TL and Perrone's box run with the guarded runs' seeds. This call took %.0f min on %d workers (runs already in the memories are read back). Tests paired over the 10 targets (Wilcoxon signed-rank on per-target means).",
          seed, paste(short(names(latent)), collapse = " and "),
          paste(round(latent, 2), collapse = " and "), paste(range(reps), collapse = "-"),
          as.numeric(elapsed), workers))
trusted <- c("", "Boxes the guard trusted for the infill:", "",
             paste0("- ", vapply(grep("^auto", unique(results$method), value = TRUE),
                                 trust_counts, character(1))))
message(paste(trusted, collapse = "\n"))
cat(trusted, file = "bench/results/guard-heldout.md", sep = "\n", append = TRUE)
