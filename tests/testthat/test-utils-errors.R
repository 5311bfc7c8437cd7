test_that("condition classes form a hierarchy with dcf_error at its root", {
  expect_identical(dcf_condition_class("memory_connect"),
                   c("dcf_error_memory_connect", "dcf_error_memory", "dcf_error"))
  expect_identical(dcf_condition_class("memory_url"),
                   c("dcf_error_memory_url", "dcf_error_argument", "dcf_error"))
  expect_identical(dcf_condition_class("bounds_degenerate", kind = "dcf_warning"),
                   c("dcf_warning_bounds_degenerate", "dcf_warning"))
  # Every class reaches its root, and no argument error is also a runtime failure.
  for (cl in dcf_condition_table$class) {
    chain <- dcf_condition_class("", kind = cl)
    expect_true(utils::tail(chain, 1) %in% c("dcf_error", "dcf_warning"))
    if ("dcf_error_argument" %in% chain) expect_false("dcf_error_memory" %in% chain)
  }
  expect_error(dcf_condition_class("no_such_class"), "unknown dcf condition class")
})

test_that("a handler of dcf_error_memory catches a connect error but not a typo", {
  not_a_db <- withr::local_tempfile(fileext = ".txt")
  writeLines("not a database", not_a_db)
  caught <- tryCatch(dcf_memory(paste0("sqlite://", not_a_db)),
                     dcf_error_memory = function(e) class(e))
  expect_identical(caught[1:4], c("dcf_error_memory_foreign", "dcf_error_memory_connect",
                                  "dcf_error_memory", "dcf_error"))
  typo <- tryCatch(
    tryCatch(dcf_optimize(toy_objective(), memory = "x"), dcf_error_memory = function(e) "swallowed"),
    dcf_error_argument = function(e) "argument error"
  )
  expect_identical(typo, "argument error")
})

test_that("choices checked like rlang::arg_match() raise dcf argument errors", {
  f <- function(type = c("alpha", "beta")) arg_match_dcf(type)
  expect_identical(f(), "alpha")
  expect_identical(f("beta"), "beta")
  expect_error(f("gamma"), class = "dcf_error_argument")
  expect_error(f(1), class = "dcf_error_argument")
  # Two of the choices are a character vector all the same: the error says one is expected.
  expect_error(f(c("beta", "alpha", "beta")), "takes one value, not 3",
               class = "dcf_error_argument")
  expect_error(dcf_optimize(toy_objective(), on_error = "ignore", memory = NULL),
               class = "dcf_error_argument")
  expect_error(dcf_settings(kernel = "linear"), class = "dcf_error_argument")
})

test_that("errors show their class and the exported function that raised them", {
  expect_snapshot(dcf_optimize(toy_objective(), memory = "x"), error = TRUE, cnd_class = TRUE)
  expect_snapshot(dcf_optimize(toy_objective(), on_error = "ignore", memory = NULL),
                  error = TRUE, cnd_class = TRUE)
  expect_snapshot(dcf_memory("db.sqlite"), error = TRUE, cnd_class = TRUE)
  expect_snapshot(dcf_space(a = c(1, 0)), error = TRUE, cnd_class = TRUE)
})

test_that("?dcf_conditions lists every class with its parents", {
  doc <- dcf_conditions_doc()
  for (cl in dcf_condition_table$class) expect_match(doc, paste0("`", cl, "`"), fixed = TRUE)
  expect_match(doc, "`dcf_error_memory_connect` < `dcf_error_memory` < `dcf_error`",
               fixed = TRUE)
})
