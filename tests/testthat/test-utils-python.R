test_that("dcf_has_torch() is a flag", {
  expect_true(rlang::is_bool(dcf_has_torch()))
})

test_that("a missing Python module is a classed error naming its Debian package", {
  missing_message <- function(name, python, modules) {
    cnd <- tryCatch(dcf_abort(python_missing_message(name, python, modules), class = "python",
                              call = NULL),
                    error = identity)
    expect_s3_class(cnd, "dcf_error_python")
    conditionMessage(cnd)
  }
  msg <- missing_message("shapes", "/usr/bin/python3", "numpy")
  expect_match(msg, "apt-get install python3-numpy", fixed = TRUE)
  expect_false(grepl("torch", msg))
  msg <- missing_message("pointnet", "/usr/bin/python3", "torch")
  expect_match(msg, "apt-get install python3-torch", fixed = TRUE)
  msg <- missing_message("binpick", "/no/python3", "python3")
  expect_match(msg, "apt-get install python3 python3-numpy", fixed = TRUE)
  expect_match(msg, "The bin-picking simulation can't run", fixed = TRUE)
  expect_false(grepl("grasping works", msg))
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
    dcf_normalize_points(matrix(stats::runif(30), ncol = 3))
    dcf_space(a = c(0, 1))
    before <- reticulate::py_available(initialize = FALSE)
    Sys.setenv(RETICULATE_MINICONDA_ENABLED = "TRUE")
    ok <- tryCatch(is.character(dcf_py_module("shapes")$FAMILIES[[1]]), error = function(e) NA)
    list(before = before, after_use = reticulate::py_available(initialize = FALSE), ok = ok,
         miniconda = Sys.getenv("RETICULATE_MINICONDA_ENABLED"))
  }, args = list(root = root, from_source = from_source))
  expect_false(res$before)
  if (!is.na(res$ok)) expect_true(res$after_use)
  # dcf keeps reticulate from offering Miniconda while Python starts, not for the session.
  expect_identical(res$miniconda, "TRUE")
})

# Runs `code` in a child R with dcf and the environment `env`; returns what it returns.
in_child_python <- function(code, env = character()) {
  root <- testthat::test_path("..", "..")
  callr::r(function(root, from_source, code) {
    if (from_source) pkgload::load_all(root, quiet = TRUE) else library(dcf)
    # The message on one line, as the tests match it.
    catch <- function(expr) tryCatch({ expr; list(class = "none", message = "") },
      error = function(e) {
        list(class = class(e), message = gsub("\\s+", " ", cli::ansi_strip(conditionMessage(e))))
      })
    eval(code)
  }, args = list(root = root, from_source = file.exists(file.path(root, "DESCRIPTION")),
                 code = code), env = c(callr::rcmd_safe_env(), env))
}

test_that("a RETICULATE_PYTHON that names no interpreter is dcf_error_python, not a bad mesh", {
  skip_if_not_installed("callr")
  res <- in_child_python(quote(list(
    mesh = catch(dcf_sample_mesh(dcf_library()$file[[1]], seed = 1)),
    embed = catch(dcf_embed(diag(3))),
    has_torch = dcf_has_torch()
  )), env = c(RETICULATE_PYTHON = "/opt/old-venv/bin/python3"))
  for (err in res[c("mesh", "embed")]) {
    expect_true("dcf_error_python" %in% err$class)
    expect_false("dcf_error_mesh" %in% err$class)
    expect_match(err$message, "/opt/old-venv/bin/python3", fixed = TRUE)
    expect_match(err$message, "RETICULATE_PYTHON", fixed = TRUE)
  }
  expect_false(res$has_torch)
  empty <- in_child_python(quote(catch(dcf_embed(diag(3)))), env = c(RETICULATE_PYTHON = ""))
  expect_true("dcf_error_python" %in% empty$class)
  expect_match(empty$message, "RETICULATE_PYTHON` is set but empty", fixed = TRUE)
  odd <- in_child_python(quote({
    options(dcf.python = 3)
    catch(dcf_embed(diag(3)))
  }))
  expect_true("dcf_error_argument" %in% odd$class)
  expect_match(odd$message, "options(dcf.python)", fixed = TRUE)
})

test_that("with Python already running, the advice is to restart R, not an option", {
  skip_if_not_installed("callr")
  skip_if_not(file.exists("/usr/bin/python3"))
  # A Python whose numpy can't be imported: a package named numpy that refuses.
  shadow <- withr::local_tempdir()
  dir.create(file.path(shadow, "numpy"))
  writeLines('raise ImportError("no numpy here")', file.path(shadow, "numpy", "__init__.py"))
  env <- c(PYTHONPATH = shadow)
  code <- quote({
    options(dcf.python = "/usr/bin/python3")
    first <- catch(dcf_sample_mesh(dcf_library()$file[[1]], seed = 1))
    list(running = reticulate::py_available(), first = first,
         again = catch(dcf_sample_mesh(dcf_library()$file[[1]], seed = 1)))
  })
  res <- in_child_python(code, env)
  expect_true(res$running)
  for (err in res[c("first", "again")]) {
    expect_true("dcf_error_python" %in% err$class)
    expect_match(err$message, "can't import \"numpy\"")
    expect_match(err$message, "restart R", fixed = TRUE)
    expect_match(err$message, "apt-get install python3-numpy", fixed = TRUE)
  }
  # RETICULATE_PYTHON chose it: the advice names the variable, which overrides the option.
  res <- in_child_python(code, c(env, RETICULATE_PYTHON = "/usr/bin/python3"))
  expect_match(res$first$message, "unset the environment variable `RETICULATE_PYTHON`",
               fixed = TRUE)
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
    list(class = class(err), message = gsub("\\s+", " ", conditionMessage(err)),
         has_torch = dcf_has_torch(),
         space = class(dcf_space(a = c(0, 1))))
  }, args = list(root = root, from_source = from_source))
  expect_true("dcf_error_python" %in% res$class)
  # Shape sampling needs numpy only.
  expect_match(res$message, "apt-get install python3 python3-numpy", fixed = TRUE)
  expect_false(grepl("torch", res$message))
  expect_false(res$has_torch)
  expect_equal(res$space, "dcf_space")
})
