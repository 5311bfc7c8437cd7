# Skips for tests that need Python: the probe imports torch and runs a tiny op for real.
# When CI promises Python (DCF_REQUIRE_PYTHON=1), a missing or broken Python fails instead.

skip_if_no_torch <- function() {
  if (dcf_has_torch()) {
    return(invisible(TRUE))
  }
  if (identical(Sys.getenv("DCF_REQUIRE_PYTHON"), "1")) {
    rlang::abort(paste("DCF_REQUIRE_PYTHON=1 but Python with numpy and torch is not usable:",
                       python_in_use()))
  }
  testthat::skip("Python with numpy and torch is not available")
}

skip_if_no_python_numpy <- function() {
  ok <- tryCatch(length(names(dcf_py_module("shapes")$FAMILIES)) > 0L, error = function(e) FALSE)
  if (ok) {
    return(invisible(TRUE))
  }
  if (identical(Sys.getenv("DCF_REQUIRE_PYTHON"), "1")) {
    rlang::abort(paste("DCF_REQUIRE_PYTHON=1 but Python with numpy is not usable:",
                       python_in_use()))
  }
  testthat::skip("Python with numpy is not available")
}
