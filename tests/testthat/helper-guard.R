# The shape of a shipped experiment's guard decisions (negative_transfer, binpick_guard):
# every guarded run in `run_ids` screened its reference once, on its `transfer` points,
# before the rest of its design, and judged the box once after its `init` design points
# when the screen probed it; faces are checked only in a box still trusted.
expect_guard_decision_shape <- function(guard, run_ids, transfer, init) {
  trust <- guard[guard$check == "trust", ]
  expect_setequal(trust$run_id, run_ids)
  expect_equal(anyDuplicated(trust$run_id), 0L)
  expect_true(all(trust$after == transfer & trust$iteration == transfer + 1L))
  expect_true(all(trust$action %in% c("probe", "distrust")))
  box <- guard[guard$check == "box", ]
  expect_setequal(box$run_id, trust$run_id[trust$action == "probe"])
  expect_equal(anyDuplicated(box$run_id), 0L)
  expect_true(all(box$after == init & box$iteration == init + 1L))
  expect_true(all(box$action %in% c("trust", "distrust")))
  face <- guard[guard$check == "face", ]
  expect_true(all(face$run_id %in% box$run_id[box$action == "trust"]))
}
