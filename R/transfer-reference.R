# The reference a strategy learns from, resolved once before the loop: a task of the
# memory, a bounds scope of a group of tasks (dcf_reduce_bounds(c(...))), or, when none
# is named, the task of the most similar known object (similar_reference()).

# Returns a list: `name` (what the run records as its reference), `kind` ("task",
# "group" or "similar"), `tasks` (the tasks behind it), `space` (their space),
# `bounds` (the latest reduced bounds stored under `name`, or NULL) and `notes` (what the
# run notes of it: parameters of its own the run leaves out).
resolve_reference <- function(memory, task, reference = NULL, object = NULL, space = NULL,
                              strategy = "tl", by = "shape", call = rlang::caller_env()) {
  if (is.null(memory)) {
    dcf_abort(c("Strategy {.val {strategy}} learns from past tasks, so it needs a {.arg memory}.",
                i = "Pass {.code memory = dcf_memory()}."),
              class = "reference", call = call)
  }
  kind <- if (is.null(reference)) "similar" else NULL
  name <- reference %||% similar_reference(memory, task, object, space, by = by, call = call)
  if (identical(name, task)) {
    dcf_abort("{.arg reference} must be another task than {.val {task}}.", class = "reference",
              call = call)
  }
  bounds <- memory_bounds_load(memory, name, call = call)
  found <- memory_task_get(memory, name, call = call)
  ref <- if (!is.null(found)) {
    list(name = name, kind = kind %||% "task", tasks = name, space = found$space,
         bounds = bounds)
  } else if (!is.null(bounds)) {
    # A member forgotten since the group's bounds were reduced lends nothing more.
    members <- as.character(unlist(bounds$task))
    known <- vapply(members, function(t) !is.null(memory_task_get(memory, t, call = call)),
                    logical(1))
    list(name = name, kind = "group", tasks = members[known], space = bounds$space,
         bounds = bounds)
  } else {
    dcf_abort(c("The reference {.val {name}} is not in the memory.",
                i = "Name a task, or the scope of bounds reduced for a group of tasks."),
              class = "reference", call = call)
  }
  ref$notes <- reference_projection_note(ref, space, strategy)
  ref
}

# A reference may have parameters this task lacks: what it lends (points, box, the guard's
# model of its evaluations) is projected onto this task's parameters (each component
# selects them), though its best values were best at its values of the others: the run
# notes it. (A reference lacking one of this task's parameters is refused where it is read.)
reference_projection_note <- function(ref, space, strategy) {
  extra <- setdiff(space_names(ref$space), space_names(space %||% ref$space))
  if (length(extra) == 0L) return(character())
  # The guard also models the reference's evaluations (reference_predictions()).
  lent <- c(transfer = "points", box = "box", guard = "evaluations")
  lent <- lent[intersect(names(lent), strategy_components[[strategy]])]
  what <- cli::format_inline("{lent}")
  verb <- if (identical(unname(lent), "box")) "is" else "are"
  one <- length(extra) == 1L
  sprintf("reference %s's parameter%s %s %s not in this task: its %s %s used without %s",
          ref$name, if (one) "" else "s", paste(extra, collapse = ", "),
          if (one) "is" else "are", what, verb, if (one) "it" else "them")
}

# The explicit step before planning a run with a box from Algorithm 1: the reference's
# stored bounds while they still describe its evaluations; else Algorithm 1 on them, seeded
# by the run's seed (so the run stays reproducible), stored in the procedural memory and
# noted in the run. Stored bounds that analysed another number of scored evaluations than
# the reference now has (runs added since, or a "too few" result of a young reference)
# are reduced again, with the settings they were reduced with. A box that reduced nothing
# is noted too: the run then searches the whole space.
reference_current_bounds <- function(memory, ref, seed) {
  stored <- ref$bounds
  if (is.null(stored)) return(reference_reduce_bounds(memory, ref, seed, ref$tasks))
  tasks <- as.character(unlist(stored$task))
  # A group's bounds outlive a member forgotten since (dcf_forget()): they can't be checked
  # against its evaluations, or reduced again without them, and are used as stored.
  gone <- tasks[vapply(tasks, function(t) is.null(memory_task_get(memory, t)), logical(1))]
  if (length(gone)) {
    ref$notes <- c(ref$notes, sprintf(
      "bounds of %s used as stored: %s, forgotten since they were reduced, can't be analysed again",
      ref$name, paste(gone, collapse = ", ")))
    return(ref)
  }
  analysed <- stored$counts[["analysed"]]
  if (!identical(bounds_analysed(memory, tasks), as.integer(analysed))) {
    return(reference_reduce_bounds(memory, ref, seed, tasks, stored = stored))
  }
  ref$notes <- c(ref$notes, bounds_plan_note(ref$name, stored))
  ref
}

# Algorithm 1 on `tasks` for the run, stored under the reference's name: with the defaults,
# or with the settings of the `stored` bounds it replaces. A reference with no evaluation
# yet (only a pending ask) reduces nothing, as one whose evaluations all failed: the run
# warns and searches the whole space (warn_reference_empty()), where dcf_reduce_bounds()
# refuses such a task.
reference_reduce_bounds <- function(memory, ref, seed, tasks, stored = NULL) {
  settings <- stored$settings[c("top", "alpha_dm", "alpha_w", "probs", "nrepl")]
  settings <- Filter(Negate(is.null), settings)
  bounds <- do.call(bounds_reduce_store, c(list(memory, tasks, scope = ref$name, seed = seed),
                                            settings))
  # Algorithm 1 has said why when it kept every bound: "analysed", not "reduced", then.
  done <- if (bounds_reduced_any(bounds)) "Reduced" else "Analysed"
  if (is.null(stored)) {
    dcf_inform("{done} the bounds of {.val {ref$name}} for this run (none were stored).")
  } else {
    dcf_inform(c("{done} the bounds of {.val {ref$name}} again for this run.",
                 i = "The stored ones analysed {stored$counts[['analysed']]} evaluation{?s}, the reference now has {bounds$counts[['analysed']]}."))
  }
  ref$bounds <- bounds
  how <- if (is.null(stored)) "fly" else "again"
  ref$notes <- c(ref$notes, bounds_plan_note(ref$name, bounds, how, stored))
  ref
}

# What the run notes of the bounds it searches: how they came (`how`: reduced "fly" on the
# fly, "again" in place of `stored` ones, or "stored": used as the memory holds them, noted
# too, since a later analysis replaces them) and, when they reduced nothing, that the box is
# the whole space, and why.
bounds_plan_note <- function(name, bounds, how = "stored", stored = NULL) {
  n <- bounds$counts[["analysed"]] %||% NA_integer_
  evaluations <- cli::pluralize("{n} evaluation{?s}")
  from <- switch(how,
    fly = sprintf("on the fly from %s", evaluations),
    again = sprintf("again on the fly from %s (the stored ones analysed %d)", evaluations,
                    stored$counts[["analysed"]] %||% NA_integer_),
    stored = sprintf("from %s, as stored", evaluations)
  )
  if (bounds_reduced_any(bounds)) return(sprintf("bounds of %s reduced %s", name, from))
  sprintf("bounds of %s: nothing reduced %s (%s): the reduced box is the whole space", name,
          from, bounds_unreduced_why(bounds))
}

# Whether Algorithm 1 narrowed any bound.
bounds_reduced_any <- function(bounds) {
  any(bounds$new$lower > bounds$old$lower | bounds$new$upper < bounds$old$upper)
}

# Why Algorithm 1 kept every bound, in the words of its decisions.
bounds_unreduced_why <- function(bounds) {
  decisions <- bounds$parameters$decision
  if (identical(bounds$counts[["analysed"]], 0L)) return("no scored evaluation")
  if (all(decisions == "too_few")) {
    return(sprintf("too few: %d kept, %d needed", bounds$counts[["kept"]],
                   bounds$settings$min_kept %||% bounds_min_kept))
  }
  if (all(decisions == "no_contrast")) return("every score ties: no contrast")
  "the best values fill every parameter's range"
}

# The reference's best optimised parameter sets: of its task, or pooled over the tasks of
# a group, best final mean first.
reference_best_params <- function(memory, ref, n) {
  best <- do.call(rbind, lapply(ref$tasks, function(t) dcf_best_params(memory, t, n = n)))
  order <- order(-best$final_mean, -best$predicted, best$run_id, na.last = TRUE)
  utils::head(best[order, , drop = FALSE], n)
}

# The learned search space of Perrone et al. (NeurIPS 2019), as Syne Tune's BoundingBox
# builds it from one configuration per previous job: the smallest box holding the best
# evaluation of each of the reference's finished runs (what the objective measured, the
# final re-evaluations left out), on this task's normalised scale. A box flat in a
# parameter cannot be searched, so each keeps at least 1 % of the space's width. One run
# gives a point, not a box: at least 2 are needed.
reference_incumbents_box <- function(memory, ref, space, call = rlang::caller_env()) {
  ids <- space_names(space)
  best <- do.call(rbind, lapply(ref$tasks, function(t) {
    runs <- dcf_runs(memory, task = t)
    it <- dcf_iterations(memory, run_id = runs$run_id[runs$status == "finished"])
    it <- it[it$phase != "final" & is.finite(it$raw), , drop = FALSE]
    reference_require_params(it, ids, t, call = call)
    do.call(rbind, lapply(split(it, it$run_id), function(x) x[which.max(x$raw), ids]))
  }))
  if (NROW(best) < 2L) {
    dcf_abort(c("{.code guard_box = \"incumbents\"} needs the best evaluations of at least 2 finished runs of the reference.",
                x = "The reference {.val {ref$name}} has {NROW(best)}.",
                i = "Use {.code dcf_settings(guard_box = \"reduced\")}, or run the reference again."),
              class = "reference", call = call)
  }
  unit <- space_to_unit(space, best[ids])
  box_with_min_width(pmin(pmax(vapply(unit, min, numeric(1)), 0), 1),
                     pmin(pmax(vapply(unit, max, numeric(1)), 0), 1), ids)
}

# Where the reference's good evaluations lie, denoised: per parameter, the mean of its top
# evaluations (the share Algorithm 1 keeps, dcf_top_iterations(), pooled over the tasks of
# a group) plus or minus one standard deviation, on this task's normalised scale, clipped to
# the space. One noisy evaluation says little, and the best of each run (the incumbents'
# box) is the luckiest one; the mean of many good ones locates the reference's optimum
# better, and their spread says how far it can be trusted. As Algorithm 1 does, it reduces
# nothing from fewer than `min_kept` top evaluations: the box is then the whole space, and
# the returned box's "note" says so (for the run's plan notes).
reference_top_box <- function(memory, ref, space, top = 0.35, min_kept = bounds_min_kept,
                              call = rlang::caller_env()) {
  ids <- space_names(space)
  kept <- do.call(rbind, lapply(ref$tasks, function(t) {
    it <- dcf_top_iterations(memory, t, top = top)
    reference_require_params(it, ids, t, call = call)
    it[ids]
  }))
  if (NROW(kept) < min_kept) {
    bounds_inform_too_few(NROW(kept), NROW(reference_evaluations(memory, ref)), min_kept,
                          ref$name, purpose = "for a box of the top evaluations",
                          outcome = "a trusted reference's box is the whole space")
    return(structure(unit_box(space), note = sprintf(
      "the reference's top evaluations are too few for a box (%d, %d needed): a trusted reference's box is the whole space",
      NROW(kept), min_kept)))
  }
  spread_box(as.matrix(space_to_unit(space, kept[ids])), call = call)
}

# The box of points on this task's normalised scale (one column per parameter): their mean
# plus or minus one standard deviation, clipped to the space. Points that all sit on a face
# (no spread) still give a searchable box there; a box wholly outside the space (a reference
# space wider than this one) is refused.
spread_box <- function(unit, call = rlang::caller_env()) {
  ids <- colnames(unit)
  centre <- colMeans(unit)
  spread <- apply(unit, 2, stats::sd)
  outside <- ids[centre + spread < 0 | centre - spread > 1]
  if (length(outside)) {
    dcf_abort("The reference's top evaluations leave no room for {.field {outside}} in this task's space.",
              class = "reference", call = call)
  }
  box_with_min_width(pmax(centre - spread, 0), pmin(centre + spread, 1), ids)
}

# A box on the normalised scale that can be searched: one flat in a parameter keeps 1 % of
# the space's width there.
box_with_min_width <- function(lower, upper, ids) {
  pad <- pmax(0, 0.01 - (upper - lower)) / 2
  list(lower = stats::setNames(pmax(0, lower - pad), ids),
       upper = stats::setNames(pmin(1, upper + pad), ids))
}

# The reference's measured evaluations, pooled over its tasks: their phase and score, and
# the parameters `ids` (which each task must have) on the real scale; the final
# re-evaluations and the failed evaluations left out.
reference_evaluations <- function(memory, ref, ids = character(), call = rlang::caller_env()) {
  do.call(rbind, lapply(ref$tasks, function(t) {
    it <- dcf_iterations(memory, task = t)
    reference_require_params(it, ids, t, call = call)
    it[it$phase != "final" & is.finite(it$raw), c(ids, "phase", "raw"), drop = FALSE]
  }))
}

reference_require_params <- function(it, ids, task, call = rlang::caller_env()) {
  missing <- setdiff(ids, names(it))
  if (length(missing)) {
    dcf_abort("The reference task {.val {task}} has no parameter {.field {missing}}.",
              class = "reference", call = call)
  }
}

# What a typical point of the space scores on the reference: the median of its runs'
# scored initial-design evaluations (phase "init", the Latin hypercube; pooled over the
# tasks of a group). The baseline of the guard's trust check under
# dcf_settings(guard_baseline = "reference"), for an objective without a natural zero.
# Runs that searched a reduced box drew their design there, so their median is higher and
# the check stricter.
reference_baseline <- function(memory, ref, call = rlang::caller_env()) {
  it <- reference_evaluations(memory, ref, call = call)
  scores <- it$raw[it$phase == "init"]
  if (length(scores) == 0L) {
    dcf_abort(c("{.code guard_baseline = \"reference\"} measures the transfer from what a typical point scores on the reference.",
                x = "The reference {.val {ref$name}} has no scored initial-design evaluation.",
                i = "Give {.arg guard_baseline} of {.fn dcf_settings} a number instead."),
              class = "reference", call = call)
  }
  stats::median(scores)
}

# What the reference's evaluations say a point of this task's normalised scale scores there:
# the mean prediction of a kriging model (the run's kernel, a nugget for the noise, as the
# BO module's surrogate) fitted to the reference's evaluations (the final re-evaluations
# left out), pooled over its tasks, on this task's normalised scale. The guard's box check
# compares the target's scores with these, point for point. At most `max_points`
# evaluations (drawn with `seed`) keep the fit's cost bounded for a reference with many
# runs. Returns a list: `values`, one per point, or NULL with a `note` saying why, when the
# reference has too few evaluations for a model or the fit fails (the check then has no
# prediction to compare with). A point outside the reference's spaces (a target's space
# wider than its reference's) has no prediction (NA): the model only extrapolates there, back
# to its mean, and a right reference would be judged by guesses.
reference_predictions <- function(memory, ref, space, unit_points, kernel, seed,
                                  min_points = bounds_min_kept, max_points = 500L,
                                  call = rlang::caller_env()) {
  ids <- space_names(space)
  it <- reference_evaluations(memory, ref, ids, call = call)
  if (NROW(it) < min_points) {
    return(list(values = NULL, note = sprintf(
      "the reference has too few evaluations for a model of its scores (%d, %d needed): the transferred points alone decide the trust",
      NROW(it), min_points)))
  }
  # Rows in an order of their values, not of their runs': which worker started first must
  # change neither the subsample nor the fit (the same evaluations, the same model).
  it <- it[do.call(order, c(unname(as.list(it[c(ids, "raw")])), method = "radix")), ,
           drop = FALSE]
  if (diff(range(it$raw)) == 0) {
    return(list(values = NULL, note = sprintf(
      "every score of the reference ties (%s): no model of them to compare with, the transferred points alone decide the trust",
      format(it$raw[[1]], digits = 4))))
  }
  with_step_seed(seed, 0L, {
    if (nrow(it) > max_points) it <- it[sort(sample.int(nrow(it), max_points)), , drop = FALSE]
    design <- as.data.frame(space_to_unit(space, it[ids]))
    # DiceKriging's own warnings (a reference whose scores are all alike draws NA starting
    # angles) say nothing a user can act on: a fit that fails is noted, below.
    model <- tryCatch(
      suppressWarnings(DiceKriging::km(design = design, response = it$raw, covtype = kernel,
                                       nugget.estim = TRUE, control = list(trace = FALSE))),
      error = function(e) e)
  })
  if (inherits(model, "error")) {
    return(list(values = NULL, note = paste0(
      "no model of the reference's scores could be fitted (", conditionMessage(model),
      "): the transferred points alone decide the trust")))
  }
  newdata <- as.data.frame(unit_points)[ids]
  values <- as.numeric(DiceKriging::predict(model, newdata = newdata, type = "UK",
                                            checkNames = FALSE)$mean)
  box <- reference_space_box(ref, space)
  inside <- apply(as.matrix(newdata), 1, function(u) in_box(u[ids], box))
  values[!inside] <- NA
  list(values = values)
}

# The reference's space (a group's tasks share one, bounds_history()) on this task's
# normalised scale: where the reference could have evaluated.
reference_space_box <- function(ref, space) {
  ids <- space_names(space)
  list(lower = space_to_unit(space, ref$space$lower[ids]),
       upper = space_to_unit(space, ref$space$upper[ids]))
}
