# The set-up shared by the simulated protocol's scripts (binpick-protocol.R, binpick-guard.R
# and bench/binpick-guard-settings.R, whose experiments must pair the same objects): `workers`
# parallel workers, a text progress bar, and the memory at `url` with every
# object of the library in its semantic part (its point cloud sampled with its
# row as the seed, and its PointNet embedding).
binpick_memory <- function(url, workers) {
  future::plan(future::multisession, workers = workers)
  progressr::handlers(progressr::handler_txtprogressbar(style = 3))
  memory <- dcf_memory(url)
  lib <- dcf_library()
  for (i in seq_len(nrow(lib))) {
    dcf_object(lib$name[[i]], mesh = lib$file[[i]], memory = memory, seed = i)
  }
  memory
}

# Checks that the reference runs of `experiment` (rerun in `memory`) are those of
# `protocol`: each one evaluated the protocol's points and scored them alike, all of them
# before its final phase. A run's final point can differ where the surrogate's predictions at
# the visited points all but tie: on a reference that scores 0 almost everywhere (the
# detergent bottle) the last digits of the kriging fit pick it, and these differ between
# builds of the numerical libraries. Returns the keys (target, rep, seed) of such runs, as
# their final point is one of the points TL transfers.
check_reference_runs <- function(memory, experiment, protocol) {
  key <- function(r) paste(r$target, r$rep, r$seed)
  shipped <- protocol$runs[protocol$runs$stage == "reference", ]
  again <- experiment$runs[experiment$runs$stage == "reference", ]
  stopifnot(nrow(again) == nrow(shipped), setequal(key(again), key(shipped)))
  before_final <- function(ev) {
    ev[ev$phase != "final", c("phase", "iteration", "score", paste0("p", 1:9))]
  }
  shipped_ev <- protocol$evaluations
  for (i in seq_len(nrow(again))) {
    mine <- dcf_iterations(memory, run_id = again$run_id[i])
    mine$score <- mine$raw
    theirs <- shipped_ev[shipped_ev$stage == "reference" & shipped_ev$target == again$target[i] &
                           shipped_ev$rep == again$rep[i], ]
    stopifnot(isTRUE(all.equal(before_final(mine), before_final(theirs),
                               check.attributes = FALSE)))
  }
  differs <- abs(again$final_mean - shipped$final_mean[match(key(again), key(shipped))]) > 1e-9
  message("the ", nrow(shipped), " reference runs evaluated the protocol's points alike; ",
          if (any(differs)) {
            paste0("final points differ in ", paste(key(again)[differs], collapse = ", "))
          } else {
            "their final points too"
          })
  key(again)[differs]
}
