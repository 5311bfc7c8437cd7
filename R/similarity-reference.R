# Choosing the reference task of a new one: the task of the most similar
# known object that has finished runs (the paper's visual similarity module).

similar_reference <- function(memory, task, object = NULL, space = NULL, by = "shape",
                              call = rlang::caller_env()) {
  object <- object %||% memory_task_get(memory, task)$object
  if (is.null(object) || is.na(object)) {
    dcf_abort(c("Can't find a reference task for {.val {task}}.",
                i = "Name one with {.arg reference}, or give the task an {.arg object} registered with {.fn dcf_object}."),
              class = "reference", call = call)
  }
  candidates <- dcf_similar(object, memory, k = Inf, by = by)
  tasks <- memory_tasks(memory)
  runs <- dcf_runs(memory)
  known <- setdiff(unique(runs$task[runs$status == "finished"]), task)
  # The tasks of `other` a reference can be: finished runs, and, when the space is known,
  # every one of its parameters (a task that lacks one can lend neither points nor a box).
  lenders <- function(other) {
    found <- tasks$task[!is.na(tasks$object) & tasks$object == other & tasks$task %in% known]
    if (is.null(space)) return(found)
    Filter(function(t) task_has_params(memory, t, space_names(space)), found)
  }
  # The most similar object with such a task; only the candidates met are read.
  for (i in seq_along(candidates$name)) {
    found <- lenders(candidates$name[[i]])
    if (length(found)) {
      dcf_inform("Reference for {.val {task}}: {.val {found[[1]]}} (object {.val {candidates$name[[i]]}}, {similar_reference_why(memory, object, candidates[i, ], by)} with finished runs on these parameters).")
      similar_reference_tie(candidates, i, lenders)
      return(found[[1]])
    }
  }
  dcf_abort(c("Can't find a reference task for {.val {task}}.",
              x = "No object similar to {.val {object}} has a task with finished runs on its parameters.",
              i = "Name one with {.arg reference}, or run a task of a similar object first."),
            class = "reference", call = call)
}

# How the chosen object (a row of the ranking) was ranked first: by shape, or by its label
# (the query's, then by shape or, with no shape to compare, by name; or, when no object of
# that label has a task to lend, the nearest shape of another).
similar_reference_why <- function(memory, object, chosen, by) {
  if (by == "shape") return("the most similar")
  query <- memory_objects_get(memory, object)$label
  if (!is.na(query) && identical(chosen$label, query)) {
    within <- if (is.na(chosen$distance)) " (no shape to compare)" else ", the most similar of them"
    return(sprintf("labelled %s like %s%s", chosen$label, object, within))
  }
  what <- if (is.na(query)) sprintf("%s has no label", object) else
    sprintf("no object labelled %s has a task", query)
  sprintf("%s: the most similar by shape", what)
}

# Objects as similar as the chosen one (row `i` of the ranking) that could have lent a task
# too (`lenders`) were passed over by name only: the user should know that the choice of
# reference was a tie. Without a distance (no shape), the objects of the same label tie.
# Only the objects after the chosen one can: those before it had no task to lend.
similar_reference_tie <- function(candidates, i, lenders) {
  d <- candidates$distance
  same <- if (is.na(d[[i]])) is.na(d) else !is.na(d) & abs(d - d[[i]]) <= 1e-9
  later <- seq_along(d) > i & same
  tied <- Filter(function(other) length(lenders(other)) > 0L, candidates$name[later])
  if (!length(tied)) return(invisible())
  how <- if (is.na(d[[i]])) "with the same label and no shape to tell them apart"
         else "at the same distance"
  dcf_inform(c("!" = "{.val {candidates$name[[i]]}} ties with {.val {tied}} {how}; the first by name was taken.",
               i = "Name the reference with {.arg reference} to choose another."))
}

# Whether a known task's space has every one of the parameters `ids` (any extra ones are
# left out by a transfer).
task_has_params <- function(memory, task, ids) {
  all(ids %in% space_names(memory_task_get(memory, task)$space))
}
