# How the guarded strategy's checks move its results: the landscape protocol's guarded runs
# (data-raw/negative-transfer.R: 10 targets x 6 runs, right and mismatched references, the
# shipped seeds) rerun under other values of dcf_settings()'s guard_* arguments, each
# compared with the default guard (the shipped negative_transfer runs) on the same seeds,
# with Perrone's box and Raw on those seeds (bench/guard-paired.R's results), and with the
# issue's criteria.
#
#   Rscript bench/guard-settings.R [folder] [workers]
#
# Each variant runs in its own SQLite memory in `folder` (default /tmp/dcf-guard-settings),
# a copy of one that holds the protocol's reference knowledge (data-raw/negative-transfer.R,
# stage "knowledge": the shipped reduced bounds and the 36 reference runs, checked there
# against paper_protocol). Resumable: run it again. Before it reports, it
# checks that every run whose guard took the default's decisions ended as the shipped one.
# The variants are measured around today's defaults (the top box, the box probe with 3 of
# its points in the whole space); "no probe" is the guard before the box probe.
# Results: bench/results/guard-settings.{csv,md}.
suppressPackageStartupMessages(library(dcf))
args <- commandArgs(trailingOnly = TRUE)
folder <- if (length(args) >= 1) args[[1]] else "/tmp/dcf-guard-settings"
workers <- if (length(args) >= 2) as.integer(args[[2]]) else 2L
dir.create(folder, showWarnings = FALSE, recursive = TRUE)

variants <- list(
  `keep 70 %` = dcf_settings(guard_keep_share = 0.7),
  `keep 90 %` = dcf_settings(guard_keep_share = 0.9),
  `no face checks` = dcf_settings(guard_checkpoints = NULL),
  # The guard before the box probe: the transferred points alone decide, at 80 %.
  `no probe` = dcf_settings(guard_screen_share = NULL),
  # Without the exploration insurance: all of the probe's 7 points in the reference's box.
  `whole probe in the box` = dcf_settings(guard_probe_outside = 0),
  # How much insurance: 1 and 5 of the 7 in the whole space, around the default's 3.
  `probe 1 outside` = dcf_settings(guard_probe_outside = 1),
  `probe 5 outside` = dcf_settings(guard_probe_outside = 5),
  # The share of the gain over a typical point of the reference, the baseline for an
  # objective without a natural zero: 65 % of it is the default's 80 % of the raw score on
  # this family for all but a few runs (the reference's random points score about 30).
  `baseline reference, keep 65 %` = dcf_settings(guard_baseline = "reference",
                                                 guard_keep_share = 0.65)
)

# Variants that draw another initial design than the default's (another probe, or none):
# their runs differ from the default's even where they decide alike.
redraws <- c("no probe", "whole probe in the box", "probe 1 outside", "probe 5 outside")

knowledge <- file.path(folder, "knowledge.sqlite")
if (!file.exists(knowledge)) {
  status <- system2("Rscript", c("data-raw/negative-transfer.R",
                                 paste0("sqlite://", knowledge), workers, "1:6", "knowledge"))
  stopifnot(status == 0L)
}

future::plan(future::multisession, workers = workers)
right <- stats::setNames(paper_protocol$pairs$reference, paper_protocol$pairs$target)
shipped <- negative_transfer$runs[negative_transfer$runs$condition == "auto", ]
shipped_guard <- negative_transfer$guard

# The wall time of the variant runs, from the memories (a resumed call reads finished runs
# back).
minutes <- 0

# The guarded runs of one variant, in its memory: target, pairing, rep, seed, final mean
# and the guard's decisions (trust or distrust; widened or not).
variant_runs <- function(label, settings) {
  path <- file.path(folder, paste0(gsub("[^a-z0-9]+", "-", label), ".sqlite"))
  if (!file.exists(path)) stopifnot(file.copy(knowledge, path))
  url <- paste0("sqlite://", path)
  memory <- dcf_memory(url)
  on.exit(dcf_memory_close(memory))
  job <- dcf:::experiment_job(landscape_objective, paper_protocol$budget, settings, url,
                              paper_protocol$name)
  do.call(rbind, lapply(c("right", "mismatched"), function(pairing) {
    references <- if (pairing == "right") right else "mismatched"
    pairs <- dcf:::experiment_pairs(names(right), references, memory, paper_protocol$seed)
    u <- dcf:::experiment_units(pairs, "auto", runs = 6, reference_runs = 6,
                                name = paper_protocol$name, seed = paper_protocol$seed)
    done <- dcf:::experiment_run_units(u[u$stage == "target", ], job, memory)
    runs <- dcf_runs(memory)
    ran <- runs[runs$run_id %in% done$run_id, ]
    minutes <<- minutes + as.numeric(difftime(max(ran$ended_at), min(ran$started_at),
                                              units = "mins"))
    decisions <- lapply(done$run_id, function(id) dcf_guard_decisions(memory, id))
    cbind(variant = label, pairing = pairing, done[c("target", "rep", "seed")],
          final_mean = runs$final_mean[match(done$run_id, runs$run_id)],
          screened = vapply(decisions, function(d) "probe" %in% d$action, logical(1)),
          trusted = vapply(decisions, function(d) "trust" %in% d$action, logical(1)),
          widened = vapply(decisions, function(d) "widen" %in% d$action, logical(1)))
  }))
}

# The default guard: the shipped runs and their decisions.
default_runs <- function() {
  actions <- split(shipped_guard$action, shipped_guard$run_id)
  act <- function(a) vapply(as.character(shipped$run_id), function(id) a %in% actions[[id]],
                            logical(1))
  data.frame(variant = "default", pairing = shipped$pairing, target = shipped$target,
             rep = shipped$rep, seed = shipped$seed, final_mean = shipped$final_mean,
             screened = act("probe"), trusted = act("trust"), widened = act("widen"))
}

results <- rbind(default_runs(), do.call(rbind, Map(variant_runs, names(variants), variants)))
stopifnot(!anyNA(results$final_mean))

# A variant's run that drew the default's design and took its decisions (the same screen,
# which decides the rest of the design, the same trust decision, and widened where the
# default widened: with the same checkpoints the same trust decision widens the same faces)
# is the default's run: the same points, the same scores.
key <- function(x) paste(x$pairing, x$target, x$rep)
base <- results[results$variant == "default", ]
others <- results[results$variant != "default", ]
m <- match(key(others), key(base))
same <- !others$variant %in% redraws & others$screened == base$screened[m] &
  others$trusted == base$trusted[m] & others$widened == base$widened[m]
stopifnot(all(others$seed == base$seed[m]),
          isTRUE(all.equal(others$final_mean[same], base$final_mean[m][same])))
message(sprintf("%d of %d variant runs drew the default's design, took its decisions and ended as shipped",
                sum(same), nrow(others)))

paired <- utils::read.csv("bench/results/guard-paired.csv")
per_object <- function(x) tapply(x$final_mean, x$target, mean)
peer <- function(method) per_object(paired[paired$method == method, ])
test <- function(x, y, alternative) {
  y <- y[names(x)]
  if (identical(unname(x), unname(y))) return("-")
  sprintf("%+.1f, %d/10, p = %.2f", mean(x - y), sum(x > y),
          dcf:::paired_signed_rank(x, y, alternative))
}
summary_of <- function(label) {
  x <- results[results$variant == label, ]
  r <- x[x$pairing == "right", ]
  w <- x[x$pairing == "mismatched", ]
  data.frame(
    variant = label,
    right = round(mean(per_object(r)), 1), mismatched = round(mean(per_object(w)), 1),
    flange_hub_right = round(per_object(r)[["flange_hub"]], 1),
    trusted_right = sum(r$trusted), trusted_mismatched = sum(w$trusted),
    widened = sum(x$widened),
    right_vs_default = test(per_object(r), per_object(base[base$pairing == "right", ]),
                            "two.sided"),
    mismatched_vs_default = test(per_object(w), per_object(base[base$pairing == "mismatched", ]),
                                 "two.sided"),
    right_gt_perrone = test(per_object(r), peer("perrone, right"), "greater"),
    mismatched_lt_raw = test(per_object(w), peer("raw"), "less"),
    check.names = FALSE
  )
}
table <- do.call(rbind, lapply(unique(results$variant), summary_of))
print(table, row.names = FALSE)
dir.create("bench/results", showWarnings = FALSE)
utils::write.csv(results, "bench/results/guard-settings.csv", row.names = FALSE)
md <- c("# The guarded strategy under other settings of its checks (bench/guard-settings.R)", "",
        sprintf("10 targets x 6 runs per variant and pairing, the seeds and reference knowledge of `negative_transfer`'s guarded runs (the default row); %d variant runs in %.0f min on %d workers; %d of them drew the default's design, took its decisions and ended as the shipped run (the variants %s draw another design).",
                nrow(others), minutes, workers, sum(same),
                paste0("\"", redraws, "\"", collapse = ", ")), "",
        "Mean final % over the objects; each test is paired over the 10 objects (Wilcoxon signed-rank on per-object means): the difference, the objects where the variant is ahead, and p. `right_gt_perrone` is one-sided (the variant above Perrone's box), `mismatched_lt_raw` one-sided (the variant below Raw), both on the guarded runs' seeds (`bench/results/guard-paired.csv`).", "",
        knitr::kable(table, row.names = FALSE))
writeLines(md, "bench/results/guard-settings.md")
