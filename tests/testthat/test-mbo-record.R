test_that("a heartbeat that can't reach the memory leaves the evaluation good", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  admin <- local_memory(url)
  outage <- local_postgres_outage(memory, admin)
  withr::local_options(dcf.heartbeat_every = 0, dcf.memory.reconnect = 1L, dcf.verbose = FALSE)
  n <- 0
  beats <- logical()
  slow <- function(x) {
    n <<- n + 1
    if (n == 3) {
      # The server goes away during a long evaluation, and is back before it ends.
      outage$cut()
      beats <<- c(beats, dcf_heartbeat())
      outage$restore()
    }
    beats <<- c(beats, dcf_heartbeat())
    sum(x)
  }
  run <- dcf_optimize(slow, space = dcf_space(a = c(0, 1), b = c(0, 1)), task = "beat",
                      budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 1,
                      memory = memory)
  expect_false(beats[[3]])
  expect_true(all(beats[-3]))
  ev <- dcf_iterations(admin, run_id = run$run_id)
  expect_identical(ev$iteration, 1:6)
  expect_true(all(is.na(ev$error)))
  expect_identical(dcf_runs(admin)$status, "finished")
})
