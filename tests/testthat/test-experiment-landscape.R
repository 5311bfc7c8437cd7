test_that("each object has its own known optimum below 100 %", {
  lib <- dcf_library()
  scores <- vapply(lib$name, function(n) objective_optimum_score(landscape_objective(n)), 1)
  expect_true(all(scores > 75 & scores < 100))
  expect_gt(length(unique(round(scores, 3))), 10)
  f <- landscape_objective("hammer_claw")
  opt <- f$optimum
  expect_equal(names(opt), space_names(grasp_space()))
  expect_s3_class(f, "dcf_objective")
  expect_identical(f$id, "landscape:hammer_claw")
  expect_identical(f$trials, 15L)
  best <- objective_optimum_score(f)
  # The optimum is a maximum: moving away in any direction scores less.
  u <- space_to_unit(f$space, opt)
  for (j in seq_along(u)) {
    for (step in c(-0.05, 0.05)) {
      v <- u
      v[j] <- min(max(v[j] + step, 0), 1)
      expect_lt(f$expected(space_to_real(grasp_space(), v)), best + 1e-9)
    }
  }
})

test_that("the landscape is multimodal and anisotropic", {
  land <- landscape_definition(landscape_descriptors("hammer_claw"))
  expect_gt(diff(range(land$widths)), 0.5)
  # A secondary mode: a local maximum away from the main one.
  at_second <- landscape_expected(land, land$second)
  midway <- landscape_expected(land, (land$center + land$second) / 2)
  expect_gt(at_second, midway)
  expect_lt(at_second, landscape_expected(land, land$center))
})

test_that("similar objects have near optima, and the poor pair a far one", {
  lib <- dcf_library()
  targets <- lib[lib$role == "target", ]
  landscape_optimum_unit <- function(object) {
    f <- landscape_objective(object)
    space_to_unit(f$space, f$optimum)
  }
  dist <- vapply(seq_len(nrow(targets)), function(i) {
    a <- landscape_optimum_unit(targets$name[i])
    b <- landscape_optimum_unit(targets$reference[i])
    sqrt(sum((a - b)^2))
  }, 1)
  names(dist) <- targets$paper_name
  expect_true(all(dist > 0))
  expect_equal(names(which.max(dist)), "P1")
  expect_lt(stats::median(dist), 0.2)
  hammers <- targets$label == "hammer"
  expect_true(all(dist[hammers] < dist[["P1"]] / 2))
})

test_that("scores are percentages of 15 grasps, noisy, reproducible under a seed", {
  f <- landscape_objective("mug_tall")
  x <- f$optimum
  a <- withr::with_seed(1, replicate(200, f(x)))
  b <- withr::with_seed(1, replicate(200, f(x)))
  expect_equal(a, b)
  expect_true(all(a >= 0 & a <= 100))
  expect_true(all(abs(a * 15 / 100 * 2 - round(a * 15 / 100 * 2)) < 1e-9))
  expect_gt(stats::sd(a), 3)
  expect_equal(mean(a), objective_optimum_score(f), tolerance = 0.05)
  trials <- attr(f(x), "details")$trials
  expect_length(trials, 15)
  expect_true(all(trials %in% c(0, 0.5, 1)))
  seeded <- landscape_objective("mug_tall", seed = 3)
  expect_equal(seeded(x), landscape_objective("mug_tall", seed = 3)(x))
})

test_that("unknown objects and incomplete descriptors are refused", {
  expect_error(landscape_objective("teapot"), class = "dcf_error_argument")
  expect_error(landscape_objective(c(extent_1 = 1)), class = "dcf_error_argument")
})

test_that("a latent grip offset is one finite number or one per parameter", {
  base <- landscape_objective("hammer_claw", latent = 0)
  shifted <- landscape_objective("hammer_claw", latent = 0.3)
  expect_false(isTRUE(all.equal(shifted$optimum, base$optimum)))
  per_parameter <- landscape_objective("hammer_claw", latent = rep(0.3, 9))
  expect_equal(per_parameter$optimum, shifted$optimum)
  # Named by parameter, in any order; other names are refused.
  shifts <- stats::setNames(seq(-0.4, 0.4, by = 0.1), paste0("p", 1:9))
  expect_equal(landscape_objective("hammer_claw", latent = rev(shifts))$optimum,
               landscape_objective("hammer_claw", latent = unname(shifts))$optimum)
  expect_error(landscape_objective("hammer_claw", latent = stats::setNames(shifts, letters[1:9])),
               "names must be the parameters", class = "dcf_error_argument")
  # Anything else would be recycled, coerced or fail inside the landscape's arithmetic.
  for (latent in list(Inf, NA_real_, TRUE, c(0.1, 0.2), "a", numeric(0), list(0.1),
                      function(x) x)) {
    expect_no_warning(expect_error(landscape_objective("hammer_claw", latent = latent),
                                   "`latent` must be", class = "dcf_error_argument"))
  }
})
