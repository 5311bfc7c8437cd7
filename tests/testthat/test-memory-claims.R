test_memory("a unit has one owner; only its token renews, finishes or releases the claim", {
  key <- "exp|t1|raw|1"
  token <- memory_claim_unit(memory, "exp", key)
  expect_type(token, "character")
  # Held by a live owner (this process, under another token): no second claim.
  expect_null(memory_claim_unit(memory, "exp", key))
  expect_false(memory_claim_renew(memory, key, "someone else's token"))
  expect_true(memory_claim_renew(memory, key, token))
  # Another token can neither finish the unit nor give it up.
  expect_false(memory_claim_done(memory, key, "someone else's token", run_id = 7L))
  memory_claim_release(memory, key, "someone else's token")
  claims <- memory_claims(memory, "exp")
  expect_identical(claims$status, "claimed")
  expect_true(is.na(claims$run_id))
  expect_true(memory_claim_done(memory, key, token, run_id = 7L))
  claims <- memory_claims(memory, "exp")
  expect_identical(claims$status, "done")
  expect_identical(as.integer(claims$run_id), 7L)
  # A unit marked done is claimed again (the caller checks its work is there), as a takeover.
  again <- memory_claim_unit(memory, "exp", key)
  expect_type(again, "character")
  expect_false(identical(again, token))
  expect_identical(as.integer(memory_claims(memory, "exp")$takeovers), 1L)
  # Released by its owner, the unit is free at once.
  memory_claim_release(memory, key, again)
  expect_identical(nrow(memory_claims(memory, "exp")), 0L)
})

test_memory("a claim whose owner is silent past stale_after on another machine is taken over once", {
  key <- claim_bounds_key("grasp A")
  token <- memory_claim_unit(memory, "exp", key)
  # The owner moves to another machine, silent for an hour.
  DBI::dbExecute(memory$con, paste("UPDATE claims SET host = 'elsewhere', heartbeat_at =",
                                   "heartbeat_at - 3600"))
  expect_null(memory_claim_unit(memory, "exp", key, stale_after = 7200))
  taker <- memory_claim_unit(memory, "exp", key, stale_after = 600)
  expect_type(taker, "character")
  # The old owner has lost it: its token no longer renews or finishes the unit.
  expect_false(memory_claim_renew(memory, key, token))
  expect_false(memory_claim_done(memory, key, token))
  expect_true(memory_claim_done(memory, key, taker))
})
