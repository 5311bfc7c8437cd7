# A reduced protocol in the real bin-picking simulation, whose results ship as
# `binpick_protocol` (data/binpick_protocol.rda), with a snapshot of the
# camera view and the grasp the best run chose (vignettes/binpick-snapshot.png),
# for the vignette "Bin-picking in pybullet".
#
# Needs pybullet for /usr/bin/python3 (not in Debian 12; see the vignette).
# One target (the wide L-bracket, the paper's D) learns from its reference
# (the narrow L-bracket, D'): 6 raw reference runs, as in the paper, then raw,
# tl, ml and ml+tl twice each; every run has the paper's 10 initial and 20
# infill evaluations, then 5 final ones (the paper: 10), of 15 grasps.
# Two workers on this project's 2-core machine took about 12 minutes.
#
#   Rscript data-raw/binpick-protocol.R [memory-url] [workers]
library(dcf)
stopifnot(dcf_has_pybullet())
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-binpick-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
future::plan(future::multisession, workers = workers)

memory <- dcf_memory(url)
started <- Sys.time()
binpick_protocol <- dcf_experiment(
  targets = "l_bracket_wide", references = c(l_bracket_wide = "l_bracket_narrow"),
  conditions = c("raw", "tl", "ml", "ml+tl"), runs = 2, reference_runs = 6,
  # Each run draws its heaps from its own stream (its seed, from dcf_experiment()'s `seed`):
  # every evaluation is a new heap, as in the paper.
  objective = function(object) grasp_objective(object, trials = 15),
  budget = dcf_budget(init = 10, infill = 20, final = 5),
  memory = memory, seed = 7, name = "binpick"
)
binpick_protocol$elapsed <- difftime(Sys.time(), started, units = "mins")
print(dcf_compare(binpick_protocol))
save(binpick_protocol, file = "data/binpick_protocol.rda", compress = "xz")

# What the best target run learned: its final point, planned on a fresh heap.
runs <- binpick_protocol$runs[binpick_protocol$runs$stage == "target", ]
best <- runs[which.max(runs$final_mean), ]
it <- dcf_iterations(memory, run_id = best$run_id)
params <- unlist(it[it$phase == "final", paste0("p", 1:9)][1, ])
grasp_snapshot("l_bracket_wide", params, "vignettes/binpick-snapshot.png", seed = 1)
