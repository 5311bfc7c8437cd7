# The set-up shared by the simulated protocol's scripts (binpick-protocol.R and
# binpick-guard.R, whose experiments must pair the same objects): `workers`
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
