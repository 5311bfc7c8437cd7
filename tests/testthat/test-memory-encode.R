test_that("numbers are written with enough digits to come back identical", {
  set.seed(1)
  x <- c(stats::runif(2000), stats::rnorm(2000) * 1e-300, stats::rnorm(2000) * 1e300,
         0.1, 1 / 3, 2^53, -2.5, 5e-324, .Machine$double.xmax)
  expect_identical(json_parse_numbers(json_numbers(x)), x)
  m <- matrix(stats::runif(300), ncol = 3)
  expect_identical(json_parse_rows(json_rows(m), 3L), m)
  expect_identical(dim(json_parse_rows(character(), 9L)), c(0L, 9L))
  expect_identical(json_parse_rows(json_rows(m[1, , drop = FALSE]), 3L), m[1, , drop = FALSE])
})

test_that("the exact codec round-trips R values with their attributes", {
  bounds <- structure(
    list(lower = c(p1 = 0.1, p2 = 1 / 3), upper = c(p1 = 0.9, p2 = 1), n = 10L,
         tasks = c("a", "x'); DROP TABLE runs; --", "é \"quoted\" \\ \n"), settings = list(),
         tests = data.frame(parameter = c("p1", "p2"), p = c(0.01, NA), reduced = c(TRUE, NA)),
         when = as.POSIXct("2024-05-01 12:00:00.25", tz = "UTC"), level = factor(c("b", "a")),
         m = matrix(1:6, 2, dimnames = list(NULL, c("a", "b", "c"))),
         odd = c(NaN, Inf, -Inf, NA), nothing = NULL, empty = character(),
         flags = c(TRUE, FALSE, NA)),
    class = "dcf_bounds"
  )
  expect_identical(json_unpack(json_pack(bounds)), bounds)
  expect_null(json_unpack(json_pack(NULL)))
  expect_null(json_unpack(NA_character_))
  expect_identical(json_unpack(json_pack(list())), list())
})

test_that("values the codec can't store are refused", {
  expect_error(json_pack(list(f = function(x) x)), class = "dcf_error_memory")
  expect_error(json_pack(new.env()), class = "dcf_error_memory")
})

test_that("the codec writes and reads C's decimal point under a decimal-comma LC_NUMERIC", {
  local_decimal_comma()
  expect_identical(sprintf("%.1f", 0.5), "0,5")
  x <- c(0.5, -1.25, 1 / 3, 1e-300)
  expect_identical(json_numbers(x), "[0.5,-1.25,0.33333333333333331,1e-300]")
  expect_identical(json_parse_numbers("[0.5,-1.25]"), c(0.5, -1.25))
  expect_identical(json_parse_numbers(json_numbers(x)), x)
  m <- matrix(x, 2)
  expect_identical(json_parse_rows(json_rows(m), 2L), m)
  expect_identical(json_unpack(json_pack(list(a = x, b = c(NA, Inf)))), list(a = x, b = c(NA, Inf)))
  # The user's locale is left as it was.
  expect_identical(Sys.getlocale("LC_NUMERIC"), "de_DE.UTF-8")
})

test_memory("a run under a decimal-comma LC_NUMERIC is stored and read as in C", {
  space <- dcf_space(a = c(0, 1), b = c(-5, 5))
  run_in <- function() {
    dcf_optimize(function(x) sum(x) + 0.25, space = space, task = "comma", seed = 1,
                 memory = memory, progress = FALSE, budget = dcf_budget(init = 4, infill = 1, final = 1))
  }
  local({
    local_decimal_comma()
    run <- run_in()
    # Read back in the same locale: the values, not their integer parts.
    it <- dcf_iterations(memory, task = "comma")
    expect_equal(it$score, as.data.frame(run)$score)
    expect_true(any(it$a != round(it$a)))
  })
  expect_identical(Sys.getlocale("LC_NUMERIC"), "C")
  it <- dcf_iterations(memory, task = "comma")
  expect_true(all(it$a >= 0 & it$a <= 1 & it$b >= -5 & it$b <= 5))
  expect_equal(it$score, it$a + it$b + 0.25)
  best <- dcf_best_params(memory, "comma")
  expect_true(best$a > 0 && best$a <= 1 && best$b > -5 && best$b <= 5 && best$a != round(best$a))
})
