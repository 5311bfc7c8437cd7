# The guarded strategy against ML+TL, Raw and Perrone's box on the same seeds.
#
# The protocol gives every condition its own seeds, and on the landscape family
# a run's seed moves its final score by as much as the strategy does (one
# target's Raw runs span 32-78 %). This benchmark removes that noise from the
# comparisons the guard is measured by: it reruns ML+TL (right references) and
# Raw with the seeds of the guarded runs of data-raw/negative-transfer.R, on
# the same memory, and Perrone et al.'s box (bench/peers.R's peer, the box of
# the best evaluation of each of the reference's 6 runs searched by dcf's raw
# BO) with the same seeds, and compares each guarded run with the run of the
# same seed, paired over objects (Wilcoxon signed-rank on per-object means).
#
#   Rscript bench/guard-paired.R [memory-url] [workers]
#
# The memory must hold the guarded runs (data-raw/negative-transfer.R with
# stages "knowledge,runs"). Results: bench/results/guard-paired.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
future::plan(future::multisession, workers = workers)
memory <- dcf_memory(url)
# The landscape protocol's pairing, seed, name and budget, as paper_protocol ran them (and
# data-raw/negative-transfer.R after it).
right <- stats::setNames(paper_protocol$pairs$reference, paper_protocol$pairs$target)
job <- dcf:::experiment_job(landscape_objective, paper_protocol$budget, dcf_settings(), url,
                            paper_protocol$name)
started <- Sys.time()

guarded_units <- function(references) {
  pairs <- dcf:::experiment_pairs(names(right), references, memory, paper_protocol$seed)
  u <- dcf:::experiment_units(pairs, "auto", runs = 6, reference_runs = 6,
                              name = paper_protocol$name, seed = paper_protocol$seed)
  u[u$stage == "target", ]
}
auto_right <- guarded_units(right)
auto_wrong <- guarded_units("mismatched")
# The same units under another strategy: the guarded runs' seeds (the right and the
# mismatched guarded runs of a target and replicate share theirs).
as_condition <- function(units, condition) {
  units$condition <- condition
  if (condition == "raw") units$reference <- units$reference_task <- NA_character_
  units
}
runs_of <- function(units) {
  done <- dcf:::experiment_run_units(units, job, memory)
  runs <- dcf_runs(memory)
  cbind(done[c("target", "rep", "seed")],
        final_mean = runs$final_mean[match(done$run_id, runs$run_id)])
}
# Perrone et al.'s box needs every run of a reference (the best evaluation of each):
# the reference runs the memory lacks are run with the protocol's seeds (data-raw/
# negative-transfer.R redoes only the 3 best), and must end as in paper_protocol.
complete_references <- function() {
  pairs <- dcf:::experiment_pairs(names(right), right, memory, paper_protocol$seed)
  u <- dcf:::experiment_units(pairs, "raw", runs = 6, reference_runs = 6,
                              name = paper_protocol$name, seed = paper_protocol$seed)
  u <- u[u$stage == "reference", ]
  done <- dcf:::experiment_run_units(u, job, memory)
  runs <- dcf_runs(memory)
  shipped <- paper_protocol$runs[paper_protocol$runs$stage == "reference", ]
  again <- runs$final_mean[match(done$run_id, runs$run_id)]
  stopifnot(isTRUE(all.equal(again, shipped$final_mean[match(done$seed, shipped$seed)])))
  split(done$run_id, done$target)
}
source("bench/perrone.R")
space <- grasp_space()
perrone_boxes <- lapply(complete_references(), function(run_ids) {
  perrone_box_of(lapply(run_ids, function(id) {
    it <- dcf_iterations(memory, run_id = id)
    it$score <- it$raw  # the objective's value, as bench/peers.R reads it
    it
  }), space)
})
# Perrone's box searched by dcf's raw BO, with a guarded run's seed; its chosen point is
# re-evaluated as bench/peers.R does.
perrone_runs <- function(units) {
  rows <- future.apply::future_lapply(seq_len(nrow(units)), function(k) {
    u <- units[k, ]
    final <- box_search_final(landscape_objective(u$target), perrone_boxes[[right[[u$target]]]],
                              u$seed, paper_protocol$budget$final)
    data.frame(target = u$target, rep = u$rep, seed = u$seed, final_mean = final)
  }, future.seed = TRUE, future.packages = "dcf", future.chunk.size = 1L)
  do.call(rbind, rows)
}
results <- rbind(
  cbind(method = "auto, right", runs_of(auto_right)),
  cbind(method = "auto, mismatched", runs_of(auto_wrong)),
  cbind(method = "ml+tl, right", runs_of(as_condition(auto_right, "ml+tl"))),
  cbind(method = "raw", runs_of(as_condition(auto_right, "raw"))),
  cbind(method = "perrone, right", perrone_runs(auto_right))
)
stopifnot(!anyNA(results$final_mean))
per_object <- tapply(results$final_mean, list(results$target, results$method), mean)
source("bench/paired.R")
tests <- rbind(
  paired_over_objects(per_object, "auto, right", "ml+tl, right", "two.sided"),
  paired_over_objects(per_object, "auto, right", "perrone, right", "greater"),
  paired_over_objects(per_object, "ml+tl, right", "perrone, right", "two.sided"),
  paired_over_objects(per_object, "auto, right", "raw", "greater"),
  paired_over_objects(per_object, "auto, mismatched", "raw", "less"),
  paired_over_objects(per_object, "auto, mismatched", "raw", "two.sided")
)
elapsed <- difftime(Sys.time(), started, units = "mins")
write_paired_results(
  results, per_object, tests, "bench/results/guard-paired",
  "The guarded strategy against ML+TL, Raw and Perrone's box on the same seeds (bench/guard-paired.R)",
  sprintf("10 targets x 6 runs per method, the seeds of the guarded runs; %.1f min on %d workers (the runs the memory held already are read back, not run again).",
          as.numeric(elapsed), workers))
