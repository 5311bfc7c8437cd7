# What a strategy changes in a run: the search box (ml, ml+tl) and the points
# forced at the end of the initial design (tl, ml+tl), both learnt from a
# reference task in the memory.

plan_strategy <- function(strategy, task, reference, object, space, budget, memory,
                          seed = NULL, call = rlang::caller_env()) {
  ids <- space_names(space)
  plan <- list(
    ids = ids,
    box = unit_box(space),
    transfer_unit = matrix(numeric(), 0L, length(ids), dimnames = list(NULL, ids)),
    reference = NULL,
    notes = character()
  )
  if (strategy == "raw") return(plan)
  if (is.null(memory)) {
    dcf_abort(c("Strategy {.val {strategy}} learns from past tasks, so it needs a {.arg memory}.",
                i = "Pass {.code memory = dcf_memory()}."),
              class = "reference", call = call)
  }
  reference <- reference %||% similar_reference(memory, task, object, call = call)
  if (identical(reference, task)) {
    dcf_abort("{.arg reference} must be another task than {.val {task}}.", class = "reference",
              call = call)
  }
  ref <- memory_task_get(memory, reference)
  if (is.null(ref)) {
    dcf_abort("The reference task {.val {reference}} is not in the memory.", class = "reference",
              call = call)
  }
  plan$reference <- reference
  if (strategy == "auto") {
    return(guard_plan(plan, memory, reference, space, budget, seed, call = call))
  }
  if (strategy %in% c("ml", "ml+tl")) {
    reduced <- reference_box(memory, reference, space, seed = seed, call = call)
    plan$box <- reduced$box
    plan$notes <- c(plan$notes, reduced$notes)
  }
  if (strategy %in% c("tl", "ml+tl")) {
    best <- dcf_best_params(memory, reference, n = budget$transfer)
    transfer <- transfer_design_points(best, space, plan$box, budget$transfer)
    plan$transfer_unit <- transfer$points
    plan$notes <- c(plan$notes, transfer$notes)
  }
  plan
}

unit_box <- function(space) {
  ids <- space_names(space)
  list(lower = stats::setNames(rep(0, length(ids)), ids),
       upper = stats::setNames(rep(1, length(ids)), ids))
}

# The reference's reduced bounds from the procedural memory, computed (and
# stored) on the fly when the memory has none yet (seeded by the run's seed,
# so the run stays reproducible), as a search box on the new task's
# normalised scale.
reference_box <- function(memory, reference, space, seed = NULL, call = rlang::caller_env()) {
  bounds <- memory_bounds_load(memory, reference)
  notes <- character()
  if (is.null(bounds)) {
    bounds <- dcf_reduce_bounds(reference, memory, seed = seed)
    notes <- sprintf("bounds of %s reduced on the fly from %d evaluations", reference,
                     bounds$counts[["analysed"]] %||% NA_integer_)
  }
  box <- box_between_spaces(bounds_to_box(bounds), bounds$space, space, call = call)
  list(box = box, notes = notes)
}

# A normalised box of one space re-expressed on another space's normalised
# scale (through the real values), clipped to [0, 1]. Tasks usually share
# their space, and then this is the identity.
box_between_spaces <- function(box, from, to, call = rlang::caller_env()) {
  ids <- space_names(to)
  missing <- setdiff(ids, space_names(from))
  if (length(missing)) {
    dcf_abort("The reference task has no parameter {.field {missing}}.", class = "reference",
              call = call)
  }
  lower <- stats::setNames(as.numeric(unlist(box$lower)), space_names(from))
  upper <- stats::setNames(as.numeric(unlist(box$upper)), space_names(from))
  real_lower <- space_to_real(from, lower)[ids]
  real_upper <- space_to_real(from, upper)[ids]
  new <- list(lower = pmin(pmax(space_to_unit(to, real_lower), 0), 1),
              upper = pmin(pmax(space_to_unit(to, real_upper), 0), 1))
  empty <- ids[new$lower >= new$upper]
  if (length(empty)) {
    dcf_abort("The reference's reduced bounds leave no room for {.field {empty}} in this task's space.",
              class = "reference", call = call)
  }
  new
}
