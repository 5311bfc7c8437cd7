# The reduced bounds of a shipped experiment (`experiment$bounds`, one per reference,
# e.g. paper_protocol$bounds), stored in `memory` for each reference task that has none
# there yet, as dcf_reduce_bounds() stores what it reduces. Shared by the scripts that
# build on a shipped experiment (data-raw/negative-transfer.R, paper-protocol.R with
# "shipped", binpick-protocol.R's new pieces, binpick-guard.R, bench/peers.R): the shipped
# bounds were reduced when Algorithm 1 still cut a tie in score at its top-35 % cut by the
# order of the runs in the memory (README, "Reproducing the paper"), so bounds reduced
# again differ from them, and with them every ml, ml+tl and auto run. Stored, they are the
# experiment's.
store_protocol_bounds <- function(memory, experiment) {
  for (ref in names(experiment$bounds)) {
    task <- paste0(experiment$name, ":", ref)
    if (is.null(dcf:::memory_bounds_load(memory, task))) {
      dcf:::bounds_store(memory, task, task, experiment$bounds[[ref]])
    }
  }
  invisible(memory)
}
