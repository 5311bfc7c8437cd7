test_that("rank_by_distance() orders candidates by Euclidean distance", {
  features <- rbind(a = c(0, 0), b = c(3, 4), c = c(1, 0), d = c(0, 2))
  labels <- c("x", "y", "y", NA)
  out <- rank_by_distance(c(0, 0), features, labels, k = 3)
  expect_equal(out$name, c("a", "c", "d"))
  expect_equal(out$distance, c(0, 1, 2))
  expect_equal(out$label, c("x", "y", NA))
  expect_named(out, c("name", "distance", "label"))
})

test_that("rank_by_distance() by label puts the same label first", {
  features <- rbind(a = c(0, 0), b = c(3, 4), c = c(1, 0), d = c(0, 2))
  labels <- c("x", "y", "y", NA)
  out <- rank_by_distance(c(0, 0), features, labels, by = "label", k = 4, query_label = "y")
  expect_equal(out$name, c("c", "b", "a", "d"))
  expect_equal(out$distance, c(1, 5, 0, 2))
  # Without a query label, "label" is the same as "shape".
  none <- rank_by_distance(c(0, 0), features, labels, by = "label", k = 4)
  expect_equal(none$name, c("a", "c", "d", "b"))
})

test_that("rank_by_distance() returns at most k rows, ties broken by name", {
  features <- rbind(b = c(1, 0), a = c(0, 1), c = c(5, 5))
  out <- rank_by_distance(c(0, 0), features, c("l", "l", "l"), k = 2)
  expect_equal(out$name, c("a", "b"))
  expect_equal(nrow(rank_by_distance(c(0, 0), features, rep(NA, 3), k = 10)), 3)
  empty <- rank_by_distance(c(0, 0), features[0, , drop = FALSE], character(), k = 2)
  expect_equal(nrow(empty), 0)
  expect_named(empty, c("name", "distance", "label"))
})

test_that("rank_by_distance() refuses a query of another dimension, or an unknown ranking", {
  expect_error(rank_by_distance(1:3, rbind(a = 1:2), "l"), class = "dcf_error_argument")
  expect_error(rank_by_distance(1:2, rbind(a = 1:2), "l", by = "colour"),
               class = "dcf_error_argument")
})

test_that("ties are ranked by name in byte order, whatever the session's collation", {
  features <- matrix(0, 3, 3, dimnames = list(c("sphere_twin", "sphere1", "Sphere"), NULL))
  ranked <- function(collate) {
    withr::local_locale(c(LC_COLLATE = collate))
    rank_by_distance(c(0, 0, 0), features, rep(NA, 3), k = 3)$name
  }
  # (With ICU, C.UTF-8 collates "sphere_twin" before "sphere1" and "Sphere" after both.)
  expect_identical(ranked("C"), c("Sphere", "sphere1", "sphere_twin"))
  expect_identical(ranked("C.UTF-8"), ranked("C"))
  scope <- function(collate) {
    withr::with_locale(c(LC_COLLATE = collate), bounds_scope(c("b", "B", "a")))
  }
  expect_identical(scope("C.UTF-8"), "B + a + b")
  expect_identical(scope("C"), "B + a + b")
})

test_that("rank_by_distance() ranks candidates without a shape by their label only", {
  features <- rbind(a = c(0, 0), b = c(NA, NA), c = c(1, 0), d = c(NA, NA), e = c(0, 3))
  labels <- c("x", "y", "y", "y", NA)
  # By shape, a candidate with no distance can't be placed.
  expect_equal(rank_by_distance(c(0, 0), features, labels, k = Inf)$name, c("a", "c", "e"))
  # By label: the query's label first, shapes by distance, then the shapeless by name.
  out <- rank_by_distance(c(0, 0), features, labels, by = "label", k = Inf, query_label = "y")
  expect_equal(out$name, c("c", "b", "d", "a", "e"))
  expect_equal(out$distance, c(1, NA, NA, 0, 3))
  # A query without a shape has no distance to anything: its label's objects, by name.
  none <- rank_by_distance(NULL, features, labels, by = "label", k = Inf, query_label = "y")
  expect_equal(none$name, c("b", "c", "d"))
  expect_true(all(is.na(none$distance)))
  expect_equal(nrow(rank_by_distance(NULL, features, labels, k = Inf)), 0)
})
