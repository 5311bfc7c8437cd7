test_memory("a new memory gets every migration, recorded once", {
  expect_identical(memory_schema_version(memory), memory_schema_known())
  versions <- DBI::dbGetQuery(memory$con, "SELECT version, name FROM schema_version")
  expect_identical(versions$version, memory_migrations()$version)
  tables <- DBI::dbListTables(memory$con)
  expect_true(all(c("objects", "tasks", "runs", "evaluations", "results", "bounds") %in% tables))

  memory_migrate(memory)
  expect_identical(nrow(DBI::dbGetQuery(memory$con, "SELECT * FROM schema_version")),
                   nrow(versions))
})

test_memory("a memory from a newer dcf is refused with dcf_error_schema", {
  DBI::dbExecute(memory$con, paste(
    "INSERT INTO schema_version (version, name, applied_at) VALUES ($1, $2, $3)"
  ), params = list(memory_schema_known() + 1L, "999-from-the-future", 0))
  reopen <- if (is.null(url) || url == "sqlite::memory:") memory$con else url
  expect_error(dcf_memory(reopen), class = "dcf_error_schema")
})

test_memory("a memory whose versions have a gap is refused, naming the missing migrations", {
  # As a development dcf (before 0.1.0) left it: versions 1 and 4, without 2 and 3's columns.
  DBI::dbExecute(memory$con, "DELETE FROM schema_version WHERE version IN (2, 3)")
  reopen <- if (is.null(url) || url == "sqlite::memory:") memory$con else url
  err <- expect_error(dcf_memory(reopen), "not one this dcf made", class = "dcf_error_schema")
  expect_match(conditionMessage(err), "002-run-record.*003-ownership")
  expect_match(conditionMessage(err), "new memory")
  expect_identical(DBI::dbGetQuery(memory$con, "SELECT version FROM schema_version")$version,
                   c(1L, 4L))
  if (!is.null(url) && url != "sqlite::memory:") {
    expect_error(memory_open_read_only(url), "not one this dcf made", class = "dcf_error_schema")
  }
})

test_that("a memory dcf refuses for its schema is left byte for byte as it was", {
  newer <- sprintf("INSERT INTO schema_version VALUES (%d, '999-future', 0)",
                   memory_schema_known() + 995L)
  gap <- "DELETE FROM schema_version WHERE version IN (2, 3)"
  for (sql in c(newer, gap)) {
    path <- local_refused_memory_file(sql)
    before <- tools::md5sum(path)
    expect_error(dcf_memory(paste0("sqlite://", path)), class = "dcf_error_schema")
    expect_identical(tools::md5sum(path), before)
    expect_identical(list.files(dirname(path)), "memory.sqlite")
    con <- DBI::dbConnect(RSQLite::SQLite(), path, flags = RSQLite::SQLITE_RO)
    expect_identical(DBI::dbGetQuery(con, "PRAGMA journal_mode")[[1]], "delete")
    DBI::dbDisconnect(con)
  }
})

test_memory("a reader refuses an older memory it can't upgrade, and says how to", {
  skip_if(is.null(url))
  dcf_optimize(function(x) sum(x), space = dcf_space(a = c(0, 1), b = c(0, 1)), task = "t",
               budget = dcf_budget(init = 4, infill = 1, final = 1), seed = 1, memory = memory)
  # As dcf 0.1.0 left it, for the schema's record (its columns are the reader's trouble).
  applied <- DBI::dbGetQuery(memory$con, "SELECT * FROM schema_version WHERE version > 1")
  DBI::dbExecute(memory$con, "DELETE FROM schema_version WHERE version > 1")
  err <- expect_error(memory_open_read_only(url), "older than this dcf", class = "dcf_error_schema")
  expect_match(conditionMessage(err), "dcf_memory")
  DBI::dbAppendTable(memory$con, "schema_version", applied)
  reader <- memory_open_read_only(url)
  withr::defer(dcf_memory_close(reader))
  expect_identical(dcf_runs(reader)$status, "finished")
}, shared = TRUE)

test_that("another program's database is refused, and left as it was", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  con <- DBI::dbConnect(RSQLite::SQLite(), path)
  DBI::dbExecute(con, "CREATE TABLE runs (x INTEGER)")
  DBI::dbDisconnect(con)
  expect_error(dcf_memory(paste0("sqlite://", path)), "not a dcf memory: it holds table runs",
               class = "dcf_error_schema")
  con <- DBI::dbConnect(RSQLite::SQLite(), path)
  withr::defer(DBI::dbDisconnect(con))
  expect_identical(DBI::dbListTables(con), "runs")
  expect_identical(DBI::dbGetQuery(con, "PRAGMA journal_mode")[[1]], "delete")
})

test_that("a database of another program's tables is refused, not given dcf's", {
  path <- withr::local_tempfile(fileext = ".sqlite")
  con <- DBI::dbConnect(RSQLite::SQLite(), path)
  withr::defer(DBI::dbDisconnect(con))
  DBI::dbExecute(con, "CREATE TABLE users (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT)")
  DBI::dbExecute(con, "INSERT INTO users (name) VALUES ('alice')")
  expect_error(dcf_memory(paste0("sqlite://", path)), "not a dcf memory: it holds table users",
               class = "dcf_error_schema")
  expect_identical(DBI::dbListTables(con), c("sqlite_sequence", "users"))
  expect_identical(DBI::dbGetQuery(con, "PRAGMA journal_mode")[[1]], "delete")
  # An empty file is a new memory, and a memory opens again.
  fresh <- withr::local_tempfile(fileext = ".sqlite")
  file.create(fresh)
  dcf_memory_close(dcf_memory(paste0("sqlite://", fresh)))
  expect_s3_class(local_memory(paste0("sqlite://", fresh)), "dcf_memory")
})

test_that("the schema error says what to do", {
  expect_snapshot(memory_check_schema(7L, 1L, NULL), error = TRUE)
})

test_that("migration files split into statements for each dialect", {
  path <- memory_migrations()$path[[1]]
  sqlite <- memory_sql_statements(path, "sqlite")
  postgres <- memory_sql_statements(path, "postgres")
  expect_length(sqlite, length(postgres))
  expect_true(any(grepl("AUTOINCREMENT", sqlite)))
  expect_true(any(grepl("GENERATED BY DEFAULT AS IDENTITY", postgres)))
  expect_false(any(grepl("{{id}}", c(sqlite, postgres), fixed = TRUE)))
  expect_false(any(grepl("^--", c(sqlite, postgres))))
  expect_true(all(grepl("^CREATE (TABLE|INDEX) ", sqlite)))
})

test_that("migrations are numbered files with distinct versions", {
  migrations <- memory_migrations()
  expect_gte(nrow(migrations), 1L)
  expect_false(anyDuplicated(migrations$version) > 0L)
  expect_identical(migrations$version[[1]], 1L)
})
