# The shipped datasets are the project's evidence: each must hold the whole
# protocol its script runs, every run finished.

test_that("binpick_protocol holds the paper's protocol on all 10 simulated targets", {
  runs <- binpick_protocol$runs
  expect_true(all(runs$status == "finished"))
  ref <- runs[runs$stage == "reference", ]
  tgt <- runs[runs$stage == "target", ]
  expect_equal(nrow(ref), 18)
  expect_setequal(unique(ref$target), dcf_library()$name[dcf_library()$role == "reference"])
  expect_equal(nrow(tgt), 120)
  cells <- table(tgt$target, tgt$condition)
  expect_equal(dim(cells), c(10, 4))
  expect_true(all(cells == 3))
  expect_false(anyNA(tgt$final_mean))
  expect_equal(anyDuplicated(tgt$seed), 0L)  # every target run has its own heap stream
  # Every evaluation is kept: 10 + 20 + 10 per run.
  ev <- binpick_protocol$evaluations
  expect_equal(nrow(ev), 138 * 40)
  per_run <- table(paste(ev$stage, ev$target, ev$condition, ev$rep))
  expect_true(all(per_run == 40))
  expect_true(all(ev$score >= 0 & ev$score <= 100, na.rm = TRUE))
  final <- ev[ev$phase == "final" & ev$stage == "target", ]
  means <- tapply(final$score, paste(final$target, final$condition, final$rep), mean)
  key <- paste(tgt$target, tgt$condition, tgt$rep)
  expect_equal(as.numeric(means[key]), tgt$final_mean)
})

test_that("dcf_compare(binpick_protocol) gives Table II and the paper's five tests", {
  cmp <- dcf_compare(binpick_protocol)
  expect_equal(nrow(cmp$table), 40)
  expect_true(all(cmp$table$runs == 3))
  means <- cmp$tests[cmp$tests$statistic == "mean", ]
  expect_setequal(means$comparison,
                  c("TL > RAW", "ML > RAW", "ML vs TL", "ML+TL > TL", "ML+TL > ML"))
  expect_true(all(means$objects == 10))
  out <- capture.output(print(cmp))
  expect_true(any(grepl("l_bracket_wide_TL_l_bracket_narrow", out, fixed = TRUE)))
  expect_true(any(grepl("Paired Wilcoxon", out)))
})

test_that("binpick_guard holds the guarded strategy on the simulated protocol's units", {
  runs <- binpick_guard$runs
  expect_true(all(runs$status == "finished" & runs$stage == "target"))
  expect_true(all(runs$condition == "auto"))
  cells <- table(runs$target, runs$rep)
  expect_equal(dim(cells), c(10, binpick_protocol$runs_per_condition))
  expect_true(all(cells == 1))
  pairing <- function(x) x$pairs[c("target", "reference")]
  expect_identical(pairing(binpick_guard), pairing(binpick_protocol))
  # Its runs learn from the protocol's references, each with a seed of its own.
  tgt <- binpick_protocol$runs[binpick_protocol$runs$stage == "target", ]
  expect_equal(runs$reference_task, tgt$reference_task[match(runs$target, tgt$target)])
  expect_length(intersect(runs$seed, tgt$seed), 0L)
  # Every evaluation is kept, and the final ones give the final means.
  ev <- binpick_guard$evaluations
  expect_true(all(table(paste(ev$target, ev$rep)) == 40))
  final <- ev[ev$phase == "final", ]
  means <- tapply(final$score, paste(final$target, final$rep), mean)
  expect_equal(as.numeric(means[paste(runs$target, runs$rep)]), runs$final_mean)
  # Every run screened its reference once and judged a probed box once, as the landscape's
  # guarded runs do.
  budget <- binpick_protocol$budget
  expect_guard_decision_shape(binpick_guard$guard, runs$run_id, transfer = budget$transfer,
                              init = budget$init)
})

test_that("peer_binpick compares every peer with dcf on the same simulated runs", {
  r <- peer_binpick$results
  is_dcf <- startsWith(r$method, "dcf_")
  peers <- r[!is_dcf, ]
  expect_setequal(unique(peers$method), c("random", "mlrmbo", "optuna", "optuna_warm", "perrone"))
  # Every peer ran once on each of the 10 targets in each of the protocol's first 2
  # replicates...
  cells <- table(peers$method, paste(peers$target, peers$rep))
  expect_true(all(cells == 1))
  expect_equal(ncol(cells), 20L)
  expect_setequal(unique(peers$rep), 1:2)
  expect_equal(peer_binpick$runs, 2L)
  # ... and dcf's rows are the protocol's runs of those targets and replicates.
  dcf <- r[is_dcf, ]
  expect_setequal(paste(dcf$target, dcf$rep), colnames(cells))
  tgt <- binpick_protocol$runs[binpick_protocol$runs$stage == "target", ]
  at <- match(paste(dcf$method, dcf$target, dcf$rep),
              paste0("dcf_", tgt$condition, " ", tgt$target, " ", tgt$rep))
  expect_false(anyNA(at))
  expect_equal(dcf$final_mean, tgt$final_mean[at])
  expect_true(all(peers$final_mean >= 0 & peers$final_mean <= 100))
})

test_that("negative_transfer holds the whole control and the guard's decisions", {
  x <- negative_transfer$runs
  expect_true(all(x$status == "finished"))
  cells <- table(paste(x$condition, x$pairing), x$target)
  expect_setequal(rownames(cells), c("tl mismatched", "ml mismatched", "ml+tl mismatched",
                                     "auto mismatched", "auto right"))
  expect_equal(ncol(cells), 10L)
  expect_true(all(cells == 6L))
  # A mismatched run has the seed of the same run with the right reference, and another
  # reference.
  right <- paper_protocol$runs[paper_protocol$runs$stage == "target", ]
  wrong <- x[x$condition %in% c("tl", "ml", "ml+tl"), ]
  at <- match(paste(wrong$target, wrong$condition, wrong$rep),
              paste(right$target, right$condition, right$rep))
  expect_equal(wrong$seed, right$seed[at])
  expect_true(all(wrong$reference != right$reference[at]))
  # Every guarded run screened its reference once and judged a probed box once.
  auto <- x[x$condition == "auto", ]
  expect_guard_decision_shape(negative_transfer$guard, auto$run_id, transfer = 3L, init = 10L)
})

test_that("the landscape peers tables hold the shipped runs of dcf", {
  # dcf's rows of peer_benchmark and peer_mismatched are the runs of paper_protocol and
  # negative_transfer (bench/peers.R checks it as it runs): a table left from another run of
  # the protocol would compare the peers with figures that no longer ship.
  protocol <- paper_protocol$runs
  protocol$pairing <- "right"
  shipped <- rbind(protocol[names(negative_transfer$runs)], negative_transfer$runs)
  shipped <- shipped[shipped$stage == "target", ]
  for (case in list(list(table = peer_benchmark, pairing = "right"),
                    list(table = peer_mismatched, pairing = "mismatched"))) {
    r <- case$table$results
    dcf <- r[startsWith(r$method, "dcf_"), ]
    runs <- shipped[shipped$pairing == case$pairing | shipped$condition == "raw", ]
    runs <- runs[!duplicated(paste(runs$condition, runs$target, runs$rep)), ]
    at <- match(paste(dcf$method, dcf$target, dcf$rep),
                paste0("dcf_", runs$condition, " ", runs$target, " ", runs$rep))
    expect_false(anyNA(at))
    expect_equal(dcf$final_mean, runs$final_mean[at])
    expect_setequal(unique(dcf$method), c("dcf_raw", "dcf_tl", "dcf_ml", "dcf_ml+tl", "dcf_auto"))
    expect_equal(nrow(dcf), 5L * 60L)
  }
  # The peers that read nothing of the reference ran once per target and replicate, the
  # carried-over ones included.
  peers <- peer_benchmark$results[!startsWith(peer_benchmark$results$method, "dcf_"), ]
  expect_true(all(table(peers$method, paste(peers$target, peers$rep)) == 1))
  expect_identical(peer_benchmark$carried, "mlr3mbo")
})
