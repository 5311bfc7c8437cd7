# A picture of what the simulated robot sees and which grasp the planner chooses.

#' Picture the planned grasp
#'
#' Builds the bin-picking world of [grasp_objective()] from `seed`, takes the camera image
#' of the first trial, plans a grasp with `params` and writes a PNG: on the left the camera
#' view with the grasp drawn (finger footprints in orange, closing line in red), on the right
#' the planner's height map with its candidate surfaces (accepted in green, rejected in red,
#' chosen in yellow).
#'
#' With the fidelity settings of an evaluation (the same `...`, by default none), the grasp
#' drawn is the one that evaluation's first trial executes on the heap of that seed
#' (`details$seed`, `details$trials[1, ]`): the camera and the planner see the image they
#' see there, and a taller picture is that image enlarged.
#'
#' @inheritParams grasp_objective
#' @param params The nine planner parameters: a named numeric vector (`p1` to `p9`, real
#'   scale, within [grasp_space()]), a named list or a one-row data frame.
#' @param file Path of the PNG file to write: a file that can't be written there (its folder
#'   missing or read-only, or `file` a folder) is an error of class `dcf_error_argument`,
#'   before anything is simulated.
#' @param seed Seed of the world (the heap).
#' @param ... Fidelity settings, as for [grasp_objective()]. `image_size` is the camera's,
#'   as in an evaluation: another one than the objective's gives the planner another image,
#'   and may draw another grasp than the one the evaluation tried.
#' @param height The picture's height in pixels (its width is twice that).
#' @returns `file`, invisibly.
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
#' x <- c(p1 = 0, p2 = 12, p3 = 60, p4 = 18, p5 = 20, p6 = 30, p7 = 100, p8 = 14, p9 = 3)
#' grasp_snapshot(obj, x, file.path(tempdir(), "grasp.png"), cache_dir = tempdir())
grasp_snapshot <- function(object, params, file, seed = 1, ..., height = 360, scale = "auto",
                           cache_dir = grasp_cache_dir()) {
  path <- grasp_object_path(object)
  params <- check_grasp_params(params)
  check_string(file)
  # Checked before the world is built and simulated, which otherwise ends unsaved with
  # Python's complaint about the path.
  check_writable_file(path.expand(file), arg = "file")
  check_seed(seed)
  check_count(height, min = 16)
  check_scale(scale)
  check_string(cache_dir)
  fidelity <- check_fidelity(list(...))
  grasp_check_part(path, scale, cache_dir, fidelity, timeout = grasp_check_timeout(NULL))
  if (is.null(seed)) seed <- 1L
  args <- c(list(path, as.list(params), seed = as.integer(seed), file = path.expand(file),
                 height = as.integer(height), scale = scale, cache_dir = cache_dir), fidelity)
  res <- grasp_worker_call("snapshot_file", args, timeout = 600)
  if (!is.null(res$failure)) {
    dcf_abort(c("The bin-picking simulation failed to picture the grasp ({res$failure}).",
                x = "{res$message}"), class = "evaluation")
  }
  invisible(file)
}
