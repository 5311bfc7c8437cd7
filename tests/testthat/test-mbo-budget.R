test_that("the default budget is the paper's", {
  b <- dcf_budget()
  expect_equal(unclass(b), list(init = 10L, infill = 20L, final = 10L, transfer = 3L))
  expect_equal(budget_total(b), 40L)
})

test_that("a small design transfers fewer points unless told otherwise", {
  # A 2-parameter task with 3 initial points needs no transfer argument to be valid.
  expect_identical(dcf_budget(init = 3)$transfer, 2L)
  expect_identical(dcf_budget(init = 2)$transfer, 1L)
  expect_identical(dcf_budget(init = 4)$transfer, 3L)
  expect_identical(dcf_budget(init = 3, transfer = 0)$transfer, 0L)
})

test_that("bad budgets give classed errors", {
  expect_error(dcf_budget(init = 1.5), class = "dcf_error_argument")
  expect_error(dcf_budget(infill = -1), class = "dcf_error_argument")
  expect_error(dcf_budget(init = 3, transfer = 3), class = "dcf_error_budget")
  expect_error(check_budget(dcf_budget(init = 9), grasp_space()), class = "dcf_error_budget")
  expect_error(check_budget(list(init = 10), grasp_space()), class = "dcf_error_budget")
  expect_snapshot(check_budget(dcf_budget(init = 5, transfer = 0), grasp_space()), error = TRUE)
})

test_that("a budget past R's integer range is refused before any evaluation", {
  expect_error(dcf_budget(init = 1e12), class = "dcf_error_argument")
  expect_error(dcf_budget(infill = 2^31), class = "dcf_error_argument")
})

test_that("a budget edited after dcf_budget() built it is checked again", {
  budget <- dcf_budget(init = 3, infill = 1, final = 1)
  budget$infill <- -3L
  expect_error(check_budget(budget, NULL), "changed after", class = "dcf_error_argument")
  budget <- dcf_budget(init = 3, infill = 1, final = 1)
  budget$transfer <- 5L
  expect_error(check_budget(budget, NULL), class = "dcf_error_budget")
  expect_no_error(check_budget(dcf_budget(), NULL))
})
