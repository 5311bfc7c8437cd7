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
#' # Noise and seeds
#' As in the paper, every evaluation is a new heap: the objective is noisy, which is why the
#' optimiser models it with a nugget and uses the expected quantile improvement. A heap is
#' built from one seed (recorded as `details$seed`; [grasp_snapshot()] shows it again), drawn
#' from a stream: evaluation `k` of a stream with seed `s` gets the `k`-th number of R's
#' Mersenne-Twister stream seeded with `s`. In [dcf_optimize()] the stream is the run's:
#' `s` is the run's seed and `k` the evaluation's number in the run, so the same run seed
#' gives the same heaps (a resumed run too) and runs with different seeds share no heap
#' ([dcf_experiment()] gives every run its own seed). Called directly, the objective uses
#' its own stream (`seed`, `k` = the number of the call).
#'
#' `crn = TRUE` (common random numbers) is a variance-reduction choice that departs from the
#' paper: the first evaluation of every parameter vector sees the stream's first heap, the
#' `k`-th evaluation of the same vector (the final evaluations of a run) its `k`-th heap, so
#' differences between vectors are not differences between heaps, but the optimiser then
#' fits the scores of a few heaps. In [dcf_optimize()] the run counts a vector's
#' evaluations (`stream`'s `visit`), its recorded ones included: a resumed run, or a second
#' run of the same seed on the same objective, sees the heaps of an uninterrupted run.
#' Called directly, the objective counts its own evaluations of the vector, per stream.
#' Calling the objective with `seed =` fixes the heap.
#'
#' # Isolation and failures
#' The simulation runs in a worker process that dcf starts on first use and reuses (one per
#' R process; parallel workers of [dcf_experiment()] each have their own), reached through
#' reticulate. When the objective is created, the worker reads, checks and decomposes the
#' mesh: a file that can't be read, has no faces, is not a closed surface (beyond a few
#' open edges), is, once scaled, larger than the largest bin holds (0.36 m) or too small
#' for the camera's height map (under four of its cells, 8 mm by default), or makes the
#' convex decomposition crash is an error of class `dcf_error_mesh`, before anything is
#' evaluated. So is a part too small for the planner to grasp: the worker drops copies of
#' it in the bin in ten orientations, sees them with the camera as an evaluation does, and
#' finds the planner's candidate regions under the most permissive parameters of
#' [grasp_space()] (`p4 = 30`, `p6 = 40`, `p7 = 30`); when no copy shows even half of the
#' least area the planner takes (120 mm², `p7 = 30`), not even two parts touching could make
#' one and every trial would score 0 (the library's compact parts under 6 to 12 mm, its
#' hammers under 16 to 23 mm).
#' When a copy shows more than half but less than the whole, only parts touching or lying
#' on one another make a region the planner takes: most trials will score 0, and a warning
#' of class `dcf_warning_part_small` says so. Either names the scale at which one part shows
#' a large enough region. The look takes a fraction of a second (a part of a usual size:
#' some 20 ms) and is cached with the part's decomposition.
#' A part wider, in every direction, than the gripper's jaws open (100 mm, `p3`'s largest:
#' a 150 mm cube) can be grasped in no pose: a warning of class `dcf_warning_part_wide`
#' gives its narrowest width and the scale at which it fits.
#' Faces wound inward (a mirrored CAD body) or inconsistently (some triangles one
#' way, some the other) are turned outward over each closed piece of the mesh, a message
#' (class `dcf_message`) says so, and the part is simulated as the correctly wound one;
#' so is a nearly closed mesh inside out as a whole (a triangle missing or doubled), and a
#' double-sided export (each face given twice, once each way) is read single-sided. A part
#' of more than 150,000 triangles (a dense scan) is seen by the camera through a copy
#' welded at 0.5 mm (the renderer leaves holes in meshes much finer than its pixels);
#' collisions and mass use the full mesh.
#' The part's collision shape is its convex decomposition (V-HACD, at `vhacd_resolution`),
#' made at the part's simulated size: the same part decomposes alike in any file units.
#' When that is a single convex hull holding more than 1.2 times the part's volume (a torus,
#' a plate with holes: the hole would be solid), the part is decomposed again at 4 and then
#' 16 times the resolution, up to the first that holds no more (an 80 mm torus: 4 s instead of
#' 0.6 s); when none does, the one holding least is kept and a warning of class
#' `dcf_warning_part_hulls` gives the ratio and the setting to raise. A file of several
#' bodies apart (pieces that neither touch nor nest: an assembly, a print plate) is simulated
#' as one rigid part, and a warning of class `dcf_warning_part_bodies` says how many. The
#' decompositions are
#' cached with the part. A part's mass is its volume at 700 kg/m³, clipped to 0.02 to 0.5 kg:
#' a 20 mm cube weighs 20 g, not 5.6 g, and a 0.62 kg part 0.5 kg.
#' When `scale = "auto"` reads the file in millimetres or rescales it, a message gives the
#' file's extent, the scale and the simulated size. These messages come once per session
#' and file.
#' During a run, a simulation that crashes (the worker dies, e.g. of a segmentation fault),
#' runs past `timeout` or raises a Python error is a failed evaluation of class
#' `dcf_error_evaluation` whose `details$failure` is `"crash"`, `"timeout"` or `"error"`:
#' [dcf_optimize()] records it and goes on (see its `on_error`), and the next evaluation
#' starts a new worker if the old one died. A worker killed from outside (signal 9 or 15:
#' another process, the system out of memory) is a `"crash"` whose message says so. A worker
#' that hangs or crashes while it starts is stopped after 60 s (option
#' `dcf.grasp_worker_start_timeout`), apart from `timeout`; its evaluation fails
#' (`"timeout"` or `"crash"`). When the mesh is checked, either of these is an error of class
#' `dcf_error_worker`, not the mesh's. A crash's message quotes the last lines the worker
#' wrote to its standard output or error (an assertion of V-HACD, a segfault's traceback).
#' The worker dies with the R process that started it, however that ends.
#'
#' @param object The part: a mesh file (Wavefront OBJ, STL or PLY; see Details), or the name
#'   of an object of the package's library (`inst/extdata/objects/<name>.obj`).
#' @param trials Number of pick-and-place trials per evaluation.
#' @param seed Seed of the objective's own heap stream (used when it is called outside
#'   [dcf_optimize()]), or `NULL` to draw one.
#' @param crn Common random numbers (see Noise and seeds)? `FALSE`, the paper's noise, by
#'   default.
#' @param ... Fidelity settings of the simulation: `solver_iterations` (30), `heap_size` (8),
#'   `image_size` (180 pixels), `cell` (0.002 m), `time_step` (1/240 s), `vhacd_resolution`
#'   (1e5), `vhacd_concavity` (0.02), `vhacd_max_vertices` (64), `settle_steps` (120),
#'   `settle_time_step` (1/120 s: the step while the heap settles, the trials run at
#'   `time_step`), `speed` (0.8 m/s). The bin, the drop box and the camera are sized for the
#'   part: a 0.30 m bin for parts up to 12 cm, larger for larger parts (2.5 times the
#'   part's largest extent, up to 0.9 m). The height-map cell is `cell` but no finer than
#'   one camera pixel on the bin's floor: with the default `image_size` a part over 12 cm
#'   gets a coarser one (2.9 mm for a 195 mm bottle, 5.2 mm for a 360 mm hammer); a larger
#'   `image_size` makes it finer, down to `cell`. Each must be above 0 (`cell` and
#'   `vhacd_concavity` may be 0), the counts (`solver_iterations`, `heap_size`,
#'   `image_size`, `vhacd_resolution`, `vhacd_max_vertices`, at least 4, and `settle_steps`)
#'   whole numbers: anything else is an error of class `dcf_error_argument`, before the mesh
#'   is read.
#' @param scale Factor from the mesh file's units to metres, or `"auto"` (metres when the
#'   largest extent is between 1 and 40 cm, millimetres when it is between 10 and 400, else
#'   rescaled to 8 cm).
#' @param cache_dir Where the cleaned meshes and their convex decompositions are cached. A
#'   full disk there is an error of class `dcf_error_cache_full` that names it (not the
#'   mesh's); a cache deleted during a run is made again.
#' @param timeout Seconds (above 0) an evaluation may take before its worker is stopped and the
#'   evaluation counts as failed (`"timeout"`). `NULL`: ten times the median of this
#'   objective's evaluations so far (at least 60 s), 600 s before the first one. The check
#'   of the mesh when the objective is created is not held to it: reading and decomposing
#'   a part the first time (then cached) may take minutes, and gets 600 s, or `timeout`
#'   when that is longer.
#' @returns A [dcf_objective()] (space [grasp_space()], `object` the mesh file, `trials`,
#'   id `"grasp:<name>@<digest>"`: the file's name, and 8 hex digits of a digest of its
#'   content and the scale, so that two parts' files of one name are two tasks): a function `f(x, seed = NULL, stream = NULL)` of a named numeric vector `x` (`p1`
#'   to `p9`, real scale, within [grasp_space()]: a point outside it is an error of class
#'   `dcf_error_argument`, before anything is simulated) that returns the score in
#'   \[0, 100\] with an attribute `"details"`:
#'   a list with `seed` (the heap's), `stream` (its stream seed and number), `crn`, `trials`
#'   (a data frame, one row per trial: `score`, `stage`, `reason` and the grasp pose),
#'   `steps` (physics steps), `cpu_seconds` and `seconds` (wall time). A failed evaluation
#'   signals an error whose field `details` holds `seed`, `stream`, `crn`, `failure`,
#'   `message` and `seconds`. [dcf_optimize()] passes `stream`. It also carries attributes
#'   `part` (what the worker
#'   found in the mesh: scale, extent, mass in kg, clipped to \[0.02, 0.5\] (see Details),
#'   number of convex hulls `n_hulls`, `hull_fill` (how many times the part's volume they
#'   hold, when measured), `vhacd_resolution` (the one they were made at), `scale_rule`,
#'   `file_extent` and `repairs`, the faces it turned), `seed` and `crn`.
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
grasp_objective <- function(object, trials = 15, seed = NULL, crn = FALSE, ...,
                            scale = "auto", cache_dir = grasp_cache_dir(), timeout = NULL) {
  path <- grasp_object_path(object)
  check_count(trials, min = 1)
  check_seed(seed)
  check_flag(crn)
  check_scale(scale)
  check_string(cache_dir)
  if (!is.null(timeout)) check_number(timeout, min = 0, above_min = TRUE)
  fidelity <- check_fidelity(list(...))
  # Taken before the worker reads the file: a change while it checks is caught by the first
  # evaluation.
  file <- grasp_file_state(path)
  part <- grasp_check_part(path, scale, cache_dir, fidelity,
                           timeout = grasp_check_timeout(timeout))
  grasp_inform_part(part, path)
  own_seed <- if (is.null(seed)) draw_seed() else as.integer(seed)
  state <- new.env(parent = emptyenv())
  state$file <- file
  state$calls <- 0L
  state$repeats <- list()
  state$seconds <- numeric()
  objective <- function(x, seed = NULL, stream = NULL) {
    check_seed(seed)
    params <- check_grasp_params(x)
    grasp_check_unchanged(path, state)
    state$calls <- state$calls + 1L
    stream <- grasp_stream(stream, params, own_seed, crn, state)
    heap <- if (is.null(seed)) grasp_heap_seed(stream[["seed"]], stream[["index"]]) else seed
    limit <- timeout %||% grasp_default_timeout(state$seconds)
    value <- tryCatch(
      grasp_evaluate(path, params, trials, heap, scale, cache_dir, fidelity, limit),
      dcf_error_evaluation = function(e) {
        # A failure's details say which heap of which stream failed, as a success's do.
        e$details <- c(e$details, list(stream = stream, crn = crn))
        stop(e)
      }
    )
    details <- utils::modifyList(attr(value, "details"), list(stream = stream, crn = crn))
    state$seconds <- c(state$seconds, details$seconds)
    structure(value, details = details)
  }
  f <- dcf_objective(objective, grasp_space(), trials = trials, object = path,
                     id = grasp_objective_id(path, state$file$sha256, part$scale %||% scale))
  structure(f, part = part, seed = own_seed, crn = crn)
}

# "grasp:<name>@<8 hex digits>": the part's file name for people, and a digest of its
# content and scale, so that two files called part.stl (two labs', or one edited since)
# are two tasks, and a run resumes only on the part it started with.
grasp_objective_id <- function(path, sha256, scale) {
  digest <- substr(digest::digest(paste(sha256, format(scale, digits = 15)), algo = "sha256",
                                  serialize = FALSE), 1L, 8L)
  paste0("grasp:", tools::file_path_sans_ext(basename(path)), "@", digest)
}

# What the objective checked of its mesh file: its content's digest, and the size and time
# that tell cheaply whether it may have changed.
grasp_file_state <- function(path) {
  info <- file.info(path, extra_cols = FALSE)
  list(size = info$size, mtime = info$mtime, sha256 = digest::digest(file = path, algo = "sha256"))
}

# A mesh file re-exported under a live objective would be scored without the checks it
# passed (its size, what the planner sees of it) and mix two parts in one run: the run
# stops instead (dcf_error_objective_changed, its evaluations kept). A file touched but
# not changed (the same content) is fine.
grasp_check_unchanged <- function(path, state, call = rlang::caller_env()) {
  info <- file.info(path, extra_cols = FALSE)
  if (identical(info$size, state$file$size) && identical(info$mtime, state$file$mtime)) {
    return(invisible())
  }
  now <- if (is.na(info$size)) NA_character_ else digest::digest(file = path, algo = "sha256")
  if (identical(now, state$file$sha256)) {
    state$file <- list(size = info$size, mtime = info$mtime, sha256 = now)
    return(invisible())
  }
  dcf_abort(c("The mesh file {.file {path}} {if (is.na(now)) 'is gone' else 'changed'} since its objective was created.",
              i = "A run continues on the part it started with: create the objective again with {.fn grasp_objective} (a changed part is a new task, its id another), and start a run on it."),
            class = "objective_changed", call = call)
}

# The heap stream of an evaluation and the heap's number in it, c(seed =, index =): the
# run's stream in dcf_optimize() (`stream` holds its seed, the evaluation's iteration and the
# run's `visit` of the point), else the objective's own. Under common random numbers the
# number is how often the point has been evaluated: the run counts (its records, a resumed
# run's included), so a resumed run, or a second run on this objective, sees the heaps of an
# uninterrupted one; a direct call counts on this objective, per stream.
grasp_stream <- function(stream, params, own_seed, crn, state) {
  seed <- if (is.null(stream)) own_seed else as.integer(stream[["seed"]])
  if (!crn) {
    index <- if (is.null(stream)) state$calls else as.integer(stream[["iteration"]])
    return(c(seed = seed, index = index))
  }
  if (!is.null(stream) && "visit" %in% names(stream)) {
    return(c(seed = seed, index = as.integer(stream[["visit"]])))
  }
  key <- paste(seed, point_key(params), sep = ",")
  state$repeats[[key]] <- (state$repeats[[key]] %||% 0L) + 1L
  c(seed = seed, index = state$repeats[[key]])
}

# The seed of heap `index` of the stream `seed`: that number of R's Mersenne-Twister stream
# seeded with `seed`, whatever the session's random number generator is.
grasp_heap_seed <- function(seed, index) {
  draws <- withr::with_seed(seed, stats::runif(index), .rng_kind = "Mersenne-Twister",
                            .rng_normal_kind = "Inversion", .rng_sample_kind = "Rejection")
  as.integer(floor(draws[[index]] * .Machine$integer.max))
}

# The check of a part when its objective is created reads, cleans and decomposes the mesh
# once (then cached): V-HACD on a dense part can take minutes, far longer than the
# evaluations that `timeout` is sized for, so it gets 600 s, or `timeout` when longer.
grasp_check_timeout <- function(timeout) {
  max(600, timeout %||% 0)
}

grasp_default_timeout <- function(seconds) {
  if (length(seconds) == 0L) return(600)
  max(60, 10 * stats::median(seconds))
}

# Asks the worker whether pybullet is there and the part can be simulated: a classed error
# before any evaluation when not. A crash of the worker here is V-HACD's (or the reader's);
# a worker killed from outside, or one that could not start, is not the mesh's fault.
grasp_check_part <- function(path, scale, cache_dir, fidelity, timeout,
                             call = rlang::caller_env()) {
  args <- c(list(path, scale = scale, cache_dir = cache_dir), fidelity)
  res <- grasp_worker_call("check_part", args, timeout = timeout, call = call)
  if (isTRUE(res$killed) || identical(res$stage, "start")) {
    dcf_abort(c("The simulation's worker process could not check {.file {path}}.",
                x = "{res$message}", i = "This is not the mesh's fault: try again."),
              class = "worker", failure = res$failure, call = call)
  }
  if (!is.null(res$failure)) {
    what <- switch(res$failure,
                   crash = "Reading or decomposing the mesh crashed the simulation's worker.",
                   timeout = "Reading or decomposing the mesh took too long.",
                   "The mesh could not be prepared for the simulation.")
    dcf_abort(c("{.file {path}} can't be simulated.", x = what, i = "{res$message}"),
              class = "mesh", failure = res$failure, call = call)
  }
  if (!isTRUE(res$value$pybullet)) abort_no_pybullet(call)
  if (!is.null(full <- res$value$cache_full)) {
    dcf_abort(c("No space left on the disk of the simulation's cache directory {.file {full}}.",
                i = paste("Free space there, or give {.arg cache_dir} (option",
                          "{.code dcf.cache_dir}) on another disk.")),
              class = "cache_full", call = call)
  }
  # The worker's sentences are interpolated, not used as templates: a path may hold braces.
  # What the planner can see of the part comes with what to do (`hint`).
  problem <- res$value$problem
  warning <- res$value$warning
  hint <- res$value$hint
  if (!is.null(problem)) {
    dcf_abort(c("{.file {path}} can't be simulated.", x = "{problem}",
                i = if (!is.null(hint)) "{hint}"),
              class = "mesh", call = call)
  }
  if (!is.null(warning)) {
    dcf_warn(c("Most trials on {.file {path}} will score 0.", "!" = "{warning}",
               i = if (!is.null(hint)) "{hint}"),
             class = "part_small")
  }
  grasp_warn_part(res$value, path)
  res$value$part
}

# What the simulation does to a part it accepts that the user would not expect: the collision
# shape fills its holes even at the finest resolution the worker tried (the setting that
# makes it finer still is the user's to pay for: V-HACD's time grows with it), the file
# holds several bodies apart, which move as one, or the part is too wide for the jaws
# whichever way it lies (a warning, not an error: the user may mean to measure just that).
grasp_warn_part <- function(checked, path) {
  if (!is.null(wide <- checked$width_warning)) {
    dcf_warn(c("Every trial on {.file {path}} will score 0.", "!" = "{wide$warning}.",
               i = "{wide$hint}"),
             class = "part_wide")
  }
  if (!is.null(found <- checked$hulls_warning)) {
    resolution <- format(4 * checked$part$vhacd_resolution, scientific = TRUE)
    dcf_warn(c("The simulation fills the holes of {.file {path}}.", "!" = "{found}.",
               i = paste("Give a finer decomposition, e.g.",
                         "{.code vhacd_resolution = {resolution}}",
                         "(V-HACD's time grows with it).")),
             class = "part_hulls")
  }
  if (!is.null(found <- checked$bodies_warning)) {
    dcf_warn(c("{.file {path}} is simulated as one rigid part.", "!" = "{found}.",
               i = "Give each body its own file to simulate them apart."),
             class = "part_bodies")
  }
  invisible()
}

# What the worker did to the user's file that the user should know, once per session and
# file: faces it turned outward, and the units or the size that `scale = "auto"` chose (a
# part in metres is simulated as written, which needs no word). The file's path is in the
# key, as the documentation promises: two files of the same geometry share their cleaned
# mesh, and the second would go unmentioned. The cleaned mesh and the scale stay in it, so
# a file edited in the session is told of anew.
grasp_inform_part <- function(part, path) {
  if (is.null(part$scale_rule)) return(invisible())
  name <- basename(path)
  key <- paste(path, part$clean, part$scale)
  for (repair in unlist(part$repairs)) {
    dcf_inform(c("Repaired the faces of {.file {name}} for the simulation.", i = "{repair}."),
               .frequency = "once", .frequency_id = paste("dcf_grasp_repair", key))
  }
  if (part$scale_rule %in% c("millimetres", "rescaled")) grasp_inform_scale(part, name, key)
  invisible()
}

# The file's extent, the scale chosen and the simulated size of a part whose units
# `scale = "auto"` read as millimetres, or that it rescaled.
grasp_inform_scale <- function(part, name, key) {
  size <- function(x) paste(vapply(signif(x, 3), format, ""), collapse = " x ")
  file_extent <- unlist(part$file_extent)
  extent <- size(file_extent)
  simulated <- size(1000 * unlist(part$extent))
  scale <- format(signif(part$scale, 3))
  message <- if (identical(part$scale_rule, "millimetres")) {
    c(paste("Read {.file {name}} in millimetres ({.code scale = \"auto\"}): its extent",
            "{extent} is simulated as {simulated} mm (scale {scale})."),
      # 10 to 40 file units also make a plausible part in centimetres.
      i = if (max(file_extent) <= 40) "If the file is in centimetres, give {.code scale = 0.01}.")
  } else {
    c(paste("Rescaled {.file {name}} to 8 cm ({.code scale = \"auto\"}): its extent {extent}",
            "is neither metres (0.01 to 0.4) nor millimetres (10 to 400); it is simulated as",
            "{simulated} mm (scale {scale})."),
      i = "Give {.arg scale} (the factor from the file's units to metres) to keep its size.")
  }
  dcf_inform(message, .frequency = "once", .frequency_id = paste("dcf_grasp_scale", key))
}

# One evaluation in the worker, its outcome as a score with details; a failure is a classed
# error carrying the details (dcf_optimize() records them with the failed evaluation).
grasp_evaluate <- function(path, params, trials, seed, scale, cache_dir, fidelity,
                           timeout = Inf, call = rlang::caller_env()) {
  args <- c(list(path, as.list(params), trials = as.integer(trials),
                 seed = as.integer(seed), scale = scale, cache_dir = cache_dir), fidelity)
  clock <- proc.time()[["elapsed"]]
  res <- grasp_worker_call("evaluate", args, timeout = timeout, call = call)
  seconds <- proc.time()[["elapsed"]] - clock
  if (!is.null(res$failure)) {
    dcf_abort(c("The bin-picking simulation failed ({res$failure}).", x = "{res$message}"),
              class = "evaluation", call = call,
              details = list(seed = as.integer(seed), failure = res$failure,
                             message = res$message, seconds = seconds))
  }
  out <- res$value
  details <- list(seed = as.integer(seed), trials = grasp_trials_frame(out$trials),
                  steps = as.integer(out$steps), cpu_seconds = out$cpu_seconds,
                  seconds = seconds)
  structure(as.numeric(out$score), details = details)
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
#' Probes for real: imports the Python module `pybullet` in the Python the simulation's
#' worker uses (the one this session runs, else option `dcf.python`, default
#' `/usr/bin/python3`) and starts and stops a simulation client, in a process of its own,
#' as every simulation call does. The answer is remembered for the session.
#'
#' @returns `TRUE` or `FALSE`.
#' @family grasp
#' @export
#' @examples
#' dcf_has_pybullet()
dcf_has_pybullet <- function() {
  if (is.null(the$has_pybullet)) the$has_pybullet <- pybullet_probe(python_in_use())
  the$has_pybullet
}

# binpick.has_pybullet() in a Python process of its own: pybullet's C++ starting a client in
# R's process could take the session down with it (see R/grasp-worker.R).
pybullet_probe <- function(python) {
  if (!nzchar(python) || !file.exists(python) || dir.exists(python)) return(FALSE)
  code <- paste("import sys; sys.path.insert(0, sys.argv[1]); from dcf import binpick;",
                "print(binpick.has_pybullet())")
  out <- suppressWarnings(tryCatch(
    system2(python, c("-c", shQuote(code), shQuote(python_path())), stdout = TRUE,
            stderr = FALSE, timeout = 60),
    error = function(e) NULL))
  is.null(attr(out, "status")) && identical(utils::tail(trimws(out), 1L), "True")
}

# The worker found no usable pybullet for the part it was asked to check. The way to
# another interpreter depends on what chose this one (RETICULATE_PYTHON overrides the
# option), as for every other Python feature.
abort_no_pybullet <- function(call = rlang::caller_env()) {
  python <- python_in_use()
  hint <- python_choice_hint(python_requested()$by, running = reticulate::py_available(),
                             needs = "it")
  dcf_abort(c(
    "The bin-picking simulation needs the Python module {.pkg pybullet}.",
    x = "It can't be imported (or can't start a simulation) in {.file {python}}.",
    i = "Install pybullet for that Python.",
    i = cli::format_inline(hint)
  ), class = "pybullet", call = call)
}

grasp_cache_dir <- function() {
  getOption("dcf.cache_dir", tools::R_user_dir("dcf", which = "cache"))
}

# A mesh file given by path, or by name in the package's object library.
grasp_object_path <- function(object, call = rlang::caller_env()) {
  check_string(object, call = call)
  if (file.exists(object) && !dir.exists(object)) return(normalizePath(object))
  lib <- system.file("extdata", "objects", package = "dcf")
  candidate <- file.path(lib, paste0(object, ".obj"))
  if (nzchar(lib) && file.exists(candidate)) return(normalizePath(candidate))
  dcf_abort(c(
    "{.arg object} must be a mesh file (OBJ, STL, PLY) or the name of an object of dcf's library.",
    x = "There is no file {.file {object}} and no library object {.val {object}}."
  ), class = "argument", call = call)
}

check_grasp_params <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  force(arg) # the argument's name, taken before a list `x` is unlisted below
  nms <- space_names(grasp_space())
  if (is.list(x) && !is.data.frame(x)) x <- unlist(x)
  if (is.data.frame(x) && nrow(x) == 1L) x <- unlist(x)
  if (!is.numeric(x) || is.null(names(x)) || !all(nms %in% names(x))) {
    dcf_abort(c("{.arg {arg}} must be a named numeric vector with {.field {nms}}.",
                x = "Missing: {.field {setdiff(nms, names(x))}}."),
              class = "names", call = call)
  }
  # Outside grasp_space() the planner is not defined (p9 = -1 divides by zero, p3 = 500 is
  # clipped to the gripper's opening): refused before a heap is built.
  check_objective_point(x[nms], grasp_space(), arg = arg, class = "argument", call = call)
}

check_scale <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  ok <- identical(x, "auto") || (is.numeric(x) && length(x) == 1L && is.finite(x) && x > 0)
  if (!ok) {
    dcf_abort("{.arg {arg}} must be {.val auto} or a positive number, not {what_was(x)}.",
              class = "argument", call = call)
  }
  invisible(x)
}

# Fidelity settings are checked against the simulation's own list, and each against what it
# means there, before any world is built: a count of at least `min` (no parts is an empty bin
# that scores 0 in every evaluation, no settling steps drop the trials' parts in mid-air, a
# hull needs 4 vertices), or a finite number above 0 (a step or a speed of 0 divides by zero
# in every evaluation), or at least 0 where 0 means something (`cell`: as fine as a camera
# pixel; `vhacd_concavity`: as concave as nothing). The Python package checks the same rules
# (`FIDELITY_RULES` in binpick.py; a test keeps the two alike).
grasp_fidelity_rules <- list(
  solver_iterations = list(count = 1), heap_size = list(count = 1),
  image_size = list(count = 1), vhacd_resolution = list(count = 1),
  vhacd_max_vertices = list(count = 4), settle_steps = list(count = 1),
  time_step = list(positive = TRUE), settle_time_step = list(positive = TRUE),
  speed = list(positive = TRUE), cell = list(min = 0), vhacd_concavity = list(min = 0)
)
grasp_fidelity_names <- names(grasp_fidelity_rules)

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
  for (nm in nms) {
    settings[[nm]] <- check_fidelity_value(settings[[nm]], grasp_fidelity_rules[[nm]], nm, call)
  }
  settings
}

# One setting checked by its rule (see grasp_fidelity_rules); a count comes back an integer.
check_fidelity_value <- function(x, rule, arg, call) {
  if (!is.null(rule$count)) {
    check_count(x, min = rule$count, arg = arg, call = call)
    return(as.integer(x))
  }
  if (isTRUE(rule$positive)) {
    if (!(is.numeric(x) && length(x) == 1L && is.finite(x) && x > 0)) {
      dcf_abort("{.arg {arg}} must be a finite number above 0, not {what_was(x)}.",
                class = "argument", call = call)
    }
    return(x)
  }
  check_number(x, min = rule$min, finite = TRUE, arg = arg, call = call)
  x
}
