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

test_that("a point cloud's columns named x, y, z are taken by name, others by position", {
  cloud <- cbind(x = 1:4, y = 11:14, z = 21:24)
  expect_identical(check_points(cloud[, c("z", "y", "x")]), check_points(cloud))
  upper <- as.data.frame(cloud[, c("y", "z", "x")])
  names(upper) <- c("Y", "Z", "X")
  expect_identical(unname(check_points(upper)), unname(check_points(cloud)))
  other <- cloud
  colnames(other) <- c("a", "b", "c")
  expect_identical(unname(check_points(other)), unname(check_points(cloud)))
  expect_identical(unname(check_points(unname(cloud))), unname(check_points(cloud)))
})

test_that("check_count() says the range a count must be in", {
  port <- 99999
  expect_error(check_count(port, min = 1, max = 65535),
               "`port` must be a whole number in \\[1, 65535\\], not 99999",
               class = "dcf_error_argument")
  expect_error(check_count(port, min = 1e6), "of at least 1e\\+06", class = "dcf_error_argument")
  expect_identical(check_count(65535, min = 1, max = 65535), 65535)
})

test_that("check_seed() says the range a whole-number seed must be in", {
  seed <- 2^31
  expect_error(check_seed(seed), paste("`seed` must be `NULL` or a whole number",
                                       "from -2147483647 to 2147483647, not 2147483648"),
               class = "dcf_error_seed")
  expect_error(check_seed(-2^31), "not -2147483648", class = "dcf_error_seed")
  expect_error(check_seed(1.5), "from -2147483647 to 2147483647, not 1.5", class = "dcf_error_seed")
  expect_identical(check_seed(2147483647), 2147483647)
  expect_identical(check_seed(-2147483647), -2147483647)
})

test_that("range errors name only the bounds there are, and R's integer range for counts", {
  expect_error(check_number(-1, min = 0, finite = TRUE, arg = "cell"),
               "`cell` must be a finite number of at least 0, not -1.", fixed = TRUE,
               class = "dcf_error_argument")
  expect_error(check_number(2, max = 1, arg = "x"), "`x` must be a number of at most 1",
               fixed = TRUE, class = "dcf_error_argument")
  expect_error(check_number(2, min = 0, max = 1, arg = "x"), "`x` must be a number in [0, 1]",
               fixed = TRUE, class = "dcf_error_argument")
  expect_error(check_number(Inf, finite = TRUE, arg = "x"), "`x` must be a finite number, not",
               fixed = TRUE, class = "dcf_error_argument")
  # A share that must keep something: its range is open at 0, and the message says so.
  for (top in c(0, 1.5)) {
    expect_error(check_number(top, min = 0, max = 1, above_min = TRUE, arg = "top"),
                 "`top` must be a number in (0, 1]", fixed = TRUE, class = "dcf_error_argument")
  }
  expect_error(check_number(0, min = 0, above_min = TRUE, arg = "x"),
               "`x` must be a number above 0, not 0.", fixed = TRUE, class = "dcf_error_argument")
  expect_identical(check_number(1e-9, min = 0, max = 1, above_min = TRUE), 1e-9)
  # The refused value as it is, not rounded to one the check allows.
  expect_error(check_number(1 + 1e-12, min = 0, max = 1, arg = "top"), "not 1.000000000001.",
               fixed = TRUE, class = "dcf_error_argument")
  expect_error(check_count(15 + 1e-9, min = 1, arg = "trials"), "not 15.000000001.",
               fixed = TRUE, class = "dcf_error_argument")
  expect_error(check_count(3e9, min = 1, arg = "heap_size"),
               "`heap_size` must be a whole number from 1 to 2147483647 (R's integer range), not 3e+09.",
               fixed = TRUE, class = "dcf_error_argument")
  expect_error(check_count(2.5, min = 1, arg = "heap_size"),
               "`heap_size` must be a whole number of at least 1, not 2.5.", fixed = TRUE,
               class = "dcf_error_argument")
})

test_that("names are strings, none blank or missing", {
  expect_identical(check_strings(c("a", "b")), c("a", "b"))
  for (x in list(NULL, character(0), c("a", NA), c("a", " "), "", 1, factor("a"), list("a"))) {
    expect_error(check_strings(x, arg = "names"), "`names` must be one or more strings, none blank or missing",
                 class = "dcf_error_argument")
  }
})
