# The dashboard screenshot of vignette("robot-cell"): a small experiment (one target, raw
# and TL, one run each after two reference runs) and a robot-cell run driven by ask/tell
# that is still going, served by dcf_dashboard_app() and photographed by a headless
# chromium through chromote. Run from the package root:
#   Rscript data-raw/dashboard-screenshot.R
library(dcf)
options(dcf.verbose = FALSE)
dir <- Sys.getenv("DCF_SCREENSHOT_DIR", tempfile("dcf-dashboard-"))
dir.create(dir, showWarnings = FALSE)
url <- paste0("sqlite://", file.path(dir, "memory.sqlite"))
rds <- file.path(dir, "experiment.rds")
if (!file.exists(rds)) { # the memory is kept for another try at the screenshot
memory <- dcf_memory(url)
ex <- dcf_experiment(targets = "hammer_slim", references = c(hammer_slim = "hammer_claw"),
                     conditions = c("raw", "tl"), runs = 1, reference_runs = 2,
                     budget = dcf_budget(init = 10, infill = 3, final = 2), memory = memory,
                     seed = 1, name = "small")
saveRDS(ex, rds)
env <- new.env()
sys.source(system.file("examples", "robot-cell-space.R", package = "dcf"), envir = env)
cell <- system.file("examples", "robot-cell.py", package = "dcf")
for (i in 1:12) {
  p <- dcf_ask("robot cell", space = env$space, seed = 5,
               budget = dcf_budget(init = 10, infill = 20, final = 10, transfer = 0),
               memory = memory)
  args <- c(cell, paste0(names(p$parameters), "=", sprintf("%.17g", p$parameters)))
  dcf_tell(p, score = as.numeric(system2("python3", args, stdout = TRUE)), memory = memory)
}
dcf_ask("robot cell", memory = memory)
dcf_memory_close(memory)
}

port <- httpuv::randomPort()
server <- callr::r_bg(function(url, rds, port) {
  shiny::runApp(dcf::dcf_dashboard_app(url, experiment = rds), port = port,
                launch.browser = FALSE)
}, list(url = url, rds = rds, port = port))
b <- chromote::ChromoteSession$new(width = 1100, height = 1500)
page <- sprintf("http://127.0.0.1:%d/", port)
for (k in 1:180) { # the server process loads dcf first
  if (!inherits(try(readLines(page, n = 1L), silent = TRUE), "try-error")) break
  Sys.sleep(1)
}
b$Page$navigate(page, timeout_ = 60)
ready <- FALSE
for (k in 1:120) {
  Sys.sleep(1)
  ready <- isTRUE(tryCatch(b$Runtime$evaluate(paste(
    "document.querySelector('#run_plot img') !== null &&",
    "document.querySelector('#run_plot img').naturalWidth > 0"))$result$value,
    error = function(e) FALSE))
  if (ready) break
}
if (!ready) stop("The dashboard did not show: ", paste(server$read_all_error_lines(), collapse = "\n"))
Sys.sleep(2)
b$screenshot("vignettes/dashboard.png", selector = "body", scale = 0.8)
b$close()
server$kill()
