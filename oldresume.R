source("/tmp/sweep-memory/common.R")
f <- dcf_objective(function(x) obj2(x), sp2, id = "toy2")
for (ver in 1:3) {
  m <- dcf_memory(sprintf("sqlite:///tmp/sweep-memory/old_v%d.sqlite", ver))
  cat("v", ver, "->", format(m), "\n")
  print(dcf_runs(m)[, c("run_id","status","n_evaluations","objective")])
  print(tryCatch(nrow(dcf:::memory_runs_resumable(m)), error=function(e) conditionMessage(e)))
  r <- tryCatch(dcf_resume(1, f, memory = m), error = function(e) e)
  if (inherits(r, "error")) cat("resume ERR", class(r)[1], conditionMessage(r), "\n") else cat("resumed ->", nrow(as.data.frame(r)), dcf_runs(m)$status, "\n")
}
