test_that("dcf_has_torch() is a flag", {
  expect_true(rlang::is_bool(dcf_has_torch()))
})

test_that("a missing Python module is a classed error naming its Debian package", {
  msg <- python_missing_message("shapes", "/usr/bin/python3", modules = "numpy")
  expect_match(msg[["i"]][[1]], "apt-get install python3-numpy", fixed = TRUE)
  expect_false(any(grepl("torch", msg)))
  msg <- python_missing_message("pointnet", "/usr/bin/python3", modules = "torch")
  expect_match(msg[[2]], "apt-get install python3-torch}", fixed = TRUE)
  msg <- python_missing_message("binpick", "/no/python3", modules = "python3")
  expect_match(msg[[2]], "apt-get install python3 python3-numpy}", fixed = TRUE)
  expect_match(msg[[1]], "The bin-picking simulation can't run", fixed = TRUE)
  expect_false(any(grepl("grasping works|bin-picking simulation works", msg)))
  expect_snapshot(dcf_abort(python_missing_message("pointnet", "<python>", c("numpy", "torch")),
                            class = "python", call = NULL),
                  error = TRUE, cnd_class = TRUE)
})

test_that("Python modules come from inst/python and are loaded once", {
  skip_if_no_torch()
  shapes <- dcf_py_module("shapes")
  expect_identical(dcf_py_module("shapes"), shapes)
  file <- reticulate::py_get_attr(shapes, "__file__")
  expect_equal(normalizePath(dirname(dirname(reticulate::py_to_r(file)))),
               normalizePath(python_path()))
  expect_true(dcf_py_module("pointnet")$selftest())
  expect_error(dcf_py_module("planner_of_doom"), class = "dcf_error_argument")
})

test_that("Python starts only when a Python feature is used", {
  skip_if_not_installed("callr")
  root <- testthat::test_path("..", "..")
  from_source <- file.exists(file.path(root, "DESCRIPTION"))
  res <- callr::r(function(root, from_source) {
    if (from_source) pkgload::load_all(root, quiet = TRUE) else library(dcf)
    ns <- asNamespace("dcf")
    before <- reticulate::py_available(initialize = FALSE)
    module <- ns$dcf_py_module("shapes")
    after_module <- reticulate::py_available(initialize = FALSE)
    ok <- tryCatch(is.character(module$FAMILIES[[1]]), error = function(e) NA)
    list(before = before, after_module = after_module,
         after_use = reticulate::py_available(initialize = FALSE), ok = ok)
  }, args = list(root = root, from_source = from_source))
  expect_false(res$before)
  expect_false(res$after_module)
  if (!is.na(res$ok)) expect_true(res$after_use)
})

test_that("without its Python, dcf fails with a classed error and keeps working", {
  skip_if_not_installed("callr")
  root <- testthat::test_path("..", "..")
  from_source <- file.exists(file.path(root, "DESCRIPTION"))
  res <- callr::r(function(root, from_source) {
    if (from_source) pkgload::load_all(root, quiet = TRUE) else library(dcf)
    options(dcf.python = "/nonexistent/python3")
    err <- tryCatch(dcf_sample_mesh(dcf_library()$file[[1]], seed = 1),
                    error = function(e) e)
    list(class = class(err), message = conditionMessage(err), has_torch = dcf_has_torch(),
         space = class(dcf_space(a = c(0, 1))))
  }, args = list(root = root, from_source = from_source))
  expect_true("dcf_error_python" %in% res$class)
  # Shape sampling needs numpy only.
  expect_match(res$message, "apt-get install python3 python3-numpy", fixed = TRUE)
  expect_false(grepl("torch", res$message))
  expect_false(res$has_torch)
  expect_equal(res$space, "dcf_space")
})
