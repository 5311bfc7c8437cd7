# dcf_compare() on experiments whose final performances are known, so the
# table, the overall means and the tests can be checked against direct
# computations.

known_experiment <- function(final, conditions = c("raw", "tl", "ml", "ml+tl")) {
  runs <- do.call(rbind, lapply(names(final), function(obj) {
    do.call(rbind, lapply(conditions, function(cond) {
      v <- final[[obj]][[cond]]
      data.frame(stage = "target", target = obj, reference = paste0(obj, "_ref"),
                 condition = cond, rep = seq_along(v), final_mean = v,
                 regret = 100 - v, status = "finished")
    }))
  }))
  structure(list(name = "known", conditions = conditions, runs_per_condition = 3,
                 runs = runs, convergence = data.frame()),
            class = "dcf_experiment")
}

five_objects <- function() {
  set.seed(3)
  objs <- paste0("obj", 1:5)
  stats::setNames(lapply(seq_along(objs), function(i) {
    base <- 60 + 4 * i
    list(raw = base + c(-6, 0, 3), tl = base + c(1, 5, 6) + i,
         ml = base + c(0, 4, 7), `ml+tl` = base + c(4, 8, 9) + i / 2)
  }), objs)
}

test_that("the table gives mean, sd, median, worst and best per object and condition", {
  final <- five_objects()
  cmp <- dcf_compare(known_experiment(final))
  expect_s3_class(cmp, "dcf_comparison")
  expect_equal(nrow(cmp$table), 5 * 4)
  row <- cmp$table[cmp$table$object == "obj2" & cmp$table$condition == "tl", ]
  v <- final$obj2$tl
  expect_equal(row$mean, mean(v))
  expect_equal(row$sd, stats::sd(v))
  expect_equal(row$median, stats::median(v))
  expect_equal(c(row$worst, row$best), range(v))
  expect_equal(row$reference, "obj2_ref")
  # Raw learns from no reference: its rows name none.
  expect_true(all(is.na(cmp$table$reference[cmp$table$condition == "raw"])))
  expect_equal(row$regret, mean(100 - v))
  expect_equal(cmp$table$condition[1:4], c("raw", "tl", "ml", "ml+tl"))
})

test_that("overall means average the per-object means and worst runs", {
  final <- five_objects()
  cmp <- dcf_compare(known_experiment(final))
  raw_means <- vapply(final, function(o) mean(o$raw), numeric(1))
  raw_worst <- vapply(final, function(o) min(o$raw), numeric(1))
  expect_equal(cmp$overall$condition, c("raw", "tl", "ml", "ml+tl"))
  expect_equal(cmp$overall$mean[1], mean(raw_means))
  expect_equal(cmp$overall$mean_worst[1], mean(raw_worst))
  expect_equal(cmp$overall$objects, rep(5L, 4))
})

test_that("the paper's paired Wilcoxon tests run over per-object means and worst runs", {
  final <- five_objects()
  cmp <- dcf_compare(known_experiment(final))
  tests <- cmp$tests
  expect_setequal(unique(tests$comparison),
                  c("TL > RAW", "ML > RAW", "ML vs TL", "ML+TL > TL", "ML+TL > ML"))
  expect_setequal(unique(tests$statistic), c("mean", "worst"))
  means <- function(cond) vapply(final, function(o) mean(o[[cond]]), numeric(1))
  worst <- function(cond) vapply(final, function(o) min(o[[cond]]), numeric(1))
  got <- function(comp, stat) tests[tests$comparison == comp & tests$statistic == stat, ]
  expect_equal(got("TL > RAW", "mean")$p_value,
               stats::wilcox.test(means("tl"), means("raw"), paired = TRUE,
                                  alternative = "greater")$p.value)
  expect_equal(got("ML vs TL", "worst")$p_value,
               suppressWarnings(stats::wilcox.test(worst("ml"), worst("tl"), paired = TRUE,
                                                   alternative = "two.sided")$p.value))
  expect_equal(got("ML+TL > ML", "mean")$wins, sum(means("ml+tl") > means("ml")))
  expect_equal(got("TL > RAW", "mean")$mean_a, mean(means("tl")))
})

test_that("differences equal but for rounding are tied in the signed-rank test", {
  # 0.7 - 0.4 and 0.9 - 0.6 are both 0.3, by 1e-16 apart as doubles; 0.1 + 0.2 - 0.3 is 0.
  raw <- c(0.4, 0.6, 0.5, 0.2, 0.3, 0.3)
  tl <- c(0.7, 0.9, 0.9, 0.3, 0.8, 0.1 + 0.2)
  final <- stats::setNames(lapply(seq_along(raw), function(i) list(raw = raw[i], tl = tl[i])),
                           paste0("obj", seq_along(raw)))
  tests <- dcf_compare(known_experiment(final, conditions = c("raw", "tl")))$tests
  exact <- c(0.3, 0.3, 0.4, 0.1, 0.5, 0)
  expected <- suppressWarnings(stats::wilcox.test(exact, alternative = "greater")$p.value)
  expect_equal(tests$p_value[tests$statistic == "mean"], expected)
  expect_false(isTRUE(all.equal(expected, stats::wilcox.test(tl, raw, paired = TRUE,
                                                             alternative = "greater")$p.value)))
  expect_equal(tests$wins[tests$statistic == "mean"], 5L)
  # On any scale (a billionth of the scores' own): the same tie and the same zero.
  for (scale in c(1e-12, 1, 1e6)) {
    d <- paired_differences(tl * scale, raw * scale)
    expect_equal(sum(d == 0), 1L)
    expect_equal(d[[1]], d[[2]])
    expect_equal(d / scale, exact, tolerance = 1e-8)
  }
})

test_that("tests are left out for conditions that were not run, and NA when tied", {
  final <- lapply(five_objects(), function(o) list(raw = o$raw, tl = o$raw))
  cmp <- dcf_compare(known_experiment(final, conditions = c("raw", "tl")))
  expect_equal(unique(cmp$tests$comparison), "TL > RAW")
  expect_true(all(is.na(cmp$tests$p_value)))
  expect_equal(cmp$tests$wins, c(0L, 0L))
})

test_that("an experiment prints dcf_compare()'s means, right and mismatched references apart", {
  ex <- known_experiment(five_objects())
  # obj1 keeps one TL run: a mean over runs would weigh the other objects more than
  # dcf_compare()'s mean over per-object means does.
  ex$runs <- ex$runs[!(ex$runs$target == "obj1" & ex$runs$condition == "tl" &
                         ex$runs$rep > 1), ]
  ex$runs$pairing <- "right"
  wrong <- ex$runs[ex$runs$condition %in% c("tl", "ml+tl"), ]
  wrong$pairing <- "mismatched"
  wrong$final_mean <- wrong$final_mean - 20
  ex$runs <- rbind(ex$runs, wrong)
  cmp <- dcf_compare(ex)
  # The control asks whether a wrong reference hurts: one-sided, transfer below Raw. TL loses
  # 20 points on all 5 objects, the exact test's smallest p-value, 1/32.
  hurt <- cmp$control$tests[cmp$control$tests$statistic == "mean" &
                              grepl("^TL ", cmp$control$tests$comparison), ]
  expect_identical(hurt$alternative, "less")
  expect_match(hurt$comparison, "TL < RAW", fixed = TRUE)
  expect_equal(hurt$p_value, 1 / 32)
  printed <- utils::capture.output(print(ex))
  shown <- function(overall, cond) {
    sprintf("%s %.2f", cond, overall$mean[overall$condition == cond])
  }
  right_line <- grep("right references", printed, value = TRUE)
  wrong_line <- grep("mismatched references", printed, value = TRUE)
  expect_length(right_line, 1L)
  expect_length(wrong_line, 1L)
  for (cond in c("raw", "tl", "ml", "ml+tl")) {
    expect_match(right_line, shown(cmp$overall, cond), fixed = TRUE)
  }
  for (cond in c("raw", "tl", "ml+tl")) {
    expect_match(wrong_line, shown(cmp$control$overall, cond), fixed = TRUE)
  }
  expect_no_match(wrong_line, "ml [0-9]")
  # Without a control, one line as before, over the runs that have a final performance.
  ex$runs <- ex$runs[ex$runs$pairing == "right", ]
  ex$runs$final_mean[ex$runs$target == "obj2" & ex$runs$condition == "ml"] <- NA
  printed <- utils::capture.output(print(ex))
  line <- grep("Mean final performance", printed, value = TRUE)
  expect_length(line, 1L)
  expect_match(line, shown(dcf_compare(ex)$overall, "ml"), fixed = TRUE)
})

test_that("printing and plotting a comparison of a real experiment work", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  ex <- dcf_experiment(
    targets = "hammer_slim", references = c(hammer_slim = "hammer_claw"),
    conditions = c("raw", "tl"), runs = 2, reference_runs = 2,
    budget = dcf_budget(init = 10, infill = 1, final = 1), memory = memory, seed = 2,
    name = "cmp"
  )
  expect_no_warning(out <- utils::capture.output(print(ex), type = "output"))
  expect_match(paste(out, collapse = " "), "raw [0-9.]+, tl [0-9.]+")
  cmp <- dcf_compare(ex)
  # Print methods write to stdout: every heading is in what capture.output() sees.
  printed <- utils::capture.output(print(cmp), type = "output")
  expect_true(any(grepl("hammer_slim_TL_hammer_claw", printed)))
  headings <- c("Final performance by object and condition:", "Overall:",
                if (nrow(cmp$tests)) "Paired Wilcoxon signed-rank tests over objects:")
  expect_true(all(headings %in% printed))
  for (type in c("box", "paired_tl", "convergence")) {
    p <- plot(cmp, type = type)
    expect_s3_class(p, "ggplot")
    expect_no_error(ggplot2::ggplot_build(p))
  }
  cv <- ex$convergence
  expect_equal(nrow(cv), 4 * 11)
  expect_true(all(tapply(cv$best, cv$rep + 10 * (cv$condition == "tl"),
                         function(b) all(diff(b) >= 0))))
  expect_error(plot(cmp, type = "violin"), class = "dcf_error_argument")
  expect_error(plot(cmp, type = c("box", "control")), "`type` takes one value",
               class = "dcf_error_argument")
  expect_error(dcf_compare(list()), class = "dcf_error_argument")
})

test_that("paired plots draw the conditions that were run, and need two of them", {
  final <- lapply(five_objects(), function(o) o[c("raw", "tl")])
  p <- plot(dcf_compare(known_experiment(final, conditions = c("raw", "tl"))), "paired_tl")
  expect_identical(p$labels$title, "Paired per-object means: Raw vs TL")
  expect_match(p$labels$subtitle, "ML+TL was not run", fixed = TRUE)
  expect_setequal(as.character(p$data$condition), c("Raw", "TL"))
  # Every object's line is named once, at its TL end.
  labels <- ggplot2::layer_data(p, 4L)
  expect_setequal(labels$label, unique(p$data$object))
  expect_equal(nrow(labels), length(unique(p$data$object)))
  expect_true(all(labels$x > 2))
  expect_no_message(expect_no_warning(ggplot2::ggplot_build(p)))
  full <- plot(dcf_compare(known_experiment(five_objects())), "paired_ml")
  expect_identical(full$labels$title, "Paired per-object means: Raw vs ML vs ML+TL")
  tl_only <- dcf_compare(known_experiment(lapply(final, `[`, "tl"), conditions = "tl"))
  expect_error(plot(tl_only, "paired_tl"), class = "dcf_error_argument")
  expect_snapshot(plot(tl_only, "paired_tl"), error = TRUE)
})

test_that("labels of lines that end close together are spread apart, in their order", {
  y <- c(5, 1, 5.1, NA, 9)
  out <- spread_apart(y, gap = 1)
  expect_true(is.na(out[4]))
  expect_equal(order(out[-4]), order(y[-4], c(1, 2, 3, 5)))
  expect_true(all(diff(sort(out)) >= 1 - 1e-9))
  expect_equal(mean(out, na.rm = TRUE), mean(y, na.rm = TRUE))
  expect_equal(out[5], 9 + (mean(y, na.rm = TRUE) - mean(c(1, 5, 6, 9))), tolerance = 1e-9)
  expect_identical(spread_apart(c(1, 4, 8), gap = 1), c(1, 4, 8))
  expect_identical(spread_apart(3, gap = 1), 3)
})

test_that("convergence is NA until a run has a score, and curves average the runs that have one", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  # Half the space fails: with this seed the first run's first evaluation does.
  slips <- function(target) {
    dcf_objective(function(x) {
      if (x[["a"]] > 0.5) stop("gripper slipped")
      80 - 100 * sum((x - 0.3)^2)
    }, space = space, id = "slips")
  }
  ex <- dcf_experiment(targets = "T1", references = c(T1 = "A"), conditions = "raw", runs = 2,
                       reference_runs = 1, objective = slips, memory = memory, seed = 3,
                       budget = dcf_budget(init = 4, infill = 1, final = 1), name = "cf")
  cv <- ex$convergence
  first <- cv[cv$iteration == 1, ]
  expect_false(any(is.infinite(cv$best)))
  expect_equal(sum(is.na(first$best)), 1L)
  curve <- ggplot2::layer_data(plot(dcf_compare(ex), type = "convergence"))
  expect_equal(curve$y[curve$x == 1], first$best[!is.na(first$best)])
  expect_true(all(is.finite(curve$y)))
})

test_that("convergence rows follow the units, not the order their runs were stored in", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  space <- dcf_space(a = c(0, 1))
  budget <- dcf_budget(init = 3, infill = 1, final = 1)
  # Unit 2's run stored before unit 1's, as when another worker started first.
  late <- dcf_optimize(function(x) x[["a"]], space = space, task = "u2", seed = 2,
                       budget = budget, memory = memory, progress = FALSE)$run_id
  early <- dcf_optimize(function(x) 1 - x[["a"]], space = space, task = "u1", seed = 1,
                        budget = budget, memory = memory, progress = FALSE)$run_id
  units <- data.frame(stage = "target", run_id = c(early, late), target = c("T1", "T2"),
                      condition = "raw", rep = 1L, pairing = "right")
  cv <- experiment_convergence(units, memory)
  expect_equal(cv$target, rep(c("T1", "T2"), each = 4))
  expect_equal(cv$iteration, rep(1:4, 2))
})

test_that("runs without a final performance are listed, and an experiment without any is refused", {
  final <- five_objects()
  ex <- known_experiment(final)
  failed <- ex$runs$target == "obj1" & ex$runs$condition == "tl"
  ex$runs$final_mean[failed] <- NA
  ex$runs$status[failed] <- "failed"
  cmp <- dcf_compare(ex)
  expect_identical(nrow(cmp$left_out), 3L)
  expect_false("obj1" %in% cmp$table$object[cmp$table$condition == "tl"])
  printed <- paste(utils::capture.output(print(cmp)), collapse = " ")
  expect_match(printed, "Left out: 3 target runs without a final performance (obj1 tl rep 1;",
               fixed = TRUE)
  expect_match(printed, "The conditions cover different objects")

  ex$runs$final_mean <- NA
  expect_error(dcf_compare(ex), "no target run with a final performance",
               class = "dcf_error_argument")
  # The error says what became of the runs: here most finished, but scored no final evaluation.
  expect_snapshot(dcf_compare(ex), error = TRUE)
  ex$runs <- ex$runs[ex$runs$status == "finished", ][1, ]
  expect_error(dcf_compare(ex), "Its 1 target run finished without a final performance",
               class = "dcf_error_argument")
  expect_error(dcf_report(ex, withr::local_tempfile(fileext = ".html")),
               class = "dcf_error_argument")
})

test_that("the overall means and the tests print their scores with the same decimals", {
  ex <- known_experiment(five_objects())
  # Regrets under 10 beside means over 60: print(digits = 4) gave them another decimal.
  ex$runs$regret <- ex$runs$regret / 4
  printed <- utils::capture.output(print(dcf_compare(ex)))
  block <- function(heading) {
    from <- match(heading, printed) + 2L
    # A block ends at a blank line, or at the note under the tests.
    ends <- (printed == "" | startsWith(printed, "wins:")) & seq_along(printed) > from
    to <- c(which(ends), length(printed) + 1L)[1] - 1L
    printed[from:to]
  }
  decimals <- function(lines, columns) {
    cells <- do.call(rbind, strsplit(trimws(lines), " +"))[, columns, drop = FALSE]
    nchar(sub("^[^.]*\\.?", "", cells))
  }
  overall <- decimals(block("Overall:"), 3:6)
  expect_true(all(overall == 2L))
  # A comparison is three words ("TL > RAW"): mean_a and mean_b are the 6th and 7th.
  tests <- decimals(block("Paired Wilcoxon signed-rank tests over objects:"), 6:7)
  expect_true(all(tests == 2L))
})

test_that("scores on a small scale print with the digits they need", {
  num <- score_formatter(c(0.012, 0.005))
  # Three significant digits of the largest score, and one more for a spread.
  expect_identical(num(c(0.012, 0.0051, NA)), c("0.0120", "0.0051", "NA"))
  expect_identical(num(0.0123, 1L), "0.01230")
  expect_identical(score_formatter(c(79.5, 84))(c(79.53, 84)), c("79.5", "84.0"))
})

test_that("the comparison's spread reads as the output can show it", {
  cmp <- dcf_compare(paper_protocol)
  header <- function(unicode) {
    withr::local_options(cli.unicode = unicode)
    printed <- utils::capture.output(print(cmp), type = "output")
    grep("^ *object ", printed, value = TRUE)[[1L]]
  }
  expect_match(header(TRUE), "mean \u00b1 sd, median", fixed = TRUE)
  ascii <- header(FALSE)
  expect_match(ascii, "mean +/- sd, median", fixed = TRUE)
  withr::local_options(cli.unicode = FALSE)
  rows <- utils::capture.output(print(cmp), type = "output")
  expect_false(any(grepl("\u00b1|<U\\+00B1>", rows)))
  expect_true(any(grepl("[0-9] \\+/- [0-9]", rows)))
})

test_that("the convergence plot counts evaluations in whole numbers", {
  ex <- known_experiment(five_objects(), conditions = c("raw", "tl"))
  ex$convergence <- data.frame(target = "obj1", condition = rep(c("raw", "tl"), each = 12),
                               rep = 1L, iteration = rep(1:12, 2),
                               best = c(cummax(1:12), cummax(12:1)))
  built <- ggplot2::ggplot_build(plot(dcf_compare(ex), type = "convergence"))
  breaks <- stats::na.omit(built$layout$panel_params[[1]]$x$breaks)
  expect_gt(length(breaks), 1L)
  expect_identical(breaks, round(breaks))
})

test_that("an experiment's name prints escaped, as a run's task does", {
  ex <- known_experiment(five_objects())
  ex$name <- "cell\n\033[2Jforged"
  out <- utils::capture.output(print(ex))
  expect_match(out[[1]], "\"cell\\n\\033[2Jforged\"", fixed = TRUE)
})

test_that("a paired test needs two pairs that differ: one pair, or none that differ, is NA", {
  expect_true(is.na(signed_rank_p(5, "greater")))
  expect_true(is.na(signed_rank_p(c(0, 0, 0), "two.sided")))
  expect_equal(signed_rank_p(c(1, 2), "greater"), 0.25)
})
