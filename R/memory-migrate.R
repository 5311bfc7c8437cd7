# The memory's schema: numbered SQL migrations in inst/sql/, each applied and recorded in
# the schema_version table in one transaction.

memory_migrations <- function() {
  dir <- system.file("sql", package = "dcf")
  files <- sort(list.files(dir, pattern = "^[0-9]{3}-.+[.]sql$"))
  data.frame(
    version = as.integer(substr(files, 1L, 3L)),
    name = sub("[.]sql$", "", files),
    path = file.path(dir, files)
  )
}

memory_schema_known <- function() max(memory_migrations()$version)

# The versions recorded in schema_version, in order; none for a database that has never
# held a memory.
memory_schema_versions <- function(memory) {
  if (!DBI::dbExistsTable(memory$con, "schema_version")) return(integer())
  sort(as.integer(db_get(memory, "SELECT version FROM schema_version")$version))
}

# 0 for a database that has never held a memory.
memory_schema_version <- function(memory) {
  applied <- memory_schema_versions(memory)
  if (length(applied)) max(applied) else 0L
}

# Reads the recorded versions and refuses a memory this dcf can't write (a newer dcf's, or
# one with versions missing below its latest); returns the latest version. Reads only: a
# refused memory is left byte for byte as it was.
memory_check_schema_of <- function(memory, call = rlang::caller_env()) {
  applied <- memory_do(memory, function() memory_schema_versions(memory), call = call)
  memory_check_schema_versions(applied, call)
}

memory_check_schema_versions <- function(applied, call) {
  current <- if (length(applied)) max(applied) else 0L
  memory_check_schema(current, memory_schema_known(), call)
  memory_check_schema_gaps(applied, memory_migrations(), call)
  current
}

memory_migrate <- function(memory, call = rlang::caller_env()) {
  migrations <- memory_migrations()
  current <- memory_check_schema_of(memory, call)
  for (i in which(migrations$version > current)) {
    memory_do(memory, function() memory_apply_migration(memory, migrations[i, ], call),
              transaction = TRUE, call = call)
  }
  invisible(memory)
}

# A database without dcf's schema is taken for an empty one and given it; one that holds
# tables of the names dcf would create belongs to another program (or is another program's
# copy of them), and is left alone: refused (dcf_error_schema) with an error that says so.
# Checked under the migration lock (memory_apply_migration()): read before it, the tables
# another dcf process was creating at that moment looked like another program's.
memory_check_foreign <- function(memory, migrations, call) {
  sql <- unlist(lapply(migrations$path, readLines))
  names <- unique(sub("^CREATE TABLE (IF NOT EXISTS )?([A-Za-z_]+).*$", "\\2",
                      grep("^CREATE TABLE", sql, value = TRUE)))
  taken <- names[vapply(names, function(n) DBI::dbExistsTable(memory$con, n), logical(1))]
  if (length(taken)) abort_memory_not_dcf(memory$url, taken, call)
}

abort_memory_not_dcf <- function(url, tables, call) {
  dcf_abort(c("{.val {memory_redact_url(url)}} is not a dcf memory: it holds {cli::qty(length(tables))}table{?s} {.field {tables}} but no dcf schema.",
              i = "Give dcf a database (or SQLite file) of its own."),
            class = "schema", call = call)
}

# Migrations are applied in order, so a memory's versions run 1, 2, ... without a gap. One
# with a gap (versions 1 and 4) was made by a development dcf (before 0.1.0) whose numbers
# meant other changes: it lacks the columns of the versions it skips, and every query on
# them would fail. Applying them is no mend (its tables are not what this dcf's migrations
# expect), so it is refused, and never modified.
memory_check_schema_gaps <- function(applied, migrations, call) {
  below <- migrations[migrations$version < max(c(applied, 0L)), ]
  missing <- below$name[!below$version %in% applied]
  if (!length(missing)) return(invisible())
  dcf_abort(c("This memory's schema is not one this dcf made: it records {cli::qty(length(applied))}version{?s} {applied}, but not {cli::qty(length(missing))}migration{?s} {.val {missing}} below them.",
              i = "It was made by a development version of dcf (before 0.1.0) whose migrations differ from this dcf's; dcf leaves it as it is.",
              i = "Give this dcf a new memory; read this one with the dcf that made it."),
            class = "schema", call = call)
}

memory_check_schema <- function(current, known, call) {
  if (current > known) {
    dcf_abort(c("This memory's schema (version {current}) is newer than this dcf knows ({known}).",
                i = "Update dcf to open it; dcf never downgrades a memory."),
              class = "schema", call = call)
  }
}

# Run inside a transaction. Several processes may open a new memory at once: PostgreSQL
# takes an advisory lock, SQLite's BEGIN IMMEDIATE already serialises writers; then the
# version is read again and a migration another process applied meanwhile is skipped.
memory_apply_migration <- function(memory, migration, call) {
  memory_dialect(memory)$lock_migrations(memory)
  db_exec(memory, paste(
    "CREATE TABLE IF NOT EXISTS schema_version (",
    "version INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_at DOUBLE PRECISION NOT NULL)"
  ))
  current <- memory_check_schema_versions(memory_schema_versions(memory), call)
  if (current >= migration$version) return(invisible(FALSE))
  if (current == 0L) memory_check_foreign(memory, memory_migrations(), call)
  for (statement in memory_sql_statements(migration$path, memory$dialect)) {
    db_exec(memory, statement)
  }
  db_exec(memory, paste("INSERT INTO schema_version (version, name, applied_at) VALUES ($1, $2,",
                        memory_dialect(memory)$now_sql, ")"),
          list(migration$version, migration$name))
  invisible(TRUE)
}

# A migration file's statements for one dialect: whole-line comments dropped, statements
# split at semicolons that end a line, {{id}} replaced by the dialect's generated key.
memory_sql_statements <- function(path, dialect) {
  lines <- readLines(path, warn = FALSE)
  lines <- lines[!grepl("^\\s*--", lines)]
  id <- memory_dialect(dialect)$id_column
  sql <- gsub("{{id}}", id, paste(lines, collapse = "\n"), fixed = TRUE)
  statements <- trimws(strsplit(sql, ";[ \t]*(\n|$)")[[1]])
  statements[nzchar(statements)]
}
