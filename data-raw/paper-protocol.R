# The paper's full protocol on the landscape benchmark family, whose results
# ship as `paper_protocol` (data/paper_protocol.rda) for the vignette
# "Reproducing the paper".
#
# 6 reference objects x 6 raw runs build the knowledge, then 10 targets x 4
# conditions (raw, tl, ml, ml+tl) x 6 runs, each 10 initial + 20 infill + 10
# final evaluations of 15 grasps: 276 runs, 11,040 evaluations. The pairing of
# targets and references is the library's (the pairing the paper took from its
# similarity module; the shipped PointNet reproduces it for all 10 targets, see
# inst/extdata/pointnet/pointnet.json and tests/testthat/test-similarity-embed.R).
#
# Resumable: run it again to finish an interrupted protocol. Two workers on
# this project's 2-core machine took 33 minutes, run in two pieces (the 18 reference runs
# that data-raw/negative-transfer.R redoes, 3 minutes, then the rest, 30); the shipped
# `elapsed` is their sum.
#
# The shipped runs searched boxes that Algorithm 1 reduced when it still broke a
# tie in score at its top-35 % cut by the order of the runs in the memory
# (README, "Reproducing the paper"). Reduced again, by today's rule (a tie is
# kept whole), the 6 boxes differ a little, and so do the ml and ml+tl runs.
# `bounds` = "shipped" stores paper_protocol's boxes in the memory first, and
# the script then gives the shipped runs, every one of them; "reduce" (the
# default) reduces them anew.
#
#   Rscript data-raw/paper-protocol.R [memory-url] [workers] [bounds]
library(dcf)
args <- commandArgs(trailingOnly = TRUE)
url <- if (length(args) >= 1) args[[1]] else "sqlite:///tmp/dcf-paper-protocol.sqlite"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
bounds <- if (length(args) >= 3) match.arg(args[[3]], c("reduce", "shipped")) else "reduce"

future::plan(future::multisession, workers = workers)
progressr::handlers(progressr::handler_txtprogressbar(style = 3))
memory <- dcf_memory(url)
if (bounds == "shipped") {
  source("data-raw/protocol-bounds.R")
  store_protocol_bounds(memory, dcf::paper_protocol)
}
lib <- dcf_library()
targets <- lib[lib$role == "target", ]
started <- Sys.time()
paper_protocol <- progressr::with_progress(dcf_experiment(
  targets = targets$name,
  references = stats::setNames(targets$reference, targets$name),
  conditions = c("raw", "tl", "ml", "ml+tl"),
  runs = 6, reference_runs = 6,
  objective = landscape_objective,
  budget = dcf_budget(init = 10, infill = 20, final = 10, transfer = 3),
  memory = memory, seed = 20190521, name = "paper"
))
paper_protocol$elapsed <- difftime(Sys.time(), started, units = "mins")
print(paper_protocol)
print(dcf_compare(paper_protocol))
save(paper_protocol, file = "data/paper_protocol.rda", compress = "xz")
