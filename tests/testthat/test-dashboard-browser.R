# The dashboard as a person sees it: served by a separate R process and opened in a real
# headless browser (Debian's chromium, driven by chromote).
#
# Nothing here may stall a test run. The browser is driven from its own R process, which is
# killed with its whole tree (chromium included) when it overruns; every chromote call in it
# has its own timeout; the server's output goes to a file, read without waiting. (The test
# once hung: a failure label read the server's stderr with read_all_error_lines(), which
# waits for a process that serves until it is killed.)

# Runs wherever chromote and chromium are; CI sets DCF_REQUIRE_BROWSER=1 so that a missing
# browser fails instead of skipping.
skip_if_no_browser <- function() {
  ok <- requireNamespace("chromote", quietly = TRUE) &&
    requireNamespace("shiny", quietly = TRUE) && requireNamespace("httpuv", quietly = TRUE) &&
    !is.null(tryCatch(chromote::find_chrome(), error = function(e) NULL))
  if (!ok && nzchar(Sys.getenv("DCF_REQUIRE_BROWSER"))) {
    stop("DCF_REQUIRE_BROWSER is set but chromote, shiny, httpuv or chromium is missing")
  }
  skip_if_not(ok, "chromote, shiny, httpuv or chromium is missing")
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

# The dashboard served from a separate R process on a free port, its output in a log file;
# killed with its tree when `env` ends.
local_dashboard_server <- function(url, env = parent.frame()) {
  log <- withr::local_tempfile(fileext = ".log", .local_envir = env)
  port <- httpuv::randomPort()
  server <- callr::r_bg(serve_dashboard, list(pkg = dcf_source_path(), url = url, port = port),
                        stdout = log, stderr = "2>&1", cleanup_tree = TRUE)
  withr::defer(server$kill_tree(), envir = env)
  list(process = server, page = sprintf("http://127.0.0.1:%d/", port), log = log)
}

server_log <- function(server) {
  lines <- if (file.exists(server$log)) readLines(server$log, warn = FALSE) else character()
  paste(c("server log:", utils::tail(lines, 30)), collapse = "\n")
}

# TRUE once the server answers (it loads dcf first), FALSE when it died or `timeout` passed.
wait_for_server <- function(server, timeout = 180) {
  withr::local_options(timeout = 5)
  deadline <- Sys.time() + timeout
  repeat {
    up <- tryCatch({
      suppressWarnings(readLines(server$page, n = 1L, warn = FALSE))
      TRUE
    }, error = function(e) FALSE)
    if (up) return(TRUE)
    if (Sys.time() > deadline || !server$process$is_alive()) return(FALSE)
    Sys.sleep(1)
  }
}

# Run in a fresh R process: opens `page` in headless chromium and reads what a person would
# look for. Returns what it found, or `error` naming the first thing that did not appear
# within `wait` seconds (with the page's text then). Self-contained, as callr requires.
browse_dashboard <- function(page, wait) {
  options(chromote.timeout = 30)
  browser <- chromote::Chrome$new(args = c(chromote::get_chrome_args(), "--disable-gpu"))
  chromote <- chromote::Chromote$new(browser = browser)
  on.exit(try(chromote$close(), silent = TRUE), add = TRUE)
  b <- chromote::ChromoteSession$new(parent = chromote, width = 1200, height = 1600)
  evaluate <- function(js) {
    tryCatch(b$Runtime$evaluate(js, returnByValue = TRUE, timeout_ = 10)$result$value,
             error = function(e) NULL)
  }
  wait_for <- function(what, js) {
    deadline <- Sys.time() + wait
    repeat {
      if (isTRUE(evaluate(js))) return(NULL)
      if (Sys.time() > deadline) {
        text <- evaluate("document.body ? document.body.innerText : '(no body)'")
        return(sprintf("%s did not appear within %g s; the page read:\n%s", what, wait,
                       substr(paste(text, collapse = ""), 1, 2000)))
      }
      Sys.sleep(0.5)
    }
  }
  b$Page$navigate(page, timeout_ = 60)
  found <- list()
  checks <- list(
    "the runs table" = "document.querySelector('#runs table') !== null",
    "the run plot" = "document.querySelector('#run_plot img') !== null &&
                      document.querySelector('#run_plot img').complete &&
                      document.querySelector('#run_plot img').naturalWidth > 0",
    "the evaluations table" = "document.querySelector('#evaluations table') !== null"
  )
  for (what in names(checks)) {
    error <- wait_for(what, checks[[what]])
    if (!is.null(error)) return(c(found, error = error))
    found[[what]] <- TRUE
  }
  c(found, list(
    runs = evaluate("document.querySelector('#runs table').innerText"),
    plot_width = evaluate("document.querySelector('#run_plot img').naturalWidth"),
    evaluations = evaluate("document.querySelector('#evaluations table').innerText")
  ))
}

# browse_dashboard() in its own R process, killed with chromium after `timeout` seconds.
# Returns its result, or `error` saying why there is none.
browse_in_process <- function(page, wait = 120, timeout = 300) {
  log <- withr::local_tempfile(fileext = ".log")
  browser <- callr::r_bg(browse_dashboard, list(page = page, wait = wait),
                         stdout = log, stderr = "2>&1", cleanup_tree = TRUE)
  on.exit(browser$kill_tree(), add = TRUE)
  browser$wait(timeout * 1000)
  output <- paste(utils::tail(readLines(log, warn = FALSE), 30), collapse = "\n")
  if (browser$is_alive()) {
    return(list(error = sprintf("the browser process did not finish within %d s (killed)\n%s",
                                timeout, output)))
  }
  tryCatch(browser$get_result(), error = function(e) {
    list(error = paste("the browser process failed:", conditionMessage(e), output))
  })
}

test_that("the dashboard opens in a browser on a memory with a finished run, with its table and plot", {
  skip_on_cran()
  skip_if_no_browser()
  fixture <- local_dashboard_memory()
  server <- local_dashboard_server(fixture$url)
  expect_true(wait_for_server(server), label = server_log(server))
  seen <- browse_in_process(server$page)
  expect_null(seen$error, label = paste(seen$error, server_log(server), sep = "\n"))
  expect_match(seen$runs, "finished")
  expect_match(seen$runs, "cell A")
  expect_match(seen$runs, "8/8")
  expect_gt(seen$plot_width, 0)
  expect_match(seen$evaluations, "phase")
})

test_that("a dashboard page that never loads fails the browser check in bounded time", {
  skip_on_cran()
  skip_if_no_browser()
  # Nothing listens on this port: the browser shows its error page, never the runs table.
  page <- sprintf("http://127.0.0.1:%d/", httpuv::randomPort())
  started <- Sys.time()
  seen <- browse_in_process(page, wait = 3, timeout = 120)
  expect_match(seen$error, "the runs table did not appear within 3 s")
  expect_null(seen$runs)
  expect_lt(as.numeric(difftime(Sys.time(), started, units = "secs")), 120)
})
