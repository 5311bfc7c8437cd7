# Kriging cost on this machine's BLAS: the surrogate fit of one infill step of a grasp run
# (DiceKriging::km, Matern 3/2, nugget estimated, as dcf_settings() configures it) on 40
# points in 9 dimensions, and a prediction at 1,000 points. Run from the package root:
#   Rscript bench/kriging.R
# Compare BLAS libraries with `update-alternatives --display libblas.so.3-x86_64-linux-gnu`.

set.seed(1)
d <- 9
x <- as.data.frame(matrix(stats::runif(40 * d), 40, d))
y <- apply(x, 1, function(u) 100 * exp(-sum((u - 0.6)^2)) + stats::rnorm(1, sd = 5))
newdata <- as.data.frame(matrix(stats::runif(1000 * d), 1000, d))
names(newdata) <- names(x)

fit <- function() {
  set.seed(2)  # the same optimiser start each time: time the BLAS, not the start
  DiceKriging::km(design = x, response = y, covtype = "matern3_2", nugget.estim = TRUE,
                  control = list(trace = FALSE), multistart = 1)
}
invisible(fit())
fits <- vapply(1:10, function(i) system.time(fit())[["elapsed"]], numeric(1))
model <- fit()
preds <- vapply(1:10, function(i) {
  system.time(DiceKriging::predict(model, newdata, type = "UK"))[["elapsed"]]
}, numeric(1))
maps <- readLines("/proc/self/maps", warn = FALSE)
blas <- unique(sub("^.* ", "", grep("libblas|openblas", maps, value = TRUE)))
cat(sprintf("load average %s; BLAS: %s\n",
            paste(readLines("/proc/loadavg", warn = FALSE), collapse = " "),
            paste(blas, collapse = ", ")))
cat(sprintf("km fit (40 x 9): median %.1f ms; predict 1000 points: median %.1f ms\n",
            1000 * stats::median(fits), 1000 * stats::median(preds)))
