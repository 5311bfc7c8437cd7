# Evidence for the guarded strategy's checks (R/transfer-guard.R), from the
# reference runs of the landscape protocol (data-raw/paper-protocol.R or
# data-raw/negative-transfer.R fill the memory) and cheap evaluations of the
# landscape objective, no optimisation run:
#
# For every target and every reference object, right or wrong: how much of
# their reference score the reference's 3 best points keep on the target
# (noise-free), how many of the target optimum's parameters the reference's
# reduced box leaves out, and how often the guard's trust check, drawn 100
# times on the real noisy objective as a run draws it (one evaluation of each
# transferred point), trusts the reference, for a range of thresholds
# `keep_share` (columns trust_<share>; the guard's default is
# dcf_settings()$guard_keep_share, measured from its default baseline 0), and
# how often the best of those points lies in the reduced box (in_box_rate;
# when it does not, a trusted box is stretched).
#
#   Rscript bench/guard-evidence.R [memory-url]
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
memory <- dcf_memory(url)
space <- grasp_space()
ids <- names(space$lower)
lib <- dcf_library()
targets <- lib[lib$role == "target", ]
refs <- lib$name[lib$role == "reference"]
wrong <- dcf:::mismatched_pairs(targets$name, 20190521)

shares <- c(0.5, 0.7, 0.8, 0.85, 0.9, 0.95)

# The trust check's evidence, drawn `n_draws` times: the share of their reference score
# that the transferred points keep, and whether the best of them lies in the reduced box.
trust_draws <- function(f, box, transfer_unit, reference_scores, n_draws = 100) {
  to_real <- function(u) dcf:::space_to_real(space, stats::setNames(u, ids))
  draws <- lapply(seq_len(n_draws), function(i) {
    s <- apply(transfer_unit, 1, function(u) f(to_real(u)))
    best <- transfer_unit[which.max(s), ]
    c(kept = mean(s) / mean(reference_scores), in_box = dcf:::in_box(best, box))
  })
  do.call(rbind, draws)
}

set.seed(20190521)
rows <- list()
for (i in seq_len(nrow(targets))) {
  t <- targets$name[i]
  f <- landscape_objective(t)
  expected <- f$expected
  opt <- dcf:::space_to_unit(space, f$optimum)
  for (r in refs) {
    task <- paste0("paper:", r)
    best <- dcf_best_params(memory, task, n = 3)
    tu <- as.matrix(best[paste0(ids, "_unit")])
    stored <- dcf:::memory_bounds_load(memory, task)
    box <- dcf:::box_between_spaces(dcf:::bounds_to_box(stored), stored$space, space)
    exp_t <- apply(best[ids], 1, function(x) expected(stats::setNames(as.numeric(x), ids)))
    draws <- trust_draws(f, box, tu, best$final_mean)
    rates <- vapply(shares, function(k) mean(draws[, "kept"] >= k), numeric(1))
    rows[[length(rows) + 1L]] <- data.frame(
      target = t, reference = r,
      pairing = if (r == targets$reference[i]) "right" else if (r == wrong$reference[i])
        "mismatched" else "other",
      reference_score = mean(best$final_mean), target_expected = mean(exp_t),
      kept_share = mean(exp_t) / mean(best$final_mean),
      optimum_outside = sum(opt < box$lower | opt > box$upper),
      in_box_rate = mean(draws[, "in_box"]),
      stats::setNames(as.list(rates), paste0("trust_", shares))
    )
  }
}
evidence <- do.call(rbind, rows)
print(evidence[evidence$pairing != "other", ], digits = 3, row.names = FALSE)
rate_columns <- c("kept_share", "optimum_outside", "in_box_rate", paste0("trust_", shares))
print(stats::aggregate(evidence[rate_columns], evidence["pairing"], mean), digits = 3)
dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(evidence, "bench/results/guard-evidence.csv", row.names = FALSE)
