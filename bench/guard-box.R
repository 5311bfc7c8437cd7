# The guarded strategy's trusted box, dcf_settings(guard_box = <box>): "reduced" (Algorithm
# 1's box, the paper's meta-learning) or "incumbents" (the box of the best evaluation of
# each of the reference's runs, Perrone et al.'s learned search space), against the
# default "top" (the spread of the reference's top 35 % evaluations), on the landscape
# protocol's guarded runs: 10 targets x 6 runs, right and mismatched references, the
# shipped seeds. Each is compared, paired over objects (Wilcoxon signed-rank on per-object
# means), with the default guard (the shipped negative_transfer runs) and with ML+TL,
# Perrone's box and Raw on the same seeds (bench/guard-paired.R's results).
#
#   Rscript bench/guard-box.R [memory-url] [workers] [box]
#
# The memory must hold the protocol's reference knowledge (data-raw/negative-transfer.R,
# stage "knowledge"), and no guarded runs: the default guard's runs have the same units,
# and would be read back. The script checks that its 36 reference runs end as in
# paper_protocol (and runs those it lacks). Resumable. Results:
# bench/results/guard-box-<box>.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-guard-box.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
box <- if (length(args) >= 3) args[[3]] else "reduced"
stopifnot(box %in% c("reduced", "incumbents"))
future::plan(future::multisession, workers = workers)
memory <- dcf_memory(url)
right <- stats::setNames(paper_protocol$pairs$reference, paper_protocol$pairs$target)
settings <- dcf_settings(guard_box = box)
job <- dcf:::experiment_job(landscape_objective, paper_protocol$budget, settings, url,
                            paper_protocol$name)
started <- Sys.time()

units_of <- function(references, condition, stage) {
  pairs <- dcf:::experiment_pairs(names(right), references, memory, paper_protocol$seed)
  u <- dcf:::experiment_units(pairs, condition, runs = 6, reference_runs = 6,
                              name = paper_protocol$name, seed = paper_protocol$seed)
  u[u$stage == stage, ]
}

# Every run of each reference, with the protocol's seeds, as in paper_protocol.
done <- dcf:::experiment_run_units(units_of(right, "raw", "reference"), job, memory)
runs <- dcf_runs(memory)
shipped <- paper_protocol$runs[paper_protocol$runs$stage == "reference", ]
stopifnot(isTRUE(all.equal(runs$final_mean[match(done$run_id, runs$run_id)],
                           shipped$final_mean[match(done$seed, shipped$seed)])))

guarded <- function(references, pairing) {
  done <- dcf:::experiment_run_units(units_of(references, "auto", "target"), job, memory)
  runs <- dcf_runs(memory)
  decisions <- lapply(done$run_id, function(id) dcf_guard_decisions(memory, id))
  cbind(method = paste0("auto ", box, ", ", pairing), done[c("target", "rep", "seed")],
        final_mean = runs$final_mean[match(done$run_id, runs$run_id)],
        trusted = vapply(decisions, function(d) "trust" %in% d$action, logical(1)))
}
results <- rbind(guarded(right, "right"), guarded("mismatched", "mismatched"))
stopifnot(!anyNA(results$final_mean))
elapsed <- difftime(Sys.time(), started, units = "mins")

# The other methods on the same seeds.
paired <- utils::read.csv("bench/results/guard-paired.csv")
paired$trusted <- NA
all <- rbind(results, paired[names(results)])
# The same seeds as the default guard's runs of the same target, replicate and pairing.
key <- function(method, x) paste(method, x$target, x$rep)
same <- match(key(sub(paste("auto", box), "auto", results$method, fixed = TRUE), results),
              key(paired$method, paired))
stopifnot(!anyNA(same), all(results$seed == paired$seed[same]))
per_object <- tapply(all$final_mean, list(all$target, all$method), mean)
source("bench/paired.R")
this <- function(pairing) paste0("auto ", box, ", ", pairing)
tests <- rbind(
  paired_over_objects(per_object, this("right"), "auto, right", "two.sided"),
  paired_over_objects(per_object, this("right"), "ml+tl, right", "two.sided"),
  paired_over_objects(per_object, this("right"), "perrone, right", "greater"),
  paired_over_objects(per_object, this("mismatched"), "auto, mismatched", "two.sided"),
  paired_over_objects(per_object, this("mismatched"), "raw", "less")
)
trusted <- tapply(results$trusted, results$method, sum)
write_paired_results(
  results, per_object, tests, file.path("bench/results", paste0("guard-box-", box)),
  sprintf("The guard's trusted box: %s against the default, top (bench/guard-box.R)", box),
  sprintf("10 targets x 6 runs per pairing, the seeds of the shipped guarded runs; %.1f min on %d workers (runs the memory held already are read back). Trusted: %s.",
          as.numeric(elapsed), workers,
          paste(sprintf("%s %d/60", names(trusted), trusted), collapse = ", ")))
