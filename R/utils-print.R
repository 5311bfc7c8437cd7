# Print methods write to stdout, so that `Rscript job.R > out.txt` and capture.output()
# keep every heading: cli's inline markup is formatted first, then written with
# cli::cat_line(). Messages and progress stay on cli's message stream.

cat_text <- function(..., .envir = parent.frame()) {
  cli::cat_line(cli::format_inline(..., .envir = .envir))
}

cat_bullets <- function(lines, .envir = parent.frame()) {
  cli::cat_bullet(vapply(lines, cli::format_inline, character(1), .envir = .envir))
}

# "±" where the output can show it, "+/-" elsewhere (a C locale would print "<U+00B1>"),
# as cli picks its bullets.
plus_minus <- function() if (cli::is_utf8_output()) "\u00b1" else "+/-"

# A name from the memory (a task's, a reference's, a host's) as every print method shows
# it: control characters and ANSI escapes written as R escapes ("\n", "\033"), so that a
# name on a shared memory can neither break a line nor clear or recolour the reader's
# terminal. Quoted by default, as a task's name is; `quote = ""` for one shown bare.
shown_name <- function(x, quote = "\"") {
  if (is.null(x)) return(NULL)
  encodeString(as.character(x), quote = quote)
}
