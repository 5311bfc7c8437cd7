# Argument checks for exported functions: each fails with a classed error
# that names the argument and says what it must be.

# What an argument was, for "must be ..., not <this>": a single number is shown as itself,
# since "not a number" says nothing of 0, 1.5 or Inf, to 15 digits: 1 + 1e-15 shown as "1"
# would read as a value the check allows.
what_was <- function(x) {
  if (is.numeric(x) && length(x) == 1L && !is.object(x)) return(format(x, digits = 15))
  cli::format_inline("{.obj_type_friendly {x}}")
}

check_string <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env(),
                         allow_null = FALSE) {
  if (allow_null && is.null(x)) return(invisible(x))
  # A name of blanks only is one no listing shows: refused like an empty one.
  if (!(is.character(x) && length(x) == 1L && !is.na(x) && nzchar(trimws(x)))) {
    given <- if (is.character(x) && length(x) == 1L && !is.na(x)) {
      if (nzchar(x)) "blanks" else "an empty string"
    } else
      cli::format_inline("{.obj_type_friendly {x}}")
    dcf_abort("{.arg {arg}} must be a single string that is not blank, not {given}.",
              class = "argument", call = call)
  }
  invisible(x)
}

# One or more names (objects, tasks), each as check_string() wants one.
check_strings <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  ok <- is.character(x) && !is.object(x) && length(x) > 0L && !anyNA(x) && all(nzchar(trimws(x)))
  if (!ok) {
    given <- if (is.character(x) && !is.object(x) && length(x) > 0L) {
      blank <- is.na(x) | !nzchar(trimws(ifelse(is.na(x), "", x)))
      if (length(x) > 1L) sprintf("%d blank or missing among %d", sum(blank), length(x))
      else if (is.na(x)) "`NA`" else if (nzchar(x)) "blanks" else "an empty string"
    } else {
      cli::format_inline("{.obj_type_friendly {x}}")
    }
    dcf_abort("{.arg {arg}} must be one or more strings, none blank or missing, not {given}.",
              class = "argument", call = call)
  }
  invisible(x)
}

# A task's name is a key of the memory, and PostgreSQL can't index a text of over about 2700
# bytes: one limit for both backends, in characters (500 four-byte characters still fit).
task_name_max <- 500L

check_task_name <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  check_string(x, arg = arg, call = call)
  n <- nchar(x, "chars", allowNA = TRUE)
  if (is.na(n)) n <- nchar(x, "bytes")
  if (n > task_name_max) {
    dcf_abort("{.arg {arg}} must be a task name of at most {task_name_max} characters, not {n}.",
              class = "argument", call = call)
  }
  invisible(x)
}

check_count <- function(x, min = 0, max = .Machine$integer.max, arg = rlang::caller_arg(x),
                        call = rlang::caller_env()) {
  # Counts become integers (iterations, ids): one past R's integer range would be NA.
  ok <- is.numeric(x) && length(x) == 1L && !is.na(x) && is.finite(x) &&
    x == round(x) && x >= min && x <= min(max, .Machine$integer.max)
  if (!ok) {
    beyond <- is.numeric(x) && length(x) == 1L && isTRUE(x > .Machine$integer.max)
    range <- if (max < .Machine$integer.max) {
      "in [{min}, {max}]"
    } else if (beyond) {
      "from {min} to 2147483647 (R's integer range)"
    } else {
      "of at least {min}"
    }
    dcf_abort(paste0("{.arg {arg}} must be a whole number ", range, ", not {what_was(x)}."),
              class = "argument", call = call)
  }
  invisible(x)
}

# `finite`: a value that goes into the model as a score (an imputation) must be finite,
# where a limit (a timeout, an age) may be infinite. `above_min`: `min` itself is refused
# (a share of the evaluations that keeps none of them).
check_number <- function(x, min = -Inf, max = Inf, arg = rlang::caller_arg(x),
                         call = rlang::caller_env(), allow_null = FALSE, finite = FALSE,
                         above_min = FALSE) {
  if (allow_null && is.null(x)) return(invisible(x))
  ok <- is.numeric(x) && length(x) == 1L && !is.na(x) && x <= max &&
    (if (above_min) x > min else x >= min) && (!finite || is.finite(x))
  if (!ok) {
    number <- if (finite) "a finite number" else "a number"
    # A bound that is no bound is not named ("in [0, Inf]" reads as if Inf were allowed).
    what <- if (is.infinite(min) && is.infinite(max)) number
      else if (is.infinite(max)) sprintf("%s %s %s", number,
                                         if (above_min) "above" else "of at least", min)
      else if (is.infinite(min)) sprintf("%s of at most %s", number, max)
      else sprintf("%s in %s%s, %s]", number, if (above_min) "(" else "[", min, max)
    dcf_abort("{.arg {arg}} must be {what}, not {what_was(x)}.", class = "argument", call = call)
  }
  invisible(x)
}

# A finite number, or the one word that names a rule instead of a value (impute's "worst",
# the guard baseline's "reference").
check_number_or_word <- function(x, word, arg = rlang::caller_arg(x),
                                 call = rlang::caller_env()) {
  if (identical(x, word) || (is.numeric(x) && length(x) == 1L && is.finite(x))) {
    return(invisible(x))
  }
  dcf_abort("{.arg {arg}} must be a finite number or {.val {word}}, not {what_was(x)}.",
            class = "argument", call = call)
}

check_flag <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  if (!(is.logical(x) && length(x) == 1L && !is.na(x))) {
    dcf_abort("{.arg {arg}} must be `TRUE` or `FALSE`, not {.obj_type_friendly {x}}.",
              class = "argument", call = call)
  }
  invisible(x)
}

# A space, budget or settings is a list its constructor checked, which a user can still
# edit (`space$upper["b"] <- NA` would reach the objective, a `cmaes_lambda` of 1 fail
# after the design was spent). Built again from its fields, it is checked as the
# constructor checks it, before any evaluation; the error keeps the constructor's class.
check_rebuilds <- function(x, rebuild, builder, arg, call) {
  tryCatch(rebuild(x), dcf_error = function(e) {
    dcf_abort(c("{.arg {arg}} was changed after {.fn {builder}} built it, and is no longer valid.",
                i = "Build it again with {.fn {builder}}."),
              class = dcf_error_class_of(e), call = call, parent = e)
  })
  invisible(x)
}

# A seed becomes an R integer (set.seed(), the stored seed), so a whole number past the
# integer range is refused too: the message gives the range, since 2^31 is a whole number.
check_seed <- function(x, arg = rlang::caller_arg(x), call = rlang::caller_env()) {
  if (is.null(x)) return(invisible(x))
  ok <- is.numeric(x) && length(x) == 1L && !is.na(x) && x == round(x) &&
    abs(x) <= .Machine$integer.max
  if (!ok) {
    most <- format(.Machine$integer.max)
    dcf_abort(paste("{.arg {arg}} must be `NULL` or a whole number from -{most} to {most},",
                    "not {what_was(x)}."), class = "seed", call = call)
  }
  invisible(x)
}

# A new seed drawn from the caller's stream, so that an unseeded run can still
# be replayed from the seed recorded with it.
draw_seed <- function() {
  sample.int(.Machine$integer.max, 1L)
}

# A point cloud: a numeric matrix (or data frame) of finite x, y, z, one row per point,
# returned as a double matrix. Columns named x, y and z (in any order and case) are taken by
# name, others by position. Each failure names what is wrong with it.
check_points <- function(points, arg = rlang::caller_arg(points), call = rlang::caller_env()) {
  force(arg) # the argument's name, taken before `points` is converted below
  if (is.data.frame(points)) points <- as.matrix(points)
  points <- points_by_axis_names(points)
  if (!(is.matrix(points) && is.numeric(points))) {
    dcf_abort("{.arg {arg}} must be a numeric matrix with 3 columns (x, y, z), not {.obj_type_friendly {points}}.",
              class = "argument", call = call)
  }
  if (ncol(points) != 3L) {
    dcf_abort("{.arg {arg}} must have 3 columns (x, y, z); it has {ncol(points)}.",
              class = "argument", call = call)
  }
  if (nrow(points) == 0L) {
    dcf_abort("{.arg {arg}} must hold at least one point.", class = "argument", call = call)
  }
  if (any(!is.finite(points))) {
    dcf_abort("{.arg {arg}} must hold finite coordinates only.", class = "argument", call = call)
  }
  storage.mode(points) <- "double"
  points
}

# A cloud whose columns name the axes in another order (a scanner's z, y, x) read as
# positions would be another shape: its columns are put in x, y, z order.
points_by_axis_names <- function(points) {
  axes <- tolower(colnames(points))
  if (length(axes) != 3L || !setequal(axes, c("x", "y", "z")) || anyDuplicated(axes)) {
    return(points)
  }
  points[, match(c("x", "y", "z"), axes), drop = FALSE]
}

# A file that work will end in writing: its folder exists and takes files, and the file, if
# there, may be replaced. Checked before the work, which otherwise ends unsaved.
check_writable_file <- function(path, arg = rlang::caller_arg(path), call = rlang::caller_env()) {
  folder <- dirname(path)
  if (!dir.exists(folder)) {
    dcf_abort("{.arg {arg}}: the folder {.file {folder}} does not exist.", class = "argument",
              call = call)
  }
  if (dir.exists(path) || file.access(folder, 2L) != 0L ||
      (file.exists(path) && file.access(path, 2L) != 0L)) {
    dcf_abort("{.arg {arg}}: {.file {path}} can't be written.", class = "argument", call = call)
  }
  invisible(path)
}
