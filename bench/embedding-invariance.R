# How far a library part's PointNet embedding moves when the part is resampled, turned 90
# degrees about z, or given as a denser cloud (20,000 points) embedded whole or through
# dcf_embed()'s fixed subsample of 1,024: the figures ?dcf_embed quotes. Run from the
# package root (about 3 minutes on 2 cores):
#   Rscript bench/embedding-invariance.R
# Writes bench/results/embedding-invariance.md.

pkgload::load_all(quiet = TRUE)
if (!dcf_has_torch()) stop("Python with numpy and torch is needed: ", python_in_use())

lib <- dcf_library()
turn_z <- function(degrees) {
  a <- degrees * pi / 180
  matrix(c(cos(a), sin(a), 0, -sin(a), cos(a), 0, 0, 0, 1), 3)
}
distance <- function(a, b) sqrt(sum((a - b)^2))

moves <- t(vapply(seq_len(nrow(lib)), function(i) {
  cloud <- dcf_sample_mesh(lib$file[[i]], seed = 1)
  resampled <- dcf_sample_mesh(lib$file[[i]], seed = 2)
  dense <- dcf_sample_mesh(lib$file[[i]], n = 20000, seed = 3)
  e <- dcf_embed(list(cloud, resampled, cloud %*% turn_z(90)))
  c(resample = distance(e[1, ], e[2, ]), turn_90 = distance(e[1, ], e[3, ]),
    dense_whole = distance(e[1, ], dcf_embed(dense, max_points = 20000)[1, ]),
    dense_subsampled = distance(e[1, ], dcf_embed(dense)[1, ]))
}, numeric(4)))
rownames(moves) <- lib$name
print(round(moves, 2))

range_row <- apply(moves, 2, function(x) sprintf("%.1f-%.1f", min(x), max(x)))
md <- c("# How far an embedding moves (bench/embedding-invariance.R)", "",
        paste("Distance from a library part's 1,024-point cloud (seed 1) to: another sample",
              "(seed 2), the same cloud turned 90 degrees about z, and 20,000 points of the",
              "part embedded whole or through dcf_embed()'s fixed 1,024-point subsample."), "",
        knitr::kable(cbind(part = rownames(moves), as.data.frame(round(moves, 2))),
                     row.names = FALSE),
        "", paste0("Range: ", paste(names(range_row), range_row, collapse = "; "), "."))
dir.create("bench/results", showWarnings = FALSE)
writeLines(md, "bench/results/embedding-invariance.md")
