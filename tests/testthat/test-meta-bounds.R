test_that("parameters whose best values are uniform keep their bounds", {
  withr::local_seed(21)
  values <- synthetic_evaluations(list(p1 = stratified_uniform, p2 = stratified_uniform))
  res <- reduce_bounds_unit(values, seed = 1)
  expect_identical(res$table$decision, c("keep", "keep"))
  expect_gt(min(res$table$p_dm), 0.15)
  expect_true(all(is.na(res$table$p_w)))
  expect_identical(res$new, res$old)
  expect_identical(unname(res$new$lower), c(0, 0))
  expect_identical(unname(res$new$upper), c(1, 1))
})

test_that("truly uniform best values are kept at about the test's level", {
  withr::local_seed(22)
  u <- function(k) stats::runif(k)
  values <- synthetic_evaluations(stats::setNames(rep(list(u), 40), paste0("p", 1:40)))
  res <- reduce_bounds_unit(values, seed = 2)
  # 40 independent parameters, level 0.15: about 34 kept, sd 2.3.
  expect_gt(mean(res$table$decision == "keep"), 0.65)
})

test_that("concentrated high values raise only the lower bound", {
  withr::local_seed(23)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.6, 1)))
  res <- reduce_bounds_unit(values, seed = 1)
  expect_identical(res$table$decision, "raise_lower")
  expect_lt(res$table$p_dm, 0.15)
  expect_lt(res$table$p_w, 0.15)
  expect_gt(res$table$median, 0.5)
  kept <- values$p1[order(values$score, decreasing = TRUE)][1:21]
  expect_equal(res$new$lower[["p1"]], unname(stats::quantile(kept, 0.05, type = 7)))
  expect_identical(res$new$upper[["p1"]], 1)
})

test_that("concentrated low values lower only the upper bound", {
  withr::local_seed(24)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0, 0.35)))
  res <- reduce_bounds_unit(values, seed = 1)
  expect_identical(res$table$decision, "reduce_upper")
  expect_lt(res$table$median, 0.5)
  kept <- values$p1[order(values$score, decreasing = TRUE)][1:21]
  expect_equal(res$new$upper[["p1"]], unname(stats::quantile(kept, 0.95, type = 7)))
  expect_identical(res$new$lower[["p1"]], 0)
})

test_that("values narrow around 0.5 move both bounds", {
  withr::local_seed(25)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.4, 0.6)))
  res <- reduce_bounds_unit(values, probs = c(0.1, 0.9), seed = 1)
  expect_identical(res$table$decision, "both")
  expect_gte(res$table$p_w, 0.15)
  kept <- values$p1[order(values$score, decreasing = TRUE)][1:21]
  q <- unname(stats::quantile(kept, c(0.1, 0.9), type = 7))
  expect_equal(unname(c(res$new$lower, res$new$upper)), q)
  expect_identical(res$settings$probs, c(0.1, 0.9))
})

test_that("a significant test with a median of exactly 0.5 moves both bounds", {
  # Ten values just below 0.5 and ten far above, the middle pair symmetric
  # about 0.5: sample median 0.5, pseudo-median well above it.
  below <- 0.5 - (1:10) / 256
  above <- c(0.5 + 1 / 256, 0.86 + (1:9) / 100)
  values <- data.frame(p1 = c(below, above), score = 1)
  p_w <- suppressWarnings(stats::wilcox.test(values$p1, mu = 0.5)$p.value)
  expect_lt(p_w, 0.15)
  expect_identical(stats::median(values$p1), 0.5)
  res <- reduce_bounds_unit(values, top = 1, seed = 1)
  expect_lt(res$table$p_dm, 0.15)
  expect_equal(res$table$p_w, p_w)
  expect_identical(res$table$decision, "both")
  expect_match(res$table$note, "ties")
})

test_that("every branch of the algorithm in one reduction", {
  withr::local_seed(26)
  values <- synthetic_evaluations(list(
    a = stratified_uniform,
    b = function(k) stats::runif(k, 0.7, 1),
    c = function(k) stats::runif(k, 0, 0.3),
    d = function(k) stats::runif(k, 0.45, 0.55)
  ), n = 40)
  res <- reduce_bounds_unit(values, seed = 3)
  expect_identical(res$table$decision, c("keep", "raise_lower", "reduce_upper", "both"))
  expect_identical(res$table$parameter, c("a", "b", "c", "d"))
  expect_identical(res$counts[["kept"]], 14L)
  expect_identical(res$settings$m, 7L)
  expect_true(all(res$table$m == 7L))
})

test_that("new bounds stay inside the old ones with lower below upper", {
  withr::local_seed(27)
  draws <- list(
    function(k) stats::runif(k, 0.8, 1), function(k) stats::runif(k, 0, 0.1),
    function(k) stats::rbeta(k, 8, 8), function(k) stats::runif(k),
    function(k) sample(c(0, 1, stats::runif(k)), k)
  )
  for (i in 1:10) {
    values <- synthetic_evaluations(stats::setNames(sample(draws), paste0("p", 1:5)),
                                    n = sample(30:60, 1))
    res <- reduce_bounds_unit(values, seed = i)
    expect_true(all(res$new$lower >= res$old$lower))
    expect_true(all(res$new$upper <= res$old$upper))
    expect_true(all(res$new$lower < res$new$upper))
  }
})

test_that("ties on the bounds are rejected as concentration and reduce the range", {
  withr::local_seed(28)
  # The optimiser often proposes points on a bound: 11 of 21 best values at 1.
  at_top <- function(k) sample(c(rep(1, 11), stats::runif(k - 11, 0.7, 1)))
  at_bottom <- function(k) sample(c(rep(0, 11), stats::runif(k - 11, 0, 0.3)))
  values <- synthetic_evaluations(list(p1 = at_top, p2 = at_bottom))
  expect_no_warning(res <- reduce_bounds_unit(values, nrepl = 500, seed = 1))
  expect_identical(res$table$statistic, c(Inf, Inf))
  expect_identical(res$table$p_dm, c(1, 1) / 501)
  expect_identical(res$table$decision, c("raise_lower", "reduce_upper"))
  expect_match(res$table$note, "ties")
  expect_gte(res$new$lower[["p1"]], 0.7)
  expect_lte(res$new$upper[["p2"]], 0.3)
})

test_that("best values all on a bound keep that bound, with a warning", {
  withr::local_seed(29)
  values <- synthetic_evaluations(list(p1 = function(k) rep(1, k), p2 = stats::runif))
  expect_warning(res <- reduce_bounds_unit(values, seed = 1),
                 class = "dcf_warning_bounds_degenerate")
  expect_identical(res$table$decision[[1]], "degenerate")
  expect_identical(unname(c(res$new$lower[["p1"]], res$new$upper[["p1"]])), c(0, 1))
  expect_snapshot(invisible(reduce_bounds_unit(values, seed = 1)))
})

test_that("best values all equal inside the range raise the lower bound to them", {
  withr::local_seed(30)
  values <- synthetic_evaluations(list(p1 = function(k) rep(0.8, k)))
  res <- reduce_bounds_unit(values, seed = 1)
  expect_identical(res$table$decision, "raise_lower")
  expect_equal(unname(c(res$new$lower, res$new$upper)), c(0.8, 1))
  expect_match(res$table$note, "ties")
})

test_that("best values all at 0.5 give an NA Wilcoxon p-value and keep the bounds", {
  withr::local_seed(31)
  values <- synthetic_evaluations(list(p1 = function(k) rep(0.5, k)))
  expect_warning(res <- reduce_bounds_unit(values, seed = 1),
                 class = "dcf_warning_bounds_degenerate")
  expect_identical(res$table$p_w, NA_real_)
  expect_match(res$table$note, "every value is at the centre")
  expect_identical(res$table$decision, "degenerate")
  expect_identical(unname(c(res$new$lower, res$new$upper)), c(0, 1))
})

test_that("too few evaluations reduce nothing and say so", {
  withr::local_seed(32)
  withr::local_options(dcf.verbose = TRUE)
  # 35 % of 25 is 9 kept evaluations, one short of the 10 the tests need.
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.8, 1)), n = 25)
  expect_message(res <- reduce_bounds_unit(values, seed = 1),
                 class = "dcf_message_bounds_too_few")
  expect_identical(res$table$decision, "too_few")
  expect_identical(res$new, res$old)
  expect_identical(res$counts[["kept"]], 9L)
  expect_null(res$settings$seed)
  expect_snapshot(invisible(reduce_bounds_unit(values[1:20, ], seed = 1)))
  # A job with several references says whose bounds had too few.
  expect_message(reduce_bounds_unit(values, seed = 1, label = "paper:ring_thick"),
                 "reduce the bounds of .paper:ring_thick.: the bounds are kept",
                 class = "dcf_message_bounds_too_few")
  withr::local_options(dcf.verbose = FALSE)
  expect_no_message(reduce_bounds_unit(values[1:20, ], seed = 1))
  # Exactly the 10 needed (35 % of 28) are enough: the concentrated parameter is reduced.
  enough <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.8, 1)), n = 28)
  res <- reduce_bounds_unit(enough, seed = 1)
  expect_identical(res$counts[["kept"]], 10L)
  expect_identical(res$table$decision, "raise_lower")
})

test_that("ties that keep every evaluation leave no contrast: nothing is reduced", {
  withr::local_seed(33)
  withr::local_options(dcf.verbose = TRUE)
  # A flat objective: every score ties, so the top 35 % is the whole sample, and where the
  # values lie says where the optimiser sampled (here all in the lower half).
  values <- data.frame(p1 = stats::runif(30, 0, 0.5), p2 = stats::runif(30), score = 7)
  expect_message(res <- reduce_bounds_unit(values, seed = 1, label = "flat"),
                 "No contrast .* of .flat.: the bounds are kept",
                 class = "dcf_message_bounds_no_contrast")
  expect_identical(res$table$decision, c("no_contrast", "no_contrast"))
  expect_match(res$table$note, "no contrast")
  expect_identical(res$new, res$old)
  expect_identical(res$counts[["kept"]], 30L)
  # A top of 1 keeps everything on purpose: the tests run.
  expect_identical(reduce_bounds_unit(values, top = 1, seed = 1)$table$decision[[1]],
                   "reduce_upper")
  # One evaluation out of the tie is contrast enough.
  values$score[1] <- 6
  expect_false(any(reduce_bounds_unit(values, seed = 1)$table$decision == "no_contrast"))
})

test_that("the kept count is ceiling(top * n) without floating-point surprises", {
  expect_identical(top_count(20, 0.35), 7L)
  expect_identical(top_count(30, 0.35), 11L)
  expect_identical(top_count(60, 0.35), 21L)
  expect_identical(top_count(100, 0.07), 7L)
  expect_identical(top_count(5, 1), 5L)
  expect_identical(top_count(0, 0.35), 0L)
  # However small a top above 0, the best evaluation is kept (?dcf_top_iterations).
  for (top in c(1e-11, 1e-12, .Machine$double.xmin)) expect_identical(top_count(20, top), 1L)
})

test_that("a tie in score at the cut is kept whole", {
  # 30 evaluations keep 11; the 11th best scores 0.5, as do 4 more.
  values <- data.frame(p1 = seq(0.01, 0.99, length.out = 30),
                       score = c(1:10, rep(0.5, 5), rep(0, 15)))
  res <- reduce_bounds_unit(values, seed = 1)
  expect_identical(res$kept$p1, values$p1[1:15][order(-values$score[1:15])])
  expect_identical(res$counts[["kept"]], 15L)
  expect_identical(res$settings$m, 7L)
  flat <- data.frame(p1 = seq(0.01, 0.99, length.out = 30), score = 0.5)
  withr::local_options(dcf.verbose = FALSE)
  expect_identical(nrow(reduce_bounds_unit(flat, seed = 1)$kept), 30L)
  expect_identical(top_rows(numeric(), 0L), integer())
  expect_identical(top_rows(c(3, 1, 2), 2L), c(1L, 3L))
})

test_that("the same evaluations give the same bounds in any order", {
  # Scores of 15 grasps tie often: a tie cut by row order would depend on the order of the
  # runs in the memory.
  withr::local_seed(5)
  n <- 60
  values <- data.frame(p1 = stats::runif(n), p2 = stats::rbeta(n, 4, 2))
  values$score <- round(30 * values$p2) / 30
  shuffled <- values[sample(n), ]
  a <- reduce_bounds_unit(values, seed = 1)
  b <- reduce_bounds_unit(shuffled, seed = 1)
  expect_gt(a$counts[["kept"]], top_count(n, 0.35))  # the cut fell in a tie
  expect_identical(a$new, b$new)
  expect_identical(a$table, b$table)
})

test_that("final re-evaluations and evaluations without score are left out", {
  withr::local_seed(33)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.6, 1),
                                       p2 = stats::runif))
  chosen <- values[which.max(values$score), ]
  finals <- chosen[rep(1, 10), ]
  finals$phase <- "final"
  finals$score <- 2
  failed <- values[1:3, ]
  failed$score <- NA
  res <- reduce_bounds_unit(rbind(values, finals, failed), seed = 1)
  expect_identical(res$counts[c("evaluations", "final", "missing", "analysed", "kept")],
                   c(evaluations = 73L, final = 10L, missing = 3L, analysed = 60L,
                     kept = 21L))
  expect_identical(res$table, reduce_bounds_unit(values, seed = 1)$table)
})

test_that("a seed makes the reduction reproducible without touching the caller's stream", {
  withr::local_seed(34)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.3, 1),
                                       p2 = stats::runif))
  before <- .Random.seed
  a <- reduce_bounds_unit(values, seed = 5)
  expect_identical(.Random.seed, before)
  dvdm_cache_clear()
  expect_identical(reduce_bounds_unit(values, seed = 5), a)
  expect_identical(a$settings$seed, 5L)
  # Without a seed, the one drawn is recorded and replays the result.
  b <- reduce_bounds_unit(values)
  expect_identical(reduce_bounds_unit(values, seed = b$settings$seed), b)
})

test_that("inside a sub-box the algorithm runs relative to that box", {
  withr::local_seed(35)
  box <- list(lower = c(p1 = 0.5, p2 = 0.2), upper = c(p1 = 1, p2 = 0.6))
  rel <- synthetic_evaluations(list(p1 = stratified_uniform,
                                    p2 = function(k) stats::runif(k, 0.6, 1)))
  task <- rel
  task$p1 <- 0.5 + 0.5 * rel$p1
  task$p2 <- 0.2 + 0.4 * rel$p2
  # Evaluations of runs in the whole space fall outside the box: left out.
  wide <- data.frame(p1 = c(0.1, 0.2), p2 = c(0.3, 0.9), score = 3, phase = "infill")
  res <- reduce_bounds_unit(rbind(task, wide), bounds = box, seed = 1)
  ref <- reduce_bounds_unit(rel, seed = 1)
  expect_identical(res$counts[["outside"]], 2L)
  expect_identical(res$table$decision, ref$table$decision)
  expect_identical(res$table$decision, c("keep", "raise_lower"))
  expect_equal(res$table$p_dm, ref$table$p_dm)
  expect_equal(res$new$lower, box$lower + (box$upper - box$lower) * ref$new$lower)
  expect_equal(res$new$upper, box$upper)
  expect_equal(res$table$median,
               unname(box$lower + (box$upper - box$lower) * ref$table$median))
})

test_that("a dcf_bounds can be refined: its new box becomes the old one", {
  withr::local_seed(36)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.6, 1)))
  first <- new_dcf_bounds(reduce_bounds_unit(values, seed = 1), dcf_space(p1 = c(0, 10)), "t")
  inside <- values[values$p1 >= first$new$lower[["p1"]], ]
  second <- reduce_bounds_unit(inside, bounds = first, seed = 1)
  expect_identical(second$old, bounds_to_box(first))
})

test_that("bad evaluations and settings fail with classed errors", {
  ok <- data.frame(p1 = stats::runif(30), score = stats::runif(30))
  expect_error(reduce_bounds_unit(list(p1 = 1)), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok["p1"]), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok["score"]), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(transform(ok, p1 = p1 * 2)), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(transform(ok, p1 = NA)), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(transform(ok, score = "a")), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, top = 0), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, top = 1.2), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, alpha_dm = -1), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, alpha_w = NA), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, probs = c(0.9, 0.1)), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, probs = 0.5), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, nrepl = 0), class = "dcf_error_argument")
  expect_error(reduce_bounds_unit(ok, seed = 1.5), class = "dcf_error_seed")
  expect_error(reduce_bounds_unit(ok, bounds = list(lower = c(p1 = 0.5), upper = c(p1 = 0.4))),
               class = "dcf_error_bounds")
  expect_error(reduce_bounds_unit(ok, bounds = list(lower = c(p2 = 0), upper = c(p2 = 1))),
               class = "dcf_error_bounds")
  expect_error(reduce_bounds_unit(ok, bounds = list(lower = c(p1 = -1), upper = c(p1 = 1))),
               class = "dcf_error_bounds")
})

test_that("dcf_reduce_bounds() checks its arguments before reading the memory", {
  expect_error(dcf_reduce_bounds(character(), memory = NULL), class = "dcf_error_argument")
  expect_error(dcf_reduce_bounds(NA_character_, memory = NULL), class = "dcf_error_argument")
  # A blank name is no task's: refused as the argument, as dcf_runs(task = " ") is.
  expect_error(dcf_reduce_bounds(c("t", " "), memory = NULL), "`task`", class = "dcf_error_argument")
  expect_error(dcf_reduce_bounds("t", memory = NULL, top = 2), class = "dcf_error_argument")
  expect_error(dcf_reduce_bounds("t", memory = NULL, probs = c(0.5, 0.5)),
               class = "dcf_error_argument")
  expect_error(dcf_reduce_bounds("t", memory = NULL, seed = "x"), class = "dcf_error_seed")
})

test_that("a task named twice is analysed once", {
  memory <- local_memory()
  fill_test_memory(memory)
  once <- dcf_reduce_bounds("grasp A", memory, seed = 1, nrepl = 200)
  twice <- dcf_reduce_bounds(c("grasp A", "grasp A"), memory, seed = 1, nrepl = 200)
  expect_identical(twice$counts, once$counts)
  expect_identical(bounds_to_box(twice), bounds_to_box(once))
  expect_identical(memory_bounds_list(memory)$tasks[[2]], memory_bounds_list(memory)$tasks[[1]])
})

test_that("a group whose scope would be too long to store asks for a scope first", {
  memory <- local_memory()
  fill_test_memory(memory)
  many <- c("grasp A", strrep("x", 300), strrep("y", 300))
  expect_error(dcf_reduce_bounds(many, memory, seed = 1, nrepl = 200),
               "Name the group with", class = "dcf_error_argument")
  expect_error(dcf_reduce_bounds("grasp A", memory, scope = strrep("z", 501)),
               "at most 500", class = "dcf_error_argument")
  expect_identical(nrow(memory_bounds_list(memory)), 0L)
})

test_that("dcf_reduce_bounds() analyses the measured scores, keeps the paper's top 35 % by default, and stores the count analysed", {
  memory <- local_memory()
  withr::local_seed(5)
  fill_test_memory(memory)
  # A failed evaluation: its imputed score (what the surrogate used) is the task's best, but
  # it measured nothing, so Algorithm 1 must not count it.
  run <- memory_run_start(memory, test_run_info(object = "A", strategy = "raw"))
  failed <- test_evaluation(1, score = 5000)
  failed$raw <- NA_real_
  failed$error <- "the gripper jammed"
  memory_record_evaluation(memory, run, failed)

  bounds <- dcf_reduce_bounds("grasp A", memory, seed = 1, nrepl = 200)
  it <- dcf_iterations(memory, task = "grasp A")
  measured <- it$raw[it$phase != "final" & !is.na(it$raw)]
  expect_identical(unname(bounds$counts[["analysed"]]), length(measured))  # 36
  # The top 35 % of 36 is 13 (ceiling(12.6)): 42 down to 33, then 32, 32 and 31, tied with
  # the other 31, so 14 are kept. The paper's share is the default (30 % would keep 12).
  expect_identical(unname(bounds$counts[["kept"]]), 14L)
  expect_identical(bounds$settings$top, 0.35)
  # Stored with the count analysed (what later staleness checks compare with), not kept.
  expect_identical(memory_bounds_list(memory, "grasp A")$n_evaluations, length(measured))
})

test_that("uniformity is rejected only below alpha_dm: a p-value equal to it keeps the bounds", {
  # Algorithm 1 reduces a parameter when the DvdM test rejects uniformity, p < alpha.
  withr::local_seed(23)
  values <- synthetic_evaluations(list(p1 = function(k) stats::runif(k, 0.6, 1)))
  first <- reduce_bounds_unit(values, alpha_dm = 1, nrepl = 99, seed = 1)
  p <- first$table$p_dm
  expect_identical(first$table$decision, "raise_lower")
  at <- reduce_bounds_unit(values, alpha_dm = p, nrepl = 99, seed = 1)
  expect_identical(at$table$p_dm, p)
  expect_identical(at$table$decision, "keep")
  expect_identical(reduce_bounds_unit(values, alpha_dm = p + 1e-9, nrepl = 99,
                                      seed = 1)$table$decision, "raise_lower")
})
