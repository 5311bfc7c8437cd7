# The guard's default trusted box, searched without the guard: on the landscape protocol's
# right references, the spread of each reference's top 35 % evaluations (their mean plus or
# minus one standard deviation per parameter, dcf_settings(guard_box = "top"),
# reference_top_box()) searched by dcf's raw BO, against Perrone et al.'s box searched the
# same way, with the same seeds: bench/guard-paired.R's Perrone runs, whose box is that of
# the best evaluation of each of the reference's 6 runs. It separates the box from the guard
# (the trust check, the transferred points, the stretch and the face checks): how much of
# the guarded strategy's result is the box's. Each chosen point is re-evaluated as
# bench/guard-paired.R re-evaluates Perrone's, and the two are compared paired over objects
# (Wilcoxon signed-rank on per-object means), with Auto and ML+TL on the same seeds too.
#
#   Rscript bench/top-box.R [memory-url] [workers]
#
# The memory must hold the protocol's 36 reference runs (data-raw/negative-transfer.R,
# stage "knowledge"); it is only read. Results: bench/results/top-box.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
future::plan(future::multisession, workers = workers)
memory <- dcf_memory(url)
right <- stats::setNames(paper_protocol$pairs$reference, paper_protocol$pairs$target)
space <- grasp_space()
started <- Sys.time()

# Each reference's top box, on the real scale, from its 6 runs (all finished).
source("bench/perrone.R")
runs <- dcf_runs(memory)
top_boxes <- lapply(stats::setNames(nm = unique(right)), function(ref) {
  task <- paste0(paper_protocol$name, ":", ref)
  stopifnot(sum(runs$task == task & runs$status == "finished") == 6L)
  top_box_of(memory, task, space)
})

paired <- utils::read.csv("bench/results/guard-paired.csv")
units <- paired[paired$method == "perrone, right", c("target", "rep", "seed")]
rows <- future.apply::future_lapply(seq_len(nrow(units)), function(k) {
  u <- units[k, ]
  final <- box_search_final(landscape_objective(u$target), top_boxes[[right[[u$target]]]],
                            u$seed, paper_protocol$budget$final)
  data.frame(method = "top box, right", target = u$target, rep = u$rep, seed = u$seed,
             final_mean = final)
}, future.seed = TRUE, future.packages = "dcf", future.chunk.size = 1L)
results <- do.call(rbind, rows)
elapsed <- difftime(Sys.time(), started, units = "mins")

all <- rbind(results, paired[names(results)])
per_object <- tapply(all$final_mean, list(all$target, all$method), mean)
per_object <- per_object[, c("top box, right", "perrone, right", "auto, right", "ml+tl, right",
                             "raw")]
source("bench/paired.R")
tests <- rbind(
  paired_over_objects(per_object, "top box, right", "perrone, right", "greater"),
  paired_over_objects(per_object, "top box, right", "auto, right", "two.sided"),
  paired_over_objects(per_object, "top box, right", "ml+tl, right", "two.sided")
)
write_paired_results(
  results, per_object, tests, "bench/results/top-box",
  "The top box without the guard, against Perrone's box (bench/top-box.R)",
  sprintf("10 targets x 6 runs, right references, the seeds of the shipped guarded runs; %.1f min on %d workers. Both boxes are searched by dcf's raw BO (10 + 20 evaluations), and the chosen point re-evaluated 10 times.",
          as.numeric(elapsed), workers))
