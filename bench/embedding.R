# Embedding cost on CPU: time per point cloud and per batch of 100 clouds of 1024 points,
# through reticulate as dcf_embed() runs it. Run from the package root:
#   Rscript bench/embedding.R [threads]
# `threads` sets torch's CPU threads (option dcf.torch_threads); the default is torch's.

pkgload::load_all(quiet = TRUE)

args <- commandArgs(trailingOnly = TRUE)
if (length(args) > 0) options(dcf.torch_threads = as.integer(args[[1]]))
if (!dcf_has_torch()) stop("Python with numpy and torch is needed: ", python_in_use())

lib <- dcf_library()
clouds <- lapply(seq_len(100), function(i) {
  dcf_sample_mesh(lib$file[[(i - 1) %% nrow(lib) + 1]], n = 1024, seed = i)
})

invisible(dcf_embed(clouds[[1]]))  # loads the network once, outside the timings

time_it <- function(expr, reps) {
  times <- vapply(seq_len(reps), function(i) {
    system.time(force(expr()))[["elapsed"]]
  }, numeric(1))
  c(median = stats::median(times), min = min(times), max = max(times))
}

single <- time_it(function() dcf_embed(clouds[[1]]), reps = 20)
batch <- time_it(function() dcf_embed(clouds), reps = 3)
sampling <- time_it(function() dcf_sample_mesh(lib$file[[1]], n = 1024, seed = 1), reps = 20)

pn <- dcf_py_module("pointnet")
torch <- reticulate::import("torch")
cat(sprintf("machine: %s, %d cores; load average %s\n", Sys.info()[["nodename"]],
            parallel::detectCores(), paste(readLines("/proc/loadavg", warn = FALSE),
                                           collapse = " ")))
# The BLAS that R and torch share in this process (torch's 1x1 convolutions use it).
maps <- readLines("/proc/self/maps", warn = FALSE)
blas <- unique(sub("^.* ", "", grep("libblas|openblas", maps, value = TRUE)))
cat(sprintf("python %s, torch %s, torch threads %d, BLAS: %s\n", python_in_use(),
            torch$`__version__`, torch$get_num_threads(), paste(blas, collapse = ", ")))
cat(sprintf("one cloud (1024 points): median %.1f ms (min %.1f, max %.1f)\n",
            1000 * single[["median"]], 1000 * single[["min"]], 1000 * single[["max"]]))
cat(sprintf("batch of 100 clouds: median %.2f s (min %.2f, max %.2f), %.1f ms per cloud\n",
            batch[["median"]], batch[["min"]], batch[["max"]], 10 * batch[["median"]]))
cat(sprintf("sampling 1024 points from an OBJ file: median %.1f ms\n",
            1000 * sampling[["median"]]))
