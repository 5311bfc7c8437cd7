# How the memory writes R values: times as seconds since 1970 UTC, everything else as JSON
# text, exactly. jsonlite writes at most 15 significant digits, which does not round-trip
# every double; 17 always do, so numbers are formatted here and only the parsing is left to
# jsonlite.

now_seconds <- function() as.numeric(Sys.time())

as_time <- function(x) .POSIXct(as.numeric(x), tz = "UTC")

# NULL and NA, as SQL parameters, are typed NAs.
sql_value <- function(x, type = c("character", "double", "integer")) {
  if (is.null(x) || length(x) == 0L || all(is.na(x))) {
    return(switch(match.arg(type), character = NA_character_, double = NA_real_,
                  integer = NA_integer_))
  }
  x
}

# Evaluates `code` with C's decimal point. C's number formatting and parsing follow
# LC_NUMERIC, and so do sprintf(), jsonlite (both ways) and the database drivers' text:
# under a decimal comma (Sys.setlocale("LC_NUMERIC", "de_DE.UTF-8")) every stored array
# read "[0,5,1,25]", which no later reader could parse, and a good memory read 0.5 as 0.
# The user's setting is put back after.
with_c_numeric <- function(code) {
  numeric <- Sys.getlocale("LC_NUMERIC")
  if (!identical(numeric, "C")) {
    Sys.setlocale("LC_NUMERIC", "C")
    # R warns on setting LC_NUMERIC to anything but C: this is the user's own setting.
    on.exit(suppressWarnings(Sys.setlocale("LC_NUMERIC", numeric)), add = TRUE)
  }
  code
}

sprintf_c <- function(fmt, ...) with_c_numeric(sprintf(fmt, ...))

# jsonlite's reader with C's decimal point (see with_c_numeric()).
json_parse <- function(txt, ...) with_c_numeric(jsonlite::parse_json(txt, ...))

# A numeric vector as a JSON array. Parameter vectors and point clouds are always finite.
json_numbers <- function(x) {
  paste0("[", paste(sprintf_c("%.17g", x), collapse = ","), "]")
}

# Each row of a numeric matrix as a JSON array, vectorised over rows.
json_rows <- function(m) {
  if (nrow(m) == 0L) return(character())
  fmt <- paste0("[", paste(rep("%.17g", ncol(m)), collapse = ","), "]")
  do.call(sprintf_c, c(list(fmt), lapply(seq_len(ncol(m)), function(j) m[, j])))
}

# JSON arrays of `d` numbers each (one per element of `txt`) back to an n x d matrix.
# One call to the parser for all rows: per-row parsing is ten times slower.
json_parse_rows <- function(txt, d) {
  if (length(txt) == 0L) return(matrix(numeric(), 0L, d))
  m <- json_parse(paste0("[", paste(txt, collapse = ","), "]"),
                  simplifyVector = TRUE, simplifyMatrix = TRUE)
  storage.mode(m) <- "double"
  matrix(m, nrow = length(txt), ncol = d)
}

# A JSON array of numbers, or of arrays of numbers, flattened in reading order (row by row).
json_parse_numbers <- function(txt) {
  as.double(unlist(json_parse(txt, simplifyVector = FALSE)))
}

# The exact codec for any R value made of NULL, logical, integer, double, character and
# lists, with their attributes (names, class, dim, factor levels, data frames...), so that
# json_unpack(json_pack(x)) is identical to x.
json_pack <- function(x) {
  type <- typeof(x)
  fields <- paste0('"type":"', type, '"')
  if (!is.null(x)) {
    fields <- c(fields, paste0('"value":', json_pack_value(x, type)))
  }
  attrs <- attributes(x)
  if (length(attrs) > 0L) {
    keys <- vapply(names(attrs), function(k) as.character(jsonlite::toJSON(k, auto_unbox = TRUE)),
                   character(1))
    values <- vapply(attrs, json_pack, character(1))
    fields <- c(fields, paste0('"attributes":{', paste0(keys, ":", values, collapse = ","), "}"))
  }
  paste0("{", paste(fields, collapse = ","), "}")
}

# What the codec can store of a value an objective reports (its details): the value itself
# where it can, and where it can't (an environment, a function, a connection's pointer) the
# description "<type>", so that the evaluation is still recorded. Returns the value with
# attribute "unstorable", the paths of the parts replaced.
json_storable <- function(x, path = "details") {
  storable <- c("NULL", "logical", "integer", "double", "character", "list")
  if (!typeof(x) %in% storable) {
    return(structure(sprintf("<%s>", typeof(x)), unstorable = path))
  }
  replaced <- character()
  if (is.list(x)) {
    labels <- names(x) %||% rep("", length(x))
    for (i in seq_along(x)) {
      if (is.null(x[[i]])) next
      label <- if (nzchar(labels[[i]])) paste0("$", labels[[i]]) else sprintf("[[%d]]", i)
      part <- json_storable(x[[i]], paste0(path, label))
      replaced <- c(replaced, attr(part, "unstorable"))
      attr(part, "unstorable") <- NULL
      x[[i]] <- part
    }
  }
  for (key in setdiff(names(attributes(x)), "unstorable")) {
    if (!typeof(attr(x, key, exact = TRUE)) %in% storable) {
      attr(x, key) <- NULL
      replaced <- c(replaced, sprintf("attr(%s, \"%s\")", path, key))
    }
  }
  attr(x, "unstorable") <- if (length(replaced)) replaced
  x
}

json_pack_value <- function(x, type) {
  attributes(x) <- NULL
  switch(type,
    list = paste0("[", paste(vapply(x, json_pack, character(1)), collapse = ","), "]"),
    double = json_doubles(x),
    integer = json_array(ifelse(is.na(x), "null", as.character(x))),
    logical = json_array(ifelse(is.na(x), "null", ifelse(x, "true", "false"))),
    character = as.character(jsonlite::toJSON(unname(x), na = "null")),
    dcf_abort("The memory can't store a value of type {.cls {type}}.", class = "memory")
  )
}

json_array <- function(items) paste0("[", paste(items, collapse = ","), "]")

# JSON has no NA, NaN or infinities: they are written as strings.
json_doubles <- function(x) {
  items <- sprintf_c("%.17g", x)
  items[is.na(x)] <- '"NA"'
  items[is.nan(x)] <- '"NaN"'
  items[is.infinite(x)] <- ifelse(x[is.infinite(x)] > 0, '"Inf"', '"-Inf"')
  json_array(items)
}

json_unpack <- function(txt) {
  if (is.na(txt)) return(NULL)
  json_unpack_node(json_parse(txt, simplifyVector = FALSE))
}

json_unpack_node <- function(node) {
  if (identical(node$type, "NULL")) return(NULL)
  v <- node$value
  value <- switch(node$type,
    list = lapply(v, json_unpack_node),
    double = vapply(v, json_unpack_double, double(1)),
    integer = vapply(v, function(e) if (is.null(e)) NA_integer_ else as.integer(e), 1L),
    logical = vapply(v, function(e) if (is.null(e)) NA else e, logical(1)),
    character = vapply(v, function(e) if (is.null(e)) NA_character_ else e, character(1)),
    dcf_abort("The memory holds a value of unknown type {.val {node$type}}.", class = "memory")
  )
  if (!is.null(node$attributes)) attributes(value) <- lapply(node$attributes, json_unpack_node)
  value
}

json_unpack_double <- function(e) {
  if (!is.character(e)) return(as.double(e))
  switch(e, "NA" = NA_real_, "NaN" = NaN, "Inf" = Inf, "-Inf" = -Inf)
}
