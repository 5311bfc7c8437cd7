# The boxes the benchmarks search without the guard, shared by bench/peers.R,
# bench/guard-paired.R, bench/top-box.R and bench/guard-heldout.R. Perrone et al.'s learned
# search space (NeurIPS 2019) as Syne Tune's BoundingBox implements it with
# num_hyperparameters_per_task = 1: the best configuration of each previous tuning job,
# min/max per parameter; `jobs` has the evaluations of one previous job a data frame: its
# `phase`, `score` (the objective's value, NA when it failed) and a column per parameter of
# `space`, on the real scale.
perrone_box_of <- function(jobs, space) {
  best <- do.call(rbind, lapply(jobs, function(it) {
    it <- it[it$phase != "final" & !is.na(it$score), ]
    it[which.max(it$score), ]
  }))
  ids <- names(space$lower)
  lo <- vapply(ids, function(p) min(best[[p]]), numeric(1))
  hi <- vapply(ids, function(p) max(best[[p]]), numeric(1))
  # A box flat in one parameter cannot be searched; keep 1 % of its range.
  pad <- pmax(0, 0.01 * (space$upper - space$lower) - (hi - lo)) / 2
  lo <- pmax(space$lower, lo - pad)
  hi <- pmin(space$upper, hi + pad)
  do.call(dcf_space, stats::setNames(Map(c, lo, hi), ids))
}

# One run of a box searched by dcf's raw BO, as bench/peers.R's Perrone peer: `box` (a
# dcf_space) searched with 10 + 20 evaluations of `f` and the run's seed, then its chosen
# point re-evaluated `final` times from seed + 1. Returns the mean of those.
box_search_final <- function(f, box, seed, final) {
  run <- dcf_optimize(f, space = box, budget = dcf_budget(init = 10, infill = 20, final = 0),
                      seed = seed, memory = NULL, progress = FALSE)
  set.seed(seed + 1L)
  mean(vapply(seq_len(final), function(i) f(run$final$real[names(box$lower)]), numeric(1)))
}

# The guard's top box of a reference `task` (its runs' top 35 % evaluations, their mean
# plus or minus one standard deviation per parameter, reference_top_box()) as a dcf_space
# on the real scale, for bench/top-box.R and bench/guard-heldout.R to search by dcf's raw BO.
top_box_of <- function(memory, task, space) {
  box <- dcf:::reference_top_box(memory, list(name = task, tasks = task), space)
  lower <- dcf:::space_to_real(space, box$lower)
  upper <- dcf:::space_to_real(space, box$upper)
  do.call(dcf_space, stats::setNames(Map(c, lower, upper), names(space$lower)))
}
