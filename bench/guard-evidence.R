# Evidence for the guarded strategy's checks (R/transfer-guard.R), from the
# reference runs of the landscape protocol (data-raw/paper-protocol.R or
# data-raw/negative-transfer.R fill the memory) and cheap evaluations of the
# landscape objective, no optimisation run:
#
# For every target and every reference object, right or wrong: how much of
# their reference score the reference's 3 best points keep on the target
# (noise-free), how many of the target optimum's parameters the reference's
# reduced box leaves out, and how often the guard's trust check, drawn 100
# times on the real noisy objective as a run would draw it (4 Latin hypercube
# points in the reduced box, 3 in the whole space, the 3 transferred points),
# trusts the reference.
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
g <- dcf:::guard_defaults
wrong <- dcf:::mismatched_pairs(targets$name, 20190521)

trust_check <- function(f, box, transfer_unit, reference_scores, n_draws = 100) {
  to_real <- function(u) dcf:::space_to_real(space, stats::setNames(u, ids))
  scaled <- function(n, lower, upper) {
    u <- lhs::maximinLHS(n, 9)
    sweep(sweep(u, 2, upper - lower, `*`), 2, lower, `+`)
  }
  vapply(seq_len(n_draws), function(i) {
    inbox <- scaled(4, box$lower, box$upper)
    ins <- scaled(g$n_insurance, rep(0, 9), rep(1, 9))
    s_in <- apply(inbox, 1, function(u) f(to_real(u)))
    s_ins <- apply(ins, 1, function(u) f(to_real(u)))
    s_tr <- apply(transfer_unit, 1, function(u) f(to_real(u)))
    kept <- mean(s_tr) / mean(reference_scores)
    kept >= g$keep_share && max(c(s_in, s_tr)) >= max(s_ins)
  }, logical(1))
}

set.seed(20190521)
rows <- list()
for (i in seq_len(nrow(targets))) {
  t <- targets$name[i]
  f <- landscape_objective(t)
  expected <- attr(f, "expected")
  opt <- attr(f, "optimum_unit")
  for (r in refs) {
    task <- paste0("paper:", r)
    best <- dcf_best_params(memory, task, n = 3)
    tu <- as.matrix(best[paste0(ids, "_unit")])
    stored <- dcf:::memory_bounds_load(memory, task)
    box <- dcf:::box_between_spaces(dcf:::bounds_to_box(stored), stored$space, space)
    exp_t <- apply(best[ids], 1, function(x) expected(stats::setNames(as.numeric(x), ids)))
    trusted <- trust_check(f, box, tu, best$final_mean)
    rows[[length(rows) + 1L]] <- data.frame(
      target = t, reference = r,
      pairing = if (r == targets$reference[i]) "right" else if (r == wrong$reference[i])
        "mismatched" else "other",
      reference_score = mean(best$final_mean), target_expected = mean(exp_t),
      kept_share = mean(exp_t) / mean(best$final_mean),
      optimum_outside = sum(opt < box$lower | opt > box$upper),
      trust_rate = mean(trusted)
    )
  }
}
evidence <- do.call(rbind, rows)
print(evidence[evidence$pairing != "other", ], digits = 3, row.names = FALSE)
print(stats::aggregate(cbind(kept_share, optimum_outside, trust_rate) ~ pairing, evidence, mean),
      digits = 3)
dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(evidence, "bench/results/guard-evidence.csv", row.names = FALSE)
