test_proposal <- function(i, space = grasp_space(), phase = "init") {
  unit <- stats::setNames(stats::runif(length(space$lower)), names(space$lower))
  list(iteration = i, phase = phase, unit = unit, real = space_to_real(space, unit),
       predicted = NA_real_, predicted_se = NA_real_, details = list(proposal = "test"))
}

test_memory("a proposal is pending until told, and the tell is an evaluation", {
  run <- memory_run_start(memory, test_run_info())
  expect_null(memory_proposal_pending(memory, run))
  p <- test_proposal(1)
  row <- memory_proposal_add(memory, run, p)
  expect_equal(row$status, "pending")
  expect_identical(row$unit, p$unit)
  expect_identical(row$details, list(proposal = "test"))
  # Adding the same iteration again keeps the first row.
  again <- memory_proposal_add(memory, run, test_proposal(1))
  expect_identical(again$unit, p$unit)
  expect_equal(memory_proposal_pending(memory, run)$iteration, 1L)
  expect_equal(memory_proposal_open_run(memory, "grasp A"), run)

  ev <- test_evaluation(1)
  ev$unit <- p$unit
  ev$real <- p$real
  memory_proposal_close(memory, run, ev, "told")
  expect_null(memory_proposal_pending(memory, run))
  expect_equal(memory_proposal_get(memory, run, 1)$status, "told")
  expect_equal(nrow(memory_run_evaluations(memory, run)), 1L)
  expect_error(memory_proposal_close(memory, run, ev, "told"),
               class = "dcf_error_proposal_told")
  expect_error(memory_proposal_add(memory, run, test_proposal(1)),
               class = "dcf_error_proposal_told")
  expect_equal(nrow(memory_run_evaluations(memory, run)), 1L)
})

test_memory("a finished run takes no proposal, and forgetting a task forgets its proposals", {
  run <- memory_run_start(memory, test_run_info())
  memory_proposal_add(memory, run, test_proposal(1))
  last <- test_evaluation(2)
  memory_run_finish(memory, run, list(unit = last$unit, real = last$real, predicted = 1,
                                      final_mean = 1))
  expect_null(memory_proposal_open_run(memory, "grasp A"))
  expect_error(memory_proposal_add(memory, run, test_proposal(2)), class = "dcf_error_memory")
  withr::local_options(dcf.verbose = FALSE)
  dcf_forget(memory, "grasp A")
  expect_equal(nrow(DBI::dbReadTable(memory$con, "proposals")), 0L)
})
