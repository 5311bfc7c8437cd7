# Paired Wilcoxon signed-rank test of method `a` against method `b` over objects, from a
# matrix of per-object means (objects x methods), as bench/guard-paired.R and
# bench/guard-box.R report it: the means, their difference, the objects where `a` is
# better, and the p-value for `alternative`.
paired_over_objects <- function(per_object, a, b, alternative) {
  x <- per_object[, a]
  y <- per_object[, b]
  data.frame(comparison = paste(a, "vs", b), alternative = alternative,
             mean_a = mean(x), mean_b = mean(y), diff = mean(x - y), wins = sum(x > y),
             p_value = suppressWarnings(stats::wilcox.test(x, y, paired = TRUE,
                                                           alternative = alternative)$p.value))
}
