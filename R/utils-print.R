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
