test_that("a good value is returned as is, with its details", {
  out <- call_objective(function(x) structure(42, details = list(n = 3)), c(a = 1))
  expect_equal(out$raw, 42)
  expect_true(is.na(out$error))
  expect_equal(out$details, list(n = 3))
  expect_gte(out$duration, 0)
})

test_that("every kind of bad value becomes a recorded error", {
  cases <- list(
    function(x) stop("gripper jammed"),
    function(x) NA_real_,
    function(x) NaN,
    function(x) Inf,
    function(x) "high",
    function(x) c(1, 2),
    function(x) NULL
  )
  msgs <- vapply(cases, function(f) call_objective(f, c(a = 1))$error, character(1))
  expect_false(any(is.na(msgs)))
  expect_match(msgs[1], "gripper jammed")
  expect_match(msgs[2], "NA")
  expect_match(msgs[4], "Inf")
  expect_match(msgs[5], "not a number")
  expect_match(msgs[6], "2 values")
  expect_match(msgs[7], "NULL")
  expect_true(all(vapply(cases, function(f) is.na(call_objective(f, c(a = 1))$raw), logical(1))))
})

test_that("failures are imputed by the worst score so far, or a constant", {
  expect_equal(impute_score(dcf_settings(), c(10, NA, 3)), 3)
  expect_equal(impute_score(dcf_settings(), numeric()), 0)
  expect_equal(impute_score(dcf_settings(impute_empty = -5), c(NA_real_)), -5)
  expect_equal(impute_score(dcf_settings(impute = 1), c(10, 20)), 1)
})

test_that("an objective returning TRUE or FALSE fails: a logical is no score", {
  for (value in list(TRUE, FALSE, c(TRUE, FALSE))) {
    out <- call_objective(function(x) value, c(a = 1))
    expect_true(is.na(out$raw))
    expect_match(out$error, "not a number")
  }
  expect_match(call_objective(function(x) NA, c(a = 1))$error, "NA")
})
