# The fast subset of bench/faults.R: a few SIGKILLs per backend, a PostgreSQL restart,
# concurrent writers for a few seconds, and malformed calls. Every row must show nothing
# lost, duplicated, changed or unclassed.

test_that("the fault figures' fast subset loses, doubles and changes nothing", {
  skip_on_cran()
  script <- testthat::test_path("..", "..", "bench", "faults.R")
  skip_if_not(file.exists(script), "bench/faults.R is not in this copy of the package")
  withr::local_options(dcf.verbose = FALSE)
  pkg <- dcf_source_path()
  withr::local_envvar(DCF_FAULTS_ROOT = if (nzchar(pkg)) pkg else ".",
                      DCF_FAULTS_LIB = if (nzchar(pkg)) "" else dirname(system.file(package = "dcf")))
  env <- new.env(parent = globalenv())
  sys.source(script, envir = env)
  table <- env$run_faults(quick = TRUE)
  expect_gte(nrow(table), 3L)
  for (col in c("lost", "duplicated", "changed", "unclassed")) {
    expect_identical(table[[col]], rep(0, nrow(table)), label = paste(col, "per row"))
  }
})
