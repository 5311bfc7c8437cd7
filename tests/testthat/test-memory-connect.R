test_that("memory URLs become connection specs", {
  expect_identical(memory_parse_url("sqlite::memory:")$path, ":memory:")
  file <- memory_parse_url("sqlite:///tmp/lab/memory.sqlite")
  expect_identical(file$dialect, "sqlite")
  expect_identical(file$path, normalizePath("/tmp/lab/memory.sqlite", mustWork = FALSE))

  pg <- memory_parse_url("postgresql://bob:s%40cr%3At@db.example.org:5433/lab?sslmode=require")
  expect_identical(pg$dialect, "postgres")
  expect_identical(
    pg$args[c("dbname", "host", "port", "user", "password", "sslmode", "connect_timeout")],
    list(dbname = "lab", host = "db.example.org", port = "5433", user = "bob",
         password = "s@cr:t", sslmode = "require", connect_timeout = "10")
  )
  short <- memory_parse_url("postgres://robots/lab")$args
  expect_identical(short[c("dbname", "host")], list(dbname = "lab", host = "robots"))
  expect_null(short$password)
  expect_identical(memory_parse_url("postgresql://u@[::1]:5432/db")$args$host, "::1")
})

test_that("malformed memory URLs are refused with dcf_error_memory_url", {
  bad <- list("mysql://u:p@h/db", "sqlite://relative/memory.sqlite", "memory.sqlite",
              "postgresql://u:p@h:port/db", "postgresql://u:p@h:5432", "postgresql://h/db?x",
              "", NA_character_, 42, c("sqlite::memory:", "sqlite::memory:"))
  for (url in bad) {
    expect_error(dcf_memory(url), class = "dcf_error_memory_url")
  }
  expect_snapshot(dcf_memory("mysql://robot:secret@lab/db"), error = TRUE)
})

test_that("unreachable servers and missing folders fail with dcf_error_memory_connect", {
  # Port 1 on loopback: nothing listens there, so the connection is refused at once.
  expect_error(dcf_memory("postgresql://dcf:pw@127.0.0.1:1/dcf"),
               class = "dcf_error_memory_connect")
  missing <- file.path(withr::local_tempdir(), "no", "such", "memory.sqlite")
  expect_error(dcf_memory(paste0("sqlite://", missing)), class = "dcf_error_memory_connect")
})

test_that("a wrong address is dcf_error_memory_setup, which the command line doesn't retry", {
  dir <- withr::local_tempdir()
  # A server out of reach may come back: try again later (3).
  expect_identical(cli_exit_status(tryCatch(dcf_memory("postgresql://dcf:pw@127.0.0.1:1/dcf"),
                                            error = identity)), 3L)
  # A folder that does not exist, or a path that is a folder, won't mend with time (2).
  for (path in c(file.path(dir, "no", "memory.sqlite"), dir)) {
    err <- expect_error(dcf_memory(paste0("sqlite://", path)), class = "dcf_error_memory_setup")
    expect_s3_class(err, "dcf_error_memory_connect")
    expect_identical(cli_exit_status(err), 2L)
  }
  expect_match(conditionMessage(err), "it is a folder")
  expect_true(memory_refused_setup('FATAL:  password authentication failed for user "dcf"'))
  expect_true(memory_refused_setup('FATAL:  database "nope" does not exist'))
  expect_false(memory_refused_setup("could not connect to server: Connection refused"))
  # A host name that no resolver knows is a wrong address (2); a resolver out of reach may
  # come back (3).
  expect_true(memory_refused_setup(
    'could not translate host name "db" to address: No address associated with hostname'))
  expect_false(memory_refused_setup(
    'could not translate host name "db" to address: Temporary failure in name resolution'))
  err <- tryCatch(dcf_memory("postgresql://robot@no-such-host.invalid:5432/dcf"),
                  error = identity)
  if (grepl("Temporary failure", conditionMessage(err))) {
    skip("this machine's resolver is out of reach: .invalid names can't be told unknown")
  }
  expect_s3_class(err, "dcf_error_memory_setup")
  expect_identical(cli_exit_status(err), 2L)
  expect_match(conditionMessage(err), "Check the URL's host name, user, password and database")
})

test_that("the default memory is DCF_MEMORY_URL, else a file in the user's data folder", {
  data <- withr::local_tempdir()
  withr::local_envvar(DCF_MEMORY_URL = NA, R_USER_DATA_DIR = data)
  memory <- local_memory(NULL)
  expected <- normalizePath(file.path(tools::R_user_dir("dcf", "data"), "memory.sqlite"))
  expect_identical(memory$path, expected)
  expect_true(file.exists(expected))

  other <- file.path(withr::local_tempdir(), "lab.sqlite")
  withr::local_envvar(DCF_MEMORY_URL = paste0("sqlite://", other))
  memory <- local_memory(NULL)
  expect_identical(memory$path, normalizePath(other))
})

test_that("a memory opened on the caller's DBI connection leaves it open", {
  con <- DBI::dbConnect(RSQLite::SQLite(), ":memory:")
  withr::defer(DBI::dbDisconnect(con))
  memory <- dcf_memory(con)
  expect_true(DBI::dbExistsTable(con, "runs"))
  expect_null(memory_url(memory))
  close(memory)
  expect_true(DBI::dbIsValid(con))
  expect_error(dcf_runs(memory), "has been closed", class = "dcf_error_argument")
})

test_that("printing a memory never shows its password", {
  expect_snapshot(print(local_memory("sqlite::memory:")))
  expect_identical(memory_redact_url("postgresql://robot:s3cret@lab:5432/db"),
                   "postgresql://robot:****@lab:5432/db")
  expect_identical(memory_redact_url("postgres://robot@lab/db"), "postgres://robot@lab/db")
  # libpq takes the password as a parameter too.
  expect_identical(memory_redact_url("postgresql://robot@lab/db?sslmode=require&password=s3cret&x=1"),
                   "postgresql://robot@lab/db?sslmode=require&password=****&x=1")
  expect_identical(memory_redact_url("postgresql://robot@lab/db?PASSWORD=s3cret"),
                   "postgresql://robot@lab/db?PASSWORD=****")
  err <- tryCatch(dcf_memory("postgresql://robot@127.0.0.1:1/db?password=s3cret&connect_timeout=1"),
                  error = identity)
  expect_s3_class(err, "dcf_error_memory_connect")
  expect_no_match(conditionMessage(err), "s3cret")
})

test_that("the PostgreSQL memory of DCF_TEST_POSTGRES_URL opens, and hides its password", {
  backend <- postgres_backend()
  url <- local_memory_url(backend)
  memory <- local_memory(url)
  expect_identical(memory$dialect, "postgres")
  expect_identical(memory_parse_url(memory_url(memory))$args, memory_parse_url(url)$args)
  password <- memory_parse_url(url)$args$password
  skip_if(is.null(password), "the test URL has no password")
  expect_no_match(format(memory), password, fixed = TRUE)
  expect_no_match(paste(utils::capture.output(print(memory)), collapse = "\n"), password,
                  fixed = TRUE)
  wrong <- sub(paste0(":", password, "@"), ":not-the-password@", url, fixed = TRUE)
  err <- expect_error(dcf_memory(wrong), class = "dcf_error_memory_setup")
  expect_no_match(conditionMessage(err), "not-the-password", fixed = TRUE)
  no_database <- sub("/([^/?]+)(\\?|$)", "/no_such_database\\2", url)
  expect_error(dcf_memory(no_database), class = "dcf_error_memory_setup")
})

test_that("a file that is not a database fails classed, and the command line exits 2", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  writeLines(strrep("not a database ", 100), path)
  url <- paste0("sqlite://", path)
  err <- expect_error(dcf_memory(url), class = "dcf_error_memory_connect")
  # No wait opens it: bad input to the command line, not a memory out of reach (3).
  expect_s3_class(err, "dcf_error_memory_foreign")
  expect_message(status <- dcf_cli(c("optimize", "--memory", url)), "^dcf: error: .*database")
  expect_identical(status, 2L)
})

test_that("passwords holding / @ or : never show in errors or printed URLs", {
  for (password in c("top/secret", "top@secret", "top:secret", "t/op@:secret")) {
    url <- paste0("postgresql://robot:", password, "@127.0.0.1:1/lab")
    parsed <- memory_parse_url(url)$args
    expect_identical(parsed[c("user", "password", "host", "port", "dbname")],
                     list(user = "robot", password = password, host = "127.0.0.1",
                          port = "1", dbname = "lab"))
    expect_no_match(memory_redact_url(url), "secret|top|op@", perl = TRUE)
    err <- expect_error(dcf_memory(url), class = "dcf_error")
    expect_no_match(conditionMessage(err), "secret|top|op@", perl = TRUE)
    expect_message(suppressWarnings(dcf_cli(c("reduce-bounds", "--task", "t", "--memory", url))),
                   "^dcf: error: (?!.*secret)", perl = TRUE)
  }
  expect_identical(memory_redact_url("mysql://robot:s3cret@lab/db"), "mysql://robot:****@lab/db")
})

test_that("the default memory is opened once per process, not once per call", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  withr::local_envvar(DCF_MEMORY_URL = paste0("sqlite://", path))
  first <- dcf_memory()
  withr::defer(dcf_memory_close(first))
  expect_identical(dcf_memory(), first)
  dcf_memory_close(first)
  again <- dcf_memory()
  expect_false(identical(again, first))
  expect_false(isTRUE(again$closed))
  dcf_memory_close(again)
})

test_that("a loop over the default PostgreSQL memory holds one connection", {
  url <- local_memory_url(postgres_backend())
  withr::local_envvar(DCF_MEMORY_URL = url)
  admin <- local_memory(url)
  count <- function() {
    DBI::dbGetQuery(admin$con, paste("SELECT COUNT(*) AS n FROM pg_stat_activity",
                                     "WHERE datname = current_database()"))$n
  }
  before <- count()
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  for (i in 1:4) {
    dcf_optimize(function(x) sum(x), space = space, task = "loop", seed = i,
                 budget = dcf_budget(init = 3, infill = 0, final = 1, transfer = 0))
  }
  expect_lte(count() - before, 1)
  expect_identical(nrow(dcf_runs(admin)), 4L)
  dcf_memory_close(dcf_memory())
})

test_that("a PostgreSQL URL without password finds it in PostgreSQL's password file", {
  url <- Sys.getenv("DCF_TEST_POSTGRES_URL")
  skip_if(!nzchar(url), "DCF_TEST_POSTGRES_URL is not set")
  args <- memory_parse_url(url)$args
  skip_if(is.null(args$password), "the test URL has no password")
  pgpass <- withr::local_tempfile()
  writeLines(paste(args$host, args$port, args$dbname, args$user, args$password, sep = ":"),
             pgpass)
  Sys.chmod(pgpass, "0600")
  withr::local_envvar(PGPASSFILE = pgpass, PGPASSWORD = NA)
  bare <- sub(paste0(":", args$password, "@"), "@", url, fixed = TRUE)
  expect_null(memory_parse_url(bare)$args$password)
  memory <- local_memory(bare)
  expect_identical(memory$dialect, "postgres")
  expect_identical(memory_redact_url(bare), bare)
})

test_that("with TZ unset, opening a PostgreSQL memory prints and warns nothing", {
  url <- Sys.getenv("DCF_TEST_POSTGRES_URL")
  skip_if(!nzchar(url), "DCF_TEST_POSTGRES_URL is not set")
  out <- callr::r(function(pkg, url) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    memory <- dcf_memory(url)
    nrow(dcf_runs(memory))
  }, args = list(pkg = dcf_source_path(), url = url), env = c(callr::rcmd_safe_env(), TZ = ""),
  stderr = "2>&1", stdout = tmp <- withr::local_tempfile())
  expect_identical(readLines(tmp), character())
})

# Opens and closes a SQLite memory as fast as it can until `stop_file` exists.
open_close_worker <- function(pkg, url, stop_file) {
  if (file.exists(file.path(pkg, "DESCRIPTION")) && dir.exists(file.path(pkg, "R"))) {
    pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
  } else {
    library(dcf)
  }
  ns <- asNamespace("dcf")
  n <- 0L
  while (!file.exists(stop_file)) {
    m <- ns$dcf_memory(url)
    nrow(ns$dcf_runs(m))
    ns$dcf_memory_close(m)
    n <- n + 1L
    if (n == 1L) file.create(file.path(dirname(stop_file), "ready"))
  }
  n
}

test_that("a SQLite memory opens while another process opens and closes it", {
  # Opening a memory must not touch the file outside SQLite: closing any descriptor of it
  # drops this process's POSIX locks on it, the held connection's included, and with
  # another process at work the next open failed with "disk I/O error" (it did here, every
  # time, when the header was checked with readBin()).
  dir <- withr::local_tempdir()
  url <- paste0("sqlite://", file.path(dir, "shared.sqlite"))
  memory <- dcf_memory(url)
  dcf_memory_close(memory)
  stop_file <- file.path(dir, "stop")
  worker <- callr::r_bg(open_close_worker,
                        list(pkg = dcf_source_path(), url = url, stop_file = stop_file))
  withr::defer(worker$kill())
  # Wait for the worker's first open and close.
  deadline <- Sys.time() + 120
  while (worker$is_alive() && Sys.time() < deadline &&
         !file.exists(file.path(dir, "ready"))) Sys.sleep(0.05)
  expect_true(file.exists(file.path(dir, "ready")))
  # Short runs, each on a memory of its own opened while the worker opens and closes it,
  # next to one connection held open all along (a robot cell's dashboard, say).
  held <- dcf_memory(url)
  withr::defer(dcf_memory_close(held))
  opened <- 0L
  budget <- dcf_budget(init = 10, infill = 2, final = 1)
  for (i in 1:12) {
    m <- dcf_memory(url)
    dcf_optimize(landscape_objective("hammer_claw"), task = paste0("t", i), budget = budget,
                 seed = i, memory = m, progress = FALSE)
    dcf_memory_close(m)
    opened <- opened + 1L
  }
  file.create(stop_file)
  worker$wait(120000)
  expect_equal(opened, 12L)
  expect_equal(nrow(dcf_runs(held)), 12L)
  expect_gt(worker$get_result(), 0L)
})

test_that("a malformed percent-encoding is a dcf_error_memory_url that hides the password", {
  for (url in c("postgresql://dcf:pa%zzss@127.0.0.1:1/db", "postgresql://dcf:pa%00ss@h/db",
                "postgresql://dcf@h/db?password=pa%zzss", "sqlite:///tmp/b%zz.sqlite")) {
    err <- expect_error(dcf_memory(url), "malformed", class = "dcf_error_memory_url")
    expect_no_match(conditionMessage(err), "pa%|zzss")
    expect_message(status <- suppressWarnings(dcf_cli(c("reduce-bounds", "--task", "t",
                                                        "--memory", url))),
                   "^dcf: error: (?!.*zzss)", perl = TRUE)
    expect_identical(status, 2L)
  }
})

test_that("memory_url() reopens the same SQLite file, whatever its name holds", {
  dir <- withr::local_tempdir()
  memory <- local_memory(paste0("sqlite://", dir, "/a%2541 b.sqlite"))
  expect_identical(basename(memory$path), "a%41 b.sqlite")
  again <- local_memory(memory_url(memory))
  expect_identical(again$path, memory$path)
  expect_identical(local_memory(memory_url(again))$path, memory$path)
})

test_that("memory_url() encodes a PostgreSQL user, password and parameters to reopen them", {
  for (password in c("t/op@:secret", "p%41ss", "a b&c=d?#", "\u043f\u0430\u0440")) {
    args <- list(dbname = "lab db", host = "::1", port = "5432", user = "robot@cell",
                 password = password, options = "-csearch_path=dcf", connect_timeout = "3")
    memory <- structure(list2env(list(dialect = "postgres", url = "given", args = args)),
                        class = "dcf_memory")
    expect_identical(memory_parse_url(memory_url(memory))$args, args)
  }
})

test_that("a PostgreSQL memory opened again from memory_url() is the same database", {
  url <- local_memory_url(postgres_backend())
  memory <- local_memory(url)
  run <- memory_run_start(memory, test_run_info())
  again <- local_memory(memory_url(memory))
  expect_identical(dcf_runs(again)$run_id, run)
})

test_that("a default memory whose folder can't be made says why", {
  file <- withr::local_tempfile()
  writeLines("not a folder", file)
  withr::local_envvar(DCF_MEMORY_URL = "", R_USER_DATA_DIR = file.path(file, "data"))
  err <- expect_error(memory_default_url(), "Can't make the default memory's folder",
                      class = "dcf_error_memory_setup")
  expect_match(conditionMessage(err), "Not a directory|cannot create dir")
  expect_match(conditionMessage(err), "DCF_MEMORY_URL")
})

test_that("a HOME that does not exist is not made to hold the default memory", {
  skip_on_os("windows")
  home <- file.path(withr::local_tempdir(), "no", "such", "home")
  withr::local_envvar(DCF_MEMORY_URL = "", R_USER_DATA_DIR = "", XDG_DATA_HOME = "", HOME = home)
  expect_error(memory_default_url(), "`HOME` .* does not exist", class = "dcf_error_memory_setup")
  expect_false(dir.exists(home))
  # A data folder given elsewhere needs no home, and R's warning about it is not passed on.
  data <- withr::local_tempdir()
  withr::local_envvar(R_USER_DATA_DIR = data)
  expect_no_warning(url <- memory_default_url())
  expect_identical(url, paste0("sqlite://", normalizePath(file.path(data, "R", "dcf", "memory.sqlite"),
                                                          mustWork = FALSE)))
  expect_false(dir.exists(home))
})

# A new memory whose file is deleted while open: memory_check_file_attached() must see it.
expect_guard_sees_deletion <- function(memory, file) {
  unlink(paste0(file, c("", "-wal", "-shm")))
  expect_error(memory_check_file_attached(memory), "deleted or replaced",
               class = "dcf_error_memory_moved")
  unlink(list.files(dirname(file), "[.]saved-", full.names = TRUE))
}

test_that("a SQLite memory's path is canonical, so the deleted-file guard sees it gone", {
  skip_if_not(dir.exists("/proc/self/fd"), "no /proc/self/fd")
  base <- withr::local_tempdir()
  real <- normalizePath(file.path(base, "real"), mustWork = FALSE)
  dir.create(real)
  skip_if_not(file.symlink(real, file.path(base, "link")), "no symbolic links")
  canonical <- function(name) file.path(normalizePath(real), name)

  # A new memory in a folder reached through a link, and a URL with a doubled slash.
  for (case in list(c(paste0("sqlite://", base, "/link/b.sqlite"), "b.sqlite"),
                    c(paste0("sqlite:///", base, "/real/e.sqlite"), "e.sqlite"))) {
    memory <- local_memory(case[[1]])
    expect_identical(memory$path, canonical(case[[2]]))
    expect_guard_sees_deletion(memory, canonical(case[[2]]))
  }

  # A DBI connection on a relative path: the file SQLite opened, wherever R is now.
  withr::with_dir(base, con <- DBI::dbConnect(RSQLite::SQLite(), "real/d.sqlite"))
  withr::defer(DBI::dbDisconnect(con))
  memory <- local_memory(con)
  expect_identical(memory$path, canonical("d.sqlite"))
  expect_identical(memory_url(memory), paste0("sqlite://", canonical("d.sqlite")))
  expect_guard_sees_deletion(memory, canonical("d.sqlite"))
})

test_that("a SQLite URL ending in / names a folder, and no file is made there", {
  base <- withr::local_tempdir()
  for (url in paste0("sqlite://", file.path(base, c("memories/", "memories//")))) {
    err <- expect_error(dcf_memory(url), "names a folder", class = "dcf_error_memory_setup")
    expect_match(conditionMessage(err), "memories/memory.sqlite", fixed = TRUE)
    expect_identical(cli_exit_status(err), 2L)
    expect_false(file.exists(file.path(base, "memories")))
  }
})

test_that("a password is masked wherever it stands in a URL that failed to parse", {
  pw <- "ZQSECRETPW42"
  wrong <- c(
    sprintf("postgresql:/secu:%s@127.0.0.1:5541/secdb", pw),
    sprintf("postgresql//secu:%s@127.0.0.1:5541/secdb", pw),
    sprintf("jdbc:postgresql://secu:%s@127.0.0.1:5541/secdb", pw),
    sprintf(" postgresql://secu:%s@127.0.0.1:5541/secdb", pw),
    sprintf("host=lab user=secu password='a %s' dbname=x", pw)
  )
  for (url in wrong) {
    expect_no_match(memory_redact_url(url), pw, fixed = TRUE)
    err <- expect_error(dcf_memory(url), class = "dcf_error_memory_url")
    expect_no_match(conditionMessage(err), pw, fixed = TRUE)
  }
  expect_identical(memory_redact_url(wrong[[1]]), "postgresql:/secu:****@127.0.0.1:5541/secdb")
  expect_identical(memory_redact_url(wrong[[3]]),
                   "jdbc:postgresql://secu:****@127.0.0.1:5541/secdb")
  # libpq decodes a parameter's key: "pass%77ord" is its password.
  encoded <- sprintf("postgresql://dcf@127.0.0.1:1/db?sslmode=disable&pass%%77ord=%s", pw)
  expect_identical(memory_redact_url(encoded),
                   "postgresql://dcf@127.0.0.1:1/db?sslmode=disable&pass%77ord=****")
  memory <- structure(list2env(list(dialect = "postgres", url = encoded)), class = "dcf_memory")
  expect_no_match(memory_dialect(memory)$describe(memory), pw, fixed = TRUE)
  # What holds no password is left as it is; a SQLite path is a path.
  for (url in c("postgresql://robot@lab:5432/db", "postgresql://u@[::1]:5432/db",
                "postgresql://h/db?options=-csearch_path%3Ddcf", "sqlite:///tmp/a:b@c.sqlite")) {
    expect_identical(memory_redact_url(url), url)
  }
})

test_that("the driver's message is shown as it is, braces included, under its own class", {
  spec <- list(dialect = "postgres", url = "postgresql://dcf@h/x", args = list())
  for (db in c("lab{\"a\": 1}", "lab{Sys.getenv('HOME')}", "{spec$url}")) {
    e <- simpleError(sprintf('FATAL:  database "%s" does not exist', db))
    err <- expect_error(abort_memory_open(e, spec, NULL), class = "dcf_error_memory_setup")
    expect_match(conditionMessage(err), db, fixed = TRUE)
  }
  e <- simpleError("could not connect: {nope}")
  err <- expect_error(abort_memory_open(e, spec, NULL), class = "dcf_error_memory_connect")
  expect_match(conditionMessage(err), "{nope}", fixed = TRUE)
})

test_that("a PostgreSQL database name holding braces is refused literally, as setup", {
  url <- Sys.getenv("DCF_TEST_POSTGRES_URL")
  skip_if(!nzchar(url), "DCF_TEST_POSTGRES_URL is not set")
  for (db in c("lab{\"a\": 1}", "lab{Sys.getenv('HOME')}", "{spec$args$password}")) {
    bad <- sub("/([^/?]+)(\\?|$)", paste0("/", memory_url_encode(db), "\\2"), url)
    err <- expect_error(dcf_memory(bad), class = "dcf_error_memory_setup")
    expect_match(conditionMessage(err), db, fixed = TRUE)
    expect_no_match(conditionMessage(err), "dcf-test-password", fixed = TRUE)
  }
})

test_that("a SQLite path longer than SQLite takes is a lasting error that names the limit", {
  dir <- withr::local_tempdir()
  long <- file.path(normalizePath(dir), paste(rep(strrep("d", 100), 4), collapse = "/"))
  dir.create(long, recursive = TRUE)
  # The longest path SQLite opens, and one byte more.
  room <- sqlite_max_path_bytes - nchar(long, "bytes") - 1L
  err <- expect_error(dcf_memory(paste0("sqlite://", file.path(long, strrep("m", room + 1L)))),
                      "at most 504", class = "dcf_error_memory_setup")
  expect_match(conditionMessage(err), "512 bytes")
  expect_identical(cli_exit_status(err), 2L)
  expect_no_error(dcf_memory_close(dcf_memory(paste0("sqlite://", file.path(long, strrep("m", room))))))
})

test_that("a memory this user may read but not write beside opens read-only, quietly", {
  skip_on_os("windows")
  # Outside R's own temporary folder, which only this user may enter.
  dir <- withr::local_tempdir(tmpdir = "/tmp")
  Sys.chmod(dir, "0755")
  url <- paste0("sqlite://", dir, "/m.sqlite")
  memory <- dcf_memory(url)
  memory_run_start(memory, test_run_info())
  dcf_memory_close(memory)
  expect_false(file.exists(file.path(dir, "m.sqlite-shm")))
  read <- function(pkg, url) {
    if (nzchar(pkg)) {
      pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE, attach_testthat = FALSE)
    } else {
      library(dcf)
    }
    ns <- asNamespace("dcf")
    memory <- ns$memory_open_read_only(url)
    # `dcf status` reads too.
    utils::capture.output(status <- suppressMessages(
      ns$dcf_cli(c("status", "--run", "1", "--memory", url))))
    paste(nrow(ns$dcf_runs(memory)), status)
  }
  if (identical(unname(Sys.info()[["effective_user"]]), "root")) {
    # Root writes anywhere: another user reads.
    skip_if(!nzchar(Sys.which("runuser")), "no runuser to read as another user")
    script <- file.path(dir, "read.R")
    writeLines(c(paste("read <-", paste(deparse(read), collapse = "\n")),
                 sprintf("cat(read(%s, %s))", deparse(dcf_source_path()), deparse(url))),
               script)
    Sys.chmod(script, "0644")
    out <- suppressWarnings(system2("runuser", c("-u", "nobody", "--", "env", "HOME=/tmp",
                                                 file.path(R.home("bin"), "Rscript"),
                                                 "--vanilla", script),
                                    stdout = TRUE, stderr = TRUE))
    expect_identical(out, "1 0")
  } else {
    Sys.chmod(dir, "0555")
    withr::defer(Sys.chmod(dir, "0755"))
    expect_no_warning(n <- read("", url))
    expect_identical(n, "1 0")
  }
})

test_that("a memory this user may read but not write is a setup error when opened to record", {
  open_to_record <- function(ns, url) {
    e <- tryCatch({
      memory <- ns$dcf_memory(url)
      ns$memory_run_start(memory, list(task = "t", space = ns$dcf_space(a = c(0, 1)),
                                       strategy = "raw", seed = 1L, budget = ns$dcf_budget()))
    }, error = identity)
    c(class(e)[[1]], ns$cli_exit_status(e), cli::ansi_strip(conditionMessage(e)))
  }
  expect_refused <- function(out, class, unwritable) {
    expect_identical(out[1:2], c(class, "2"))
    text <- gsub("\\s+", " ", paste(out[-(1:2)], collapse = " "))
    expect_match(text, "its file, or the folder that holds it, can't be written by this user")
    if (!is.null(unwritable)) expect_match(text, paste0("This user can't write .*", unwritable))
    expect_match(text, "give this user write permission")
  }
  # Its folder read-only: SQLite can't make the -shm file it reads a WAL file by.
  for (version in c(1L, memory_schema_known())) {
    file <- local_old_memory_file(version)
    out <- run_without_write(c(dirname(file), file), open_to_record, paste0("sqlite://", file))
    expect_refused(out, "dcf_error_memory_setup", dirname(file))
  }
  # The file read-only in a folder this user may write, old or current: refused before
  # SQLite opens it (it would leave -wal and -shm files of this user's there).
  for (version in c(1L, memory_schema_known())) {
    file <- local_old_memory_file(version)
    out <- run_without_write(file, open_to_record, paste0("sqlite://", file),
                             writable = dirname(file))
    expect_refused(out, "dcf_error_memory_setup", file)
    expect_identical(list.files(dirname(file)), basename(file))
  }
})

test_that("a reader who can't write a memory leaves nothing beside it for its owner to trip on", {
  file <- local_old_memory_file(memory_schema_known())
  memory <- local_memory(paste0("sqlite://", file))
  memory_run_start(memory, test_run_info(task = "watched"))
  dcf_memory_close(memory)
  expect_identical(list.files(dirname(file)), basename(file))
  read <- function(ns, url) {
    memory <- ns$memory_open_read_only(url)
    runs <- ns$dcf_runs(memory)
    ns$dcf_memory_close(memory)
    c(runs$task, list.files(dirname(sub("^sqlite://", "", url))))
  }
  # In a folder this reader may write, SQLite would make a -shm file of the reader's, and
  # the owner's next write would fail on it.
  out <- run_without_write(file, read, paste0("sqlite://", file), writable = dirname(file))
  expect_identical(utils::tail(out, 2L), c("watched", basename(file)))
  expect_identical(list.files(dirname(file)), basename(file))
  memory <- local_memory(paste0("sqlite://", file))
  expect_no_error(memory_run_start(memory, test_run_info(task = "still recording")))
})

test_that("a reader who can't write an older memory hears who can upgrade it", {
  err <- expect_error(memory_check_schema_current(1L, 4L, NULL, unwritable = "/lab/m.sqlite"),
                      class = "dcf_error_schema")
  expect_match(conditionMessage(err), "can't write .*/lab/m.sqlite.*the account that records")
  err <- expect_error(memory_check_schema_current(1L, 4L, NULL), class = "dcf_error_schema")
  expect_match(conditionMessage(err), "^.*\n.*Open it once with")
})

test_that("a relative data folder is refused by name before any folder is made", {
  dir <- withr::local_tempdir()
  withr::local_dir(dir)
  for (var in c("R_USER_DATA_DIR", "XDG_DATA_HOME")) {
    env <- c(DCF_MEMORY_URL = "", R_USER_DATA_DIR = "", XDG_DATA_HOME = "")
    env[[var]] <- "rdata"
    withr::local_envvar(env)
    err <- expect_error(dcf_memory(), "must be an absolute path",
                        class = "dcf_error_memory_setup")
    expect_match(conditionMessage(err), var, fixed = TRUE)
    expect_identical(list.files(dir), character())
  }
})

test_that("an error from a URL written into the call shows no password in its call", {
  err <- tryCatch(dcf_memory("postgresql://secu:ZQSECRETPW42@127.0.0.1:1/secdb"), error = identity)
  expect_s3_class(err, "dcf_error_memory_connect")
  expect_no_match(paste(deparse(conditionCall(err)), collapse = ""), "ZQSECRETPW42")
  expect_match(paste(deparse(conditionCall(err)), collapse = ""), "dcf_memory", fixed = TRUE)
  err <- tryCatch(dcf_memory("postgresql:/secu:ZQSECRETPW42@h/db"), error = identity)
  expect_s3_class(err, "dcf_error_memory_url")
  expect_no_match(paste(deparse(conditionCall(err)), collapse = ""), "ZQSECRETPW42")
})

test_that("the default memory's folder is private", {
  skip_on_os("windows")
  data <- withr::local_tempdir()
  withr::local_envvar(DCF_MEMORY_URL = "", R_USER_DATA_DIR = data)
  umask <- Sys.umask("022")
  withr::defer(Sys.umask(umask))
  memory_default_url()
  expect_identical(format(file.mode(file.path(data, "R", "dcf"))), "700")
  expect_identical(format(file.mode(file.path(data, "R"))), "755")
})

test_that("tools/start-postgres.sh starts a server in a folder whose name holds a space", {
  script <- file.path(dcf_source_path(), "tools", "start-postgres.sh")
  skip_if(!nzchar(dcf_source_path()) || !file.exists(script), "not a source checkout")
  skip_if(!length(Sys.glob("/usr/lib/postgresql/*/bin/initdb")), "no PostgreSQL server")
  skip_on_cran()
  # Outside R's own temporary folder, which the server's user (as root: postgres) can't enter.
  dir <- file.path(withr::local_tempdir(tmpdir = "/tmp"), "pg dir 'q'")
  port <- as.character(20000L + Sys.getpid() %% 10000L)
  env <- c(paste0("DCF_PG_DIR=", shQuote(dir)), paste0("DCF_PG_PORT=", port))
  withr::defer(system2("env", c(env, "bash", shQuote(script), "stop"), stdout = FALSE,
                       stderr = FALSE))
  out <- suppressWarnings(system2("env", c(env, "bash", shQuote(script)), stdout = TRUE,
                                  stderr = TRUE))
  expect_null(attr(out, "status"))
  expect_match(out[length(out)], paste0("^postgresql://.*:", port, "/"))
})

test_that("a closed memory, or no memory where one is needed, is a slip refused before any evaluation", {
  memory <- local_memory()
  dcf_memory_close(memory)
  calls <- 0
  count <- function(x) {
    calls <<- calls + 1
    sum(x)
  }
  space <- dcf_space(a = c(0, 1), b = c(0, 1))
  closed <- expect_error(dcf_optimize(count, space = space, memory = memory, progress = FALSE),
                         "has been closed.*Open it again", class = "dcf_error_argument")
  expect_false(inherits(closed, "dcf_error_memory"))
  expect_error(dcf_runs(memory), class = "dcf_error_argument")
  expect_error(dcf_optimize(count, space = space, memory = "memory.sqlite"),
               "must be `NULL` or a memory", class = "dcf_error_argument")
  expect_error(dcf_resume(1, count, memory = NULL), class = "dcf_error_argument")
  expect_error(dcf_resume(1, 3, memory = local_memory()), "a function or a `dcf_objective",
               class = "dcf_error_objective")
  expect_identical(calls, 0)
})
