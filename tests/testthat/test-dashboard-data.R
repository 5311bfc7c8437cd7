test_that("the runs table says where each run stands", {
  skip_on_cran()
  fixture <- local_dashboard_memory()
  ro <- memory_open_read_only(fixture$url)
  withr::defer(dcf_memory_close(ro))
  runs <- dashboard_runs(ro)
  expect_equal(runs$run, 1:4)
  expect_equal(runs$status, c(rep("finished", 3), "running"))
  expect_equal(runs$progress, c(rep("8/8", 3), "0/8"))
  expect_equal(runs$pending, c(NA, NA, NA, 1L))
  it <- dcf_iterations(ro, run_id = 2)
  expect_equal(runs$best[2], max(it$raw[it$phase != "final"]))
  expect_equal(runs$final[1:3], dcf_runs(ro)$final_mean[1:3])
  ev <- dashboard_evaluations(ro, 2)
  expect_equal(ev$iteration, 1:8)
  expect_true(all(c("a", "b", "c") %in% names(ev)))
  expect_s3_class(dashboard_run_plot(ro, 2), "ggplot")
})

test_that("the dashboard reads a memory it can't write to, and never blocks a writer", {
  skip_on_cran()
  fixture <- local_dashboard_memory()
  ro <- memory_open_read_only(fixture$url)
  withr::defer(dcf_memory_close(ro))
  before <- dashboard_signature(ro)
  expect_error(db_exec(ro, "DELETE FROM evaluations"), "readonly")
  expect_error(memory_open_read_only("sqlite::memory:"), class = "dcf_error_memory_url")
  # A writer with no patience at all still writes while the dashboard reads.
  withr::local_options(dcf.memory.busy_timeout = 0L)
  writer <- dcf_memory(fixture$url)
  withr::defer(dcf_memory_close(writer))
  dashboard_runs(ro)
  p <- dcf_ask("cell B", memory = writer)
  dcf_tell(p, score = 50, memory = writer)
  expect_false(identical(dashboard_signature(ro), before))
  expect_equal(dashboard_runs(ro)$progress[4], "1/8")
  # A run marked stopped, its heartbeat unchanged (as memory_run_release() marks it).
  told <- dashboard_signature(ro)
  DBI::dbExecute(writer$con, "UPDATE runs SET status = 'interrupted', ended_at = 1 WHERE run_id = 4")
  expect_false(identical(dashboard_signature(ro), told))
})

test_that("neighbours come from stored embeddings of the same network", {
  fixture <- local_dashboard_memory()
  nn <- dashboard_neighbours(fixture$memory, "bracket")
  expect_equal(nn$neighbour, c("flange", "hammer"))
  expect_equal(nn$distance, c(1, sqrt(9 + 9 + 4)))
  expect_equal(nrow(dashboard_neighbours(fixture$memory, "unknown")), 0L)
  expect_equal(dashboard_objects(fixture$memory)$embedded, c(TRUE, TRUE, TRUE))
})

test_that("an experiment's runs are read from the memory only where the memory holds them", {
  fixture <- local_dashboard_memory()
  runs <- dcf_runs(fixture$memory)
  # Another memory's experiment whose run ids 1 to 3 are this memory's ids too.
  other <- data.frame(stage = "target", target = "bolt", reference = "nut", condition = "raw",
                      rep = 1:3, task = "paper:bolt", seed = 11:13, run_id = 1:3,
                      status = "finished", final_mean = c(70, 71, 72))
  ex <- structure(list(name = "elsewhere", runs = other), class = "dcf_experiment")
  shown <- dashboard_experiment(ex, fixture$memory)
  expect_identical(shown$experiment$runs$final_mean, c(70, 71, 72))
  expect_match(shown$note, "3 of the experiment's 3 runs are not in this memory")
  # Its own runs (task, id and seed) are brought up to date; a recorded memory must be this one.
  own <- transform(other, task = "cell A", seed = 1:3, status = "running",
                   final_mean = NA_real_)
  ex <- structure(list(name = "here", runs = own, memory = fixture$url),
                  class = "dcf_experiment")
  shown <- dashboard_experiment(ex, fixture$memory)
  expect_identical(shown$experiment$runs$final_mean, runs$final_mean[1:3])
  expect_identical(shown$experiment$runs$status, rep("finished", 3))
  expect_match(shown$note, "read from this memory")
  ex$memory <- "sqlite:///elsewhere/landscape.sqlite"
  shown <- dashboard_experiment(ex, fixture$memory)
  expect_identical(shown$experiment$runs$final_mean, rep(NA_real_, 3))
  expect_match(shown$note, "was run on sqlite:///elsewhere/landscape.sqlite")
})

test_that("a run with one evaluation is plotted without a line through one point", {
  memory <- local_memory()
  run <- memory_run_start(memory, test_run_info(task = "one"))
  memory_record_evaluation(memory, run, test_evaluation(1, score = 50))
  plot <- dashboard_run_plot(memory, run)
  expect_s3_class(plot, "ggplot")
  withr::local_pdf(NULL)
  expect_silent(print(plot))
})

test_that("a run with no evaluation yet is plotted as such, not as all failed", {
  memory <- local_memory()
  p <- dcf_ask("robot cell", space = dcf_space(speed = c(0.1, 1), force = c(5, 40)), seed = 2,
               memory = memory, budget = dcf_budget(init = 4, infill = 3, final = 2))
  plot <- dashboard_run_plot(memory, p$run_id)
  expect_identical(plot$labels$subtitle, "Nothing evaluated yet")
  expect_identical(plot$labels$title, "Run 1: robot cell (raw)")
  withr::local_pdf(NULL)
  expect_silent(print(plot))
})

test_that("the comparison's p-values keep two significant digits, as print() gives them", {
  cmp <- dcf_compare(paper_protocol)
  cmp$tests$p_value[1:2] <- c(0.0002, NA)
  shown <- dashboard_show_comparison(cmp)
  expect_identical(shown$tests$p_value[1:2], c("0.0002", ""))
  expect_identical(shown$tests$p_value[-(1:2)], format_p(cmp$tests$p_value[-(1:2)]))
  expect_match(shown$table$mean, "^[0-9]+\\.[0-9]$")
})
