test_that("the statistic is minus scipy's Vasicek entropy in bits", {
  skip_if_no_scipy()
  withr::local_seed(11)
  xs <- list(
    round(stats::runif(11), 6),
    round(stats::runif(21), 6),
    round(stats::rbeta(15, 5, 1), 6),
    round(stats::runif(30, 0.2, 0.4), 6),
    c(0, 0, 0.1, 0.25, 0.4, 0.55, 0.7, 1, 1),
    round(stats::runif(8), 6)
  )
  # scipy needs m < n / 2: the default for odd n, smaller windows for even n.
  ms <- c(5L, 10L, 7L, 6L, 4L, 3L)
  h <- mapply(function(x, m) dvdm_test(x, m = m, nrepl = 10, seed = 1)$statistic, xs, ms)
  expect_equal(unname(h), -scipy_vasicek_bits(xs, ms), tolerance = 1e-10)
  expect_equal(dvdm_test(xs[[1]], nrepl = 10, seed = 1)$parameter[["m"]], 5L)
})

test_that("the statistic follows the padded-sample formula for even n and m = n / 2", {
  # Vasicek's sum written as uniftest writes it: the sorted sample padded
  # with m copies of its minimum and maximum; scipy refuses m = n / 2.
  by_padding <- function(x, m) {
    n <- length(x)
    y <- c(rep(min(x), m), sort(x), rep(max(x), m))
    -sum(log(n / (2 * m) * (y[seq_len(n) + 2 * m] - y[seq_len(n)]), base = 2)) / n
  }
  withr::local_seed(12)
  for (n in c(4, 10, 20)) {
    x <- stats::runif(n)
    res <- dvdm_test(x, nrepl = 10, seed = 1)
    expect_identical(res$parameter[["m"]], as.integer(n / 2))
    expect_equal(unname(res$statistic), by_padding(x, n / 2), tolerance = 1e-12)
  }
})

test_that("dvdm_test() returns a complete htest", {
  x <- c(0.1, 0.5, 0.52, 0.9, 0.3, 0.33, 0.7)
  res <- dvdm_test(x, seed = 3)
  expect_s3_class(res, "htest")
  expect_named(res$statistic, "H")
  expect_identical(res$parameter, c(m = 3L, n = 7L))
  expect_identical(res$data.name, "x")
  expect_match(res$method, "Dudewicz-van der Meulen")
  expect_match(res$alternative, "not uniform")
  expect_identical(res$nrepl, 2000L)
  expect_identical(res$seed, 3L)
  expect_output(print(res), "p-value")
})

test_that("the p-value counts the observed sample among the replicates", {
  withr::local_seed(13)
  res <- dvdm_test(stats::runif(15), nrepl = 500, seed = 4)
  # (1 + #{H0 >= H}) / (nrepl + 1): a whole number of 1 / 501 in (0, 1].
  count <- res$p.value * 501
  expect_equal(count, round(count), tolerance = 1e-9)
  expect_gte(res$p.value, 1 / 501)
  expect_lte(res$p.value, 1)
  # An evenly spread sample has a high entropy: a high p-value.
  even <- dvdm_test((seq_len(15) - 0.5) / 15, nrepl = 500, seed = 4)
  expect_gt(even$p.value, 0.5)
})

test_that("uniform samples are rarely rejected and concentrated ones always", {
  withr::local_seed(14)
  p_uniform <- vapply(1:300, function(i) dvdm_test(stats::runif(11), seed = 5)$p.value,
                      numeric(1))
  # Size 0.15 by construction; 300 samples give a standard error of 0.02.
  expect_gt(mean(p_uniform < 0.15), 0.08)
  expect_lt(mean(p_uniform < 0.15), 0.22)
  for (i in 1:20) {
    expect_lt(dvdm_test(stats::runif(11, 0.6, 0.9), seed = i)$p.value, 0.01)
  }
  # Uniform on [0.1, 0.9] is not uniform on [0, 1]: the test is not scale free.
  expect_lt(dvdm_test(stratified_uniform(21) * 0.8 + 0.1, seed = 5)$p.value, 0.15)
})

test_that("a seed makes the p-value reproducible and leaves the caller's stream alone", {
  withr::local_seed(15)
  x <- stats::runif(21)
  before <- .Random.seed
  a <- dvdm_test(x, seed = 99)
  expect_identical(.Random.seed, before)
  dvdm_cache_clear()
  b <- dvdm_test(x, seed = 99)
  expect_identical(.Random.seed, before)
  expect_identical(a$p.value, b$p.value)
  expect_false(identical(dvdm_null(21, 10, 2000, 98), dvdm_null(21, 10, 2000, 99)))
})

test_that("the p-value does not depend on the session's RNG kind", {
  x <- c(0.05, 0.2, 0.22, 0.4, 0.41, 0.6, 0.7, 0.71, 0.9, 0.95, 0.97)
  default <- dvdm_test(x, seed = 7)$p.value
  withr::local_seed(1, .rng_kind = "L'Ecuyer-CMRG")
  dvdm_cache_clear()
  expect_identical(dvdm_test(x, seed = 7)$p.value, default)
  expect_identical(RNGkind()[[1]], "L'Ecuyer-CMRG")
})

test_that("without a seed one is drawn from the caller's stream and reported", {
  x <- c(0.05, 0.2, 0.22, 0.4, 0.41, 0.6, 0.7, 0.71, 0.9, 0.95, 0.97)
  withr::local_seed(16)
  a <- dvdm_test(x)
  withr::local_seed(16)
  b <- dvdm_test(x)
  expect_identical(a$seed, b$seed)
  expect_identical(a$p.value, b$p.value)
  expect_identical(dvdm_test(x, seed = a$seed)$p.value, a$p.value)
})

test_that("the null distribution is simulated once per n, m, nrepl and seed", {
  dvdm_cache_clear()
  first <- dvdm_null(11, 5, 300, 21)
  expect_length(first, 300)
  expect_true(all(is.finite(first)))
  expect_true(exists("11/5/300/21", envir = dvdm_cache(), inherits = FALSE))
  expect_identical(dvdm_null(11, 5, 300, 21), first)
  expect_false(identical(dvdm_null(11, 4, 300, 21), first))
})

test_that("zero spacings give H = Inf and the smallest p-value, without warning", {
  # m + 1 = 6 values tied at 0: the first window has no width.
  x <- c(rep(0, 6), 0.2, 0.4, 0.6, 0.8, 1)
  expect_no_warning(res <- dvdm_test(x, nrepl = 200, seed = 1))
  expect_identical(unname(res$statistic), Inf)
  expect_identical(res$p.value, 1 / 201)
  # The same at the top end, and all values equal.
  expect_identical(unname(dvdm_test(c(0.1, 0.3, 0.5, rep(1, 4)), seed = 1)$statistic), Inf)
  expect_identical(dvdm_test(rep(0.7, 12), nrepl = 200, seed = 1)$p.value, 1 / 201)
})

test_that("fewer ties, and values exactly at 0 and 1, keep H finite", {
  x <- c(0, 0, 0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 1, 1, 1)
  res <- dvdm_test(x, seed = 1)
  expect_true(is.finite(res$statistic))
  expect_gt(res$p.value, 1 / 2001)
})

test_that("dvdm_test() rejects bad input with classed errors", {
  expect_error(dvdm_test(c(0.1, 0.2)), class = "dcf_error_argument")
  expect_error(dvdm_test(c(0.1, NA, 0.3, 0.4)), class = "dcf_error_argument")
  expect_error(dvdm_test(c(0.1, Inf, 0.3, 0.4)), class = "dcf_error_argument")
  expect_error(dvdm_test(c(-0.1, 0.2, 0.3)), class = "dcf_error_argument")
  expect_error(dvdm_test(c(0.1, 0.2, 1.3)), class = "dcf_error_argument")
  expect_error(dvdm_test(letters), class = "dcf_error_argument")
  expect_error(dvdm_test(runif(11), m = 0), class = "dcf_error_argument")
  expect_error(dvdm_test(runif(11), m = 2.5), class = "dcf_error_argument")
  expect_error(dvdm_test(runif(11), m = 6), class = "dcf_error_argument")
  expect_error(dvdm_test(runif(11), nrepl = 0), class = "dcf_error_argument")
  expect_error(dvdm_test(runif(11), seed = "a"), class = "dcf_error_seed")
  expect_snapshot(dvdm_test(c(0.1, 0.2, 1.3)), error = TRUE)
})

test_that("the null distribution is the same whatever the chunk it is simulated in", {
  # Large tasks simulate the null in chunks, to bound memory: the stream and its order stay.
  dvdm_cache_clear()
  whole <- dvdm_null(37, 18, 500, 11, chunk = Inf)
  dvdm_cache_clear()
  chunked <- dvdm_null(37, 18, 500, 11, chunk = 37 * 7)
  dvdm_cache_clear()
  expect_identical(chunked, whole)
  expect_length(whole, 500)
})
