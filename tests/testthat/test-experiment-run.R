tiny_experiment <- function(memory, ...) {
  dcf_experiment(
    targets = "hammer_slim", references = c(hammer_slim = "hammer_claw"),
    conditions = c("raw", "ml+tl"), runs = 1, reference_runs = 2,
    budget = dcf_budget(init = 10, infill = 1, final = 1), memory = memory, seed = 1,
    name = "tiny", ...
  )
}

test_that("an experiment builds the reference knowledge, then runs every unit", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  ex <- tiny_experiment(memory)
  expect_s3_class(ex, "dcf_experiment")
  runs <- ex$runs
  expect_equal(runs$stage, c("reference", "reference", "target", "target"))
  expect_equal(runs$condition, c("raw", "raw", "raw", "ml+tl"))
  expect_true(all(runs$status == "finished"))
  expect_equal(anyDuplicated(runs$seed), 0L)
  stored <- dcf_runs(memory)
  expect_equal(stored$seed[match(runs$run_id, stored$run_id)], runs$seed)
  expect_equal(stored$reference[stored$strategy == "ml+tl"], "tiny:hammer_claw")
  expect_s3_class(memory_bounds_load(memory, "tiny:hammer_claw"), "dcf_bounds")
  expect_true(all(runs$regret[runs$stage == "target"] >= -1e-9))
  expect_true(all(is.finite(runs$final_expected)))
})

test_that("re-running an experiment skips finished runs and resumes interrupted ones", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  ex <- tiny_experiment(memory)
  # Interrupt the last unit's run as a killed worker would leave it.
  last <- ex$runs$run_id[4]
  DBI::dbExecute(memory$con, "UPDATE runs SET status = 'interrupted' WHERE run_id = $1",
                 params = list(last))
  DBI::dbExecute(memory$con, "DELETE FROM evaluations WHERE run_id = $1 AND iteration > 5",
                 params = list(last))
  DBI::dbExecute(memory$con, "DELETE FROM results WHERE run_id = $1", params = list(last))
  again <- tiny_experiment(memory)
  expect_equal(again$runs$run_id, ex$runs$run_id)
  expect_equal(nrow(dcf_runs(memory)), 4L)
  expect_equal(dcf_runs(memory)$status, rep("finished", 4))
  expect_equal(nrow(dcf_iterations(memory, run_id = last)), 12L)
})

test_that("unit seeds come from L'Ecuyer streams and leave the caller's stream alone", {
  withr::local_seed(5)
  before <- .Random.seed
  s <- stream_seeds(1, 4)
  expect_identical(.Random.seed, before)
  expect_equal(s, stream_seeds(1, 4))
  expect_equal(stream_seeds(1, 6)[1:4], s)
  expect_false(identical(stream_seeds(2, 4), s))
})

test_that("an experiment leaves the caller's random stream as it was", {
  withr::local_options(dcf.verbose = FALSE)
  skip_if_not_installed("future.apply")
  # A memory with a URL: the units go through future, whose seeds are drawn from the stream.
  url <- paste0("sqlite://", file.path(withr::local_tempdir(), "memory.sqlite"))
  memory <- local_memory(url)
  withr::local_seed(42)
  before <- .Random.seed
  tiny_experiment(memory)
  expect_identical(.Random.seed, before)
})

test_that("bad experiment settings fail before any run", {
  memory <- local_memory()
  expect_error(dcf_experiment(1, "a", memory = memory), class = "dcf_error_argument")
  expect_error(dcf_experiment("a", "b", conditions = "magic", memory = memory),
               class = "dcf_error_strategy")
  expect_error(dcf_experiment("a", c(x = "b"), memory = memory), class = "dcf_error_reference")
  # Blank names are refused as the argument that holds them, not as a missing pairing.
  expect_error(dcf_experiment(" ", c(a = "b"), memory = memory), "`targets`",
               class = "dcf_error_argument")
  expect_error(dcf_experiment("a", " ", memory = memory), "`references`",
               class = "dcf_error_argument")
  for (conditions in list(NULL, character(0), function(x) x, new.env())) {
    expect_error(dcf_experiment("a", c(a = "b"), conditions = conditions, memory = memory),
                 "`conditions` must name strategies", class = "dcf_error_strategy")
  }
  expect_equal(nrow(dcf_runs(memory)), 0L)
})

test_that("an objective factory that fails for one object stops the experiment before any run", {
  memory <- local_memory()
  evaluated <- 0
  factory <- function(object) {
    if (object == "t2") stop("no model for object 't2'")
    space <- dcf_space(a = c(0, 1), b = c(0, 1))
    dcf_objective(function(x) { evaluated <<- evaluated + 1; sum(x) }, space)
  }
  run <- function(factory) {
    dcf_experiment(targets = c("t1", "t2"), references = c(t1 = "r", t2 = "r"),
                   conditions = c("raw", "tl"), runs = 1, reference_runs = 1, objective = factory,
                   budget = dcf_budget(init = 4, infill = 1, final = 1, transfer = 1), memory = memory,
                   seed = 1)
  }
  expect_error(run(factory), "fails for the object \"t2\"", class = "dcf_error_objective")
  # dcf's own error (a mesh the simulator can't use) reaches the user with its class.
  mesh_error <- function(object) {
    if (object == "t2") dcf:::dcf_abort("The part file is not a mesh.", class = "mesh")
    factory(object)
  }
  err <- expect_error(run(mesh_error), "not a mesh", class = "dcf_error_mesh")
  expect_false(grepl("fails for the object", conditionMessage(err)))
  # Every object must search one space: a transfer needs it.
  other <- function(object) {
    dcf_objective(function(x) sum(x), if (object == "t2") dcf_space(a = c(0, 2), b = c(0, 1)) else
      dcf_space(a = c(0, 1), b = c(0, 1)))
  }
  expect_error(run(other), "same space", class = "dcf_error_space")
  expect_identical(evaluated, 0)
  expect_equal(nrow(dcf_runs(memory)), 0L)
})

test_that("repeated targets, a target paired with itself or chained and a budget its strategies can't use stop before any run", {
  memory <- local_memory()
  evaluated <- 0
  factory <- function(object) {
    dcf_objective(function(x) { evaluated <<- evaluated + 1; sum(x) },
                  dcf_space(a = c(0, 1), b = c(0, 1)))
  }
  run <- function(targets, references, budget = dcf_budget(init = 4, infill = 1, final = 1,
                                                            transfer = 1)) {
    dcf_experiment(targets = targets, references = references, conditions = c("raw", "tl"),
                   runs = 1, reference_runs = 1, objective = factory, budget = budget,
                   memory = memory, seed = 1)
  }
  expect_error(run(c("t1", "t1"), c(t1 = "r")), "distinct", class = "dcf_error_argument")
  expect_error(run(c("t1", "t2"), c(t1 = "t1", t2 = "r")), "own reference",
               class = "dcf_error_reference")
  # A chain: t1's target runs would be t2's reference knowledge.
  expect_error(run(c("t1", "t2"), c(t1 = "q", t2 = "t1")), "both a target and a reference",
               class = "dcf_error_reference")
  expect_error(run("t1", c(t1 = "r"), dcf_budget(init = 4, infill = 0, final = 0, transfer = 0)),
               "transfers none", class = "dcf_error_budget")
  expect_identical(evaluated, 0)
  expect_equal(nrow(dcf_runs(memory)), 0L)
})

test_that("a memory that fails while looking for done units stops the experiment", {
  withr::local_options(dcf.verbose = FALSE, dcf.memory.retries = 1L)
  memory <- local_memory()
  ex <- tiny_experiment(memory)
  con <- DBI::dbConnect(RSQLite::SQLite(), ":memory:")
  broken <- dcf_memory(con)
  DBI::dbDisconnect(con)
  # Read as "nothing done", this would run every unit again.
  expect_error(experiment_existing(ex$runs, broken), class = "dcf_error_memory")
  expect_error(experiment_run_units(ex$runs, list(name = "tiny", stale_after = 600), broken),
               class = "dcf_error_memory")
})

test_that("a unit claimed by a dead worker is taken over and run once", {
  withr::local_options(dcf.verbose = FALSE)
  memory <- local_memory()
  units <- experiment_units(data.frame(target = "hammer_slim", reference = "hammer_claw"),
                            "raw", 1, 2, "tiny", 1)
  dead <- processx::process$new("true")
  dead$wait()
  key <- experiment_unit_key(units[1, ])
  DBI::dbExecute(memory$con, paste(
    "INSERT INTO claims (unit_key, experiment, status, owner_token, host, pid, claimed_at,",
    "heartbeat_at) VALUES ($1, 'tiny', 'claimed', 'gone', $2, $3, $4, $4)"
  ), params = list(key, memory_host(), dead$get_pid(), now_seconds()))
  ex <- tiny_experiment(memory)
  claims <- memory_claims(memory, "tiny")
  expect_identical(claims$status, rep("done", 5L))
  expect_identical(claims$takeovers[claims$unit_key == key], 1L)
  runs <- dcf_runs(memory)
  expect_identical(nrow(runs), 4L)
  expect_false(anyDuplicated(runs[c("task", "strategy", "seed")]) > 0L)
})

test_that("a live owner's claim is not taken; a silent one's is, by one process only", {
  memory <- local_memory()
  token <- memory_claim_unit(memory, "x", "run|a", stale_after = 600)
  expect_type(token, "character")
  expect_null(memory_claim_unit(memory, "x", "run|a", stale_after = 600))
  DBI::dbExecute(memory$con, "UPDATE claims SET host = 'other-robot', heartbeat_at = 0")
  second <- memory_claim_unit(memory, "x", "run|a", stale_after = 600)
  expect_type(second, "character")
  expect_false(memory_claim_renew(memory, "run|a", token))
  expect_true(memory_claim_renew(memory, "run|a", second))
  expect_null(memory_claim_unit(memory, "x", "run|a", stale_after = 600))
})

test_that("two experiment processes on one PostgreSQL memory run each unit once", {
  skip_on_cran()
  url <- local_memory_url(postgres_backend())
  start <- withr::local_tempfile()
  workers <- lapply(1:2, function(k) {
    callr::r_bg(experiment_worker, list(pkg = dcf_source_path(), url = url,
                                        start_file = start), supervise = TRUE)
  })
  withr::defer(for (w in workers) if (w$is_alive()) w$kill())
  Sys.sleep(2)
  file.create(start)
  for (w in workers) w$wait(300000)
  tables <- lapply(workers, function(w) w$get_result())
  memory <- local_memory(url)
  runs <- dcf_runs(memory)
  expect_identical(nrow(runs), 4L)
  expect_identical(runs$status, rep("finished", 4L))
  expect_false(anyDuplicated(runs[c("task", "strategy", "seed")]) > 0L)
  expect_identical(tables[[1]]$run_id, tables[[2]]$run_id)
  expect_setequal(tables[[1]]$run_id, runs$run_id)
  expect_identical(nrow(memory_bounds_list(memory)), 1L)
  expect_identical(memory_claims(memory, "tiny")$status, rep("done", 5L))
})

test_that("a parallel worker that dies is a dcf error that says the units done are kept", {
  skip_if_not_installed("future.apply")
  withr::local_options(dcf.verbose = FALSE)
  url <- paste0("sqlite://", withr::local_tempfile(fileext = ".sqlite"))
  memory <- local_memory(url)
  # What future raises when a multisession worker's process is killed mid-unit.
  local_package_binding("experiment_future_lapply", function(unit_list, worker) {
    stop(structure(class = c("FutureError", "error", "condition"),
                   list(message = "Failed to retrieve the result of MultisessionFuture", call = NULL)))
  })
  factory <- function(object) dcf_objective(function(x) sum(x), dcf_space(a = c(0, 1), b = c(0, 1)))
  err <- expect_error(
    dcf_experiment(targets = "t1", references = c(t1 = "r"), conditions = "raw", runs = 1,
                   reference_runs = 1, objective = factory, memory = memory, seed = 1,
                   budget = dcf_budget(init = 4, infill = 1, final = 1)),
    "parallel worker of the experiment died", class = "dcf_error_worker")
  expect_match(conditionMessage(err), "the same call again runs the others")
  expect_identical(rlang::call_name(err$call), "dcf_experiment")
})
