# Fixtures for the bin-picking tests: a part written as an OBJ file, and a skip that
# probes pybullet for real and turns into a failure where CI promises pybullet.

# `inside_out`: every face wound inward, as a mirrored CAD body comes.
local_box_obj <- function(sx = 0.06, sy = 0.035, sz = 0.025, inside_out = FALSE,
                          env = parent.frame()) {
  path <- withr::local_tempfile(fileext = ".obj", .local_envir = env)
  x <- c(-1, 1, 1, -1, -1, 1, 1, -1) * sx / 2
  y <- c(-1, -1, 1, 1, -1, -1, 1, 1) * sy / 2
  z <- c(-1, -1, -1, -1, 1, 1, 1, 1) * sz / 2
  faces <- c("1 3 2", "1 4 3", "5 6 7", "5 7 8", "1 2 6", "1 6 5",
             "2 3 7", "2 7 6", "3 4 8", "3 8 7", "4 1 5", "4 5 8")
  if (inside_out) {
    faces <- vapply(strsplit(faces, " "), function(t) paste(rev(t), collapse = " "), "")
  }
  writeLines(c(sprintf("v %.4f %.4f %.4f", x, y, z), paste("f", faces)), path)
  path
}

# A worker whose check_part answers `part` (what binpick.check_part returns for a prepared
# part), with a `problem` or a `warning` and its `hint` when given, and any other field of
# its answer in `...` (`hulls_warning`): a module written for the test, so the R side of
# grasp_objective() (messages, errors) is tested without pybullet.
local_checked_part <- function(part, problem = NULL, warning = NULL, hint = NULL, ...,
                               env = parent.frame()) {
  skip_if_no_python_numpy()
  dir <- withr::local_tempdir(.local_envir = env)
  part$clean <- file.path(dir, "clean.obj")  # the key of "once per session" messages
  answer <- list(pybullet = TRUE, part = part, problem = problem, warning = warning,
                 hint = hint, ...)
  json <- jsonlite::toJSON(answer, auto_unbox = TRUE, null = "null", digits = NA)
  writeLines(c("import json", "", "def has_pybullet():", "    return True", "",
               "def check_part(path, scale='auto', cache_dir=None, **settings):",
               sprintf("    return json.loads(%s)", encodeString(json, quote = "'"))),
             file.path(dir, "dcf_checked_part.py"))
  withr::local_options(dcf.grasp_worker_module = c(module = "dcf_checked_part", path = dir),
                       .local_envir = env)
  grasp_worker_stop()
  withr::defer(grasp_worker_stop(), envir = env)
  invisible(part)
}

# A prepared part as binpick.check_part describes it (metres; file units in `file_extent`).
checked_part <- function(scale_rule = "metres", scale = 1, file_extent = c(0.06, 0.035, 0.025),
                         repairs = character()) {
  list(source = "part.obj", scale = scale, scale_rule = scale_rule,
       extent = as.list(scale * file_extent), file_extent = as.list(file_extent),
       repairs = as.list(repairs), mass = 0.03675, com = list(0, 0, 0), n_hulls = 1L)
}

skip_if_no_pybullet <- function() {
  if (dcf_has_pybullet()) return(invisible(TRUE))
  if (identical(Sys.getenv("DCF_REQUIRE_PYBULLET"), "1")) {
    testthat::fail("DCF_REQUIRE_PYBULLET=1 but pybullet can't be used.")
  }
  testthat::skip("pybullet is not available")
}

good_grasp_params <- function() {
  c(p1 = 0, p2 = 12, p3 = 60, p4 = 18, p5 = 20, p6 = 30, p7 = 100, p8 = 14, p9 = 3)
}

# The simulation's worker with the test suite's stand-in for pybullet
# (fixtures/standin/dcf_standin.py: scripted outcomes, no physics), so CI exercises the R
# side of grasp_objective() without pybullet. `script` lists one action per evaluation
# ("ok", "abort", "sleep 5", "raise"); the worker is restarted so that it reads it.
local_standin_worker <- function(script = character(), env = parent.frame()) {
  skip_if_no_python_numpy()
  file <- withr::local_tempfile(.local_envir = env)
  writeLines(script, file)
  withr::local_envvar(DCF_STANDIN_SCRIPT = file,
                      DCF_STANDIN_DCF_PATH = python_path(), .local_envir = env)
  withr::local_options(dcf.grasp_worker_module = c(
    module = "dcf_standin", path = normalizePath(testthat::test_path("fixtures", "standin"))
  ), .local_envir = env)
  withr::local_options(dcf.cache_dir = withr::local_tempdir(.local_envir = env),
                       .local_envir = env)
  grasp_worker_stop()
  withr::defer(grasp_worker_stop(), envir = env)
  invisible(file)
}

# Runs `f(ns, ...)` (`ns`: dcf's namespace) in a child R process with dcf loaded, the source
# tree under test_local() and the installed package under R CMD check, and this session's
# stand-in worker module; `background = TRUE` gives the callr::r_bg() process instead of f's
# value. `f` must be self-contained: it runs where none of this session's objects are.
in_child_with_standin <- function(f, args = list(), background = FALSE) {
  pkg <- normalizePath(testthat::test_path("..", ".."))
  if (!file.exists(file.path(pkg, "DESCRIPTION"))) pkg <- NULL
  environment(f) <- globalenv()
  child <- function(pkg, module, env, f, args) {
    do.call(Sys.setenv, as.list(env))
    options(dcf.grasp_worker_module = module, dcf.verbose = FALSE)
    if (is.null(pkg)) {
      loadNamespace("dcf")
    } else {
      suppressMessages(pkgload::load_all(pkg, quiet = TRUE, helpers = FALSE))
    }
    do.call(f, c(list(asNamespace("dcf")), args))
  }
  given <- list(pkg = pkg, module = getOption("dcf.grasp_worker_module"),
                env = Sys.getenv(c("DCF_STANDIN_SCRIPT", "DCF_STANDIN_DCF_PATH")),
                f = f, args = args)
  if (background) callr::r_bg(child, given) else callr::r(child, given)
}

# How many evaluations the stand-in has been asked for (it counts in a file next to the
# script, across crashes of its worker).
standin_evaluations <- function(script) {
  counter <- paste0(script, ".count")
  if (file.exists(counter)) as.integer(readLines(counter, warn = FALSE)) else 0L
}

# Width and height of a PNG file, from its IHDR chunk (big-endian).
png_size <- function(file) {
  bytes <- readBin(file, "raw", 24)
  size <- function(b) sum(as.integer(b) * 256^(3:0))
  c(size(bytes[17:20]), size(bytes[21:24]))
}
