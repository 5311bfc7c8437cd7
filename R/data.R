#' The paper's full protocol on the landscape benchmark family
#'
#' The results of `data-raw/paper-protocol.R`: the protocol of Petit,
#' Dellandréa and Chen (sections IV-V) run with [landscape_objective()] on the
#' 16 objects of [dcf_library()]. Six reference objects were optimised first
#' (6 raw runs each; their runs filled the memory and gave the reduced bounds),
#' then each of the 10 target objects was optimised 6 times in each of the
#' four conditions Raw, TL, ML and ML+TL: 276 runs of 10 initial + 20 infill +
#' 10 final evaluations of 15 simulated grasps, 11,040 evaluations in all.
#'
#' It is a [dcf_experiment()] result: [dcf_compare()] gives the paper's
#' Table II and Wilcoxon tests, and its `plot()` method the paper's figures.
#' The memory the runs were recorded in is not shipped (its URL is kept,
#' redacted, in `memory`); rerun the script to rebuild it.
#'
#' @format A `dcf_experiment`: a list with `name`, `pairs` (target and
#'   reference objects), `conditions`, `runs_per_condition`, `reference_runs`,
#'   `budget`, `seed` (the experiment's seed; every run's own L'Ecuyer seed is
#'   in `runs`), `memory`, `runs` (one row per run: `stage`, `target`,
#'   `reference`, `condition`, `rep`, `pairing` (`"right"` for a target's runs,
#'   `NA` for a reference's), `task`, `reference_task`, `seed`,
#'   `run_id`, `status`, `final_mean`, and for benchmarks that know their
#'   optimum `final_expected`, the noise-free score of the final point,
#'   `optimum` and `regret`), `convergence` (best score so far per evaluation of every
#'   target run), `bounds` (the reduced bounds of each reference task, as
#'   [dcf_reduce_bounds()] results) and `elapsed` (wall time of the protocol).
#' @source `data-raw/paper-protocol.R`, run with 2 workers.
#' @seealso `vignette("paper", package = "dcf")`
#' @examples
#' paper_protocol
#' dcf_compare(paper_protocol)$overall
"paper_protocol"

#' The paper's protocol in the pybullet bin-picking simulation
#'
#' The results of `data-raw/binpick-protocol.R`, produced with the real
#' pybullet simulation of [grasp_objective()] on the 16 objects of
#' [dcf_library()]. Every object is registered with [dcf_object()], and each
#' of the 10 targets learns from the reference object that [dcf_similar()]
#' finds closest (the paper's pairing, for all 10). Three raw runs of each of
#' the 6 references fill the memory and give the reduced bounds, then each
#' target is optimised 3 times in each of the conditions Raw, TL, ML and ML+TL
#' (the paper: 6). Every run has the paper's budget, 10 initial + 20 infill
#' evaluations and 10 final evaluations of the chosen point, each evaluation 15
#' simulated grasps on a new heap (`crn = FALSE`), at the default fidelity: 138
#' runs, 5,520 evaluations. `elapsed` is the protocol's time on 2 workers, in
#' minutes.
#'
#' @format A `dcf_experiment`, as [paper_protocol] (without known optima, so
#'   `final_expected`, `optimum` and `regret` are `NA`), with one more element,
#'   `evaluations`: every evaluation of every run, one row each (`stage`,
#'   `target`, `condition`, `rep`, `phase`, `iteration`, `score` in % success,
#'   `NA` when the evaluation failed, `error`, `duration` in seconds, `time`, when
#'   it ended, and the
#'   parameters `p1` to `p9` on the real scale).
#' @source `data-raw/binpick-protocol.R`; needs pybullet.
#' @seealso `vignette("binpicking", package = "dcf")`
#' @examples
#' dcf_compare(binpick_protocol)
"binpick_protocol"

#' dcf against the optimizers a user would pick instead
#'
#' The results of `bench/peers.R` on the landscape benchmark family, with the
#' tasks, seeds and budget of [paper_protocol] (30 evaluations, then 10
#' re-evaluations of each method's chosen point): random search, plain
#' mlrMBO with its own defaults, mlr3mbo's default Bayesian optimization,
#' Optuna's TPE sampler cold and warm-started with the 3 points dcf's TL
#' transfers, the search-space learning baseline of Perrone et al. (2019),
#' dcf's four conditions (whose runs are those of [paper_protocol]) and its
#' guarded strategy `"auto"` (the runs of [negative_transfer] with the right
#' references). The script checks that each of dcf's runs is the shipped one.
#'
#' @format A list: `results` (one row per run: `method`, `target`, `rep`,
#'   `final_mean`, the mean of the 10 re-evaluations, `final_expected`, the
#'   noise-free score of the chosen point, `optimum`, `regret`,
#'   `evals_to_90`, the first evaluation whose noise-free score reached 90 %
#'   of the optimum, `NA` when none did, and `proposal_s`, the optimizer's
#'   mean seconds per proposal after the initial design); `summary` (one row
#'   per method); `per_object` (mean final score and regret per method and
#'   object); `tests` (paired one-sided Wilcoxon signed-rank tests over
#'   per-object means of dcf ML+TL against each other method); `budget`,
#'   `runs`, `elapsed`, `versions` and `carried`, the peers whose runs were
#'   carried over from the benchmark's previous results rather than run again
#'   (mlr3mbo, which reads nothing of the reference and could not be installed
#'   on the machine of the rerun).
#' @source `bench/peers.R`, run with 2 workers on a memory holding the
#'   reference runs of `data-raw/paper-protocol.R`, its shipped reduced bounds
#'   and the guarded runs of `data-raw/negative-transfer.R`.
#' @seealso `vignette("paper", package = "dcf")`
#' @examples
#' peer_benchmark$summary
"peer_benchmark"

#' dcf and the peers that learn from a reference, with the wrong reference
#'
#' The results of `bench/peers.R mismatched`: the negative-transfer control of
#' [negative_transfer] (every target paired with the reference of another
#' family, `dcf_experiment(references = "mismatched")`, the seeds of
#' [paper_protocol]) for the two peers that learn from a reference, Optuna's
#' TPE warm-started with the wrong reference's 3 best points and Perrone et
#' al.'s box drawn around the wrong reference's runs, next to dcf's runs of
#' the control (Raw, which needs no reference, TL, ML, ML+TL and the guarded
#' strategy `"auto"`).
#'
#' @format As [peer_benchmark]; `tests` are paired one-sided Wilcoxon
#'   signed-rank tests over per-object means of dcf auto against each other
#'   method.
#' @source `bench/peers.R mismatched`, run with 2 workers on the memory of
#'   `data-raw/paper-protocol.R` and `data-raw/negative-transfer.R`.
#' @seealso `vignette("paper", package = "dcf")`, section "When the reference
#'   is wrong".
#' @examples
#' peer_mismatched$summary[c("method", "runs", "mean_final", "mean_regret")]
"peer_mismatched"

#' dcf and its peers in the pybullet bin-picking simulation
#'
#' The results of `bench/peers.R binpick`: random search, plain mlrMBO with its
#' defaults, Optuna's TPE sampler cold and warm-started with the 3 points dcf's
#' TL transfers, and Perrone et al.'s search-space baseline (the box of the
#' reference runs' best points searched by dcf's BO) on the 10 targets of
#' [binpick_protocol], with its seeds (each peer run has the seed of dcf's raw
#' run of the same object and replicate) and budget (30 evaluations of 15
#' simulated grasps, then 10 re-evaluations of the chosen point), next to
#' dcf's four conditions from that protocol. `runs` is the number of the
#' protocol's replicates it covers, each method one run per target and
#' replicate.
#'
#' @format As [peer_benchmark], with `NA` for what needs a known optimum
#'   (`final_expected`, `optimum`, `regret`, `evals_to_90`).
#' @source `bench/peers.R binpick`, run with 2 workers from the shipped
#'   [binpick_protocol]; needs pybullet.
#' @seealso `vignette("binpicking", package = "dcf")`
#' @examples
#' peer_binpick$summary[c("method", "runs", "mean_final", "proposal_s")]
"peer_binpick"

#' The negative-transfer control and the guarded strategy on the landscape protocol
#'
#' The results of `data-raw/negative-transfer.R`: the protocol of
#' [paper_protocol] (same memory layout, reference runs, budget and seeds) with
#' two additions. The negative-transfer control pairs every target with the
#' reference of another family (`dcf_experiment(references = "mismatched")`)
#' under TL, ML and ML+TL; each of its runs has the seed of the same run with
#' the right reference, so the two differ in the reference only. And the
#' guarded strategy `"auto"` ([dcf_optimize()]) runs with the right references
#' and with the mismatched ones. Raw runs need no reference: they are those of
#' [paper_protocol], as are TL, ML and ML+TL with the right references, so the
#' two datasets are compared together: `dcf_compare(c(paper_protocol,
#' negative_transfer))`.
#'
#' @format A `dcf_experiment`, as [paper_protocol]; `runs` has a column
#'   `pairing` (`"right"` or `"mismatched"`), and `pairs` the mismatched
#'   pairing. One more element, `guard`: the guarded runs' decisions, one row
#'   each (`target`, `pairing`, `rep`, `run_id`, then as
#'   [dcf_guard_decisions()]: `iteration`, the evaluation that carries it,
#'   `after`, the evaluations it was taken on, `check`, `action`, `text`); and
#'   `coverage`, the
#'   number of targets each `condition`, `pairing` and `rep` covers (see
#'   Source).
#' @source `data-raw/negative-transfer.R`, run with 2 workers on a memory
#'   holding [paper_protocol]'s reduced bounds and all 36 of its reference runs
#'   (which the script redoes with their seeds, checking that they end as
#'   shipped): 10 targets x 6 runs of each condition and pairing (`coverage`
#'   counts them). The guarded runs are those of the guard as it is now, rerun
#'   alone after its last change (blocks `"auto"`, 120 runs, the 6.8 minutes in
#'   `elapsed`); the control's
#'   runs do not depend on the guard and are kept from the first run (65
#'   minutes for all 300). `bench/guard-paired.R` compares the guarded runs
#'   with ML+TL and Raw on their own seeds.
#' @seealso `vignette("paper", package = "dcf")`, section "When the reference
#'   is wrong".
#' @examples
#' cmp <- dcf_compare(c(paper_protocol, negative_transfer))
#' cmp$control$overall
#' head(negative_transfer$guard[c("target", "pairing", "action", "text")])
"negative_transfer"

#' The guarded strategy in the pybullet bin-picking simulation
#'
#' The results of `data-raw/binpick-guard.R`: the guarded strategy `"auto"`
#' ([dcf_optimize()]) on the simulated protocol of [binpick_protocol], the same
#' experiment (name, seed, objects, the pairing the similarity module chose,
#' budget and reference runs) with that condition alone. Its runs have the
#' seeds the protocol gives them and sit next to the protocol's raw, tl, ml and
#' ml+tl runs of the same replicates: `dcf_compare(c(binpick_protocol,
#' binpick_guard))`.
#'
#' @format A `dcf_experiment`, as [binpick_protocol], holding the target runs
#'   (`runs`, `convergence`, and `evaluations`, every evaluation of them); one
#'   more element, `guard`: the guarded runs' decisions, one row each (`target`,
#'   `rep`, `run_id`, `iteration`, the evaluation that carries it, `after`, the
#'   evaluations it was taken on, `check`, `action`, `text`), and
#'   `reference_differs`, the rerun reference runs (`"<target> <rep> <seed>"`)
#'   whose final point differs from [binpick_protocol]'s (see Source).
#' @source `data-raw/binpick-guard.R`, run with 2 workers with pybullet and the
#'   guard's default settings; it redoes the protocol's 18 reference runs,
#'   checks that they evaluated [binpick_protocol]'s points and scored them
#'   alike (all of them before the final phase), and stores that protocol's
#'   reduced bounds. One rerun run's final point differs (the detergent
#'   bottle's second, which scores 0 at 29 of its 30 points, so that the
#'   surrogate's predictions all but tie there): TL transfers it to the soda
#'   bottle in place of the shipped one.
#' @seealso `vignette("binpicking", package = "dcf")`
#' @examples
#' table(binpick_guard$guard$check, binpick_guard$guard$action)
#' aggregate(final_mean ~ condition, rbind(binpick_protocol$runs, binpick_guard$runs), mean)
"binpick_guard"
