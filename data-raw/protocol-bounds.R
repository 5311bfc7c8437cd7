# The reduced bounds of a shipped experiment (`experiment$bounds`, one per reference,
# e.g. paper_protocol$bounds), stored in `memory` for each reference task that has none
# there yet. Shared by the scripts that build on the landscape protocol's reference
# knowledge (data-raw/negative-transfer.R, bench/peers.R): Algorithm 1 breaks ties at its
# top-35 % cut by the order of the runs in the memory (README, "Reproducing the paper"),
# so bounds reduced again in a memory filled in another order can differ from the
# protocol's, and with them every ml and ml+tl run. Stored, they are the protocol's.
store_protocol_bounds <- function(memory, experiment) {
  for (ref in names(experiment$bounds)) {
    task <- paste0(experiment$name, ":", ref)
    b <- experiment$bounds[[ref]]
    if (is.null(dcf:::memory_bounds_load(memory, task))) {
      dcf:::memory_bounds_save(memory, task, b, settings = b$settings,
                               n_evaluations = b$counts[["evaluations"]])
    }
  }
  invisible(memory)
}
