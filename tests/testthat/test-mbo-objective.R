test_that("an objective is a validated function with its space and what is known", {
  space <- dcf_space(a = c(0, 1), b = c(-1, 1))
  f <- dcf_objective(function(x) sum(x), space, trials = 5, id = "sum", object = "cube",
                     optimum = c(b = 1, a = 1), expected = function(x) sum(x))
  expect_s3_class(f, "dcf_objective")
  expect_identical(f(c(a = 0.5, b = 0.25)), 0.75)
  expect_identical(f$space, space)
  expect_identical(f$trials, 5L)
  expect_identical(f$optimum, c(a = 1, b = 1))
  expect_identical(objective_optimum_score(f), 2)
  expect_identical(dcf_objective(f, space)$id, NULL)
  expect_error(f$nothing, "Its fields: .*space", class = "dcf_error_objective")
  expect_error(dcf_objective("sum", space), class = "dcf_error_objective")
  expect_error(dcf_objective(sum, list(a = c(0, 1))), class = "dcf_error_space")
  expect_error(dcf_objective(sum, space, trials = 0), class = "dcf_error_argument")
  # Unknown trials are a missing number; NaN, a missing string or a function are no count.
  for (trials in list(NA, NA_integer_, NA_real_)) {
    expect_true(is.na(dcf_objective(sum, space, trials = trials)$trials))
  }
  for (trials in list(NaN, NA_character_, function(x) x, c(NA, NA))) {
    expect_no_warning(expect_error(dcf_objective(sum, space, trials = trials), "`trials`",
                                   class = "dcf_error_argument"))
  }
  expect_error(dcf_objective(sum, space, optimum = c(a = 2, b = 0)), "`optimum` must be",
               class = "dcf_error_objective")
  expect_error(dcf_objective(sum, space, optimum = c(a = 0)), class = "dcf_error_objective")
  expect_error(dcf_objective(sum, space, expected = 3), class = "dcf_error_objective")
})

test_that("an objective prints on stdout", {
  f <- toy_objective()
  out <- utils::capture.output(print(f), type = "output")
  expect_match(out[[1]], "<dcf_objective> toy", fixed = TRUE)
  expect_snapshot(print(f))
})

test_that("a bare function gets the grasp space; a given space must match the objective", {
  f <- as_objective(function(x) 1)
  expect_identical(f$space, grasp_space())
  expect_true(is.na(f$trials))
  expect_error(as_objective(toy_objective(), dcf_space(a = c(0, 1))), class = "dcf_error_space")
  # A space may narrow the objective's bounds, not widen them: outside them it is undefined.
  f <- dcf_objective(function(x) 1, dcf_space(a = c(0, 1), b = c(0, 1)))
  expect_identical(as_objective(f, dcf_space(a = c(0.2, 0.5), b = c(0, 1)))$space, f$space)
  expect_error(as_objective(f, dcf_space(a = c(-10, 1), b = c(0, 1))),
               "a: \\[-10, 1\\], beyond the objective's \\[0, 1\\]", class = "dcf_error_space")
  evaluated <- 0
  g <- dcf_objective(function(x) { evaluated <<- evaluated + 1; 1 }, f$space)
  expect_error(dcf_optimize(g, space = dcf_space(a = c(0, 1), b = c(0, 2)), memory = NULL),
               class = "dcf_error_space")
  expect_identical(evaluated, 0)
  expect_error(as_objective(42), class = "dcf_error_objective")
})

test_that("the toy objective's expected score peaks at its optimum", {
  f <- toy_objective()
  best <- objective_optimum_score(f)
  expect_equal(best, 100 * (0.9 + 0.1 / 6))
  expect_lt(f$expected(space_to_real(f$space, stats::setNames(rep(0.1, 9), paste0("p", 1:9)))),
            best)
})

test_that("an inline objective is named by its whole code, so two never share a task", {
  short <- quote(function(x) sum(x))
  expect_identical(expression_label(short), "function(x) sum(x)")
  expect_identical(expression_label(quote(my_cell)), "my_cell")
  one <- quote(function(x) {
    stop("unplugged")
  })
  other <- quote(function(x) {
    100 * exp(-sum((x - 0.8)^2))
  })
  expect_identical(expression_label(one), "function(x) { stop(\"unplugged\") }")
  long <- quote(function(x) {
    100 * exp(-sum((x - 0.8)^2)) + 0.5 * sin(10 * x[[1]]) - 0.25 * cos(5 * x[[2]])
  })
  label <- expression_label(long)
  expect_lte(nchar(label), 60L)
  expect_match(label, "^function\\(x\\) \\{ 100 \\* exp.*\\.\\.\\. \\[[0-9a-f]{8}\\]$")
  expect_false(identical(expression_label(one), expression_label(other)))
  # Through dcf_optimize(): the default task and objective id.
  memory <- local_memory()
  budget <- dcf_budget(init = 3, infill = 0, final = 0, transfer = 0)
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  dcf_optimize(function(x) {
    sum(x)
  }, space = space, budget = budget, seed = 1, memory = memory)
  dcf_optimize(function(x) {
    -sum(x)
  }, space = space, budget = budget, seed = 1, memory = memory)
  runs <- dcf_runs(memory)
  expect_identical(runs$task, c("function(x) { sum(x) }", "function(x) { -sum(x) }"))
  expect_identical(runs$objective, runs$task)
})

test_that("a function that can't take the point is refused before any evaluation", {
  space <- dcf_space(speed = c(0, 1), force = c(0, 1))
  calls <- 0
  per_parameter <- function(speed, force) {
    calls <<- calls + 1
    speed + force
  }
  expect_error(dcf_optimize(per_parameter, space = space, memory = NULL, seed = 1,
                            budget = dcf_budget(init = 3, infill = 1, final = 1)),
               "`objective` must take the point as one argument", class = "dcf_error_objective")
  expect_error(dcf_objective(function() 42, space), "takes no argument",
               class = "dcf_error_objective")
  expect_error(dcf_objective(function(x, y) 1, space), "needs `y`", class = "dcf_error_objective")
  expect_identical(calls, 0)
  # The point alone, or with arguments dcf names or that have defaults, or a primitive.
  for (ok in list(function(x) 1, function(...) 1, function(x, stream) 1,
                  function(x, seed = NULL) 1, sum)) {
    expect_no_error(dcf_objective(ok, space))
  }
})

test_that("a point that is not of the space says what is wrong with it", {
  space <- dcf_space(a = c(0, 1), b = c(-5, 5))
  problem <- function(x) {
    e <- tryCatch(check_objective_point(x, space, arg = "executed"), error = identity)
    expect_s3_class(e, "dcf_error_objective")
    cli::ansi_strip(conditionMessage(e))
  }
  expect_match(problem(c(a = 2, b = 0.5)), "a = 2 is outside \\[0, 1\\]\\.")
  expect_match(problem(c(b = 9, a = -1)), "a = -1 is outside \\[0, 1\\]; b = 9 is outside \\[-5, 5\\]")
  expect_match(problem(c(a = 0.2)), "Missing b")
  expect_match(problem(c(a = 0.1, b = 1, c = 3)), "Not parameters of the space: c")
  expect_match(problem(c(a = 1, a = 2, b = 1)), "a given twice")
  expect_match(problem(c(a = NA, b = 1)), "Not finite: a")
  expect_match(problem(c(0.1, 0.2)), "without names")
  expect_match(problem("a"), "It is a string")
  # Within the bounds' tolerance, and in any order, is a point of the space.
  expect_identical(check_objective_point(c(b = 5 + 1e-12, a = 0.5), space), c(a = 0.5, b = 5 + 1e-12))
})
