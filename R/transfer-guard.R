# The guarded strategy "auto": the paper's ML+TL (the reference's reduced box
# and its best points), made safe against a wrong reference. It searches the
# whole space but proposes inside a search box that it chooses from what the
# target itself says:
#
# 1. Insurance. The initial design keeps the 3 transferred points, but some of
#    its Latin hypercube points cover the whole space instead of the reduced
#    box, so the surrogate sees the space outside the box from the start.
# 2. Trust check, after the initial design. The transferred points must score
#    on the target like they scored on the reference, and the best point in
#    the reduced box (transferred or not) must not lose to the best insurance
#    point. If either fails, the reference is not trusted: infill proposals
#    come from the whole space, as in a raw run (with the design's points
#    kept in the surrogate).
# 3. Face check, during the infill. While the reduced box is trusted, an
#    incumbent (best observed point) on a face of the box that is not a face of
#    the space is evidence that the box cuts the optimum off: that face is
#    widened by the box's width in that parameter.
#
# Every decision is stored with its evidence in the details of the first
# evaluation that it shaped, so the memory holds it, and `run$guard` (shown by
# summary(run)), dcf_guard_decisions() and dcf_status() read it back from the
# evaluations. The decisions depend on the recorded evaluations only, so a
# context rebuilt from the memory (a resume, an ask) replays the checks already
# passed to restore the search box, without recording their decisions again.

guard_defaults <- list(
  # Latin hypercube points of the initial design drawn in the whole space.
  n_insurance = 3L,
  # The transferred points must keep this share of their reference score.
  keep_share = 0.5,
  # Infill iterations after which the incumbent is checked against the box.
  checkpoints = c(5L, 10L, 15L),
  # An incumbent this close to a face (as a share of the box's width) is on it.
  face_tolerance = 0.05
)

# The plan of an "auto" run: the whole space as the surrogate's domain, the
# reference's reduced box (`reduced`, on this task's normalised scale) as the
# first search box, the reference's best points (not clamped: the space is
# whole) with their scores on the reference.
guard_plan <- function(space, ref, reduced, budget, memory, notes = character()) {
  best <- reference_best_params(memory, ref, n = budget$transfer)
  transfer <- transfer_design_points(best, space, unit_box(space), budget$transfer)
  n <- nrow(transfer$points)
  plan <- new_plan(space, transfer_unit = transfer$points, reference = ref$name,
                   notes = c(notes, transfer$notes))
  plan$guard <- c(guard_defaults, list(
    reduced = reduced,
    reference_scores = if (n) best$final_mean[seq_len(n)] else numeric()
  ))
  guard_components(plan)
}

# The guard's parts of the loop (see run_optimization()): the initial design,
# the check after it, and the check before each infill proposal.
guard_components <- function(plan) {
  plan$hooks <- list(design = guard_initial_design, after_design = guard_trust_check,
                     before_infill = guard_face_check)
  plan
}

# Rebuilding the plan of a resumed "auto" run from what its start recorded.
guard_resumed_plan <- function(plan, recorded) {
  ids <- plan$ids
  unbox <- function(b) list(lower = stats::setNames(as.numeric(unlist(b$lower)), ids),
                            upper = stats::setNames(as.numeric(unlist(b$upper)), ids))
  g <- recorded
  plan$guard <- list(
    n_insurance = as.integer(unlist(g$n_insurance)), keep_share = as.numeric(unlist(g$keep_share)),
    checkpoints = as.integer(unlist(g$checkpoints)),
    face_tolerance = as.numeric(unlist(g$face_tolerance)),
    reduced = unbox(g$reduced), reference_scores = as.numeric(unlist(g$reference_scores))
  )
  guard_components(plan)
}

# What the run records at its start to replay the guard.
guard_record <- function(plan) {
  if (is.null(plan$guard)) return(NULL)
  list(guard = plan$guard)
}

# The initial design: Latin hypercube points in the reduced box, insurance
# points from a Latin hypercube of the whole space, then the transferred points.
guard_initial_design <- function(ctx) {
  g <- ctx$plan$guard
  ids <- ctx$plan$ids
  transfer <- ctx$plan$transfer_unit
  n_lhs <- ctx$budget$init - nrow(transfer)
  n_out <- min(g$n_insurance, max(n_lhs - 1L, 0L))
  n_in <- n_lhs - n_out
  points <- rbind(latin_hypercube_in_box(n_in, g$reduced, ids),
                  latin_hypercube_in_box(n_out, unit_box(ctx$space), ids), transfer)
  design <- as.data.frame(points)
  names(design) <- ids
  design$phase <- c(rep("init", n_lhs), rep("transfer", nrow(transfer)))
  ctx$guard_roles <- c(rep("box", n_in), rep("insurance", n_out), rep("transfer", nrow(transfer)))
  ctx$search$box <- g$reduced
  design
}

# After the initial design: trust the reference's box, or search the whole space.
guard_trust_check <- function(ctx) {
  g <- ctx$plan$guard
  design <- Filter(function(r) r$phase %in% c("init", "transfer"), ctx$records)
  scores <- vapply(design, function(r) r$score, numeric(1))
  roles <- ctx$guard_roles[seq_along(scores)]
  transferred <- scores[roles == "transfer"]
  in_box <- scores[roles %in% c("box", "transfer")]
  insurance <- scores[roles == "insurance"]
  kept <- if (length(transferred) && length(g$reference_scores)) {
    mean(transferred) / max(mean(g$reference_scores[seq_along(transferred)]), 1e-8)
  } else {
    NA_real_
  }
  transfer_holds <- is.na(kept) || kept >= g$keep_share
  box_holds <- length(insurance) == 0L || max(in_box) >= max(insurance)
  trusted <- transfer_holds && box_holds
  evidence <- list(
    transfer_target = mean(transferred), transfer_reference = mean(g$reference_scores),
    kept_share = kept, best_in_box = max(in_box),
    best_insurance = if (length(insurance)) max(insurance) else NA_real_
  )
  why <- c(if (!transfer_holds) sprintf(
             "the transferred points kept %.0f %% of their reference score (%.1f vs %.1f)",
             100 * kept, evidence$transfer_target, evidence$transfer_reference),
           if (!box_holds) sprintf("the best insurance point (%.1f) beat the reduced box (%.1f)",
                                   evidence$best_insurance, evidence$best_in_box))
  if (trusted) {
    ctx$search$box <- g$reduced
    action <- "trust"
    text <- sprintf("reference trusted: transferred points kept %.0f %% of their reference score, the box's best %.1f >= insurance's %.1f; infill in the reduced box",
                    100 * kept, evidence$best_in_box, evidence$best_insurance)
  } else {
    ctx$search$box <- unit_box(ctx$space)
    action <- "distrust"
    text <- sprintf("reference distrusted: %s; infill in the whole space",
                    paste(why, collapse = "; "))
  }
  guard_entry(ctx, check = "trust", action = action, after = length(design), evidence = evidence,
            text = text)
}

# Before an infill proposal: at each checkpoint, widen the faces of the
# search box that the incumbent sits on. Checkpoints already passed (a resumed
# run) are replayed on the evaluations that were there then.
guard_face_check <- function(ctx) {
  g <- ctx$plan$guard
  records <- Filter(function(r) r$phase != "final", ctx$records)
  n_design <- sum(vapply(records, function(r) r$phase %in% c("init", "transfer"), logical(1)))
  n_infill <- length(records) - n_design
  due <- setdiff(g$checkpoints[g$checkpoints <= n_infill], ctx$guard_done)
  out <- NULL
  for (cp in sort(due)) {
    ctx$guard_done <- c(ctx$guard_done, cp)
    out <- c(out, guard_widen_faces(ctx, records[seq_len(n_design + cp)], cp))
  }
  out
}

guard_widen_faces <- function(ctx, records, checkpoint) {
  box <- ctx$search$box
  full <- unit_box(ctx$space)
  if (isTRUE(all.equal(box, full))) return(NULL)
  ids <- ctx$plan$ids
  best <- best_observed_record(records)$unit[ids]
  width <- box$upper - box$lower
  tol <- ctx$plan$guard$face_tolerance * width
  low <- ids[best <= box$lower + tol & box$lower > full$lower]
  high <- ids[best >= box$upper - tol & box$upper < full$upper]
  if (length(low) + length(high) == 0L) return(NULL)
  new <- box
  new$lower[low] <- pmax(full$lower[low], box$lower[low] - width[low])
  new$upper[high] <- pmin(full$upper[high], box$upper[high] + width[high])
  ctx$search$box <- new
  faces <- c(if (length(low)) paste0(low, " lower"), if (length(high)) paste0(high, " upper"))
  text <- sprintf("after %d infill evaluations the incumbent (%.1f) sits on the %s face%s of the search box: widened",
                  checkpoint, best_observed_record(records)$score, paste(faces, collapse = ", "),
                  if (length(faces) > 1L) "s" else "")
  guard_entry(ctx, check = "face", action = "widen", after = length(records),
            evidence = list(faces = faces, incumbent = unname(best_observed_record(records)$score)),
            text = text)
}

# One decision, taken on the first `after` evaluations, for the details of the
# next evaluation. A check replayed on a rebuilt context (`after` is before its
# last record) restores the search box only: its decision is recorded already,
# with the evaluation it shaped.
guard_entry <- function(ctx, check, action, after, evidence, text) {
  if (after < length(ctx$records)) return(NULL)
  entry <- list(check = check, action = action, after = as.integer(after),
                box = ctx$search$box, evidence = evidence, text = text)
  list(guard = entry)
}

# The guard's decisions of a run, one row each, in order, from its evaluations'
# `iteration` and `details` (the loop's records, or rows read from the memory):
# each decision is stored with the evaluation it shaped. No rows for a run of
# another strategy.
guard_decisions <- function(iteration, details) {
  shaped <- which(vapply(details, function(d) !is.null(d[["guard"]]), logical(1)))
  entries <- lapply(details[shaped], function(d) d[["guard"]])
  text <- function(f) vapply(entries, function(e) as.character(e[[f]]), character(1))
  data.frame(iteration = as.integer(iteration[shaped]),
             after = vapply(entries, function(e) as.integer(e[["after"]]), integer(1)),
             check = text("check"), action = text("action"), text = text("text"))
}

#' The guarded strategy's decisions in a run
#'
#' What an `"auto"` run of [dcf_optimize()] detected and changed, read back
#' from the long-term memory: each decision is stored with the first
#' evaluation it shaped.
#'
#' @param memory A [dcf_memory()].
#' @param run_id A run's id, as in [dcf_runs()].
#' @returns A data frame, one row per decision: `iteration` (the evaluation
#'   that carries it), `after` (the evaluations it was taken on), `check`
#'   (`"trust"`, after the initial design, or `"face"`, during the infill),
#'   `action` (`"trust"`, `"distrust"` or `"widen"`), and `text`, what it
#'   saw and did. No rows for a run of another strategy.
#' @family optimisation
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' budget <- dcf_budget(init = 10, infill = 2, final = 1)
#' for (s in 1:2) dcf_optimize(landscape_objective("hammer_claw"), task = "claw",
#'   budget = budget, seed = s, memory = memory)
#' run <- dcf_optimize(landscape_objective("hammer_slim"), task = "slim", strategy = "auto",
#'   reference = "claw", budget = budget, seed = 3, memory = memory)
#' dcf_guard_decisions(memory, run$run_id)
#' }
dcf_guard_decisions <- function(memory, run_id) {
  check_memory(memory)
  check_count(run_id, min = 1)
  ev <- memory_run_evaluations(memory, run_id)
  guard_decisions(ev$iteration, ev$details)
}
