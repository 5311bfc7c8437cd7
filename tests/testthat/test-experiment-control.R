# The negative-transfer control: dcf_experiment(references = "mismatched"),
# its seeds, and its own block in dcf_compare().

test_that("every target learns from a reference of another family, fixed by the seed", {
  lib <- dcf_library()
  targets <- lib$name[lib$role == "target"]
  pairs <- mismatched_pairs(targets, seed = 20190521)
  family <- stats::setNames(lib$family, lib$name)
  right <- stats::setNames(lib$reference, lib$name)
  expect_equal(pairs$target, targets)
  expect_true(all(pairs$reference %in% lib$name[lib$role == "reference"]))
  expect_true(all(family[pairs$reference] != family[pairs$target]))
  expect_true(all(family[pairs$reference] != family[right[pairs$target]]))
  expect_equal(pairs$right_reference, unname(right[targets]))
  expect_identical(mismatched_pairs(targets, seed = 20190521), pairs)
  # A target's wrong reference does not depend on the other targets asked for.
  expect_equal(mismatched_pairs(rev(targets[3:5]), seed = 20190521)$reference,
               rev(pairs$reference[3:5]))
  expect_false(identical(mismatched_pairs(targets, seed = 1)$reference, pairs$reference))
  expect_error(mismatched_pairs("hammer_claw", 1), class = "dcf_error_reference")
  # Whatever the seed: never the target's family, nor its right reference's (the poor pair's
  # right reference is of another family than the target, which one seed may not draw).
  for (seed in 1:60) {
    drawn <- mismatched_pairs(targets, seed = seed)$reference
    expect_true(all(family[drawn] != family[targets] & family[drawn] != family[right[targets]]))
  }
})

test_that("unit seeds depend neither on the pairing nor on the other conditions", {
  lib <- dcf_library()
  targets <- lib[lib$role == "target", ]
  right <- experiment_pairs(targets$name, stats::setNames(targets$reference, targets$name),
                            NULL, 7)
  wrong <- experiment_pairs(targets$name, "mismatched", NULL, 7)
  key <- function(u) paste(u$stage, u$target, u$condition, u$rep)
  full <- experiment_units(right, paper_strategies, 3, 2, "x", 7)
  # The paper's layout: references, then target x paper strategy x run.
  expect_equal(full$seed, stream_seeds(7, nrow(full)))
  control <- experiment_units(wrong, c("tl", "ml+tl"), 3, 2, "x", 7)
  expect_equal(control$seed, full$seed[match(key(control), key(full))])
  expect_equal(unique(control$reference[control$stage == "target"]),
               unique(wrong$reference))
  expect_true(all(control$pairing[control$stage == "target"] == "mismatched"))
  guarded <- experiment_units(right, c("raw", "auto"), 3, 2, "x", 7)
  raw <- guarded[guarded$condition == "raw" & guarded$stage == "target", ]
  expect_equal(raw$seed, full$seed[match(key(raw), key(full))])
  auto <- guarded$seed[guarded$condition == "auto"]
  expect_length(auto, 3 * nrow(targets))
  expect_false(any(auto %in% full$seed))
})

test_that("a mismatched control reuses raw runs and keeps its transfer runs apart", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  control <- function(references, conditions) {
    dcf_experiment(targets = "hammer_slim", references = references, conditions = conditions,
                   runs = 1, reference_runs = 2, memory = memory, seed = 3, name = "ctl",
                   budget = dcf_budget(init = 10, infill = 1, final = 1))
  }
  right <- control(c(hammer_slim = "hammer_claw"), c("raw", "tl"))
  wrong <- control("mismatched", c("raw", "tl"))
  runs <- dcf_runs(memory)
  wrong_ref <- mismatched_pairs("hammer_slim", 3)$reference
  # Reference runs of both references; one raw run, shared; two tl runs, same seed.
  expect_equal(sum(runs$task == "ctl:hammer_slim" & runs$strategy == "raw"), 1L)
  tl <- runs[runs$strategy == "tl", ]
  expect_equal(sort(tl$reference), sort(c("ctl:hammer_claw", paste0("ctl:", wrong_ref))))
  expect_equal(length(unique(tl$seed)), 1L)
  expect_equal(wrong$runs$run_id[wrong$runs$condition == "raw" & wrong$runs$stage == "target"],
               right$runs$run_id[right$runs$condition == "raw" & right$runs$stage == "target"])
  # Running it again finds every run.
  again <- control("mismatched", c("raw", "tl"))
  expect_equal(again$runs$run_id, wrong$runs$run_id)
  expect_equal(nrow(dcf_runs(memory)), nrow(runs))
  both <- c(right, wrong)
  expect_equal(sum(both$runs$stage == "target"), 3L)
  cmp <- dcf_compare(both)
  expect_equal(cmp$table$condition, c("raw", "tl"))
  expect_equal(cmp$table$reference[2], "hammer_claw")
  expect_equal(cmp$control$table$reference[2], wrong_ref)
  expect_equal(cmp$control$table$mean[1], cmp$table$mean[1])
  expect_error(c(right, list(name = "ctl")), class = "dcf_error_argument")
  other <- right
  other$seed <- 4
  expect_error(c(right, other), class = "dcf_error_argument")
})

test_that("the control has its own block in dcf_compare(): does transfer hurt?", {
  objs <- paste0("o", 1:6)
  row <- function(obj, cond, pairing, v) {
    data.frame(stage = "target", target = obj, reference = paste0(obj, "_", pairing),
               condition = cond, rep = 1:3, pairing = pairing, final_mean = v, regret = 100 - v,
               status = "finished")
  }
  runs <- do.call(rbind, lapply(seq_along(objs), function(i) rbind(
    row(objs[i], "raw", "right", 60 + i + c(-1, 0, 1)),
    row(objs[i], "ml+tl", "right", 70 + i + c(-1, 0, 1)),
    row(objs[i], "ml+tl", "mismatched", 50 + i + c(-1, 0, 1)),
    row(objs[i], "auto", "mismatched", 60 + i + c(-2, 0, 1))
  )))
  ex <- structure(list(name = "k", conditions = c("raw", "ml+tl", "auto"),
                       runs_per_condition = 3, runs = runs, convergence = data.frame()),
                  class = "dcf_experiment")
  cmp <- dcf_compare(ex)
  expect_equal(cmp$overall$condition, c("raw", "ml+tl"))
  expect_equal(cmp$overall$mean, c(63.5, 73.5))
  ctl <- cmp$control
  expect_equal(ctl$overall$condition, c("raw", "ml+tl", "auto"))
  expect_equal(ctl$overall$mean, c(63.5, 53.5, 63.5 - 1 / 3))
  # Raw's runs are shared and learn from no reference: its rows name none in either block.
  expect_equal(ctl$table$reference[ctl$table$object == "o1"],
               c(NA, "o1_mismatched", "o1_mismatched"))
  expect_equal(cmp$table$reference[cmp$table$object == "o1"], c(NA, "o1_right"))
  hurt <- ctl$tests[ctl$tests$statistic == "mean", ]
  expect_equal(hurt$comparison, c("ML+TL < RAW", "AUTO < RAW"))
  expect_equal(hurt$p_value[1],
               suppressWarnings(stats::wilcox.test(51:56, 61:66, paired = TRUE,
                                                   alternative = "less"))$p.value)
  printed <- utils::capture.output(print(cmp))
  expect_true(any(grepl("Negative-transfer control", printed)))
  # wins counts where the strategy scored above Raw, which "ML+TL < RAW" could hide.
  expect_equal(hurt$wins, c(0L, 0L))
  expect_true(any(grepl("wins: the objects on which the first condition named scored above",
                        printed, fixed = TRUE)))
  expect_true(any(grepl("o1_ML\\+TL_o1_mismatched", printed)))
  p <- plot(cmp, type = "control")
  expect_s3_class(p, "ggplot")
  expect_error(plot(dcf_compare(structure(list(name = "k", conditions = "raw",
                                                runs = runs[runs$condition == "raw", ],
                                                convergence = data.frame()),
                                           class = "dcf_experiment")), type = "control"),
               class = "dcf_error_argument")
})

test_that("the control plot needs Raw runs, and says so before drawing", {
  # negative_transfer holds no Raw run: it is read with paper_protocol's.
  cmp <- dcf_compare(negative_transfer)
  expect_error(plot(cmp, type = "control"), "needs Raw runs", class = "dcf_error_argument")
  expect_snapshot(plot(cmp, type = "control"), error = TRUE)
  p <- plot(dcf_compare(c(paper_protocol, negative_transfer)), type = "control")
  expect_no_warning(ggplot2::ggplot_build(p))
})

test_that("the convergence plot draws the right references, and the control apart", {
  grid <- expand.grid(iteration = 1:3, rep = 1:2, target = c("o1", "o2"),
                      stringsAsFactors = FALSE)
  curve <- function(condition, pairing, level) {
    cbind(grid, condition = condition, pairing = pairing, best = level + grid$iteration)
  }
  runs <- do.call(rbind, lapply(c("o1", "o2"), function(obj) {
    data.frame(stage = "target", target = obj, reference = paste0(obj, "_ref"),
               condition = c("raw", "tl", "tl"), rep = 1,
               pairing = c("right", "right", "mismatched"),
               final_mean = c(53, 63, 43), regret = NA, status = "finished")
  }))
  ex <- structure(list(name = "k", conditions = c("raw", "tl"), runs_per_condition = 2,
                       runs = runs, convergence = rbind(curve("raw", "right", 50),
                                                        curve("tl", "right", 60),
                                                        curve("tl", "mismatched", 40))),
                  class = "dcf_experiment")
  p <- plot(dcf_compare(ex), type = "convergence")
  d <- p$data
  end <- function(cond, facet) d$best[d$condition == cond & d$iteration == 3 & d$pairing == facet]
  expect_equal(end("TL", "Right references"), 63)
  expect_equal(end("TL", "Mismatched references (control)"), 43)
  # Raw needs no reference: it is the baseline of both.
  expect_equal(end("Raw", "Right references"), 53)
  expect_equal(end("Raw", "Mismatched references (control)"), 53)
  expect_no_warning(ggplot2::ggplot_build(p))
  # Without a control, one panel as before.
  ex$convergence <- ex$convergence[ex$convergence$pairing == "right", ]
  ex$runs <- ex$runs[ex$runs$pairing == "right", ]
  p <- plot(dcf_compare(ex), type = "convergence")
  expect_equal(nlevels(droplevels(p$data$pairing)), 1L)
  expect_s3_class(p$facet, "FacetNull")
})

test_that("replicates outside the protocol fail before any run", {
  memory <- local_memory()
  expect_error(dcf_experiment("hammer_slim", c(hammer_slim = "hammer_claw"), runs = 2, reps = 3,
                              memory = memory),
               class = "dcf_error_argument")
  expect_error(dcf_experiment("hammer_slim", c(hammer_slim = "hammer_claw"), runs = 2,
                              reps = 1.5, memory = memory),
               class = "dcf_error_argument")
  expect_error(dcf_experiment("flange", "mismatched", memory = memory),
               class = "dcf_error_reference")
  expect_equal(nrow(dcf_runs(memory)), 0L)
})
