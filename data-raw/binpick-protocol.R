# The paper's protocol on the paper's black box, the pybullet bin-picking
# simulation of grasp_objective(), whose results ship as `binpick_protocol`
# (data/binpick_protocol.rda) for the vignette "Bin-picking in pybullet", with
# a snapshot of the camera view and the grasp the best run chose
# (vignettes/binpick-snapshot.png).
#
# All 16 objects of the library are registered in the semantic memory
# (dcf_object(): a point cloud and its PointNet embedding), and each of the 10
# targets learns from the reference that the similarity module picks among the
# 6 reference objects (dcf_similar(), as the paper's pipeline does); the script
# says where that pairing differs from the paper's. 3 raw runs per reference,
# then every target x {raw, tl, ml, ml+tl} x 3 runs (the paper had 6 of each),
# every run 10 initial + 20 infill evaluations and 10 final ones, each
# evaluation 15 simulated grasps on a new heap (each run its own heap stream:
# crn = FALSE, grasp_objective()'s default), at the default fidelity:
# 138 runs, 5,520 evaluations.
#
# That is more than one sitting, so the protocol runs replicate by replicate
# and each finished piece is kept as a small file under
# data-raw/binpick-protocol/ (the runs, their convergence and every
# evaluation's score: never the memory database). A piece found there is not
# run again: a new machine reruns only the 18 reference runs, which the
# target runs learn from (the simulation is deterministic for a seed, and the
# script checks that they score as the piece's did), takes the reduced bounds
# of the stored pieces, and the pieces are merged with c(). Delete the folder
# to run the whole protocol afresh.
#
# Needs pybullet for /usr/bin/python3 (not in Debian 12; see the vignette).
# Two workers on this project's 2-core machine: see `elapsed` (minutes, the
# sum over the pieces).
#
#   Rscript data-raw/binpick-protocol.R [memory-url] [workers] [replicates]
library(dcf)
`%||%` <- function(a, b) if (is.null(a)) b else a
stopifnot(dcf_has_pybullet())
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-binpick-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
runs <- 3L
replicates <- if (length(args) >= 3) eval(parse(text = args[[3]])) else seq_len(runs)
pieces <- "data-raw/binpick-protocol"
dir.create(pieces, showWarnings = FALSE)

source("data-raw/binpick-memory.R")
memory <- binpick_memory(url, workers)
lib <- dcf_library()
targets <- lib[lib$role == "target", ]
references <- lib$name[lib$role == "reference"]

protocol <- function(reps) {
  progressr::with_progress(dcf_experiment(
    targets = targets$name, references = references,  # unnamed: dcf_similar() pairs them
    conditions = c("raw", "tl", "ml", "ml+tl"), runs = runs, reference_runs = 3,
    objective = function(object) grasp_objective(object, trials = 15),
    budget = dcf_budget(init = 10, infill = 20, final = 10, transfer = 3),
    memory = memory, seed = 7, name = "binpick", reps = reps
  ))
}

# Every evaluation of the piece's runs (final re-evaluations included).
piece_evaluations <- function(experiment) {
  runs <- experiment$runs
  it <- dcf_iterations(memory, run_id = runs$run_id)
  at <- match(it$run_id, runs$run_id)
  data.frame(stage = runs$stage[at], target = runs$target[at], condition = runs$condition[at],
             rep = runs$rep[at], phase = it$phase, iteration = it$iteration, score = it$raw,
             error = it$error, duration = it$duration, time = it$time, it[paste0("p", 1:9)])
}

# The reference runs a piece learned from must score here as they did there.
check_references <- function(piece, current) {
  key <- function(r) paste(r$target, r$rep, r$seed)
  a <- piece$runs[piece$runs$stage == "reference", ]
  b <- current$runs[current$runs$stage == "reference", ]
  same <- isTRUE(all.equal(a$final_mean, b$final_mean[match(key(a), key(b))]))
  if (!same) warning("the reference runs score differently from those of a stored piece")
}

# A new piece learns from the reduced bounds that the stored pieces learned from (each
# holds them): reduced again, by the rule of another dcf version, they could differ
# (data-raw/protocol-bounds.R).
stored <- Filter(file.exists, file.path(pieces, sprintf("rep-%d.rds", seq_len(runs))))
if (length(stored)) {
  source("data-raw/protocol-bounds.R")
  store_protocol_bounds(memory, readRDS(stored[[1]]))
}

parts <- list()
fresh <- NULL
for (k in replicates) {
  file <- file.path(pieces, sprintf("rep-%d.rds", k))
  if (file.exists(file)) {
    parts[[length(parts) + 1L]] <- readRDS(file)
    next
  }
  started <- Sys.time()
  piece <- protocol(k)
  piece$elapsed <- difftime(Sys.time(), started, units = "mins")
  piece$evaluations <- piece_evaluations(piece)
  piece$memory <- "<binpick protocol>"
  stopifnot(all(piece$runs$status == "finished"))
  saveRDS(piece, file, compress = "xz")
  parts[[length(parts) + 1L]] <- piece
  fresh <- fresh %||% piece
}
if (!is.null(fresh)) for (p in parts) check_references(p, fresh)

# The pairing the similarity module chose, against the paper's.
pairs <- parts[[1]]$pairs
paper <- stats::setNames(targets$reference, targets$name)
differs <- pairs$target[pairs$reference != paper[pairs$target]]
if (length(differs)) {
  message("The similarity module paired ", toString(paste(differs, "with",
          pairs$reference[match(differs, pairs$target)])), "; the paper's pairing: ",
          toString(paste(differs, "with", paper[differs])), ".")
} else {
  message("The similarity module found the paper's pairing for all ", nrow(pairs), " targets.")
}

binpick_protocol <- do.call(c, parts)
binpick_protocol$elapsed <- sum(vapply(parts, function(p) as.numeric(p$elapsed), numeric(1)))
binpick_protocol$elapsed <- as.difftime(binpick_protocol$elapsed, units = "mins")
# Every piece holds the reference runs: keep them once (their times differ between machines).
evaluations <- do.call(rbind, lapply(parts, `[[`, "evaluations"))
evaluations <- evaluations[!duplicated(evaluations[c("stage", "target", "condition", "rep",
                                                     "iteration")]), ]
rownames(evaluations) <- NULL
binpick_protocol$evaluations <- evaluations
binpick_protocol$memory <- "<binpick protocol>"
print(binpick_protocol)
print(dcf_compare(binpick_protocol))
if (length(replicates) < runs) quit(save = "no")
save(binpick_protocol, file = "data/binpick_protocol.rda", compress = "xz")

# What the best target run learned: its final point, planned on a fresh heap.
tgt <- binpick_protocol$runs[binpick_protocol$runs$stage == "target", ]
best <- tgt[which.max(tgt$final_mean), ]
ev <- binpick_protocol$evaluations
final <- ev[ev$stage == "target" & ev$target == best$target & ev$condition == best$condition &
              ev$rep == best$rep & ev$phase == "final", ]
params <- unlist(final[1, paste0("p", 1:9)])
grasp_snapshot(best$target, params, "vignettes/binpick-snapshot.png", seed = 1)
