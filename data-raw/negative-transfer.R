# The negative-transfer control of the landscape protocol and the guarded
# strategy, whose results ship as `negative_transfer`
# (data/negative_transfer.rda; vignette "Reproducing the paper", section
# "When the reference is wrong").
#
# The protocol of data-raw/paper-protocol.R (the same tasks, budget and unit
# seeds: 10 targets x 6 runs of 10 initial + 20 infill + 10 final evaluations
# of 15 grasps), with two additions:
#   * the control: every target learns from the reference of another family
#     (references = "mismatched"), under tl, ml and ml+tl; a run keeps the
#     seed it has with the right reference, so it differs in the reference only;
#   * the guarded strategy "auto", with the right references and with the
#     mismatched ones.
# Raw runs need no reference: they are paper_protocol's (same seeds), and so
# are tl, ml and ml+tl with the right references.
#
# The reference knowledge is paper_protocol's: the reduced bounds of each
# reference (shipped in paper_protocol$bounds) are stored as they are, and the
# 36 reference runs are redone with their seeds (2 minutes on 2 workers); the
# script checks that they end as they did there. dcf_best_params() reads their
# 3 best, so TL's points are the protocol's, and the guard's box of the
# reference's top evaluations (dcf_settings(guard_box = "top"), the default)
# pools the evaluations of all 6 runs of a reference, as Perrone's box does.
#
# Target runs go replicate by replicate, the guarded runs first, so a run
# stopped early (the 2-core machine is shared) still covers every target:
# `coverage` says how many targets each condition and replicate covers.
# Resumable: run it again.
#
#   Rscript data-raw/negative-transfer.R [memory-url] [workers] [reps] [stages] [blocks]
#
# reps: e.g. "1:6" (the default) or "1"; stages: any of "knowledge", "runs",
# "save" (the default: all three); blocks: "all" (the default) or "auto", the
# guarded runs alone. The control's runs (tl, ml, ml+tl) do not depend on the
# guard, so after a change to it "auto" reruns only its 120 runs, and "save"
# takes the control's runs from the shipped data/negative_transfer.rda for the
# blocks the memory lacks.
library(dcf)
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
reps <- if (length(args) >= 3) eval(parse(text = args[[3]])) else 1:6
stages <- if (length(args) >= 4) strsplit(args[[4]], ",")[[1]] else c("knowledge", "runs", "save")
only_auto <- length(args) >= 5 && identical(args[[5]], "auto")

future::plan(future::multisession, workers = workers)
memory <- dcf_memory(url)
lib <- dcf_library()
targets <- lib[lib$role == "target", ]
right <- stats::setNames(targets$reference, targets$name)
seed <- 20190521
name <- "paper"
budget <- dcf_budget(init = 10, infill = 20, final = 10, transfer = 3)
job <- dcf:::experiment_job(landscape_objective, budget, dcf_settings(), url, name)
units_of <- function(references, conditions) {
  pairs <- dcf:::experiment_pairs(targets$name, references, memory, seed)
  dcf:::experiment_units(pairs, conditions, runs = 6, reference_runs = 6, name = name,
                         seed = seed)
}

if ("knowledge" %in% stages) {
  source("data-raw/protocol-bounds.R")
  store_protocol_bounds(memory, paper_protocol)
  shipped <- paper_protocol$runs[paper_protocol$runs$stage == "reference", ]
  ref_units <- units_of(right, "raw")
  ref_units <- ref_units[ref_units$stage == "reference", ]
  stopifnot(nrow(ref_units) == 36L, all(ref_units$seed %in% shipped$seed))
  done <- dcf:::experiment_run_units(ref_units, job, memory)
  runs <- dcf_runs(memory)
  again <- runs$final_mean[match(done$run_id, runs$run_id)]
  was <- shipped$final_mean[match(done$seed, shipped$seed)]
  stopifnot(isTRUE(all.equal(again, was)))
  message("the 36 reference runs end as in paper_protocol")
}

# Replicate by replicate: the guard with mismatched and with right references,
# target by target (the poor pair first, so that its decisions come early),
# then the control under ML+TL, then under TL and ML.
blocks <- list(
  list(references = "mismatched", conditions = "auto"),
  list(references = right, conditions = "auto"),
  list(references = "mismatched", conditions = "ml+tl"),
  list(references = "mismatched", conditions = c("tl", "ml"))
)
is_auto <- vapply(blocks, function(b) identical(b$conditions, "auto"), logical(1))
run_blocks <- if (only_auto) which(is_auto) else seq_along(blocks)
groups <- Filter(length, lapply(list(1:2, 3, 4), intersect, run_blocks))
priority <- c("flange_hub", setdiff(targets$name, "flange_hub"))
if ("runs" %in% stages) {
  for (r in reps) {
    for (group in groups) {
      u <- do.call(rbind, lapply(blocks[group], function(b) {
        u <- units_of(b$references, b$conditions)
        u[u$stage == "target" & u$rep == r, ]
      }))
      u <- u[order(match(u$target, priority)), ]
      dcf:::experiment_run_units(u, job, memory)
      message(sprintf("%s: replicate %d of block(s) %s done", format(Sys.time()), r,
                      paste(group, collapse = ", ")))
    }
  }
}

# A block of the control as the shipped data holds it: its runs and convergence.
control_block <- function(shipped, b) {
  pairing <- if (identical(b$references, "mismatched")) "mismatched" else "right"
  keep <- function(df) df$condition %in% b$conditions & df$pairing %in% pairing
  x <- shipped
  x$runs <- x$runs[keep(x$runs), ]
  x$convergence <- x$convergence[keep(x$convergence), ]
  x$pairs <- x$pairs[x$pairs$pairing %in% pairing, ]
  x$conditions <- b$conditions
  x$guard <- x$coverage <- NULL
  x
}

# The finished target runs as one experiment, with the guard's decisions.
if ("save" %in% stages) {
  shipped <- if (only_auto) local({
    e <- new.env()
    get(load("data/negative_transfer.rda", envir = e), envir = e)
  })
  parts <- lapply(seq_along(blocks), function(k) {
    b <- blocks[[k]]
    if (!k %in% run_blocks) return(control_block(shipped, b))
    u <- units_of(b$references, b$conditions)
    u <- cbind(u, dcf:::experiment_existing(u, memory))
    u <- u[u$stage == "reference" | u$status %in% "finished", ]
    pairs <- dcf:::experiment_pairs(targets$name, b$references, memory, seed)
    dcf:::new_dcf_experiment(name, pairs, b$conditions, 6, 6, budget, seed, u, memory,
                             landscape_objective)
  })
  negative_transfer <- do.call(c, parts)
  negative_transfer$runs <- negative_transfer$runs[negative_transfer$runs$stage == "target", ]
  auto <- negative_transfer$runs[negative_transfer$runs$condition == "auto", ]
  negative_transfer$guard <- do.call(rbind, lapply(seq_len(nrow(auto)), function(i) {
    d <- dcf_guard_decisions(memory, auto$run_id[i])
    if (nrow(d) == 0L) return(NULL)
    cbind(auto[rep(i, nrow(d)), c("target", "pairing", "rep", "run_id")], d)
  }))
  rownames(negative_transfer$guard) <- NULL
  # How many targets each condition, pairing and replicate covers.
  x <- negative_transfer$runs
  negative_transfer$coverage <- stats::aggregate(list(targets = x$target),
                                                 x[c("condition", "pairing", "rep")], length)
  # The wall time of the runs, from the memory (a resumed or a save-only call reads them
  # back): the span of the guarded runs with blocks "auto" rerun alone, else of every
  # target run.
  r <- dcf_runs(memory)
  r <- r[r$run_id %in% (if (only_auto) auto else negative_transfer$runs)$run_id, ]
  negative_transfer$elapsed <- difftime(max(r$ended_at), min(r$started_at), units = "mins")
  print(dcf_compare(c(paper_protocol, negative_transfer)))
  save(negative_transfer, file = "data/negative_transfer.rda", compress = "xz")
}
