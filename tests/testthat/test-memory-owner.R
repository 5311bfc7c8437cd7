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

test_that("a killed owner not yet reaped (a zombie) is gone", {
  skip_if_not(dir.exists("/proc/self"), "no /proc here")
  skip_if(Sys.which("bash") == "" || Sys.which("sleep") == "", "no bash or sleep")
  # A child that has exited stays a zombie while its parent does not wait for it: here the
  # parent execs into a sleep that never does, as a worker killed under a busy parent.
  pids <- withr::local_tempfile()
  system2("bash", c("-c", shQuote(sprintf("sleep 0.1 & echo $! $$ > %s; exec sleep 30", pids))),
          wait = FALSE)
  for (i in 1:100) if (file.exists(pids) && length(scan(pids, quiet = TRUE)) == 2L) break else
    Sys.sleep(0.05)
  ids <- scan(pids, quiet = TRUE)
  withr::defer(tools::pskill(ids[[2]]))
  state <- function() {
    tryCatch(strsplit(sub("^.*\\) ", "", readLines(file.path("/proc", ids[[1]], "stat"), 1L)),
                      " ")[[1]][[1]], error = function(e) "gone")
  }
  for (i in 1:100) if (state() == "Z") break else Sys.sleep(0.05)
  expect_identical(state(), "Z")
  expect_false(process_alive(ids[[1]]))
  expect_true(process_alive(ids[[2]]))
})
