# What a strategy changes in a run: the search box (ml, ml+tl) and the points
# forced at the end of the initial design (tl, ml+tl), both learnt from a
# reference task in the memory. A plan is built by new_plan() alone, whether a
# run starts (plan_strategy()) or resumes (plan_from_record()).

# A strategy is a set of components, each learnt from the reference.
strategy_components <- list(raw = character(), tl = "transfer", ml = "box",
                            `ml+tl` = c("box", "transfer"))

# The one constructor of a plan: the search box on the task's normalised scale (all of
# [0, 1] by default), the forced points (normalised, one column per parameter), the
# reference's name and what planning noted.
new_plan <- function(space, box = NULL, transfer_unit = NULL, reference = NULL,
                     notes = character()) {
  ids <- space_names(space)
  box <- box %||% unit_box(space)
  named <- function(v) stats::setNames(as.numeric(unlist(v)), ids)
  if (is.null(transfer_unit) || NROW(transfer_unit) == 0L) {
    transfer_unit <- matrix(numeric(), 0L, length(ids), dimnames = list(NULL, ids))
  }
  transfer_unit <- as.matrix(as.data.frame(transfer_unit)[ids])
  dimnames(transfer_unit) <- list(NULL, ids)
  list(ids = ids, box = list(lower = named(box$lower), upper = named(box$upper)),
       transfer_unit = transfer_unit, reference = reference,
       notes = as.character(unlist(notes)))
}

plan_strategy <- function(strategy, task, reference, object, space, budget, memory,
                          seed = NULL, call = rlang::caller_env()) {
  components <- strategy_components[[strategy]]
  if (length(components) == 0L) return(new_plan(space))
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
  box <- NULL
  transfer <- NULL
  notes <- character()
  if ("box" %in% components) {
    reduced <- reference_box(memory, reference, space, seed = seed, call = call)
    box <- reduced$box
    notes <- c(notes, reduced$notes)
  }
  if ("transfer" %in% components) {
    best <- dcf_best_params(memory, reference, n = budget$transfer)
    transfer <- transfer_design_points(best, space, box %||% unit_box(space), budget$transfer)
    notes <- c(notes, transfer$notes)
    transfer <- transfer$points
  }
  new_plan(space, box = box, transfer_unit = transfer, reference = reference, notes = notes)
}

# The plan of a recorded run, as memory_run_info() gives it back: its box, its transfer
# points (stored on the real scale) and its notes (older memories kept them in the settings).
plan_from_record <- function(info) {
  transfer <- info$transfer
  transfer_unit <- if (NROW(transfer) > 0L) space_to_unit(info$space, as.data.frame(transfer))
  new_plan(info$space, box = info$bounds, transfer_unit = transfer_unit,
           reference = info$reference, notes = info$notes %||% info$settings$plan_notes)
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
