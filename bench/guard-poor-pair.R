# The guarded strategy on one target, with enough runs to tell a strategy's
# effect from its seed's.
#
# On the landscape family one target's final scores span 30-78 % over seeds
# under one strategy, so the protocol's 6 runs decide little about a single
# object: on the poor pair (flange_hub, whose latent grip property its shape
# does not show) the guard's 6 runs of bench/guard-paired.R ended 11.8 points
# below Raw's on the same seeds, while with the protocol's own seeds TL, which
# the guard falls back to there, ended 1.5 points above Raw. This benchmark
# runs Raw, TL and the guard on `n` seeds of their own (the same for the three),
# with the right reference and with the mismatched one of
# data-raw/negative-transfer.R, and compares them paired over seeds (Wilcoxon
# signed-rank).
#
#   Rscript bench/guard-poor-pair.R [memory-url] [workers] [target] [n]
#
# The memory must hold the reference knowledge of the landscape protocol
# (data-raw/paper-protocol.R, or data-raw/negative-transfer.R's "knowledge"
# stage). Results: bench/results/guard-poor-pair.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
target <- if (length(args) >= 3) args[[3]] else "flange_hub"
n <- if (length(args) >= 4) as.integer(args[[4]]) else 20L
future::plan(future::multisession, workers = workers)

pairs <- negative_transfer$pairs[negative_transfer$pairs$target == target, ]
reference <- stats::setNames(paste0(paper_protocol$name, ":", pairs$reference), pairs$pairing)
# Seeds of their own, drawn from the protocol's seed: none is a protocol unit's.
seeds <- withr::with_seed(paper_protocol$seed + 1L, sample.int(.Machine$integer.max, n))
units <- rbind(
  data.frame(method = "raw", strategy = "raw", reference = NA_character_, seed = seeds),
  do.call(rbind, lapply(names(reference), function(p) {
    rbind(data.frame(method = paste0("tl, ", p), strategy = "tl", reference = reference[[p]],
                     seed = seeds),
          data.frame(method = paste0("auto, ", p), strategy = "auto", reference = reference[[p]],
                     seed = seeds))
  }))
)
task <- paste0("bench-poor-pair:", target)
started <- Sys.time()

# One run a future, on a connection of its own; a finished run of the same strategy,
# reference and seed in the memory is read back instead (the benchmark resumes).
run_unit <- function(k) {
  u <- units[k, ]
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  runs <- dcf_runs(memory)
  runs <- runs[runs$task %in% task, ]
  hit <- runs[runs$strategy == u$strategy & runs$seed == u$seed & runs$status == "finished" &
                (is.na(u$reference) | runs$reference %in% u$reference), ]
  run_id <- if (nrow(hit)) hit$run_id[1] else {
    withr::local_options(dcf.verbose = FALSE)
    dcf_optimize(landscape_objective(target), task = task, object = target,
                 strategy = u$strategy, reference = if (is.na(u$reference)) NULL else u$reference,
                 budget = paper_protocol$budget, seed = u$seed, progress = FALSE,
                 memory = memory)$run_id
  }
  runs <- dcf_runs(memory)
  # The guard's verdict: trusted when one of its decisions trusted the box (the screen may
  # have passed it to the box check, "probe", which then decides); and the screen's action.
  d <- if (u$strategy == "auto") dcf_guard_decisions(memory, run_id)
  verdict <- if (is.null(d)) NA_character_ else if ("trust" %in% d$action) "trust" else "distrust"
  screen <- if (is.null(d)) NA_character_ else d$action[d$check == "trust"][1]
  cbind(u, run_id = run_id, final_mean = runs$final_mean[runs$run_id == run_id],
        trust = verdict, screen = screen)
}
results <- do.call(rbind, future.apply::future_lapply(seq_len(nrow(units)), run_unit,
                                                      future.seed = TRUE,
                                                      future.chunk.size = 1L))
elapsed <- difftime(Sys.time(), started, units = "mins")

wide <- stats::reshape(results[c("method", "seed", "final_mean")], idvar = "seed",
                       timevar = "method", direction = "wide")
score <- function(m) wide[[paste0("final_mean.", m)]]
paired <- function(a, b) {
  d <- score(a) - score(b)
  data.frame(comparison = paste(a, "vs", b), mean_a = mean(score(a)), mean_b = mean(score(b)),
             diff = mean(d), se_diff = stats::sd(d) / sqrt(length(d)), wins = sum(d > 0),
             p_value = dcf:::paired_signed_rank(score(a), score(b)))
}
tests <- do.call(rbind, c(
  lapply(names(reference), function(p) paired(paste0("auto, ", p), "raw")),
  lapply(names(reference), function(p) paired(paste0("tl, ", p), "raw")),
  lapply(names(reference), function(p) paired(paste0("auto, ", p), paste0("tl, ", p)))
))
summary_table <- do.call(rbind, lapply(unique(results$method), function(m) {
  r <- results[results$method == m, ]
  data.frame(method = m, runs = nrow(r), mean_final = mean(r$final_mean),
             sd_final = stats::sd(r$final_mean),
             trusted = if (all(is.na(r$trust))) NA_real_ else mean(r$trust == "trust"),
             probed = if (all(is.na(r$screen))) NA_real_ else mean(r$screen == "probe"))
}))
print(summary_table, digits = 3, row.names = FALSE)
print(tests, digits = 3, row.names = FALSE)
dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(results, "bench/results/guard-poor-pair.csv", row.names = FALSE)
writeLines(c(
  sprintf("# The guard on %s, %d seeds (bench/guard-poor-pair.R)", target, n), "",
  sprintf("Raw, TL and the guarded strategy on the same %d seeds of their own; references: %s. %.1f min on %d workers.",
          n, paste(sprintf("%s %s", names(reference), reference), collapse = ", "),
          as.numeric(elapsed), workers), "",
  knitr::kable(summary_table, digits = 2, row.names = FALSE), "",
  "Paired over seeds (two-sided Wilcoxon signed-rank):", "",
  knitr::kable(tests, digits = 4, row.names = FALSE)
), "bench/results/guard-poor-pair.md")
