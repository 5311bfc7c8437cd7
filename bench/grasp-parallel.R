# Speed-up of a small dcf_experiment() on the pybullet simulation with two parallel workers
# (future multisession): each worker runs its own simulation process (R/grasp-worker.R).
#
#   R_LIBS=<library with dcf installed> Rscript bench/grasp-parallel.R [trials] [workers] [runs]
#
# Needs dcf installed (the future workers load it) and pybullet for /usr/bin/python3. The
# experiment: the narrow L-bracket as reference of the wide one, `runs` (2) reference runs,
# then `runs` raw target runs, each of 10 initial, 2 infill and 2 final evaluations (56
# evaluations with 2 runs). The same experiment (same seed) runs sequentially, then on the
# workers, each in a fresh SQLite memory; the scores must agree. Every process (this one,
# then each worker) starts its simulation worker and checks the part before the clock starts,
# as in a long protocol, where that start is paid once.
library(dcf)
stopifnot(dcf_has_pybullet())
args <- commandArgs(trailingOnly = TRUE)
trials <- if (length(args) >= 1) as.integer(args[[1]]) else 15L
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
runs <- if (length(args) >= 3) as.integer(args[[3]]) else 2L

experiment <- function() {
  url <- paste0("sqlite://", tempfile("dcf-grasp-parallel-", fileext = ".sqlite"))
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory), add = TRUE)
  clock <- proc.time()[["elapsed"]]
  ex <- dcf_experiment(
    targets = "l_bracket_wide", references = c(l_bracket_wide = "l_bracket_narrow"),
    conditions = "raw", runs = runs, reference_runs = runs,
    # (trials travels with the function to the workers: a local environment, not the global.)
    objective = local({
      n <- trials
      function(object) grasp_objective(object, trials = n)
    }),
    budget = dcf_budget(init = 10, infill = 2, final = 2), memory = memory, seed = 3,
    name = "parallel"
  )
  list(seconds = proc.time()[["elapsed"]] - clock, final = ex$runs$final_mean)
}

options(dcf.verbose = FALSE)
# The simulation worker of this process, started and given the parts before any timing.
warm_up <- function() {
  for (part in c("l_bracket_narrow", "l_bracket_wide")) grasp_objective(part, trials = 1)
  NULL
}
future::plan(future::sequential)
invisible(warm_up())
sequential <- experiment()
future::plan(future::multisession, workers = workers)
# The same for each worker (R sessions loading dcf, and their simulation workers).
invisible(future::value(lapply(seq_len(workers), function(i) {
  future::future(warm_up(), packages = "dcf", globals = list(warm_up = warm_up), seed = TRUE)
})))
parallel <- experiment()
future::plan(future::sequential)

cat(sprintf("trials %d, %d + %d runs, %d workers, %d cores\n", trials, runs, runs, workers,
            parallel::detectCores()))
cat(sprintf("sequential: %.1f s; %d workers: %.1f s; speed-up %.2fx\n", sequential$seconds,
            workers, parallel$seconds, sequential$seconds / parallel$seconds))
cat("final means, sequential:", format(sequential$final, digits = 4), "\n")
cat("final means, parallel:  ", format(parallel$final, digits = 4), "\n")
stopifnot(isTRUE(all.equal(sequential$final, parallel$final)))
