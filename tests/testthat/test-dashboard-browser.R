# The dashboard as a person sees it: served by a separate R process and opened in a real
# headless browser (Debian's chromium, driven by chromote).

# Opt-in (DCF_TEST_BROWSER=1): under a loaded machine the page has hung without timing out,
# which would stall a whole test run, so the suite does not run it by default.
skip_if_no_browser <- function() {
  skip_if_not(nzchar(Sys.getenv("DCF_TEST_BROWSER")), "set DCF_TEST_BROWSER=1 to run it")
  required <- nzchar(Sys.getenv("DCF_REQUIRE_BROWSER"))
  ok <- requireNamespace("chromote", quietly = TRUE) && requireNamespace("shiny", quietly = TRUE) &&
    !is.null(tryCatch(chromote::find_chrome(), error = function(e) NULL))
  if (!ok && required) stop("DCF_REQUIRE_BROWSER is set but chromote or chromium is missing")
  skip_if_not(ok, "chromote or chromium is missing")
}

serve_dashboard <- function(pkg, url, port) {
  if (nzchar(pkg)) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  shiny::runApp(dcf_dashboard_app(url, refresh = 0.5), port = port, host = "127.0.0.1",
                launch.browser = FALSE)
}

wait_for_server <- function(page, server, timeout = 180) {
  deadline <- Sys.time() + timeout
  repeat {
    up <- tryCatch({
      suppressWarnings(readLines(page, n = 1L, warn = FALSE))
      TRUE
    }, error = function(e) FALSE)
    if (up) return(TRUE)
    if (Sys.time() > deadline || !server$is_alive()) return(FALSE)
    Sys.sleep(1)
  }
}

# Evaluates `js` in the page until it is true, or fails after `timeout` seconds.
wait_for_page <- function(b, js, timeout = 120) {
  deadline <- Sys.time() + timeout
  repeat {
    ok <- tryCatch(isTRUE(b$Runtime$evaluate(js)$result$value), error = function(e) FALSE)
    if (ok) return(TRUE)
    if (Sys.time() > deadline) return(FALSE)
    Sys.sleep(0.5)
  }
}

test_that("the dashboard opens in a browser on a memory with a finished run, with its table and plot", {
  skip_on_cran()
  skip_if_no_browser()
  fixture <- local_dashboard_memory()
  port <- httpuv::randomPort()
  server <- callr::r_bg(serve_dashboard, list(pkg = dcf_source_path(), url = fixture$url,
                                              port = port))
  withr::defer(server$kill())
  b <- chromote::ChromoteSession$new(width = 1200, height = 1600)
  withr::defer(b$close())
  page <- sprintf("http://127.0.0.1:%d/", port)
  # The server process loads dcf first; the page is opened once it answers, then given time
  # (a reload would start its session again).
  expect_true(wait_for_server(page, server), label = paste(server$read_all_error_lines(),
                                                           collapse = "\n"))
  b$Page$navigate(page, timeout_ = 60)
  loaded <- wait_for_page(b, "document.querySelector('#runs table') !== null", timeout = 120)
  expect_true(loaded, label = paste(server$read_all_error_lines(), collapse = "\n"))
  text <- b$Runtime$evaluate("document.querySelector('#runs table').innerText")$result$value
  expect_match(text, "finished")
  expect_match(text, "cell A")
  expect_match(text, "8/8")
  expect_true(wait_for_page(b, "document.querySelector('#run_plot img') !== null &&
                                document.querySelector('#run_plot img').naturalWidth > 0"))
  expect_true(wait_for_page(b, "document.querySelector('#evaluations table') !== null"))
})
