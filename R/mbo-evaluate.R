# Calling the objective: one evaluation, checked, timed, and turned into a
# record whether it succeeded or not.

# Returns a list: raw (the number returned, NA on failure), error (NA or the
# message), duration (seconds), time (start), details (attribute "details" of
# the value, or field `details` of the error, if any).
#
# An objective with a `stream` argument (a simulation, see grasp_objective())
# is given the run's random stream, c(seed = run seed, iteration = number of
# the evaluation in the run, visit = how often the run has evaluated the point):
# its noise then depends on the run's seed only, the same after dcf_resume().
call_objective <- function(objective, real, stream = NULL) {
  start <- Sys.time()
  clock <- proc.time()[["elapsed"]]
  fun <- if (is_objective(objective)) objective$fun else objective
  takes_stream <- !is.null(stream) && "stream" %in% names(formals(fun))
  # Losing the run to another process (seen by dcf_heartbeat()) stops the run: it is no
  # failure of the objective. Nor is an objective that no longer evaluates what the run
  # started on (a mesh file changed under it): scoring on would mix two tasks in one run.
  # (Re-raised after the catch: a handler listed before `error` in one tryCatch() would
  # re-raise inside the `error` handler's reach, and be caught as a failure.)
  value <- tryCatch(
    if (takes_stream) objective(real, stream = stream) else objective(real),
    error = function(e) e
  )
  if (inherits(value, c("dcf_error_run_busy", "dcf_error_objective_changed"))) stop(value)
  duration <- proc.time()[["elapsed"]] - clock
  error <- NA_character_
  details <- NULL
  if (inherits(value, "error")) {
    error <- conditionMessage(value)
    details <- if (is.list(value$details)) value$details
    value <- NA_real_
  } else {
    details <- attr(value, "details", exact = TRUE)
    error <- objective_value_problem(value)
    value <- if (is.na(error)) as.numeric(value) else NA_real_
  }
  list(raw = value, error = error, duration = duration, time = start,
       details = storable_details(details))
}

# Details the memory can't store would lose the evaluation they come with: they are kept as
# their descriptions, and the user is told which.
storable_details <- function(details) {
  if (is.null(details)) return(NULL)
  details <- json_storable(details)
  replaced <- attr(details, "unstorable")
  attr(details, "unstorable") <- NULL
  if (length(replaced)) {
    dcf_warn(c("The objective's details hold values the memory can't store: {.code {replaced}}.",
               i = "They are recorded as their type; the evaluation itself is recorded."),
             class = "details")
  }
  details
}

# A logical is no score: TRUE would be read as 1, FALSE as 0.
objective_value_problem <- function(value) {
  if (!is.numeric(value) && !identical(value, NA)) {
    return(sprintf("the objective returned %s, not a number", obj_type(value)))
  }
  if (length(value) != 1L) {
    return(sprintf("the objective returned %d values, not one", length(value)))
  }
  if (!is.finite(value)) {
    return(sprintf("the objective returned %s", format(value)))
  }
  NA_character_
}

obj_type <- function(x) {
  if (is.null(x)) return("NULL")
  paste0("an object of class <", paste(class(x), collapse = "/"), ">")
}

# The score the optimiser sees for a failed evaluation (see dcf_settings()).
impute_score <- function(settings, scores) {
  if (is.numeric(settings$impute)) return(settings$impute)
  scores <- scores[is.finite(scores)]
  if (length(scores) == 0L) settings$impute_empty else min(scores)
}

# The id a dcf_objective carries; NULL for a bare function or an objective without one.
objective_id_of <- function(objective) {
  if (is_objective(objective)) objective$id else NULL
}
