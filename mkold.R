suppressMessages(library(dcf)); library(DBI)
src <- dbConnect(RSQLite::SQLite(), "/tmp/sweep-memory/old_src.sqlite")
for (ver in 1:3) {
path <- sprintf("/tmp/sweep-memory/old_v%d.sqlite", ver); unlink(paste0(path, c("", "-wal", "-shm")))
con <- dbConnect(RSQLite::SQLite(), path)
mig <- dcf:::memory_migrations()
dbExecute(con, "CREATE TABLE schema_version (version INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_at DOUBLE PRECISION NOT NULL)")
for (i in seq_len(ver)) {
  for (s in dcf:::memory_sql_statements(mig$path[i], "sqlite")) dbExecute(con, s)
  dbExecute(con, "INSERT INTO schema_version VALUES (?, ?, ?)", list(mig$version[i], mig$name[i], 0))
}
for (tb in c("objects", "tasks", "runs", "evaluations", "results")) {
  cols <- intersect(dbListFields(con, tb), dbListFields(src, tb))
  d <- dbGetQuery(src, paste("SELECT", paste(cols, collapse=","), "FROM", tb))
  if (nrow(d)) dbAppendTable(con, tb, d)
}
cat(ver, ":", dbGetQuery(con, "select run_id, status from runs")$status, dbGetQuery(con, "select count(*) n from evaluations")$n, "\n")
dbDisconnect(con)
}
