# The guarded strategy's trust threshold on the simulated protocol: `binpick_guard`
# (data-raw/binpick-guard.R: 10 targets x 3 runs of "auto" in pybullet) rerun with a
# lower dcf_settings(guard_keep_share), the same seeds and the same reference knowledge.
#
# Why: 15 grasps make a score noisy (a success rate near 50 % has a standard deviation of
# about 13 points), so the design's scores often keep less than the default 80 % of what the
# reference gives them: the guard before the box probe, judged on the 3 transferred points
# alone, distrusted 14 of its 30 runs, today's 14 too (2 at the screen, 12 at the box check).
# This measures whether trusting more of them pays there.
#
# It builds its memory as binpick-guard.R does (the library's objects, the protocol's
# stored bounds, the 18 reference runs again, which the simulation replays exactly for
# their seeds), runs the 30 guarded runs with the threshold given, checks that every run
# whose guard decided as the shipped run did ends as that run, and compares the variant
# with the shipped guard, Raw, TL and ML+TL (binpick_protocol's runs of the same replicates),
# paired over the 10 objects (Wilcoxon signed-rank on per-object means).
#
# Needs pybullet for /usr/bin/python3 (not in Debian 12; see the vignette "Bin-picking in
# pybullet"). Resumable from its memory: run it again to finish.
#
#   Rscript bench/binpick-guard-settings.R [memory-url] [workers] [keep-share]
#
# Results: bench/results/binpick-guard-settings.{csv,md}.
library(dcf)
stopifnot(dcf_has_pybullet())
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-binpick-guard-settings.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
share <- if (length(args) >= 3) as.numeric(args[[3]]) else 0.6
source("data-raw/binpick-memory.R")
memory <- binpick_memory(url, workers)
source("data-raw/protocol-bounds.R")
store_protocol_bounds(memory, binpick_protocol)
lib <- dcf_library()
variant <- progressr::with_progress(dcf_experiment(
  targets = lib$name[lib$role == "target"], references = lib$name[lib$role == "reference"],
  conditions = "auto", runs = binpick_protocol$runs_per_condition,
  reference_runs = binpick_protocol$reference_runs,
  objective = function(object) grasp_objective(object, trials = 15),
  budget = binpick_protocol$budget, memory = memory, seed = binpick_protocol$seed,
  name = binpick_protocol$name, settings = dcf_settings(guard_keep_share = share),
  reps = seq_len(binpick_protocol$runs_per_condition)
))
runs <- variant$runs[variant$runs$stage == "target", ]
stopifnot(all(runs$status == "finished"))
spans <- dcf_runs(memory)
spans <- spans[spans$run_id %in% runs$run_id, ]
minutes <- as.numeric(difftime(max(spans$ended_at), min(spans$started_at), units = "mins"))

# The target runs learned from the protocol's reference runs, and those of binpick_guard.
stopifnot(identical(check_reference_runs(memory, variant, binpick_protocol),
                    binpick_guard$reference_differs))
key <- function(x) paste(x$target, x$rep, x$seed)

# Each run beside the shipped run of the same object and replicate, with both trust
# decisions: a run that decided as the shipped one did is that run (the same seed, box and
# checks give the same points; the simulation is deterministic for a seed).
trusted <- function(run_ids) {
  vapply(run_ids, function(id) "trust" %in% dcf_guard_decisions(memory, id)$action, logical(1))
}
shipped_trusted <- function(run_ids) {
  g <- binpick_guard$guard
  vapply(run_ids, function(id) "trust" %in% g$action[g$run_id == id], logical(1))
}
shipped <- binpick_guard$runs
m <- match(key(runs), key(shipped))
results <- data.frame(
  target = runs$target, rep = runs$rep, seed = runs$seed,
  trusted = trusted(runs$run_id), final_mean = runs$final_mean,
  shipped_trusted = shipped_trusted(shipped$run_id[m]),
  shipped_final_mean = shipped$final_mean[m]
)
same <- results$trusted == results$shipped_trusted
stopifnot(all(results$seed == shipped$seed[m]),
          isTRUE(all.equal(results$final_mean[same], results$shipped_final_mean[same])))
message(sprintf("%d of %d runs took the shipped guard's decision and ended as shipped",
                sum(same), nrow(results)))

per_object <- function(target, score) tapply(score, target, mean)
protocol <- binpick_protocol$runs[binpick_protocol$runs$stage == "target", ]
condition <- function(name) {
  x <- protocol[protocol$condition == name, ]
  per_object(x$target, x$final_mean)
}
methods <- list(
  variant = per_object(results$target, results$final_mean),
  `auto (shipped)` = per_object(results$target, results$shipped_final_mean),
  raw = condition("raw"), tl = condition("tl"), `ml+tl` = condition("ml+tl")
)
label <- sprintf("auto, keep %.0f %%", 100 * share)
names(methods)[1] <- label
by_object <- data.frame(target = names(methods[[1]]),
                        lapply(methods, function(x) round(x[names(methods[[1]])], 1)),
                        check.names = FALSE)
compare <- function(b, alternative) {
  x <- methods[[1]]
  y <- methods[[b]][names(x)]
  data.frame(comparison = paste(label, "vs", b), alternative = alternative,
             mean_a = mean(x), mean_b = mean(y), diff = mean(x - y), wins = sum(x > y),
             p_value = dcf:::paired_signed_rank(x, y, alternative))
}
tests <- rbind(compare("auto (shipped)", "two.sided"), compare("raw", "greater"),
               compare("tl", "two.sided"), compare("ml+tl", "two.sided"))
print(by_object, row.names = FALSE)
print(tests, row.names = FALSE, digits = 3)

dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(cbind(keep_share = share, results),
                 "bench/results/binpick-guard-settings.csv", row.names = FALSE)
md <- c(sprintf("# The guarded strategy with guard_keep_share = %.2f on the simulated protocol (bench/binpick-guard-settings.R)", share), "",
        sprintf("10 targets x %d runs of `auto` in pybullet, the seeds and reference knowledge of `binpick_guard`; the target runs took %.0f min on %d workers. The variant trusted %d of %d references (the shipped guard, at 80 %%: %d); %d runs took the shipped decision and ended as shipped.",
                binpick_protocol$runs_per_condition, minutes, workers, sum(results$trusted),
                nrow(results), sum(results$shipped_trusted), sum(same)), "",
        "Mean final % per object; Raw, TL and ML+TL are `binpick_protocol`'s runs of the same replicates (their own seeds). Tests are paired over the 10 objects (Wilcoxon signed-rank on per-object means).", "",
        knitr::kable(by_object, row.names = FALSE), "",
        knitr::kable(tests, row.names = FALSE, digits = 4))
writeLines(md, "bench/results/binpick-guard-settings.md")
