# Ask/tell fixtures: a small space and budget, and a deterministic black box standing for a
# robot cell (its score depends on the point only, so any process that evaluates a point
# gets the same score).

ask_space <- function() dcf_space(a = c(0, 1), b = c(0, 10), c = c(-1, 1))

ask_budget <- function() dcf_budget(init = 4, infill = 3, final = 2, transfer = 0)

ask_cell <- function(x) {
  x <- unname(x)
  round(100 * exp(-sum(((x - c(0.6, 3, 0.2)) / c(0.4, 5, 0.8))^2)), 6)
}

# Drives a run through ask/tell until it finishes; returns its status.
ask_tell_loop <- function(task, memory, seed, budget = ask_budget(), space = ask_space(),
                          cell = ask_cell) {
  repeat {
    p <- dcf_ask(task, space = space, budget = budget, seed = seed, memory = memory)
    status <- dcf_tell(p, score = cell(p$parameters), memory = memory)
    if (status$status == "finished") return(status)
  }
}

# The rows that define a run in the memory, without timings.
run_rows <- function(memory, run_id) {
  ev <- dcf_iterations(memory, run_id = run_id)
  ev[setdiff(names(ev), c("run_id", "task", "duration", "time"))]
}
