# The random state of each step of a run, derived from the run's seed alone. A proposal then
# depends on the seed, its iteration and the scores before it, and on nothing that happened
# in the process: the same in one dcf_optimize() call, after dcf_resume(), and when dcf_ask()
# and dcf_tell() run in different processes days apart.

# An integer seed for `step` of a run: 0 is the initial design, i is iteration i. `stream`
# separates what the optimiser draws ("propose") from what the objective draws
# ("evaluate"), so an objective that uses the random stream changes no later proposal. The
# seeds come from L'Ecuyer-CMRG streams (one per step, a substream per purpose), so runs
# with neighbouring seeds share no step's stream.
step_seed <- function(seed, step, stream = c("propose", "evaluate")) {
  stream <- match.arg(stream)
  # Every kind named: sample.int() follows the session's sample kind (RNGversion("3.5.0")'s
  # "Rounding" gave other step seeds, so another run for the same seed).
  withr::with_seed(seed, .rng_kind = "L'Ecuyer-CMRG", .rng_normal_kind = "Inversion",
                   .rng_sample_kind = "Rejection", {
    s <- get(".Random.seed", envir = globalenv())
    for (k in seq_len(step)) s <- parallel::nextRNGStream(s)
    if (stream == "evaluate") s <- parallel::nextRNGSubStream(s)
    assign(".Random.seed", s, envir = globalenv())
    sample.int(.Machine$integer.max, 1L)
  })
}

# Evaluates `code` with the random state of `step` (the caller's state is restored after).
with_step_seed <- function(seed, step, code, stream = c("propose", "evaluate")) {
  withr::with_seed(step_seed(seed, step, stream), code, .rng_kind = "Mersenne-Twister",
                   .rng_normal_kind = "Inversion", .rng_sample_kind = "Rejection")
}
