# Evidence for the guarded strategy's checks (R/transfer-guard.R), from the
# reference runs of the landscape protocol (data-raw/paper-protocol.R or
# data-raw/negative-transfer.R fill the memory) and cheap evaluations of the
# landscape objective, no optimisation run.
#
# For every target and every reference object, right or wrong:
#   * kept_share: how much of their reference score the reference's 3 best
#     points keep on the target (noise-free);
#   * optimum_outside: how many of the target optimum's parameters the box
#     that a trusted reference gives (dcf_settings()$guard_box, the top box by
#     default) leaves out;
#   * probe_kept: how much of the reference's model's predictions the probe of
#     that box (the 7 design points after the transferred ones, of which
#     dcf_settings()$guard_probe_outside in the whole space) keeps on the
#     target (noise-free);
#   * and, drawn 100 times on the real noisy objective as a run draws them (one
#     evaluation of each point, the probe drawn as a run draws it): how
#     often the transferred points alone would trust the reference at shares
#     `keep_share` (columns trust_<share>, measured from the default baseline
#     0), and how often the guard's two checks with their defaults trust it
#     (screen_pass: the transferred points keep guard_screen_share; trusted:
#     then the whole design keeps guard_keep_share of the reference's scores
#     and predictions).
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
settings <- dcf_settings()
n_probe <- paper_protocol$budget$init - paper_protocol$budget$transfer
shares <- c(0.5, 0.7, 0.8, 0.85, 0.9, 0.95)
to_real <- function(u) dcf:::space_to_real(space, stats::setNames(u, ids))

# The checks' evidence, drawn `n_draws` times: the share of their reference score that the
# transferred points keep, and the share of the reference's scores and predictions that the
# whole design keeps, its probe a Latin hypercube in `box` predicted by the reference's
# model (one model, as a run fits it; each draw has its own probe).
check_draws <- function(f, ref, box, transfer_unit, reference_scores, n_draws = 100) {
  probes <- lapply(seq_len(n_draws), function(i) dcf:::guard_probe_draw(space, box, n_probe,
                                                                        settings))
  all_predicted <- dcf:::reference_predictions(memory, ref, space, do.call(rbind, probes),
                                               settings$kernel, seed = 1)$values
  draws <- lapply(seq_len(n_draws), function(i) {
    probe <- probes[[i]]
    predicted <- all_predicted[(i - 1) * n_probe + seq_len(n_probe)]
    s_tr <- apply(transfer_unit, 1, function(u) f(to_real(u)))
    s_probe <- apply(probe, 1, function(u) f(to_real(u)))
    c(kept = mean(s_tr) / mean(reference_scores),
      design_kept = mean(c(s_tr, s_probe)) / mean(c(reference_scores, predicted)),
      probe_expected = mean(apply(probe, 1, function(u) f$expected(to_real(u)))) /
        mean(predicted))
  })
  do.call(rbind, draws)
}

set.seed(20190521)
rows <- list()
for (i in seq_len(nrow(targets))) {
  t <- targets$name[i]
  f <- landscape_objective(t)
  opt <- dcf:::space_to_unit(space, f$optimum)
  for (r in refs) {
    task <- paste0("paper:", r)
    ref <- dcf:::resolve_reference(memory, t, task, strategy = "auto")
    box <- dcf:::plan_strategy("auto", ref, space, paper_protocol$budget, memory, settings,
                               seed = 1)$guard$reduced
    best <- dcf_best_params(memory, task, n = 3)
    tu <- as.matrix(best[paste0(ids, "_unit")])
    exp_t <- apply(best[ids], 1, function(x) f$expected(stats::setNames(as.numeric(x), ids)))
    draws <- check_draws(f, ref, box, tu, best$final_mean)
    screened <- draws[, "kept"] >= settings$guard_screen_share
    rates <- vapply(shares, function(k) mean(draws[, "kept"] >= k), numeric(1))
    rows[[length(rows) + 1L]] <- data.frame(
      target = t, reference = r,
      pairing = if (r == targets$reference[i]) "right" else if (r == wrong$reference[i])
        "mismatched" else "other",
      reference_score = mean(best$final_mean), target_expected = mean(exp_t),
      kept_share = mean(exp_t) / mean(best$final_mean),
      optimum_outside = sum(opt < box$lower | opt > box$upper),
      probe_kept = mean(draws[, "probe_expected"]),
      stats::setNames(as.list(rates), paste0("trust_", shares)),
      screen_pass = mean(screened),
      trusted = mean(screened & draws[, "design_kept"] >= settings$guard_keep_share)
    )
  }
  message(t)
}
evidence <- do.call(rbind, rows)
print(evidence[evidence$pairing != "other", ], digits = 3, row.names = FALSE)
rate_columns <- c("kept_share", "optimum_outside", "probe_kept", paste0("trust_", shares),
                  "screen_pass", "trusted")
print(stats::aggregate(evidence[rate_columns], evidence["pairing"], mean), digits = 3)
dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(evidence, "bench/results/guard-evidence.csv", row.names = FALSE)
