# Paired Wilcoxon signed-rank test of method `a` against method `b` over objects, from a
# matrix of per-object means (objects x methods), as bench/guard-paired.R and
# bench/guard-box.R report it: the means, their difference, the objects where `a` is
# better, and the p-value for `alternative`.
paired_over_objects <- function(per_object, a, b, alternative) {
  x <- per_object[, a]
  y <- per_object[, b]
  data.frame(comparison = paste(a, "vs", b), alternative = alternative,
             mean_a = mean(x), mean_b = mean(y), diff = mean(x - y), wins = sum(x > y),
             p_value = dcf:::paired_signed_rank(x, y, alternative))
}

# The results of a paired benchmark, as bench/guard-paired.R, bench/guard-box.R and
# bench/top-box.R write them: the runs to `<out>.csv`, and to `<out>.md` a title, a line
# saying what ran, the per-object means (rounded to 0.1) and the tests.
write_paired_results <- function(results, per_object, tests, out, title, summary) {
  print(round(per_object, 1))
  print(tests, digits = 3, row.names = FALSE)
  dir.create(dirname(out), showWarnings = FALSE, recursive = TRUE)
  utils::write.csv(results, paste0(out, ".csv"), row.names = FALSE)
  md <- c(paste0("# ", title), "", summary, "",
          knitr::kable(cbind(target = rownames(per_object), as.data.frame(round(per_object, 1))),
                       row.names = FALSE),
          "", knitr::kable(tests, digits = 4, row.names = FALSE))
  writeLines(md, paste0(out, ".md"))
}
