test_that("the dashboard's server shows the runs, a run's plot and a task's bounds", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  fixture <- local_dashboard_memory()
  app <- dcf_dashboard_app(fixture$url, refresh = 0.2)
  shiny::testServer(app, {
    session$flushReact()
    expect_equal(runs()$run, 1:4)
    expect_match(output$runs, "<table")
    expect_match(output$runs, "cell B")
    session$setInputs(run = "2", task = "cell A", object = "bracket")
    expect_match(output$run_plot$src, "^data:image/png;base64")
    expect_match(output$evaluations, "infill")
    expect_match(output$bounds_note, "Reduced bounds of \"cell A\"")
    expect_match(output$bounds_plot$src, "^data:image/png")
    expect_match(output$neighbours, "flange")
    session$setInputs(task = "cell B")
    expect_match(output$bounds_note, "No reduced bounds")
    # A tell from elsewhere shows at the next poll.
    p <- dcf_ask("cell B", memory = fixture$memory)
    dcf_tell(p, score = 12, memory = fixture$memory)
    session$elapse(500)
    expect_equal(runs()$progress[4], "1/8")
  })
})

test_that("an experiment's comparison is shown, brought up to date from the memory", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  fixture <- local_dashboard_memory()
  conditions <- c("raw", "tl", "ml", "ml+tl")
  # Saved while the memory's runs 1 to 3 (object "cell", raw) were still running.
  runs <- do.call(rbind, lapply(c("cell", "other"), function(obj) {
    do.call(rbind, lapply(conditions, function(cond) {
      data.frame(stage = "target", target = obj, reference = "ref", condition = cond,
                 rep = 1:3, task = if (obj == "cell") "cell A" else obj, seed = 1:3,
                 run_id = if (obj == "cell" && cond == "raw") 1:3 else NA_integer_,
                 final_mean = if (obj == "cell" && cond == "raw") NA_real_ else 50 + 1:3,
                 regret = NA_real_, status = "running")
    }))
  }))
  ex <- structure(list(name = "saved early", conditions = conditions, runs_per_condition = 3,
                       runs = runs, convergence = data.frame()), class = "dcf_experiment")
  finals <- dcf_runs(fixture$memory)$final_mean[1:3]
  app <- dcf_dashboard_app(fixture$url, experiment = ex)
  shiny::testServer(app, {
    session$flushReact()
    table <- comparison()$table
    expect_equal(table$mean[table$object == "cell" & table$condition == "raw"], mean(finals))
    expect_match(output$comparison, "other")
    expect_match(output$paired_tl$src, "^data:image/png")
    expect_match(output$paired_ml$src, "^data:image/png")
  })
  expect_error(dcf_dashboard_app(fixture$url, experiment = "none.rds"),
               class = "dcf_error_argument")
  expect_error(dcf_dashboard_app(list(a = 1)), "`memory` must be a memory URL",
               class = "dcf_error_memory_url")
  expect_error(dcf_dashboard_app("memory.sqlite"), "`memory` must start with `sqlite://`",
               class = "dcf_error_memory_url")
})

test_that("an experiment of another memory keeps its own scores, and the tab says so", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  fixture <- local_dashboard_memory()
  conditions <- c("raw", "tl", "ml", "ml+tl")
  # Run ids 1 to 3 of another memory: this memory's runs 1 to 3 are other tasks' runs.
  runs <- do.call(rbind, lapply(c("bolt", "screw"), function(obj) {
    do.call(rbind, lapply(seq_along(conditions), function(k) {
      data.frame(stage = "target", target = obj, reference = "nut", condition = conditions[k],
                 rep = 1:3, task = paste0("paper:", obj), seed = 1:3,
                 run_id = 3L * (k - 1L) + 1:3, status = "finished",
                 final_mean = 50 + 10 * k + 1:3, regret = NA_real_)
    }))
  }))
  ex <- structure(list(name = "paper", conditions = conditions, runs_per_condition = 3,
                       runs = runs, memory = "sqlite:///elsewhere/paper.sqlite",
                       convergence = data.frame()), class = "dcf_experiment")
  app <- dcf_dashboard_app(fixture$url, experiment = ex)
  shiny::testServer(app, {
    session$flushReact()
    table <- comparison()$table
    expect_equal(table$mean[table$condition == "raw"], c(62, 62))
    expect_match(output$comparison, "62.0")
    expect_match(output$experiment_note, "was run on sqlite:///elsewhere/paper.sqlite")
  })
})

test_that("scores show on their task's scale: a 1e-9 task is not a task that scores zero", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  memory <- local_memory()
  tiny <- record_scored_run(memory, "tiny", c(1.2e-9, 7.4e-8, 3.1e-9, 7.38e-8))
  zero <- record_scored_run(memory, "zero", c(0, 0, 0, 0))
  large <- record_scored_run(memory, "large", c(1004.21, 1003.74, 1004.5, 1004.49))
  app <- dcf_dashboard_app(memory)
  shiny::testServer(app, {
    session$flushReact()
    cells <- function(html) {
      cells <- regmatches(html, gregexpr("<td[^>]*>[^<]*</td>", html))[[1]]
      trimws(gsub("<[^>]+>", "", cells))
    }
    runs_cells <- cells(output$runs)
    expect_true(all(c("0.0000000740", "0.0000000738") %in% runs_cells))
    expect_true("0.00" %in% runs_cells)
    expect_true("1004.5" %in% runs_cells)
    session$setInputs(run = as.character(tiny))
    expect_true(all(c("0.0000000012", "0.0000000740") %in% cells(output$evaluations)))
    session$setInputs(run = as.character(zero))
    expect_false(any(grepl("^0\\.0{3,}$", cells(output$evaluations))))
  })
})

test_that("a run whose process died shows that its owner is gone and how to resume it", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  fixture <- local_dashboard_memory()
  killed <- memory_run_start(fixture$memory, test_run_info(task = "cell A", space = ask_space()))
  memory_record_evaluation(fixture$memory, killed, test_evaluation(1, ask_space(), 40))
  p <- processx::process$new("true")
  p$wait()
  DBI::dbExecute(fixture$memory$con, "UPDATE runs SET pid = $1 WHERE run_id = $2",
                 params = list(p$get_pid(), killed))
  app <- dcf_dashboard_app(fixture$url)
  shiny::testServer(app, {
    session$flushReact()
    # The stored status stays "running" (dcf_resume() continues the run); the table says more.
    expect_identical(runs()$status[runs()$run == killed], "running, owner gone")
    expect_identical(runs()$status[runs()$run == 4L], "running") # waits for a tell
    note <- as.character(output$runs_note$html)
    expect_match(note, sprintf("Run %d is marked running, but its owner \\(pid %d on host %s\\)",
                               killed, p$get_pid(), memory_host()))
    expect_match(note, "its process is gone")
    expect_match(note, sprintf("dcf_resume(%d, objective)", killed), fixed = TRUE)
  })
})

test_that("every table shows a missing value as a blank", {
  skip_on_cran()
  skip_if_not_installed("shiny")
  fixture <- local_dashboard_memory()
  app <- dcf_dashboard_app(fixture$url)
  shiny::testServer(app, {
    session$flushReact()
    session$setInputs(run = "2", task = "cell A", object = "bracket")
    cells <- function(html) {
      cells <- regmatches(html, gregexpr("<td[^>]*>[^<]*</td>", html))[[1]]
      trimws(gsub("<[^>]+>", "", cells))
    }
    # The objects have no stored points; the bounds have tests that did not apply.
    expect_true("" %in% cells(output$objects))
    for (table in list(output$runs, output$evaluations, output$objects, output$bounds_table,
                       output$neighbours)) {
      expect_false("NA" %in% cells(table))
    }
  })
})

test_that("a port another server holds is a dcf_error_dashboard before shiny starts", {
  skip_if_not_installed("shiny")
  skip_if_not_installed("httpuv")
  port <- httpuv::randomPort()
  holder <- httpuv::startServer("127.0.0.1", port, list())
  withr::defer(httpuv::stopServer(holder))
  url <- paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite"))
  dcf_memory_close(dcf_memory(url))
  err <- expect_error(dcf_dashboard(url, port = port, launch.browser = FALSE),
                      class = "dcf_error_dashboard")
  expect_match(conditionMessage(err), paste("port", port))
  free <- httpuv::randomPort()
  expect_identical(check_port_free("127.0.0.1", free), free)
})
