# The negative-transfer control of the protocol: every target paired with the
# reference of another family, so that transfer is deliberately wrong. What a
# strategy loses there is what a wrong automatic pick of the similarity
# module would cost it.

# The pairing used by `dcf_experiment(references = "mismatched")`: each
# target of the library gets a reference object of the library whose family
# differs from both the target's own family and the family of its right
# reference (the poor pair's right reference is already of another family).
# Drawn for every target of the library in the library's order from the
# experiment's seed, so a target's wrong reference does not depend on which
# other targets run.
mismatched_pairs <- function(targets, seed, call = rlang::caller_env()) {
  lib <- dcf_library()
  unknown <- setdiff(targets, lib$name[lib$role == "target"])
  if (length(unknown)) {
    dcf_abort(c("{.code references = \"mismatched\"} pairs targets of the object library only.",
                x = "Not a target of {.fn dcf_library}: {.val {unknown}}."),
              class = "reference", call = call)
  }
  lib_targets <- lib[lib$role == "target", ]
  refs <- lib[lib$role == "reference", ]
  family_of <- stats::setNames(lib$family, lib$name)
  drawn <- withr::with_preserve_seed(withr::with_seed(
    seed, .rng_kind = "Mersenne-Twister", .rng_normal_kind = "Inversion",
    .rng_sample_kind = "Rejection",
    vapply(seq_len(nrow(lib_targets)), function(i) {
      own <- family_of[c(lib_targets$name[i], lib_targets$reference[i])]
      candidates <- refs$name[!refs$family %in% own]
      candidates[sample.int(length(candidates), 1L)]
    }, character(1))
  ))
  names(drawn) <- lib_targets$name
  data.frame(target = targets, reference = unname(drawn[targets]),
             right_reference = lib_targets$reference[match(targets, lib_targets$name)],
             pairing = "mismatched")
}
