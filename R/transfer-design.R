# Transfer learning: turning a reference task's optimised parameter sets into
# the last points of a new run's initial design.

# `best_real`: optimised sets of the reference on the real scale, best first,
# one column per parameter of `space` (extra columns are ignored). Returns the
# first `n` as normalised points inside the run's search box `box`, with notes
# on what happened.
#
# Rule for points outside the box (ml+tl: the reference's optimum can lie
# outside its own reduced bounds, and mlrMBO rejects infeasible design
# points): each coordinate is clamped to the box, the nearest feasible point,
# and the run records which points were moved. Points that clamp onto one spot
# (a box or a narrower space that excludes the reference's optimum: they all
# land on its nearest corner) are evaluated once, the first of them kept: a
# repeated design point teaches the surrogate nothing, and the Latin hypercube
# fills the freed slots, as it does when fewer points are available.
#
# `rows` gives, for each point returned, its row of `best_real`.
transfer_design_points <- function(best_real, space, box, n) {
  ids <- space_names(space)
  notes <- character()
  empty <- matrix(numeric(), 0L, length(ids), dimnames = list(NULL, ids))
  if (n == 0L) return(list(points = empty, notes = notes, rows = integer()))
  available <- if (is.null(best_real)) 0L else nrow(best_real)
  if (available < n) {
    notes <- c(notes, sprintf("%d of %d transfer points available; the Latin hypercube fills the rest",
                              available, n))
  }
  if (available == 0L) return(list(points = empty, notes = notes, rows = integer()))
  missing <- setdiff(ids, names(best_real))
  if (length(missing)) {
    dcf_abort("The reference's parameter sets lack {.field {missing}}.", class = "reference")
  }
  u <- as.matrix(space_to_unit(space, best_real[seq_len(min(n, available)), ids, drop = FALSE]))
  clamped <- pmin(pmax(u, matrix(box$lower[ids], nrow(u), length(ids), byrow = TRUE)),
                  matrix(box$upper[ids], nrow(u), length(ids), byrow = TRUE))
  moved <- which(rowSums(abs(clamped - u) > 1e-12) > 0)
  if (length(moved)) {
    notes <- c(notes, sprintf("transfer point %s clamped into the search box",
                              paste(moved, collapse = ", ")))
  }
  dimnames(clamped) <- list(NULL, ids)
  repeated <- repeated_points(clamped)
  if (any(repeated)) {
    which_ones <- paste(which(repeated), collapse = ", ")
    notes <- c(notes, paste0(
      if (sum(repeated) == 1L) sprintf("transfer point %s repeats an earlier one", which_ones)
      else sprintf("transfer points %s repeat earlier ones", which_ones),
      ": evaluated once, the Latin hypercube fills the rest"))
  }
  list(points = clamped[!repeated, , drop = FALSE], notes = notes, rows = which(!repeated))
}

# Rows of a matrix of normalised points that repeat an earlier row within `tol` in every
# coordinate.
repeated_points <- function(points, tol = 1e-9) {
  out <- logical(nrow(points))
  for (i in seq_len(nrow(points))[-1L]) {
    earlier <- points[seq_len(i - 1L), , drop = FALSE][!out[seq_len(i - 1L)], , drop = FALSE]
    gap <- abs(sweep(earlier, 2, points[i, ]))
    out[i] <- any(apply(gap <= tol, 1, all))
  }
  out
}
