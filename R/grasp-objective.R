# The bin-picking objective: the grasp planner's nine parameters scored by the pybullet
# simulation in inst/python/dcf/binpick.py, one fresh simulated world per evaluation.

#' Bin-picking objective for a part
#'
#' Returns the function that the optimiser tunes the grasp planner with: it takes the nine
#' planner parameters and returns the percentage of successful picks in a simulated
#' bin-picking cell, as the paper's black box (its section IV) does.
#'
#' The simulation (pybullet, `DIRECT` mode) holds a bin with a heap of identical instances of
#' the part, a top-view camera giving a metric depth image, a parallel-jaw gripper and a
#' second box. In each trial the planner proposes a grasp on the current depth image; the
#' gripper approaches, closes, lifts, carries the part to the second box and opens. A trial
#' scores 1 when the part ends in the box, 0.5 when it was grasped and lifted but not
#' delivered, 0 otherwise. One evaluation is `trials` trials on a world rebuilt from its seed;
#' the objective returns the mean score in percent.
#'
#' # The nine parameters
#' Default bounds as in the paper's Table I (see [grasp_space()]):
#'
#' | | bounds | unit | meaning |
#' |---|---|---|---|
#' | `p1` | -20:20 | degree | offset added to the closing direction (across the part's long axis) |
#' | `p2` | 5:15 | mm | depth of the fingertips below the local top of the part |
#' | `p3` | 16:100 | mm | opening of the jaws before closing |
#' | `p4` | 5:30 | mm per 10 mm | depth-gradient edge threshold that separates parts |
#' | `p5` | 5:30 | mm | margin between the finger footprints and the bin walls |
#' | `p6` | 5:40 | mm | thickness of the top layer, from the highest point down |
#' | `p7` | 30:300 | 4 mm² | smallest visible area of a candidate surface |
#' | `p8` | 5:20 | mm | depth below the local top that must be free under each finger |
#' | `p9` | 1:10 | ratio | ranking weight of height against centrality in the bin |
#'
#' # Seeds and noise
#' A seed fixes the heap and everything random in an evaluation, so an evaluation is
#' reproducible. With `crn = TRUE` (common random numbers) the first evaluation of every
#' parameter vector uses the same seed, so differences between parameter vectors are not
#' swamped by differences between heaps, and the `k`-th evaluation of the same vector (the
#' final evaluations of a run) uses `seed + k - 1`, so repeated evaluations estimate its
#' performance over different heaps; with `crn = FALSE` evaluation `i` uses `seed + i - 1`, so repeated evaluations of a
#' point differ as they would on a real cell. Calling the objective with `seed = ` overrides
#' both. The seed used is recorded in the details.
#'
#' @param object The part: the path of a Wavefront OBJ file, or the name of an object of the
#'   package's library (`inst/extdata/objects/<name>.obj`).
#' @param trials Number of pick-and-place trials per evaluation.
#' @param seed Base seed of the simulated worlds, or `NULL` to draw one.
#' @param crn Use the same seed for every evaluation (common random numbers)?
#' @param ... Fidelity settings of the simulation: `solver_iterations` (30), `heap_size` (8),
#'   `image_size` (180 pixels), `cell` (0.002 m), `time_step` (1/240 s), `vhacd_resolution`
#'   (1e5), `vhacd_concavity` (0.02), `settle_steps` (240), `speed` (0.8 m/s). The bin, the
#'   drop box and the camera are sized for the part: a 0.30 m bin for parts up to 12 cm.
#' @param scale Factor from the OBJ file's units to metres, or `"auto"` (metres when the
#'   largest extent is between 1 and 40 cm, millimetres when it is between 10 and 400, else
#'   rescaled to 8 cm).
#' @param cache_dir Where the convex decompositions of the parts are cached.
#' @returns A function `f(x, seed = NULL)` of a named numeric vector `x` (`p1` to `p9`, real
#'   scale) that returns the score in \[0, 100\] with an attribute `"details"`: a list with
#'   `seed`, `trials` (a data frame, one row per trial: `score`, `stage`, `reason` and the
#'   grasp pose), `steps` (physics steps) and `cpu_seconds`. It is a [dcf_objective()] with
#'   the `space` [grasp_space()], the `object` (the OBJ file), `trials` and the id
#'   `"grasp:<object>"`.
#' @family grasp
#' @export
#' @examplesIf dcf_has_pybullet()
#' obj <- tempfile(fileext = ".obj")
#' writeLines(c(
#'   "v -0.03 -0.0175 -0.0125", "v 0.03 -0.0175 -0.0125", "v 0.03 0.0175 -0.0125",
#'   "v -0.03 0.0175 -0.0125", "v -0.03 -0.0175 0.0125", "v 0.03 -0.0175 0.0125",
#'   "v 0.03 0.0175 0.0125", "v -0.03 0.0175 0.0125",
#'   "f 1 3 2", "f 1 4 3", "f 5 6 7", "f 5 7 8", "f 1 2 6", "f 1 6 5",
#'   "f 2 3 7", "f 2 7 6", "f 3 4 8", "f 3 8 7", "f 4 1 5", "f 4 5 8"
#' ), obj)
#' f <- grasp_objective(obj, trials = 3, seed = 1, heap_size = 4,
#'                      cache_dir = tempdir())
#' x <- c(p1 = 0, p2 = 12, p3 = 60, p4 = 18, p5 = 20, p6 = 30, p7 = 100, p8 = 14, p9 = 3)
#' score <- f(x)
#' score
#' attr(score, "details")$trials
grasp_objective <- function(object, trials = 15, seed = NULL, crn = TRUE, ...,
                            scale = "auto", cache_dir = grasp_cache_dir()) {
  path <- grasp_object_path(object)
  check_count(trials, min = 1)
  check_seed(seed)
  check_flag(crn)
  check_scale(scale)
  check_string(cache_dir)
  check_pybullet()
  fidelity <- check_fidelity(list(...))
  base_seed <- if (is.null(seed)) draw_seed() else as.integer(seed)
  count <- 0L
  repeats <- new.env(parent = emptyenv())
  objective <- function(x, seed = NULL) {
    check_seed(seed)
    params <- check_grasp_params(x)
    count <<- count + 1L
    # Common random numbers: every point's first evaluation sees the same
    # worlds; a point evaluated again (the final evaluations) sees new ones.
    key <- paste(format(params, digits = 12), collapse = ",")
    seen <- repeats[[key]] %||% 0L
    repeats[[key]] <- seen + 1L
    eval_seed <- if (!is.null(seed)) seed else if (crn) base_seed + seen else base_seed + count - 1L
    grasp_evaluate(path, params, trials, eval_seed, scale, cache_dir, fidelity)
  }
  dcf_objective(objective, grasp_space(), trials = trials, object = path,
                id = paste0("grasp:", tools::file_path_sans_ext(basename(path))))
}

# One evaluation in the Python simulation, its outcome as a score with details.
grasp_evaluate <- function(path, params, trials, seed, scale, cache_dir, fidelity,
                           call = rlang::caller_env()) {
  binpick <- dcf_py_module("binpick")
  args <- c(list(path, as.list(params), trials = as.integer(trials),
                 seed = as.integer(seed), scale = scale, cache_dir = cache_dir), fidelity)
  res <- tryCatch(do.call(binpick$evaluate, args), error = function(e) {
    dcf_abort("The bin-picking simulation failed.", class = "evaluation", parent = e,
              call = call)
  })
  details <- list(seed = as.integer(seed), trials = grasp_trials_frame(res$trials),
                  steps = as.integer(res$steps), cpu_seconds = res$cpu_seconds)
  structure(as.numeric(res$score), details = details)
}

# Per-trial outcomes as a data frame: every trial has every column (NA where a trial
# planned no grasp), so the details are JSON-able and easy to summarise.
grasp_trials_frame <- function(trials) {
  num <- function(t, nm) if (is.null(t[[nm]])) NA_real_ else as.numeric(t[[nm]])
  chr <- function(t, nm) if (is.null(t[[nm]])) NA_character_ else as.character(t[[nm]])
  data.frame(
    trial = seq_along(trials),
    score = vapply(trials, num, numeric(1), "score"),
    stage = vapply(trials, chr, character(1), "stage"),
    reason = vapply(trials, chr, character(1), "reason"),
    x = vapply(trials, num, numeric(1), "x"),
    y = vapply(trials, num, numeric(1), "y"),
    z = vapply(trials, num, numeric(1), "z"),
    angle = vapply(trials, num, numeric(1), "angle"),
    opening = vapply(trials, num, numeric(1), "opening"),
    stringsAsFactors = FALSE
  )
}

#' Is the bin-picking simulation available?
#'
#' Probes for real: imports the Python module `pybullet` in the Python that dcf uses
#' (option `dcf.python`, default `/usr/bin/python3`) and starts and stops a simulation
#' client. The answer is remembered for the session.
#'
#' @returns `TRUE` or `FALSE`.
#' @family grasp
#' @export
#' @examples
#' dcf_has_pybullet()
dcf_has_pybullet <- function() {
  if (is.null(the$has_pybullet)) {
    the$has_pybullet <- tryCatch(
      isTRUE(dcf_py_module("binpick")$has_pybullet()),
      error = function(e) FALSE
    )
  }
  the$has_pybullet
}

check_pybullet <- function(call = rlang::caller_env()) {
  if (!dcf_has_pybullet()) {
    python <- python_binary()
    dcf_abort(c(
      "The bin-picking simulation needs the Python module {.pkg pybullet}.",
      x = "It can't be imported (or can't start a simulation) in {.file {python}}.",
      i = "Install pybullet for that Python, or point option {.code dcf.python} at one that has it."
    ), class = "pybullet", call = call)
  }
  invisible(TRUE)
}

grasp_cache_dir <- function() {
  getOption("dcf.cache_dir", tools::R_user_dir("dcf", which = "cache"))
}

# An OBJ file given by path, or by name in the package's object library.
grasp_object_path <- function(object, call = rlang::caller_env()) {
  check_string(object, call = call)
  if (file.exists(object) && !dir.exists(object)) return(normalizePath(object))
  lib <- system.file("extdata", "objects", package = "dcf")
  candidate <- file.path(lib, paste0(object, ".obj"))
  if (nzchar(lib) && file.exists(candidate)) return(normalizePath(candidate))
  dcf_abort(c(
    "{.arg object} must be an OBJ file or the name of an object of dcf's library.",
    x = "There is no file {.file {object}} and no library object {.val {object}}."
  ), class = "argument", call = call)
}

check_grasp_params <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  nms <- space_names(grasp_space())
  if (is.list(x) && !is.data.frame(x)) x <- unlist(x)
  if (is.data.frame(x) && nrow(x) == 1L) x <- unlist(x)
  if (!is.numeric(x) || is.null(names(x)) || !all(nms %in% names(x))) {
    dcf_abort(c("{.arg {arg}} must be a named numeric vector with {.field {nms}}.",
                x = "Missing: {.field {setdiff(nms, names(x))}}."),
              class = "names", call = call)
  }
  x <- x[nms]
  if (any(!is.finite(x))) {
    dcf_abort("Grasp parameters must be finite, not {.val {x[!is.finite(x)]}}.",
              class = "argument", call = call)
  }
  stats::setNames(as.numeric(x), nms)
}

check_scale <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  ok <- identical(x, "auto") || (is.numeric(x) && length(x) == 1L && is.finite(x) && x > 0)
  if (!ok) {
    dcf_abort("{.arg {arg}} must be {.val auto} or a positive number.", class = "argument",
              call = call)
  }
  invisible(x)
}

# Fidelity settings are checked against the simulation's own list.
grasp_fidelity_names <- c("solver_iterations", "time_step", "heap_size", "image_size", "cell",
                          "vhacd_resolution", "vhacd_concavity", "settle_steps", "speed")

check_fidelity <- function(settings, call = rlang::caller_env()) {
  nms <- names(settings)
  if (length(settings) > 0L && (is.null(nms) || any(!nzchar(nms)))) {
    dcf_abort("Fidelity settings in {.arg ...} must be named.", class = "argument", call = call)
  }
  bad <- setdiff(nms, grasp_fidelity_names)
  if (length(bad) > 0L) {
    dcf_abort(c("Unknown fidelity setting{?s}: {.field {bad}}.",
                i = "Known: {.field {grasp_fidelity_names}}."),
              class = "argument", call = call)
  }
  for (nm in nms) check_number(settings[[nm]], min = 0, arg = nm, call = call)
  integers <- intersect(nms, c("solver_iterations", "heap_size", "image_size",
                               "vhacd_resolution", "settle_steps"))
  settings[integers] <- lapply(settings[integers], as.integer)
  settings
}
