# Who owns a run: what tells a live owner from a gone one (R/memory-owner.R).

owner_row <- function(started, pid = 999999L, silent = 0) {
  now <- now_seconds()
  list(host = memory_host(), pid = pid, owner_started = started, heartbeat_at = now - silent,
       now = now)
}

test_that("an owner on this machine is gone when its process is, and its identity tells reuse", {
  skip_if(is.na(process_identity(Sys.getpid())), "no /proc here")
  here <- identity_parts(process_identity(Sys.getpid()))
  expect_match(here$namespace, "^[0-9]+$")
  expect_identical(owner_gone_reason(owner_row(process_identity(Sys.getpid())), 600),
                   "its process is gone")
  # Recorded before the namespace was: the boot alone places it here.
  old <- paste(here$boot, "1", sep = ":")
  expect_identical(owner_gone_reason(owner_row(old), 600), "its process is gone")
  expect_identical(owner_gone_reason(owner_row(old, pid = Sys.getpid()), 600),
                   "its pid now belongs to another process")
  expect_true(is.na(owner_gone_reason(owner_row(process_identity(Sys.getpid()),
                                                pid = Sys.getpid()), 600)))
  expect_true(owner_is_this_process(owner_row(process_identity(Sys.getpid()), pid = Sys.getpid())))
  expect_false(owner_is_this_process(owner_row(old, pid = Sys.getpid())))
})

test_that("a live owner on another machine of the same host name is judged by its heartbeat", {
  skip_if(is.na(process_identity(Sys.getpid())), "no /proc here")
  here <- identity_parts(process_identity(Sys.getpid()))
  # A robot cloned from this one's image (another boot), and a container sharing this
  # host's network (this boot, another pid namespace): their pids mean nothing here.
  clone <- paste("another-boot", "1234", here$namespace, sep = ":")
  container <- paste(here$boot, "1234", "1", sep = ":")
  for (started in c(clone, container)) {
    expect_true(is.na(owner_gone_reason(owner_row(started), 600)))
    expect_true(is.na(owner_gone_reason(owner_row(started, pid = Sys.getpid()), 600)))
    expect_false(owner_is_this_process(owner_row(started, pid = Sys.getpid())))
    expect_match(owner_gone_reason(owner_row(started, silent = 700), 600), "silent for 700 s")
  }
})

test_that("every default of stale_after is the one the readers judge by", {
  expect_identical(formals(dcf_resume)$stale_after, stale_after_default)
  expect_identical(formals(dcf_experiment)$stale_after, stale_after_default)
  option <- Filter(function(o) identical(o@long_flag, "--stale-after"), cli_resume_options())
  expect_equal(option[[1]]@default, stale_after_default)
})
