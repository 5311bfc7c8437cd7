# The guarded strategy on landscape families that no design decision saw.
#
# Every setting of the guard was chosen on the landscape protocol's 10 targets (data-raw/
# negative-transfer.R, bench/guard-settings.R), so its figures there are the figures it was
# tuned on. This benchmark draws 10 new families of the same benchmark (landscape_objective()
# with descriptors of its own: a reference object and a target near it, bench/heldout.R),
# two of whose targets carry a latent grip that shape does not show, as the library's poor
# pair does, and runs on them what the issue measures: the guard with the right references
# and with mismatched ones (each target with another family's reference), and Raw, ML+TL,
# Perrone's box and the guard's top box searched without the guard (bench/perrone.R,
# bench/top-box.R) with the guarded runs' seeds. The guard runs twice, with the default
# settings and with a variant, each decided by a rule written here before its families ran:
#
# - seed 20261224, "no face checks" (dcf_settings(guard_checkpoints = NULL)):
#   bench/guard-settings.R found it +0.3 on both pairings of the protocol, not significant,
#   and above Perrone's box at p = 0.014 where the default is at 0.053. It becomes the default
#   only if, on these families, it ends no lower than the default with the right references
#   and with the mismatched ones (mean over the 10 targets). It did not (-0.6 right).
# - seed 20261225, "spread 3" (dcf_settings(guard_spread = 3)): after a box check that
#   distrusts the box, the infill's first 3 points fill the space. On seed 20261224's
#   families the 9 runs of the latent-grip targets that probed and then distrusted a box
#   ended 7.1 points below Raw. Rerun with spread on those families' 29 runs that probed
#   and distrusted a box (a development check, on families now seen), 3 points ended 1.0
#   higher than the default (the latent-grip targets' right runs +4.5, the other
#   targets' mismatched runs -2.9) and 5 points 0.3 higher (-0.4 and -0.7): no effect
#   that stands out of the runs' noise, and 3 is the one measured here. It becomes the
#   default only if, on seed 20261225's families, it ends no lower than the default with
#   the right references and with the mismatched ones (mean over the 10 targets), and
#   higher over the runs whose box the default distrusted after probing it.
#
#   Rscript bench/guard-heldout.R [folder] [workers] [reps] [seed] [variant]
#
# Memories in `folder` (default /tmp/dcf-guard-heldout, /tmp/dcf-guard-heldout-<seed> for
# another seed): one for the reference runs and the default guard's conditions, a copy of
# it with the reference runs for the variant. Resumable: run it again. Results:
# bench/results/guard-heldout.{csv,md} for seed 20261224, guard-heldout-<seed>.{csv,md}
# for another.
suppressPackageStartupMessages(library(dcf))
source("bench/heldout.R")
args <- commandArgs(trailingOnly = TRUE)
seed <- if (length(args) >= 4) as.integer(args[[4]]) else 20261224L
# Each variant with the runs it can change (it decides as the default does until then):
# face checks act in a box the guard trusted, the spread after a box it distrusted.
variants <- list(
  "no face checks" = list(settings = dcf_settings(guard_checkpoints = NULL),
                          changes = "trusted", runs = "whose box the default guard trusted"),
  "spread 3" = list(settings = dcf_settings(guard_spread = 3), changes = "box_distrusted",
                    runs = "whose box the default guard probed and distrusted"))
variant <- if (length(args) >= 5) args[[5]] else if (seed == 20261224L) "no face checks" else "spread 3"
stopifnot(variant %in% names(variants))
suffix <- if (seed == 20261224L) "" else paste0("-", seed)
folder <- if (length(args) >= 1) args[[1]] else paste0("/tmp/dcf-guard-heldout", suffix)
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
reps <- if (length(args) >= 3) eval(parse(text = args[[3]])) else 1:6
out <- paste0("bench/results/guard-heldout", suffix)
dir.create(folder, showWarnings = FALSE, recursive = TRUE)
future::plan(future::multisession, workers = workers)
started <- Sys.time()
name <- "heldout"
budget <- dcf_budget(init = 10, infill = 20, final = 10, transfer = 3)
families <- heldout_families(10, seed, name)
heldout_objective <- heldout_objective_of(families)

knowledge <- file.path(folder, "default.sqlite")
variant_path <- file.path(folder, paste0(gsub(" ", "-", variant), ".sqlite"))
run_units <- function(units, url, settings) run_heldout_units(units, url, settings, families, budget)

# The reference runs, in the first memory; the variant's memory starts as a copy of it.
right_units <- heldout_units(families, "right", "auto", reps)
wrong_units <- heldout_units(families, "mismatched", "auto", reps)
url <- paste0("sqlite://", knowledge)
run_heldout_references(rbind(right_units, wrong_units), url, families, budget)
copy_reference_memory(knowledge, variant_path)
message(format(Sys.time()), ": reference runs done")

# Raw and ML+TL run with the guarded runs' seeds, as bench/guard-paired.R does: on this
# family a run's seed moves its score by as much as a strategy does (the right and the
# mismatched guarded runs of a target and replicate share theirs).
default <- rbind(run_units(right_units, url, dcf_settings()),
                 run_units(wrong_units, url, dcf_settings()),
                 run_units(heldout_as_condition(right_units, "ml+tl"), url, dcf_settings()),
                 run_units(heldout_as_condition(right_units, "raw"), url, dcf_settings()))
default$method <- ifelse(default$condition == "auto",
                         paste0("auto, ", default$pairing), default$condition)
message(format(Sys.time()), ": default conditions done")
guarded <- function(units) units[units$stage == "target" & units$condition == "auto", ]
variant_url <- paste0("sqlite://", variant_path)
variant_settings <- variants[[variant]]$settings
variant_runs <- rbind(run_units(guarded(right_units), variant_url, variant_settings),
                      run_units(guarded(wrong_units), variant_url, variant_settings))
variant_runs$method <- paste0("auto ", variant, ", ", variant_runs$pairing)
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
               box_distrusted = NA, method = paste0(method, ", right"))
  }, future.seed = TRUE, future.packages = "dcf", future.chunk.size = 1L))
}

results <- rbind(default, variant_runs, box_runs(perrone_boxes, "perrone"),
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
  paired_over_objects(per_object, paste0("auto ", variant, ", right"), "auto, right",
                      "two.sided"),
  paired_over_objects(per_object, paste0("auto ", variant, ", mismatched"), "auto, mismatched",
                      "two.sided"),
  paired_over_objects(per_object, paste0("auto ", variant, ", right"), "perrone, right",
                      "greater"),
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
  results, per_object, tests, out,
  "The guarded strategy on 10 held-out landscape families (bench/guard-heldout.R)",
  sprintf("10 families drawn from seed %d (targets %s carry a latent grip of %s), 6 runs per target and method (replicates %s); Raw, ML+TL and Perrone's box run with the guarded runs' seeds. This call took %.0f min on %d workers (runs already in the memories are read back). Tests paired over the 10 targets (Wilcoxon signed-rank on per-target means).",
          seed, paste(short(names(latent)), collapse = " and "),
          paste(round(latent, 2), collapse = " and "), paste(range(reps), collapse = "-"),
          as.numeric(elapsed), workers))
trusted <- c("", "Boxes the guard trusted for the infill:", "",
             paste0("- ", vapply(grep("^auto", unique(results$method), value = TRUE),
                                 trust_counts, character(1))))
# The runs the variant can change, against the variant's runs and Raw's on the same seeds.
key <- function(x) paste(x$target, x$pairing, x$rep)
guarded_default <- results[grepl("^auto, ", results$method), ]
can_change <- guarded_default[guarded_default[[variants[[variant]]$changes]], ]
raw_runs <- results[results$method == "raw", ]
changed <- data.frame(
  default = can_change$final_mean,
  variant = variant_runs$final_mean[match(key(can_change), key(variant_runs))],
  raw = raw_runs$final_mean[match(paste(can_change$target, can_change$rep),
                                  paste(raw_runs$target, raw_runs$rep))],
  latent = can_change$target %in% names(latent))
changed_text <- function(rows, what) {
  x <- changed[rows, , drop = FALSE]
  if (nrow(x) == 0L) return(sprintf("- %s: none", what))
  d <- x$variant - x$default
  test <- if (all(d == 0)) "every run the same" else if (nrow(x) < 2L) "one run" else
    sprintf("paired Wilcoxon over runs p = %.2f",
            dcf:::paired_signed_rank(x$variant, x$default))
  sprintf("- %s: %d runs, default %.1f, %s %.1f (%+.1f, better in %d, %s), Raw %.1f",
          what, nrow(x), mean(x$default), variant, mean(x$variant), mean(d), sum(d > 0), test,
          mean(x$raw))
}
trusted <- c(trusted, "",
             sprintf("Runs %s (what \"%s\" can change), same seeds:", variants[[variant]]$runs,
                     variant), "",
             changed_text(TRUE, "all"), changed_text(changed$latent, "latent-grip targets"),
             changed_text(!changed$latent, "the others"))
message(paste(trusted, collapse = "\n"))
cat(trusted, file = paste0(out, ".md"), sep = "\n", append = TRUE)
