# The Dudewicz-van der Meulen entropy test of uniformity on [0, 1], written
# from the formula, with a seeded and cached Monte Carlo null distribution.

#' Dudewicz-van der Meulen test of uniformity on \[0, 1\]
#'
#' Tests whether `x` is a sample from the uniform distribution on \[0, 1\]
#' with the entropy statistic of Dudewicz and van der Meulen (1981), built on
#' Vasicek's (1976) spacing estimator of entropy. The uniform law has the
#' largest entropy of all laws on \[0, 1\], so values that are concentrated
#' anywhere have a low estimated entropy and a large statistic. The bounds
#' reduction of [dcf_reduce_bounds()] uses it to find parameters whose best
#' values do not fill their range.
#'
#' @section Statistic:
#' With `x` sorted, \eqn{x_{(1)} \le \dots \le x_{(n)}}, and window `m`,
#' Vasicek's estimator is
#' \deqn{V = \frac{1}{n} \sum_{i=1}^{n} \log\left[\frac{n}{2m}
#'   \left(x_{(i+m)} - x_{(i-m)}\right)\right],}
#' with \eqn{x_{(j)} = x_{(1)}} for \eqn{j < 1} and \eqn{x_{(j)} = x_{(n)}}
#' for \eqn{j > n}. The reported statistic is \eqn{H = -V / \log 2}, the
#' negated entropy in bits, as in the `uniftest` package. For \eqn{m < n/2}
#' \eqn{H} is `-scipy.stats.differential_entropy(x, window_length = m, method =
#' "vasicek", base = 2)` (scipy refuses larger windows, such as the default
#' \eqn{m = n/2} for an even `n`). It is not scale invariant: a sample uniform on
#' \[0.1, 0.9\] has a larger \eqn{H} than one uniform on \[0, 1\] and is
#' rejected, which is what the bounds reduction needs.
#'
#' @section Window:
#' `m` defaults to `n %/% 2`: the `uniftest` default `n / 2` for even `n`,
#' rounded down for odd `n`, where `n / 2` is not a valid window. At level
#' 0.15 its size stayed within simulation error of 0.15 for `n` from 8 to 21,
#' and it was as powerful as any smaller window against the alternatives
#' bounds reduction meets (values crowded into part of the range): power
#' 0.96 against U(0.3, 1) and 0.64 against Beta(2, 2) at `n = 11`, 1 and 0.88
#' at `n = 21` (`bench/meta-dvdm-power.R`, 1000 samples each).
#'
#' @section P-value:
#' `nrepl` samples of `n` values uniform on \[0, 1\] give the null
#' distribution of \eqn{H}; the p-value is \eqn{(1 + \#\{H_0 \ge H\}) /
#' (\mathrm{nrepl} + 1)}, the usual Monte Carlo p-value that counts the
#' observed sample as one of the replicates. It is never 0, gives a test of
#' exactly the nominal size, and differs from `uniftest`'s
#' \eqn{\#\{H_0 > H\} / \mathrm{nrepl}} by less than `1 / nrepl`. Its
#' Monte Carlo standard error is about \eqn{\sqrt{p (1 - p) / \mathrm{nrepl}}},
#' 0.008 at p = 0.15 with the default `nrepl`.
#'
#' The replicates are drawn with `seed` (Mersenne-Twister, whatever the
#' session's RNG kind) inside [withr::with_seed()], so the caller's random
#' stream is left as it was. With `seed = NULL` one seed is drawn from the
#' caller's stream (so [set.seed()] makes the result reproducible) and
#' reported in the result. The null distribution of a given `n`, `m`, `nrepl`
#' and `seed` is computed once per session and reused.
#'
#' @section Ties and edge cases:
#' Values exactly at 0 or 1 are valid. Tied values shorten the spacings and
#' raise \eqn{H}; when `m + 1` values at either end of the sample, or
#' `2 m + 1` values anywhere, are equal, a spacing is zero, \eqn{H = \infty}
#' and the p-value is its smallest value, `1 / (nrepl + 1)`: so many equal
#' values are not a sample of a continuous uniform law. All values equal is
#' the extreme case. No warning is given.
#'
#' @param x Numeric vector of at least 3 finite values in \[0, 1\].
#' @param m Window, a whole number from 1 to `length(x) %/% 2`; `NULL` for
#'   `length(x) %/% 2`.
#' @param nrepl Number of Monte Carlo replicates for the p-value.
#' @param seed Seed of the Monte Carlo replicates, or `NULL` to draw one.
#' @returns An object of class `htest`: `statistic` (`H`), `parameter` (`m`
#'   and `n`), `p.value`, `method`, `data.name`, `alternative`, and `nrepl`
#'   and `seed`, the seed used.
#' @references
#' Dudewicz, E. J. and van der Meulen, E. C. (1981). Entropy-based tests of
#' uniformity. *Journal of the American Statistical Association*, 76(376),
#' 967-974.
#'
#' Vasicek, O. (1976). A test for normality based on sample entropy.
#' *Journal of the Royal Statistical Society B*, 38(1), 54-59.
#' @family bounds reduction
#' @export
#' @examples
#' dvdm_test(runif(20), seed = 1)
#' dvdm_test(runif(20, 0.6, 1), seed = 1)
dvdm_test <- function(x, m = NULL, nrepl = 2000, seed = NULL) {
  data_name <- deparse1(substitute(x))
  check_unit_sample(x)
  n <- length(x)
  m <- check_window(m, n)
  check_count(nrepl, min = 1)
  check_seed(seed)
  if (is.null(seed)) seed <- draw_seed()

  h <- dvdm_statistic(matrix(sort(x)), m)
  null <- dvdm_null(n, m, nrepl, seed)
  structure(
    list(
      statistic = c(H = h),
      parameter = c(m = m, n = n),
      p.value = (1 + sum(null >= h)) / (nrepl + 1),
      method = "Dudewicz-van der Meulen entropy test of uniformity on [0, 1]",
      data.name = data_name,
      alternative = "the values are not uniform on [0, 1]",
      nrepl = as.integer(nrepl),
      seed = as.integer(seed)
    ),
    class = "htest"
  )
}

# H for each column of `x`, whose columns are sorted samples of one size.
dvdm_statistic <- function(x, m) {
  n <- nrow(x)
  i <- seq_len(n)
  spacing <- x[pmin(i + m, n), , drop = FALSE] - x[pmax(i - m, 1L), , drop = FALSE]
  -colMeans(log2(n / (2 * m) * spacing))
}

# Null distribution of H: the replicates in matrices of `chunk` doubles at most, each column
# sorted by a single radix order on (column, value), so one call costs milliseconds and
# Algorithm 1 can afford it for every parameter, and a task with 10^6 evaluations needs
# megabytes, not n x nrepl doubles at once. The uniforms come from one stream in one order
# whatever the chunk, so the null is the same. Cached per session: the parameters of one
# bounds reduction share n, m, nrepl and seed.
dvdm_null <- function(n, m, nrepl, seed, chunk = 2e6) {
  key <- paste(n, m, nrepl, seed, sep = "/")
  cache <- dvdm_cache()
  if (!is.null(cache[[key]])) return(cache[[key]])
  columns <- as.integer(max(1, min(nrepl, chunk %/% n)))
  null <- withr::with_seed(
    seed,
    {
      null <- numeric(nrepl)
      for (first in seq(1L, nrepl, by = columns)) {
        k <- min(columns, nrepl - first + 1L)
        u <- stats::runif(n * k)
        u <- matrix(u[order(rep(seq_len(k), each = n), u, method = "radix")], nrow = n)
        null[first - 1L + seq_len(k)] <- dvdm_statistic(u, m)
      }
      null
    },
    .rng_kind = "Mersenne-Twister",
    .rng_normal_kind = "Inversion",
    .rng_sample_kind = "Rejection"
  )
  # A small bound on the cache: each entry is nrepl doubles.
  if (length(cache) >= 64L) rm(list = ls(cache), envir = cache)
  assign(key, null, envir = cache)
  null
}

dvdm_cache <- function() {
  if (is.null(the$dvdm_null)) the$dvdm_null <- new.env(parent = emptyenv())
  the$dvdm_null
}

dvdm_cache_clear <- function() {
  the$dvdm_null <- NULL
  invisible()
}

check_unit_sample <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  if (!is.numeric(x) || anyNA(x) || any(!is.finite(x))) {
    dcf_abort("{.arg {arg}} must be a numeric vector without missing or infinite values.",
              class = "argument", call = call)
  }
  if (length(x) < 3L) {
    dcf_abort(c("{.arg {arg}} must have at least 3 values.",
                x = "It has {length(x)}."),
              class = "argument", call = call)
  }
  if (any(x < 0 | x > 1)) {
    dcf_abort(c("{.arg {arg}} must lie in [0, 1].",
                x = "Its range is [{signif(min(x), 3)}, {signif(max(x), 3)}]."),
              class = "argument", call = call)
  }
  invisible(x)
}

check_window <- function(m, n, arg = rlang::caller_arg(m), call = rlang::caller_env()) {
  if (is.null(m)) return(n %/% 2L)
  ok <- is.numeric(m) && length(m) == 1L && !is.na(m) && m == round(m) &&
    m >= 1 && m <= n %/% 2L
  if (!ok) {
    dcf_abort("{.arg {arg}} must be a whole number from 1 to {n %/% 2} for {n} values.",
              class = "argument", call = call)
  }
  as.integer(m)
}
