# The guarded strategy "auto" (R/transfer-guard.R) on the simulated protocol of
# data-raw/binpick-protocol.R, whose results ship as `binpick_guard`
# (data/binpick_guard.rda; vignette "Bin-picking in pybullet").
#
# The same experiment as binpick_protocol (name, seed, objects, the pairing the
# similarity module chooses, budget, the 3 reference runs of each reference),
# with the condition "auto" alone: its units get the seeds that the protocol
# gives them (a unit's seed does not depend on the conditions asked for), and
# its runs sit next to the protocol's raw, tl, ml and ml+tl runs of the same
# replicates. The 18 reference runs are run again, as binpick-protocol.R does on
# a new machine (the simulation is deterministic for a seed), the reduced bounds
# are the protocol's (stored, not reduced again: data-raw/protocol-bounds.R), and
# the script checks that the reference runs end as in binpick_protocol.
#
# Needs pybullet for /usr/bin/python3 (not in Debian 12; see the vignette).
# Resumable from its memory: run it again to finish.
#
#   Rscript data-raw/binpick-guard.R [memory-url] [workers] [replicates]
library(dcf)
stopifnot(dcf_has_pybullet())
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-binpick-guard.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
reps <- if (length(args) >= 3) eval(parse(text = args[[3]])) else 1:3
source("data-raw/binpick-memory.R")
memory <- binpick_memory(url, workers)
source("data-raw/protocol-bounds.R")
store_protocol_bounds(memory, binpick_protocol)
lib <- dcf_library()
targets <- lib[lib$role == "target", ]
binpick_guard <- progressr::with_progress(dcf_experiment(
  targets = targets$name, references = lib$name[lib$role == "reference"],
  conditions = "auto", runs = binpick_protocol$runs_per_condition,
  reference_runs = binpick_protocol$reference_runs,
  objective = function(object) grasp_objective(object, trials = 15),
  budget = binpick_protocol$budget, memory = memory, seed = binpick_protocol$seed,
  name = binpick_protocol$name, reps = reps
))
# From the first run's start to the last one's end, in the memory: a resumed experiment
# spans its sittings.
spans <- dcf_runs(memory)
spans <- spans[spans$run_id %in% binpick_guard$runs$run_id, ]
binpick_guard$elapsed <- difftime(max(spans$ended_at), min(spans$started_at), units = "mins")
pairing <- function(x) x$pairs[c("target", "reference")]
stopifnot(all(binpick_guard$runs$status == "finished"),
          identical(pairing(binpick_guard), pairing(binpick_protocol)))

# The target runs learned from the protocol's reference runs (binpick-memory.R).
binpick_guard$reference_differs <- check_reference_runs(memory, binpick_guard, binpick_protocol)

# What ships: the guarded target runs, every evaluation of them (the layout of
# binpick_protocol$evaluations) and the guard's decisions.
runs <- binpick_guard$runs[binpick_guard$runs$stage == "target", ]
it <- dcf_iterations(memory, run_id = runs$run_id)
at <- match(it$run_id, runs$run_id)
binpick_guard$runs <- runs
binpick_guard$evaluations <- data.frame(
  stage = runs$stage[at], target = runs$target[at], condition = runs$condition[at],
  rep = runs$rep[at], phase = it$phase, iteration = it$iteration, score = it$raw,
  error = it$error, duration = it$duration, time = it$time, it[paste0("p", 1:9)]
)
binpick_guard$guard <- do.call(rbind, lapply(seq_len(nrow(runs)), function(i) {
  d <- dcf_guard_decisions(memory, runs$run_id[i])
  if (nrow(d)) cbind(runs[rep(i, nrow(d)), c("target", "rep", "run_id")], d)
}))
binpick_guard$memory <- "<binpick protocol>"
print(binpick_guard)
print(binpick_guard$guard[c("target", "rep", "check", "action")])
save(binpick_guard, file = "data/binpick_guard.rda", compress = "xz")
