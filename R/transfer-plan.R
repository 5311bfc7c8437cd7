# What a strategy changes in a run: the search box (ml, ml+tl) and the points
# forced at the end of the initial design (tl, ml+tl), both learnt from a
# reference task in the memory. A plan is built by new_plan() alone, whether a
# run starts (plan_strategy()) or resumes (plan_from_record()).

# A strategy is a set of components, each learnt from the reference.
# "auto" is guarded transfer (R/transfer-guard.R): a box and points, checked.
strategy_components <- list(raw = character(), tl = "transfer", ml = "box",
                            `ml+tl` = c("box", "transfer"), auto = c("box", "transfer", "guard"))

# Where a strategy's box comes from: NULL without one; Algorithm 1's reduced bounds of the
# reference ("reduced"), or, for the guard, the box its dcf_settings(guard_box =) names:
# "incumbents" (the box of the reference runs' best evaluations) and "top" (the spread of
# its top evaluations) need no reduced bounds.
strategy_box_source <- function(strategy, settings) {
  components <- strategy_components[[strategy]]
  if (!"box" %in% components) return(NULL)
  if ("guard" %in% components) guard_box_of(settings) else "reduced"
}

# The one constructor of a plan: the search box on the task's normalised scale (all of
# [0, 1] by default), the forced points (normalised, one column per parameter), the
# reference's name and what planning noted.
new_plan <- function(space, box = NULL, transfer_unit = NULL, reference = NULL,
                     notes = character()) {
  ids <- space_names(space)
  box <- named_box(box %||% unit_box(space), ids)
  if (is.null(transfer_unit) || NROW(transfer_unit) == 0L) {
    transfer_unit <- matrix(numeric(), 0L, length(ids), dimnames = list(NULL, ids))
  }
  transfer_unit <- as.matrix(as.data.frame(transfer_unit)[ids])
  dimnames(transfer_unit) <- list(NULL, ids)
  list(ids = ids, box = box,
       transfer_unit = transfer_unit, reference = reference,
       notes = as.character(unlist(notes)))
}

# A strategy that transfers points needs a budget that transfers some: checked by
# dcf_optimize() and dcf_ask() for their run, and by dcf_experiment() for every condition
# before its first run is spent.
check_strategy_budget <- function(strategy, budget, call = rlang::caller_env()) {
  if ("transfer" %in% strategy_components[[strategy]] && budget$transfer == 0L) {
    dcf_abort(c("Strategy {.val {strategy}} transfers the reference's best points, and the budget transfers none.",
                i = "Give {.code dcf_budget(transfer = )} 1 or more, or use strategy {.val ml} (the box alone)."),
              class = "budget", call = call)
  }
  invisible(strategy)
}

# The plan of a new run, for dcf_optimize() and dcf_ask() alike: the reference
# resolved, its bounds reduced when a strategy with a box needs them and the
# memory has none yet, or none from the reference's evaluations as they are now
# (an explicit step, noted in the run), then the strategy's components.
plan_new_run <- function(strategy, task, reference, object, space, budget, memory, seed,
                         settings, call = rlang::caller_env()) {
  check_strategy_budget(strategy, budget, call = call)
  ref <- NULL
  box_source <- strategy_box_source(strategy, settings)
  if (strategy == "raw" && !is.null(reference)) {
    dcf_warn(c("Strategy {.val raw} learns from no reference: {.val {reference}} is ignored.",
               i = "Give {.arg strategy} {.val tl}, {.val ml}, {.val ml+tl} or {.val auto} to learn from it."),
             class = "reference_ignored")
  }
  if (strategy != "raw") {
    ref <- resolve_reference(memory, task, reference, object, space, strategy = strategy,
                             by = settings$similarity %||% "shape", call = call)
    if (identical(box_source, "reduced")) ref <- reference_current_bounds(memory, ref, seed)
  }
  plan <- plan_strategy(strategy, ref, space, budget, memory, settings, seed = seed, call = call)
  if (!is.null(ref)) warn_reference_empty(strategy, ref, plan)
  plan
}

# A tl, ml or ml+tl run whose reference lends it nothing (no measured point to transfer,
# too few scored evaluations to reduce bounds) searches as a raw run would, yet is recorded,
# and compared, under its strategy: the user hears so before any evaluation. An auto run
# says so itself, by distrusting the reference.
warn_reference_empty <- function(strategy, ref, plan) {
  components <- strategy_components[[strategy]]
  if ("guard" %in% components) return(invisible())
  why <- character()
  if ("transfer" %in% components) {
    if (nrow(plan$transfer_unit) > 0L) return(invisible())
    why <- c(x = "It has no finished run with a measured point to transfer.")
  }
  if ("box" %in% components) {
    if (!all(ref$bounds$parameters$decision == "too_few")) return(invisible())
    n <- ref$bounds$counts[["analysed"]]
    why <- c(why, x = if (n == 0L) {
      "It has no scored evaluation to reduce bounds from."
    } else {
      "Its {n} scored evaluation{?s} are too few for Algorithm 1 to reduce bounds."
    })
  }
  dcf_warn(c("The reference {.val {ref$name}} holds nothing a {.val {strategy}} run can use.",
             why,
             i = "The run searches as a raw run would (a Latin hypercube in the whole space), recorded as {.val {strategy}}."),
           class = "reference_empty")
}

# The plan of a new run: the components of its strategy, learnt from the reference that
# resolve_reference() found, and the guard's checks from the run's dcf_settings(). Planning
# only reads the memory: the reference's reduced bounds must be there (dcf_optimize()
# reduces them first, as a step of its own, when needed). The guard draws its probe of the
# reference's box with the run's `seed`.
plan_strategy <- function(strategy, ref, space, budget, memory, settings, seed = NULL,
                          call = rlang::caller_env()) {
  components <- strategy_components[[strategy]]
  if (length(components) == 0L) return(new_plan(space))
  transfer <- NULL
  notes <- ref$notes
  box <- switch(strategy_box_source(strategy, settings) %||% "none",
    reduced = box_between_spaces(bounds_to_box(ref$bounds), ref$bounds$space, space, call = call),
    incumbents = reference_incumbents_box(memory, ref, space, call = call),
    top = reference_top_box(memory, ref, space, call = call),
    none = NULL
  )
  notes <- c(notes, attr(box, "note"))
  if ("guard" %in% components) {
    return(guard_plan(space, ref, box, budget, memory, settings, seed, notes, call = call))
  }
  if ("transfer" %in% components) {
    transfer <- reference_transfer(memory, ref, space, box %||% unit_box(space), budget)
    notes <- c(notes, transfer$notes)
    transfer <- transfer$points
  }
  new_plan(space, box = box, transfer_unit = transfer, reference = ref$name, notes = notes)
}

# The reference's best optimised sets (`best`, as reference_best_params() gives them) made
# the run's transferred points in `box` (transfer_design_points(): `points`, and `rows`, the
# row of `best` of each), with the notes of where they came from and what was done to them.
reference_transfer <- function(memory, ref, space, box, budget) {
  best <- reference_best_params(memory, ref, n = budget$transfer)
  transfer <- transfer_design_points(best, space, box, budget$transfer)
  transfer$notes <- c(transfer_source_note(ref, best[transfer$rows, , drop = FALSE]),
                      transfer$notes)
  transfer$best <- best
  transfer
}

# Which of the reference's runs lent the transferred points: the reference grows and may be
# forgotten, and the run must still say where its points came from.
transfer_source_note <- function(ref, used) {
  if (NROW(used) == 0L) return(character())
  sprintf("transfer points from %s: the optimised points of run%s %s", ref$name,
          if (nrow(used) > 1L) "s" else "", paste(used$run_id, collapse = ", "))
}

# The plan of a recorded run, as memory_run_info() gives it back: its box, its transfer
# points (stored on the real scale) and its notes (older memories kept them in the settings).
plan_from_record <- function(info) {
  transfer <- info$transfer
  transfer_unit <- if (NROW(transfer) > 0L) space_to_unit(info$space, as.data.frame(transfer))
  plan <- new_plan(info$space, box = info$bounds, transfer_unit = transfer_unit,
                   reference = info$reference, notes = info$notes %||% info$settings$plan_notes)
  if (!is.null(info$settings$guard)) plan <- guard_resumed_plan(plan, info$settings$guard)
  plan
}

# A box as named numeric vectors, `ids` in order; a box read back from the memory's JSON
# holds lists.
named_box <- function(box, ids) {
  list(lower = stats::setNames(as.numeric(unlist(box$lower)), ids),
       upper = stats::setNames(as.numeric(unlist(box$upper)), ids))
}

unit_box <- function(space) {
  ids <- space_names(space)
  list(lower = stats::setNames(rep(0, length(ids)), ids),
       upper = stats::setNames(rep(1, length(ids)), ids))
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
  box <- named_box(box, space_names(from))
  real_lower <- space_to_real(from, box$lower)[ids]
  real_upper <- space_to_real(from, box$upper)[ids]
  new <- list(lower = pmin(pmax(space_to_unit(to, real_lower), 0), 1),
              upper = pmin(pmax(space_to_unit(to, real_upper), 0), 1))
  empty <- ids[new$lower >= new$upper]
  if (length(empty)) {
    dcf_abort("The reference's reduced bounds leave no room for {.field {empty}} in this task's space.",
              class = "reference", call = call)
  }
  new
}
