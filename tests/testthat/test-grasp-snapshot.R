test_that("a snapshot is a PNG of the camera view and the height map", {
  skip_if_no_pybullet()
  file <- withr::local_tempfile(fileext = ".png")
  out <- grasp_snapshot(local_box_obj(), good_grasp_params(), file, seed = 3,
                        heap_size = 3, image_size = 120, height = 120,
                        cache_dir = withr::local_tempdir())
  expect_equal(out, file)
  bytes <- readBin(file, "raw", 24)
  expect_equal(bytes[1:8], as.raw(c(0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a)))
  expect_equal(png_size(file), c(240, 120))
  # By default 360 pixels high, whatever the camera's resolution.
  grasp_snapshot(local_box_obj(), good_grasp_params(), file, seed = 3, heap_size = 3,
                 cache_dir = withr::local_tempdir())
  expect_equal(png_size(file), c(720, 360))
})

test_that("a snapshot plans on the image an evaluation sees, drawn at its own height", {
  # The default picture once raised the camera to 360 pixels, and the planner chose on that
  # image another grasp than the evaluation's trial had executed.
  calls <- list()
  local_package_binding("grasp_check_part", function(...) list())
  local_package_binding("grasp_worker_call", function(fun, args, ...) {
    calls[[fun]] <<- args
    list(value = args$file)
  })
  grasp_snapshot(local_box_obj(), good_grasp_params(), tempfile(), seed = 3)
  args <- calls$snapshot_file
  expect_false("image_size" %in% names(args))
  expect_equal(args$height, 360L)
  grasp_snapshot(local_box_obj(), good_grasp_params(), tempfile(), image_size = 240,
                 height = 480)
  expect_equal(calls$snapshot_file[c("image_size", "height")],
               list(image_size = 240L, height = 480L))
})

test_that("without pybullet a snapshot is a classed error", {
  skip_if(dcf_has_pybullet(), "pybullet is available")
  file <- withr::local_tempfile(fileext = ".png")
  expect_error(grasp_snapshot(local_box_obj(), good_grasp_params(), file),
               class = "dcf_error_pybullet")
  expect_false(file.exists(file))
})

test_that("snapshot parameters are checked", {
  expect_error(grasp_snapshot(local_box_obj(), c(p1 = 0), tempfile()),
               class = "dcf_error_names")
  expect_error(grasp_snapshot(local_box_obj(), replace(good_grasp_params(), "p9", -1),
                              tempfile()),
               class = "dcf_error_argument", "p9 = -1 is outside")
  expect_error(grasp_snapshot(local_box_obj(), good_grasp_params(), tempfile(), height = 0),
               class = "dcf_error_argument")
})

test_that("a file that can't be written is refused before the world is built", {
  # The world was built and simulated first, and Python's FileNotFoundError blamed on the
  # simulation (dcf_error_evaluation).
  local_package_binding("grasp_worker_call", function(...) stop("the worker was called"))
  dir <- withr::local_tempdir()
  expect_error(grasp_snapshot(local_box_obj(), good_grasp_params(),
                              file.path(dir, "no", "such", "grasp.png")),
               class = "dcf_error_argument", "does not exist")
  expect_error(grasp_snapshot(local_box_obj(), good_grasp_params(), dir),
               class = "dcf_error_argument", "can't be written")
})
