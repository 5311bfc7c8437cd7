# Benchmark: dcf against the optimizers a user would pick instead, on the same
# tasks, seeds and budget as the paper protocol (data-raw/paper-protocol.R):
# 10 target objects of the landscape family x 6 runs, 30 evaluations, then 10
# re-evaluations of each method's chosen point; or on the bin-picking protocol in
# pybullet (data-raw/binpick-protocol.R): its 10 targets, the first 2 of its 3
# replicates, the same budget.
#
#   random        uniform random search in the default bounds; chosen: best observed
#   mlrmbo        plain mlrMBO::mbo() with mlrMBO's defaults (kriging, confidence
#                 bound, focus search, best.true.y), given the same budget: a
#                 10-point design from mlrMBO's own generator, 20 iterations
#   mlr3mbo       mlr3mbo's default Bayesian optimization (OptimizerMbo with its
#                 defaults) after the same kind of 10-point random LHS design
#   optuna        Optuna's TPE sampler (Debian's python3-optuna), cold
#   optuna_warm   the same, with the 3 points dcf's TL transfers enqueued first
#                 (Optuna's own warm-start route, study.enqueue_trial)
#   perrone       the search-space learning baseline of Perrone et al. (NeurIPS
#                 2019) as Syne Tune's BoundingBox implements it: bounds = per-
#                 parameter min/max of the top-1 configuration of each previous
#                 tuning job (here: each of the reference object's 6 runs), then
#                 the same BO as dcf raw inside them
#   dcf raw, tl, ml, ml+tl   the paper protocol's runs, read from its memory
#                 (run or resumed by this script when missing, in the protocol's
#                 reduced bounds, which it stores there: data-raw/protocol-bounds.R)
#   dcf auto      the guarded ML+TL beyond the paper (R/transfer-guard.R), the
#                 runs of data-raw/negative-transfer.R with the right references
#   The script stops unless each of dcf's runs ends as in the shipped paper_protocol
#   and negative_transfer, so that the table goes with the figures they give.
#
# Each run of a peer uses the seed of dcf's raw run of the same object and
# replicate. The landscape's noise-free score (attr "expected") and optimum
# give the regret and the evaluations needed to reach 90 % of the optimum; the
# optimizers never see them.
#
#   Rscript bench/peers.R [landscape|mismatched|binpick] [memory-url] [workers]
#
# mismatched: the negative-transfer control of data-raw/negative-transfer.R
# (every target paired with the reference of another family, same seeds) for
# the peers that learn from the reference, Optuna warm-started and Perrone's
# box; dcf's runs are the control's and the guarded strategy's, read from the
# same memory, and the tests compare dcf auto with every other method.
#
# binpick needs pybullet and the finished protocol's shipped results
# (data/binpick_protocol.rda, with every evaluation: no memory; a memory-url given is
# ignored). It runs the peers the issue of the simulated protocol lists (random,
# mlrMBO, Optuna cold and warm, Perrone's box), not mlr3mbo, whose runs would add a
# fifth to the cost.
#
# The memory defaults to the protocol's own; the results go to
# bench/results/peers[-binpick].{csv,md} and ship as data/peer_benchmark.rda
# (vignette "Reproducing the paper") and data/peer_binpick.rda (vignette
# "Bin-picking in pybullet").
# mlr3mbo is not a dependency of dcf, and its mlr3 stack needs a newer checkmate
# (>= 2.3) than Debian 12's: install them into a library of their own,
#   mkdir -p ~/R/bench && Rscript -e '.libPaths(c("~/R/bench", .libPaths()));
#     install.packages(c("checkmate", "mlr3mbo", "mlr3learners", "ranger"), lib = "~/R/bench",
#                      dependencies = NA)'
# and run with R_LIBS=~/R/bench; without mlr3mbo that method is skipped, unless
# DCF_PEERS_KEEP=mlr3mbo carries its runs over from bench/results/<table>.csv (below).
suppressPackageStartupMessages(library(dcf))
`%||%` <- function(a, b) if (is.null(a)) b else a

# The two benchmarks, each with the settings of the protocol whose dcf runs it
# reads: the paper protocol on the landscape family (data-raw/paper-protocol.R)
# and the reduced protocol in the pybullet simulation (data-raw/binpick-protocol.R).
lib <- dcf_library()
library_targets <- lib[lib$role == "target", ]
setups <- list(
  landscape = list(
    name = "paper", seed = 20190521, runs = 6, reference_runs = 6,
    targets = stats::setNames(library_targets$reference, library_targets$name),
    objective = landscape_objective, budget = dcf_budget(init = 10, infill = 20, final = 10),
    memory = "sqlite:///tmp/dcf-paper-protocol.sqlite", out = "peers", data = "peer_benchmark"
  ),
  mismatched = list(
    name = "paper", seed = 20190521, runs = 6, reference_runs = 6,
    targets = stats::setNames(library_targets$reference, library_targets$name),
    references = "mismatched", methods = c("optuna_warm", "perrone"), against = "dcf_auto",
    objective = landscape_objective, budget = dcf_budget(init = 10, infill = 20, final = 10),
    memory = "sqlite:///tmp/dcf-paper-protocol.sqlite", out = "peers-mismatched",
    data = "peer_mismatched"
  ),
  binpick = list(
    protocol = "data/binpick_protocol.rda", runs = 3, reps = 1:2,
    methods = c("random", "mlrmbo", "optuna", "optuna_warm", "perrone"),
    objective = function(object) grasp_objective(object, trials = 15),
    budget = dcf_budget(init = 10, infill = 20, final = 10),
    out = "peers-binpick", data = "peer_binpick"
  )
)
args <- commandArgs(trailingOnly = TRUE)
setup_name <- if (length(args) >= 1) args[[1]] else "landscape"
setup <- setups[[setup_name]]
if (is.null(setup)) stop("the first argument must be one of: ", toString(names(setups)))
url <- if (length(args) >= 2) args[[2]] else setup$memory
workers <- if (length(args) >= 3) as.integer(args[[3]]) else 2L
runs <- setup$runs
reps <- setup$reps %||% seq_len(runs)
# A benchmark not finished yet can be reported in part, keeping its finished peer runs
# for the whole one: DCF_PEERS_REPS=1 reports the first replicate alone, and
# DCF_PEERS_FINISHED=1 runs nothing and reports the targets whose peer runs are all done.
complete <- !nzchar(Sys.getenv("DCF_PEERS_REPS")) && !nzchar(Sys.getenv("DCF_PEERS_FINISHED"))
if (nzchar(Sys.getenv("DCF_PEERS_REPS"))) {
  reps <- intersect(reps, eval(parse(text = Sys.getenv("DCF_PEERS_REPS"))))
}
budget <- setup$budget
n_evals <- budget$init + budget$infill
space <- grasp_space()

future::plan(future::multisession, workers = workers)
started <- Sys.time()

# dcf's runs. From the shipped results of a protocol that keeps every evaluation (binpick:
# data/binpick_protocol.rda, whose pieces may come from several machines), so that the peers
# need no memory and resume anywhere; else from the protocol's memory, where dcf_experiment()
# reuses its runs (a unit's seed does not depend on the conditions asked for) or runs them.
if (!is.null(setup$protocol)) {
  experiment <- local({
    e <- new.env()
    get(load(setup$protocol, envir = e), envir = e)
  })
  keep <- experiment$runs$stage == "reference" | experiment$runs$rep %in% reps
  experiment$runs <- experiment$runs[keep, ]
  memory <- NULL
} else {
  memory <- dcf_memory(url)
  # The protocol's reduced bounds, not bounds reduced again (data-raw/protocol-bounds.R):
  # with them dcf's runs are the shipped ones, which check_shipped() makes sure of below.
  source("data-raw/protocol-bounds.R")
  store_protocol_bounds(memory, paper_protocol)
  experiment <- dcf_experiment(
    targets = names(setup$targets), references = setup$references %||% setup$targets,
    conditions = setup$conditions %||% c("raw", "tl", "ml", "ml+tl", "auto"), runs = runs,
    reference_runs = setup$reference_runs, objective = setup$objective, budget = budget,
    memory = memory, seed = setup$seed, name = setup$name, reps = reps
  )
}

# dcf's runs must be the shipped ones (paper_protocol, and negative_transfer for the guarded
# runs and the control) for the table to go with the figures of the README and vignettes: a
# run of the same unit (target, strategy, reference and seed) that ended otherwise stops the
# benchmark before any peer runs.
check_shipped <- function(runs, shipped) {
  # A raw run reads no reference: the control's raw runs are the protocol's.
  key <- function(r) paste(r$target, r$condition, ifelse(r$condition == "raw", "", r$reference),
                           r$seed)
  at <- match(key(runs), key(shipped))
  compared <- !is.na(at)
  differs <- compared & abs(runs$final_mean - shipped$final_mean[at]) > 1e-9
  if (any(differs)) {
    print(cbind(runs[differs, c("target", "condition", "reference", "rep")],
                here = runs$final_mean[differs], shipped = shipped$final_mean[at[differs]]))
    stop(sum(differs), " of dcf's runs end otherwise than in the shipped data")
  }
  message(sprintf("%d of dcf's %d runs checked against the shipped data: identical",
                  sum(compared), nrow(runs)))
}
if (!is.null(memory)) {
  check_shipped(experiment$runs, rbind(paper_protocol$runs,
                                       negative_transfer$runs[names(paper_protocol$runs)]))
}

# The evaluations of one of dcf's runs (a row of experiment$runs), in one layout whatever the
# source: phase, score (the objective's value, NA when it failed), time, duration and the
# parameters on the real scale.
run_evaluations <- function(r) {
  ev <- experiment$evaluations
  if (is.null(ev)) {
    it <- dcf_iterations(memory, run_id = r$run_id)
    it$score <- it$raw
    return(it)
  }
  ev[ev$stage == r$stage & ev$target == r$target & ev$condition == r$condition &
       ev$rep == r$rep, ]
}

reference_runs <- function(reference) {
  runs <- experiment$runs
  runs[runs$stage == "reference" & runs$target == reference & runs$status == "finished", ]
}

# ---- the peers -------------------------------------------------------------
# Each returns the evaluated points (real scale, one row each), their scores,
# the chosen point and the optimizer's own seconds per proposal.

# The peers search the unit cube; dcf's own scaling takes a point (a vector) or
# the points of a run (a matrix with columns p1..p9) to the real scale.
unit_to_real <- function(u) {
  if (is.null(dim(u))) {
    return(dcf:::space_to_real(space, stats::setNames(as.numeric(u), names(space$lower))))
  }
  as.matrix(dcf:::space_to_real(space, u))
}

peer_random <- function(f, seed, ...) {
  set.seed(seed)
  t0 <- proc.time()[["elapsed"]]
  u <- matrix(stats::runif(n_evals * 9), ncol = 9)
  colnames(u) <- names(space$lower)
  x <- unit_to_real(u)
  propose <- (proc.time()[["elapsed"]] - t0) / n_evals
  y <- apply(x, 1, f)
  list(x = x, y = y, chosen = x[which.max(y), ], proposal = rep(propose, n_evals))
}

peer_mlrmbo <- function(f, seed, ...) {
  set.seed(seed)
  ps <- ParamHelpers::makeNumericParamSet("p", len = 9, lower = 0, upper = 1)
  fun <- smoof::makeSingleObjectiveFunction(
    name = "landscape", fn = function(u) f(unit_to_real(u)), par.set = ps,
    noisy = TRUE, minimize = FALSE
  )
  control <- mlrMBO::makeMBOControl()
  control <- mlrMBO::setMBOControlTermination(control, iters = budget$infill)
  design <- ParamHelpers::generateDesign(budget$init, ps)
  res <- mlrMBO::mbo(fun, design = design, control = control, show.info = FALSE)
  op <- as.data.frame(res$opt.path)
  u <- as.matrix(op[paste0("p", 1:9)])
  list(x = unit_to_real(u), y = op$y, chosen = unit_to_real(unlist(res$x$p)),
       proposal = ifelse(is.na(op$propose.time), 0, op$propose.time) +
         ifelse(is.na(op$train.time), 0, op$train.time))
}

peer_mlr3mbo <- function(f, seed, ...) {
  requireNamespace("mlr3mbo", quietly = TRUE)  # registers "mbo" with bbotk
  for (logger in c("bbotk", "mlr3/bbotk")) lgr::get_logger(logger)$set_threshold("warn")
  set.seed(seed)
  domain <- do.call(paradox::ps, stats::setNames(
    lapply(1:9, function(i) paradox::p_dbl(0, 1)), paste0("p", 1:9)))
  codomain <- paradox::ps(y = paradox::p_dbl(tags = "maximize"))
  objective <- bbotk::ObjectiveRFun$new(
    fun = function(xs) list(y = f(unit_to_real(unlist(xs)[paste0("p", 1:9)]))),
    domain = domain, codomain = codomain)
  instance <- bbotk::OptimInstanceBatchSingleCrit$new(
    objective = objective, terminator = bbotk::trm("evals", n_evals = n_evals))
  design <- as.data.frame(lhs::maximinLHS(budget$init, 9))
  names(design) <- paste0("p", 1:9)
  instance$eval_batch(data.table::as.data.table(design))
  optimizer <- bbotk::opt("mbo")
  optimizer$optimize(instance)
  archive <- as.data.frame(instance$archive$data)
  u <- as.matrix(archive[paste0("p", 1:9)])
  stamps <- as.numeric(archive$timestamp)
  proposal <- c(rep(0, budget$init), pmax(diff(stamps)[budget$init:(nrow(archive) - 1)], 0))
  chosen <- unlist(instance$result[, paste0("p", 1:9), with = FALSE])
  list(x = unit_to_real(u), y = archive$y, chosen = unit_to_real(chosen),
       proposal = proposal)
}

peer_optuna <- function(f, seed, warm = NULL, ...) {
  if (!reticulate::py_available()) reticulate::use_python("/usr/bin/python3", required = TRUE)
  set.seed(seed)  # the objective's noise, as for the other peers; the sampler has its own seed
  optuna <- reticulate::import("optuna")
  optuna$logging$set_verbosity(optuna$logging$WARNING)
  sampler <- optuna$samplers$TPESampler(seed = as.integer(seed %% .Machine$integer.max))
  study <- optuna$create_study(direction = "maximize", sampler = sampler)
  if (!is.null(warm)) {
    for (i in seq_len(nrow(warm))) study$enqueue_trial(as.list(warm[i, names(space$lower)]))
  }
  x <- matrix(NA_real_, n_evals, 9, dimnames = list(NULL, names(space$lower)))
  y <- proposal <- numeric(n_evals)
  for (i in seq_len(n_evals)) {
    t0 <- proc.time()[["elapsed"]]
    trial <- study$ask()
    for (p in names(space$lower)) {
      x[i, p] <- trial$suggest_float(p, space$lower[[p]], space$upper[[p]])
    }
    proposal[i] <- proc.time()[["elapsed"]] - t0
    y[i] <- f(x[i, ])
    study$tell(trial, y[i])
  }
  list(x = x, y = y, chosen = unlist(study$best_params)[names(space$lower)],
       proposal = proposal)
}

# dcf records when each evaluation ended: the gap between two, less the
# evaluation itself, is the optimizer's time for the proposal.
proposal_seconds <- function(time, duration) {
  c(NA, diff(as.numeric(time))) - duration
}

peer_perrone <- function(f, seed, box, ...) {
  run <- dcf_optimize(f, space = box, budget = dcf_budget(init = 10, infill = 20, final = 0),
                      seed = seed, memory = NULL, progress = FALSE)
  d <- as.data.frame(run)
  list(x = as.matrix(d[names(space$lower)]), y = d$score,
       chosen = run$final$real[names(space$lower)],
       proposal = proposal_seconds(d$time, d$duration))
}

# The previous tuning jobs are the reference's runs: the best evaluation of each.
source("bench/perrone.R")
perrone_box <- function(reference) {
  refs <- reference_runs(reference)
  perrone_box_of(lapply(seq_len(nrow(refs)), function(k) run_evaluations(refs[k, ])), space)
}

# The points dcf's TL transfers: the optimised sets (final points) of the reference's
# best runs by their final mean, as dcf_best_params() ranks them.
transferred_points <- function(reference, n) {
  refs <- reference_runs(reference)
  refs <- refs[order(-refs$final_mean), ][seq_len(min(n, nrow(refs))), ]
  do.call(rbind, lapply(seq_len(nrow(refs)), function(k) {
    it <- run_evaluations(refs[k, ])
    as.data.frame(it[it$phase == "final", names(space$lower)][1, ])
  }))
}

peers <- list(random = peer_random, mlrmbo = peer_mlrmbo, mlr3mbo = peer_mlr3mbo,
              optuna = peer_optuna, optuna_warm = peer_optuna, perrone = peer_perrone)
if (!is.null(setup$methods)) peers <- peers[setup$methods]
# Only checked, not loaded: mlr3's paradox and mlr's ParamHelpers must not share a
# session (both register c.ParamSet), so mlr3mbo runs in workers of its own, below.
# mlr3mbo's default surrogate is a random forest from ranger, loaded only when it first fits.
has_mlr3mbo <- all(vapply(c("mlr3mbo", "mlr3learners", "ranger"),
                          function(p) nzchar(system.file(package = p)), logical(1)))
# Peers carried over from the benchmark's previous results (bench/results/<out>.csv) instead
# of run, e.g. DCF_PEERS_KEEP=mlr3mbo where mlr3mbo cannot be installed: only for a peer that
# reads nothing of the reference, whose runs depend on the unit's seed and the objective
# alone. The other peers of that kind are run again and must end as in those results, which
# shows that neither changed.
carried <- setdiff(strsplit(Sys.getenv("DCF_PEERS_KEEP"), ",")[[1]], "")
if (length(setdiff(carried, c("random", "mlrmbo", "mlr3mbo", "optuna")))) {
  stop("DCF_PEERS_KEEP can only name peers that read nothing of the reference")
}
previous_file <- file.path("bench/results", paste0(setup$out, ".csv"))
previous <- if (length(carried)) utils::read.csv(previous_file, stringsAsFactors = FALSE)
peers[carried] <- NULL
if (!has_mlr3mbo && !"mlr3mbo" %in% carried) {
  message("mlr3mbo is not installed: skipping it")
  peers$mlr3mbo <- NULL
}

# ---- the units ---------------------------------------------------------------
raw_units <- experiment$runs[experiment$runs$stage == "target" &
                               experiment$runs$condition == "raw", ]
contexts <- lapply(split(raw_units, raw_units$target), function(u) {
  reference <- u$reference[1]
  list(box = perrone_box(reference), warm = transferred_points(reference, budget$transfer))
})
units <- expand.grid(method = names(peers), i = seq_len(nrow(raw_units)),
                     stringsAsFactors = FALSE)
units$target <- raw_units$target[units$i]
units$rep <- raw_units$rep[units$i]
units$seed <- raw_units$seed[units$i]
# Replicate by replicate, as dcf_experiment() runs its units: a benchmark stopped early
# has runs of every method and target.
units <- units[order(units$rep, units$i), ]
rownames(units) <- NULL
# A smoke test of the script: DCF_PEERS_UNITS=12 runs only the first 12 peer runs.
max_units <- as.integer(Sys.getenv("DCF_PEERS_UNITS", nrow(units)))
units <- units[seq_len(min(max_units, nrow(units))), ]

# Each peer run's row is kept in a file of its own as soon as it ends, so that a
# benchmark stopped before its end (a crash, the end of a sitting) resumes with the
# runs it has not done; the folder goes once the whole benchmark's results are written.
units_dir <- file.path("bench/results", paste0(setup$out, "-units"))
dir.create(units_dir, showWarnings = FALSE, recursive = TRUE)
unit_file <- function(u) file.path(units_dir, sprintf("%s-%s-%d.csv", u$method, u$target, u$rep))

run_unit <- function(k) {
  u <- units[k, ]
  done <- unit_file(u)
  if (file.exists(done)) return(utils::read.csv(done, stringsAsFactors = FALSE))
  row <- run_peer(u)
  utils::write.csv(row, paste0(done, ".tmp"), row.names = FALSE)
  file.rename(paste0(done, ".tmp"), done)
  row
}

run_peer <- function(u) {
  f <- setup$objective(u$target)
  ctx <- contexts[[u$target]]
  warm <- if (u$method == "optuna_warm") ctx$warm else NULL
  res <- peers[[u$method]](f, u$seed, warm = warm, box = ctx$box)
  set.seed(u$seed + 1L)
  final <- mean(vapply(seq_len(budget$final), function(i) f(res$chosen), numeric(1)))
  summarise_unit(u$method, u$target, u$rep, f, res$x, res$chosen, final, res$proposal)
}

summarise_unit <- function(method, target, rep, f, x, chosen, final, proposal) {
  # Only benchmarks know their noise-free score; the simulator does not.
  known <- inherits(f, "dcf_objective") && !is.null(f$expected)
  expected <- if (known) f$expected else function(x) NA_real_
  optimum <- if (known && !is.null(f$optimum)) f$expected(f$optimum) else NA_real_
  e <- apply(x, 1, expected)
  hit <- which(e >= 0.9 * optimum)
  data.frame(method = method, target = target, rep = rep, final_mean = final,
             final_expected = expected(chosen), optimum = optimum,
             regret = optimum - expected(chosen),
             evals_to_90 = if (length(hit)) min(hit) else NA_integer_,
             # proposals after the initial design: evaluations 11 to 30
             proposal_s = mean(proposal[(budget$init + 1L):length(proposal)], na.rm = TRUE))
}

# dcf's runs: the same summaries.
dcf_rows <- function() {
  tgt <- experiment$runs[experiment$runs$stage == "target", ]
  objectives <- lapply(split(tgt$target, tgt$target), function(t) setup$objective(t[1]))
  do.call(rbind, lapply(seq_len(nrow(tgt)), function(k) {
    r <- tgt[k, ]
    f <- objectives[[r$target]]
    it <- run_evaluations(r)
    x <- as.matrix(it[it$phase != "final", names(space$lower)])
    chosen <- unlist(it[it$phase == "final", names(space$lower)][1, ])
    nf <- it[it$phase != "final", ]
    proposal <- proposal_seconds(nf$time, nf$duration)
    summarise_unit(paste0("dcf_", r$condition), r$target, r$rep, f, x, chosen,
                   r$final_mean, proposal)
  }))
}

bench_globals <- c("units", "peers", "contexts", "run_unit", "run_peer", "unit_file", "units_dir",
                   "summarise_unit", "budget",
                   "n_evals", "space", "unit_to_real", "proposal_seconds", "setup", "%||%")
run_units <- function(which) {
  if (length(which) == 0L) return(NULL)
  do.call(rbind, future.apply::future_lapply(
    which, run_unit, future.seed = TRUE, future.chunk.size = 1L,  # in order: replicate 1 first
    future.globals = mget(bench_globals, envir = globalenv()), future.packages = "dcf"
  ))
}
if (nzchar(Sys.getenv("DCF_PEERS_FINISHED"))) {
  finished <- vapply(seq_len(nrow(units)), function(k) file.exists(unit_file(units[k, ])),
                     logical(1))
  whole <- tapply(finished, paste(units$target, units$rep), all)
  units <- units[whole[paste(units$target, units$rep)], ]
  experiment$runs <- experiment$runs[experiment$runs$stage == "reference" |
                                       paste(experiment$runs$target, experiment$runs$rep) %in%
                                       paste(units$target, units$rep), ]
}
message(sprintf("%d peer runs on %d workers", nrow(units), workers))
peer_results <- run_units(which(units$method != "mlr3mbo"))
# Fresh workers for mlr3mbo, where nothing of mlr's runs after paradox is loaded.
future::plan(future::sequential)
future::plan(future::multisession, workers = workers)
peer_results <- rbind(peer_results, suppressWarnings(run_units(which(units$method == "mlr3mbo"))))
if (length(carried)) {
  unit_key <- function(d) paste(d$method, d$target, d$rep)
  seed_only <- intersect(c("random", "mlrmbo", "optuna"), unique(peer_results$method))
  again <- peer_results[peer_results$method %in% seed_only, ]
  before <- previous[match(unit_key(again), unit_key(previous)), ]
  if (!nrow(again) || anyNA(before$final_mean) ||
      any(abs(again$final_mean - before$final_mean) > 1e-9)) {
    stop("the peers run again (", toString(seed_only), ") do not end as in ", previous_file,
         ": its rows of ", toString(carried), " cannot be carried over")
  }
  wanted <- unique(paste(units$target, units$rep))
  kept <- previous[previous$method %in% carried &
                     paste(previous$target, previous$rep) %in% wanted, names(peer_results)]
  if (nrow(kept) != length(carried) * length(wanted)) {
    stop(previous_file, " lacks runs of ", toString(carried))
  }
  message(sprintf("%d runs of %s carried over from %s (%d runs of %s ended as there)",
                  nrow(kept), toString(carried), previous_file, nrow(again), toString(seed_only)))
  peer_results <- rbind(peer_results, kept)
}
results <- rbind(peer_results, dcf_rows())
elapsed <- difftime(Sys.time(), started, units = "mins")
dir.create("bench/results", showWarnings = FALSE, recursive = TRUE)
out <- file.path("bench/results", setup$out)
utils::write.csv(results, paste0(out, ".csv"), row.names = FALSE)  # before anything can fail
if (complete) unlink(units_dir, recursive = TRUE)

# ---- the report --------------------------------------------------------------
methods <- unique(results$method)
# Regret is NA where the optimum is unknown (the simulator): keep those rows.
per_object <- stats::aggregate(cbind(final_mean, regret) ~ method + target, results, mean,
                               na.action = stats::na.pass)
summary_table <- do.call(rbind, lapply(methods, function(m) {
  r <- results[results$method == m, ]
  po <- per_object[per_object$method == m, ]
  data.frame(method = m, runs = nrow(r), mean_final = mean(po$final_mean),
             mean_regret = mean(po$regret),
             reached_90 = if (all(is.na(r$optimum))) NA_real_ else mean(!is.na(r$evals_to_90)),
             median_evals_to_90 = stats::median(r$evals_to_90, na.rm = TRUE),
             proposal_s = stats::median(r$proposal_s))
}))
wide <- stats::reshape(per_object[c("method", "target", "final_mean")], idvar = "target",
                       timevar = "method", direction = "wide")
# Paired over objects, as the paper's tests: meaningless with a handful of objects. Each
# method against dcf ML+TL, or against the method the setup names (dcf auto for the control).
against <- setup$against %||% "dcf_ml+tl"
label <- sub("^dcf_", "dcf ", against)
label <- sub("ml\\+tl$", "ML+TL", label)
paired_test <- function(m) {
  a <- wide[[paste0("final_mean.", against)]]
  b <- wide[[paste0("final_mean.", m)]]
  data.frame(comparison = paste(label, ">", m), wins = sum(a > b),
             p_value = dcf:::paired_signed_rank(a, b, "greater"))
}
tests <- if (nrow(wide) < 5) data.frame() else
  do.call(rbind, lapply(setdiff(methods, against), paired_test))

# The version of a carried-over peer is the one its rows were run with.
shipped_versions <- if (length(carried)) local({
  e <- new.env()
  get(load(file.path("data", paste0(setup$data, ".rda")), envir = e), envir = e)$versions
})
benchmark <- list(results = results, summary = summary_table, per_object = per_object,
                  tests = tests, budget = budget, runs = length(unique(units$rep)), elapsed = elapsed,
                  versions = c(mlrMBO = as.character(utils::packageVersion("mlrMBO")),
                               optuna = reticulate::import("optuna")$`__version__`,
                               mlr3mbo = if (has_mlr3mbo)
                                 as.character(utils::packageVersion("mlr3mbo"))
                               else if ("mlr3mbo" %in% carried) shipped_versions[["mlr3mbo"]]
                               else NA),
                  carried = carried)
print(summary_table, digits = 3, row.names = FALSE)
if (nrow(tests)) print(tests, digits = 3, row.names = FALSE)
md <- c(sprintf("# dcf against its peers (bench/peers.R %s)", setup_name), "",
        sprintf("%d target(s) x %d runs, %d evaluations + %d re-evaluations; %s.",
                length(unique(results$target)), length(unique(units$rep)), n_evals, budget$final,
                if (complete) sprintf("%s min on %d workers", format(round(as.numeric(elapsed), 1)),
                                      workers)
                else "a part of the benchmark, reported from its finished peer runs"),
        if (length(carried)) c("", sprintf(
          "The runs of %s are carried over from the previous results (DCF_PEERS_KEEP).",
          toString(carried))),
        "", knitr::kable(summary_table, digits = 3), "",
        if (nrow(tests)) knitr::kable(tests, digits = 4))
writeLines(md, paste0(out, ".md"))
assign(setup$data, benchmark)
save(list = setup$data, file = file.path("data", paste0(setup$data, ".rda")), compress = "xz")
