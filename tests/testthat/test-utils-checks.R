test_that("a name must be a string with something to show", {
  expect_error(check_string("   "), "not blanks", class = "dcf_error_argument")
  expect_error(check_string(""), "not an empty string", class = "dcf_error_argument")
  expect_error(check_string(c("a", "b")), class = "dcf_error_argument")
  expect_error(check_string(NA_character_), class = "dcf_error_argument")
  expect_invisible(check_string(" grasp A "))
  expect_null(check_string(NULL, allow_null = TRUE))
  # Checked before any evaluation.
  calls <- 0
  f <- dcf_objective(function(x) { calls <<- calls + 1; 1 }, space = dcf_space(a = c(0, 1)))
  expect_error(dcf_optimize(f, task = " \t", budget = dcf_budget(init = 2, infill = 0, final = 0),
                            memory = NULL), class = "dcf_error_argument")
  expect_identical(calls, 0)
})
