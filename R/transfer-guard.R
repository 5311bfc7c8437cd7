# The guarded strategy "auto": the paper's ML+TL (the reference's reduced box
# and its best points), made safe against a wrong reference. The reference's
# best points are a cheap bet, its box an expensive one: on the landscape
# protocol TL's points alone gained with a wrong reference (data-raw/
# negative-transfer.R: TL 68.2 %, Raw 66.0 %), while every strategy that
# searched the wrong reference's box lost (ML 64.9, ML+TL 65.0 %). So:
#
# 1. The screen. The transferred points are evaluated first, and the reference
#    is distrusted at once when they keep less than `screen_share` of the
#    score they had on it (a clearly wrong reference's points keep less,
#    bench/guard-evidence.R). The share is measured from a baseline, the score
#    of a worthless point: 0 by default (a success rate), or what a typical
#    point scores on the reference, for an objective with no natural zero (a
#    negated cost, a score with an offset), where a share of the raw score
#    means nothing. Distrusted, the rest of the design (a Latin hypercube with
#    the run's seed) and the infill search the whole space: the run is TL's,
#    which a wrong reference does not hurt.
# 2. The box check. Otherwise the rest of the design probes the reference's
#    box: a Latin hypercube there, drawn when the run starts, with what a
#    kriging model of the reference's evaluations predicts for each point
#    (reference_predictions()). Once the design is evaluated, the box is
#    trusted for the infill when the whole design keeps `keep_share` of what
#    the reference gives its points (its scores for the transferred ones, its
#    predictions for the probe), and the infill searches the whole space when
#    it does not. Three best points are thin evidence: a right reference's
#    optimum can score poorly on a target whose optimum its box still holds
#    (the landscape's mug: 79 % kept, trusted in 42 % of draws on them alone,
#    in 93 % with the probe), while a box that misses the target's good region
#    shows in all of its points. The box is the spread of the reference's top
#    evaluations by default (dcf_settings(guard_box = "top"),
#    reference_top_box(): the mean of many good evaluations places the
#    reference's optimum better than any run's luckiest one), or Algorithm 1's
#    reduced box, when a trusted run is ML+TL's (its points in another order);
#    the infill's box is stretched to hold the best transferred point. Without
#    a model of the reference (fewer than 10 evaluations), the transferred
#    points alone decide, at `keep_share`.
# 3. Face check, during the infill. While the reference's box is trusted, an
#    incumbent (best observed point) on a face of the box that is not a face of
#    the space is evidence that the box cuts the optimum off: that face is
#    widened by the box's width in that parameter.
#
# Every decision is stored with its evidence in the details of the first
# evaluation that it shaped, so the memory holds it, and `run$guard` (shown by
# summary(run)), dcf_guard_decisions() and dcf_status() read it back from the
# evaluations. The decisions depend on the recorded evaluations only, so a
# context rebuilt from the memory (a resume, an ask) replays the checks already
# passed to restore the search box, without recording their decisions again.

# The guard's checks as dcf_settings() gives them (its guard_* arguments): the share of
# their reference score the transferred points must keep, the baseline it is measured from
# (a number, or "reference", which guard_plan() resolves to a score) and where that comes
# from, the infill evaluations after which the incumbent is checked against the box, and
# how close to a face (as a share of the box's width) an incumbent is on it.
guard_settings <- function(settings) {
  baseline <- settings$guard_baseline
  list(keep_share = settings$guard_keep_share,
       screen_share = settings$guard_screen_share,
       baseline = baseline,
       baseline_source = if (identical(baseline, "reference")) "reference" else "setting",
       checkpoints = settings$guard_checkpoints, face_tolerance = settings$guard_face_tolerance,
       box = guard_box_of(settings), spread = settings$guard_spread %||% 0L)
}

# The guard's box setting. Settings recorded before dcf_settings() had `guard_box` (runs
# resumed or asked again) searched Algorithm 1's reduced bounds, and go on doing so; new
# settings always hold it ("top" by default).
guard_box_of <- function(settings) settings$guard_box %||% "reduced"

# The trusted box in words, for the settings and the trust decision.
guard_box_words <- function(box) {
  switch(box %||% "reduced",
         incumbents = "the box of the reference runs' best evaluations",
         top = "the box of the reference's top evaluations",
         "the reduced box")
}

# The box a decision sends the search to, in words: the setting's box, or the whole space
# when the reference's evaluations were too few to draw it (the run's notes say why).
guard_searched_box_words <- function(g) {
  whole <- all(g$reduced$lower <= 0) && all(g$reduced$upper >= 1)
  if (whole) "the whole space (the reference's box could not be drawn)" else guard_box_words(g$box)
}

# The baseline in words: NULL for the default 0, which the decisions have always left
# unsaid; the reference's median initial score (with its value once resolved); a number.
guard_baseline_words <- function(baseline, source) {
  if (identical(source, "reference")) {
    return(paste0("the reference's median initial score",
                  if (is.numeric(baseline)) paste0(" (", format(signif(baseline, 4)), ")")))
  }
  if (baseline != 0) format(signif(baseline, 4))
}

# What the kept share is a share of: "of their <score_words>", above the baseline.
guard_share_of <- function(score_words, baseline, source) {
  words <- guard_baseline_words(baseline, source)
  paste0("of their ", score_words, if (!is.null(words)) paste0(" above ", words))
}

guard_settings_text <- function(settings) {
  g <- guard_settings(settings)
  faces <- if (length(g$checkpoints)) {
    sprintf("faces checked after %s infill evaluations", paste(g$checkpoints, collapse = ", "))
  } else {
    "no face checks"
  }
  share_of <- guard_share_of("score", g$baseline, g$baseline_source)
  if (is.null(g$screen_share)) {
    return(sprintf("guard (strategy auto): trusts a reference whose points keep %s %% %s, %s; trusted, searches %s",
                   guard_pct(g$keep_share), share_of, faces, guard_box_words(g$box)))
  }
  outside <- settings$guard_probe_outside %||% 0L
  spread <- if (g$spread > 0L) {
    sprintf(" (or spreads its first %d infill points over the space)", g$spread)
  } else {
    ""
  }
  sprintf("guard (strategy auto): probes the box of a reference whose points keep %s %% %s with the rest of the design%s, trusts it when the design keeps %s %%%s, %s; trusted, searches %s",
          guard_pct(g$screen_share), share_of,
          if (outside > 0L) sprintf(" (%d of its points in the whole space)", outside) else "",
          guard_pct(g$keep_share), spread, faces, guard_box_words(g$box))
}

# The plan of an "auto" run: the whole space as the surrogate's domain, the
# reference's best points (not clamped: the space is whole) with their scores
# on the reference, the baseline of the trust check (a score), and the
# reference's box (`reduced`, on this task's normalised scale, as dcf_settings(guard_box =)
# names it: the spread of its top evaluations, "top"; Algorithm 1's bounds, "reduced"; or
# the box of its runs' best evaluations, "incumbents") for the design and the infill if the
# target confirms it.
guard_plan <- function(space, ref, reduced, budget, memory, settings, seed, notes = character(),
                       call = rlang::caller_env()) {
  g <- guard_settings(settings)
  if (g$baseline_source == "reference") g$baseline <- reference_baseline(memory, ref, call = call)
  transfer <- reference_transfer(memory, ref, space, unit_box(space), budget)
  best <- transfer$best
  n <- nrow(transfer$points)
  plan <- new_plan(space, transfer_unit = transfer$points, reference = ref$name,
                   notes = c(notes, transfer$notes))
  # guard_screen_share = NULL: no probe, the transferred points alone decide.
  n_probe <- if (is.null(g$screen_share)) 0L else budget$init - n
  probe <- guard_probe(space, ref, reduced, n_probe, memory, settings, seed %||% draw_seed(),
                       call = call)
  plan$guard <- c(g, list(
    reduced = reduced,
    reference_scores = if (n) reference_point_scores(best)[transfer$rows] else numeric(),
    probe_unit = probe$unit, probe_reference = probe$reference
  ))
  plan$notes <- c(plan$notes, probe$note)
  guard_warn_foregone(plan$guard)
  if (g$baseline_source == "setting") guard_warn_blind(plan$guard, memory, ref)
  guard_components(plan)
}

# The probe of the reference's box: the initial design's points after the transferred
# ones, drawn by guard_probe_draw() from the run's seed (step 0, as the design draws),
# and what the reference's model predicts they score there
# (reference_predictions()). The box check compares the target's scores with these. No
# probe (both NULL) without such points or without a model of the reference: the
# transferred points alone then decide.
guard_probe <- function(space, ref, box, n_points, memory, settings, seed,
                        call = rlang::caller_env()) {
  if (n_points <= 0L) return(list(unit = NULL, reference = NULL))
  unit <- with_step_seed(seed, 0L, guard_probe_draw(space, box, n_points, settings))
  predicted <- reference_predictions(memory, ref, space, unit, settings$kernel, seed, call = call)
  if (is.null(predicted$values)) return(list(unit = NULL, reference = NULL, note = predicted$note))
  list(unit = unit, reference = predicted$values)
}

# The probe's points in unit coordinates, from the current random stream: a Latin
# hypercube in the box, then `guard_probe_outside` of them (at most all but one) as a
# Latin hypercube of the whole space, exploration insurance for a box that fails.
guard_probe_draw <- function(space, box, n_points, settings) {
  ids <- space_names(space)
  n_out <- min(settings$guard_probe_outside %||% 0L, n_points - 1L)
  rbind(latin_hypercube_in_box(n_points - n_out, box, ids),
        latin_hypercube_in_box(n_out, unit_box(space), ids))
}

# Whether the guard probes the reference's box before trusting it: a plan with a probe
# (guard_probe()), and a check recorded with one (runs recorded before the probe had none).
guard_probes <- function(g) length(g$probe_reference) > 0L

# What each of the reference's best points scored there: its run's mean final evaluation,
# or, for a run that made none (a budget with `final = 0`), the surrogate's prediction at it.
reference_point_scores <- function(best) {
  ifelse(is.na(best$final_mean), best$predicted, best$final_mean)
}

# Reference points that all scored no better than the baseline there keep no share of
# anything, whatever they score here: the trust check is decided before it runs, which a
# user with a negated cost and the default baseline should hear before the evaluations.
guard_warn_foregone <- function(g) {
  scores <- g$reference_scores[is.finite(g$reference_scores)]
  if (length(scores) == 0L || any(scores > g$baseline)) return(invisible())
  dcf_warn(c("The reference's best points scored {signif(max(scores), 3)} at most there, not above the guard's baseline ({signif(g$baseline, 3)}): the guard will distrust the reference, and the run will search the whole space, as {.val tl} does.",
             i = if (g$baseline_source != "reference")
               "For an objective without a natural zero (a negated cost), measure from a typical point: {.code dcf_settings(guard_baseline = \"reference\")}."),
           class = "guard_foregone")
}

# A baseline far below every score makes the check blind: when a typical point of the
# reference (its median initial score), though worse than the transferred points there,
# would itself keep the share asked of them, any reference is trusted (a score with an
# offset of 1000 keeps about 100 %). Said before the evaluations; a reference without a
# scored initial design can't be judged.
guard_warn_blind <- function(g, memory, ref) {
  gain <- mean(g$reference_scores[is.finite(g$reference_scores)]) - g$baseline
  if (!is.finite(gain) || gain <= 0) return(invisible())
  typical <- tryCatch(reference_baseline(memory, ref), dcf_error_reference = function(e) NULL)
  if (is.null(typical)) return(invisible())
  kept <- (typical - g$baseline) / gain
  # At 1 or more the best points are no better than a typical one (short reference runs):
  # the check then distrusts a target that does not match them, and sees rightly.
  if (kept < g$keep_share || kept >= 1) return(invisible())
  dcf_warn(c("A typical point of the reference (its median initial score, {signif(typical, 4)}) would keep {round(100 * kept)} % of the transferred points' score, measured from {signif(g$baseline, 4)}: the guard's trust check can't tell a right reference from a wrong one.",
             i = "For an objective without a natural zero (a score with an offset), measure from a typical point: {.code dcf_settings(guard_baseline = \"reference\")}."),
           class = "guard_blind")
}

# The guard's parts of the loop (see run_optimization()): the initial design
# in two stages with the trust check between them, and the check before each
# infill proposal.
guard_components <- function(plan) {
  plan$hooks <- list(design = guard_initial_design, before_infill = guard_infill_checks,
                     propose = guard_spread_proposal)
  plan
}

# Before an infill proposal: the box check once the probe is evaluated, then the faces.
guard_infill_checks <- function(ctx) {
  c(guard_box_check(ctx), guard_face_check(ctx))
}

# Rebuilding the plan of a resumed "auto" run from what its start recorded.
guard_resumed_plan <- function(plan, recorded) {
  g <- recorded
  probe <- g$probe_unit
  plan$guard <- list(
    keep_share = as.numeric(unlist(g$keep_share)),
    # Runs recorded before the screen was a setting had none.
    screen_share = if (length(g$screen_share)) as.numeric(unlist(g$screen_share)),
    # Runs recorded before the baseline was a setting measured from 0.
    baseline = as.numeric(unlist(g$baseline %||% 0)),
    baseline_source = as.character(unlist(g$baseline_source %||% "setting")),
    checkpoints = as.integer(unlist(g$checkpoints)),
    face_tolerance = as.numeric(unlist(g$face_tolerance)),
    # Runs recorded before the box was a setting searched the reduced box.
    box = as.character(unlist(g$box %||% "reduced")),
    # Runs recorded before the spread was a setting had none.
    spread = as.integer(unlist(g$spread %||% 0L)),
    reduced = named_box(g$reduced, plan$ids),
    reference_scores = as.numeric(unlist(g$reference_scores)),
    # Runs recorded before the probe had none: their transferred points alone decided.
    probe_unit = if (length(probe)) matrix(as.numeric(unlist(probe)), ncol = length(plan$ids),
                                           dimnames = list(NULL, plan$ids)),
    probe_reference = if (length(probe)) as.numeric(unlist(g$probe_reference))
  )
  guard_components(plan)
}

# What the run records at its start to replay the guard.
guard_record <- function(plan) {
  if (is.null(plan$guard)) return(NULL)
  list(guard = plan$guard)
}

# The initial design in two stages (see current_design()): the transferred
# points; once they are evaluated, the trust check and a Latin hypercube in
# the box it chose, the decision going with the first of those points.
guard_initial_design <- function(ctx) {
  ids <- ctx$plan$ids
  transfer <- as.data.frame(ctx$plan$transfer_unit)[ids]
  transfer$phase <- rep("transfer", nrow(transfer))
  n_tr <- nrow(transfer)
  if (n_tr > 0L && length(ctx$records) < n_tr) {
    return(structure(transfer, complete = FALSE))
  }
  decided <- guard_trust_check(ctx)
  n_lhs <- ctx$budget$init - n_tr
  lhs_points <- if (isTRUE(ctx$guard_probing)) {
    as.data.frame(ctx$plan$guard$probe_unit)[ids]
  } else {
    as.data.frame(latin_hypercube_in_box(n_lhs, ctx$search$box, ids))
  }
  lhs_points$phase <- rep("init", n_lhs)
  design <- rbind(transfer, lhs_points)
  rownames(design) <- NULL
  structure(design, complete = TRUE,
            details = stats::setNames(list(decided), as.character(n_tr + 1L)))
}

# On the evaluated transferred points: the screen. With a probe (guard_probes()), points
# that keep `screen_share` of their reference score send the rest of the design into the
# reference's box (stretched to hold the best of them), where the box check judges it;
# without one, points that keep `keep_share` trust the box at once. Otherwise the design
# and the infill go to the whole space.
guard_trust_check <- function(ctx) {
  g <- ctx$plan$guard
  probes <- guard_probes(g)
  threshold <- if (probes) g$screen_share else g$keep_share
  transferred <- Filter(function(r) r$phase == "transfer", ctx$records)
  # What the objective returned: a transferred point whose evaluation failed (scored as
  # the run's settings say, for the surrogate) says nothing of the transfer, nor does one
  # without a score on the reference.
  reference <- g$reference_scores[seq_along(transferred)]
  scored <- vapply(transferred, function(r) is.finite(r$raw), logical(1)) & is.finite(reference)
  best <- if (any(scored)) best_observed_record(transferred[scored])
  evidence <- guard_trust_evidence(transferred[scored], reference[scored], best, g$reduced,
                                   g$baseline)
  kept <- evidence$kept_share
  share_of <- guard_share_of("reference score", g$baseline, g$baseline_source)
  scores <- guard_scores_text(evidence$transfer_target, evidence$transfer_reference,
                              evidence$baseline, threshold)
  if (!is.na(kept) && kept >= threshold) {
    ctx$search$box <- stretch_box(g$reduced, best$unit[ctx$plan$ids], g$face_tolerance)
    ctx$guard_probing <- probes
    stretched <- if (evidence$incumbent_in_box) "" else
      sprintf(", stretched to hold the best of them (%s)", guard_num(evidence$incumbent))
    action <- if (probes) "probe" else "trust"
    text <- if (probes) {
      sprintf("reference screened: the transferred points kept %s %% %s (%s), at least %s %%; the rest of the design probes %s, for the box check%s",
              guard_pct(kept, threshold), share_of, scores, guard_pct(threshold),
              guard_searched_box_words(g), if (nzchar(stretched)) paste0("; the infill's box is that box", stretched) else "")
    } else {
      sprintf("reference trusted: the transferred points kept %s %% %s (%s); design and infill in %s%s",
              guard_pct(kept, threshold), share_of, scores, guard_searched_box_words(g), stretched)
    }
  } else {
    ctx$search$box <- unit_box(ctx$space)
    action <- "distrust"
    text <- if (is.na(evidence$transfer_reference)) {
      "reference distrusted: no transferred point was scored; design and infill in the whole space"
    } else if (is.na(kept)) {
      guard_no_share_text(evidence, g$baseline, g$baseline_source)
    } else {
      sprintf("reference distrusted: the transferred points kept %s %% %s (%s), less than %s %%; design and infill in the whole space",
              guard_pct(kept, threshold), share_of, scores, guard_pct(threshold))
    }
  }
  guard_entry(ctx, check = "trust", action = action, after = length(transferred),
              evidence = evidence, text = text)
}

# Once the design is evaluated, after a screen that probed the reference's box: the box is
# trusted for the infill when the design's points (the transferred ones and the probe) keep
# `keep_share` of what the reference gives them, their scores there for the transferred
# points and its model's predictions for the probe, measured from the baseline. Ten points
# spread over the box say more than the three best ones: a right reference's best points
# can score poorly on a target whose optimum its box still holds, and a wrong box shows in
# all of its points. Distrusted, the infill searches the whole space.
guard_box_check <- function(ctx) {
  g <- ctx$plan$guard
  if (!isTRUE(ctx$guard_probing) || isTRUE(ctx$guard_box_checked)) return(NULL)
  ctx$guard_box_checked <- TRUE
  design <- Filter(function(r) r$phase %in% c("transfer", "init"), ctx$records)
  phase <- vapply(design, function(r) r$phase, character(1))
  target <- vapply(design, function(r) as.numeric(r$raw), numeric(1))
  # Each point's score on the reference: measured for a transferred point, predicted for
  # the probe's, in the order the design drew them.
  reference <- numeric(length(design))
  reference[phase == "transfer"] <- g$reference_scores[seq_len(sum(phase == "transfer"))]
  reference[phase == "init"] <- g$probe_reference[seq_len(sum(phase == "init"))]
  scored <- is.finite(target) & is.finite(reference)
  evidence <- guard_box_evidence(target[scored], reference[scored], g$baseline)
  kept <- evidence$kept_share
  share_of <- guard_share_of("reference score, measured or predicted", g$baseline,
                             g$baseline_source)
  if (!is.na(kept) && kept >= g$keep_share) {
    action <- "trust"
    text <- sprintf("box trusted: its %d design points kept %s %% %s (%s); infill in %s",
                    evidence$points, guard_pct(kept, g$keep_share), share_of,
                    guard_scores_text(evidence$target, evidence$reference, evidence$baseline,
                                      g$keep_share),
                    guard_searched_box_words(g))
  } else {
    ctx$search$box <- unit_box(ctx$space)
    ctx$guard_spread <- g$spread
    action <- "distrust"
    infill <- if (ctx$guard_spread > 0L) {
      sprintf("infill in the whole space, its first %d points spread over it", ctx$guard_spread)
    } else {
      "infill in the whole space"
    }
    text <- if (is.na(kept)) {
      sprintf("box distrusted: %s; %s",
              if (evidence$points == 0L) "none of its design points was scored" else
                "the reference's scores for its design points are not above the baseline",
              infill)
    } else {
      sprintf("box distrusted: its %d design points kept %s %% %s (%s), less than %s %%; %s",
              evidence$points, guard_pct(kept, g$keep_share), share_of,
              guard_scores_text(evidence$target, evidence$reference, evidence$baseline,
                                g$keep_share),
              guard_pct(g$keep_share), infill)
    }
  }
  guard_entry(ctx, check = "box", action = action, after = length(design),
              evidence = evidence, text = text)
}

# After a box the check distrusted, the infill's first `guard_spread` points fill the
# space instead of following the surrogate: the design spent most of its points in that
# box (the transferred ones and the probe), so the surrogate has seen little of the rest,
# and a box that is decent but wrong (a target whose optimum shape does not show) draws
# the expected quantile improvement back to it. Each point is the candidate farthest from
# every point evaluated so far, among a Latin hypercube of candidates drawn from the
# step's seed; NULL hands the proposal to the surrogate.
guard_spread_proposal <- function(ctx) {
  n <- ctx$guard_spread %||% 0L
  if (n == 0L) return(NULL)
  ids <- ctx$plan$ids
  records <- Filter(function(r) r$phase != "final", ctx$records)
  infill <- sum(vapply(records, function(r) r$phase == "infill", logical(1)))
  if (infill >= n) return(NULL)
  seen <- do.call(rbind, lapply(records, function(r) r$unit[ids]))
  candidates <- lhs::randomLHS(spread_candidates(length(ids)), length(ids))
  nearest <- apply(candidates, 1, function(x) min(sqrt(colSums((t(seen) - x)^2))))
  best <- which.max(nearest)
  list(x = stats::setNames(candidates[best, ], ids),
       details = list(proposal = "spread", nearest = nearest[[best]]))
}

# Enough candidates for the farthest of them to sit near the emptiest region of the space.
spread_candidates <- function(d) 100L * d

# What the design's scored points say of the box: how many, their mean scores here and on
# the reference, and the share they kept (kept_share()).
guard_box_evidence <- function(target, reference, baseline = 0) {
  list(points = length(target), target = if (length(target)) mean(target) else NA_real_,
       reference = if (length(reference)) mean(reference) else NA_real_, baseline = baseline,
       kept_share = kept_share(target, reference, baseline))
}

# The smallest box holding `box` and the point `unit` with a margin of
# `tolerance` box widths (a point inside leaves the box as it is), clipped to
# the space: the incumbent must stay inside the search box, and off its faces.
stretch_box <- function(box, unit, tolerance) {
  margin <- tolerance * (box$upper - box$lower)
  lower <- ifelse(unit < box$lower, pmax(0, unit - margin), box$lower)
  upper <- ifelse(unit > box$upper, pmin(1, unit + margin), box$upper)
  list(lower = stats::setNames(lower, names(box$lower)),
       upper = stats::setNames(upper, names(box$upper)))
}

# What the scored transferred points say of the reference: the share of their
# `reference` scores above `baseline` they kept (NA when those are not above it), and
# whether the best of them lies in the reduced box.
guard_trust_evidence <- function(scored, reference, best, reduced, baseline = 0) {
  if (length(scored) == 0L) {
    return(list(transfer_target = NA_real_, transfer_reference = NA_real_,
                baseline = baseline, kept_share = NA_real_, incumbent = NA_real_,
                incumbent_in_box = FALSE))
  }
  target <- vapply(scored, function(r) as.numeric(r$raw), numeric(1))
  list(
    transfer_target = mean(target), transfer_reference = mean(reference), baseline = baseline,
    kept_share = kept_share(target, reference, baseline), incumbent = unname(best$score),
    incumbent_in_box = in_box(best$unit[names(reduced$lower)], reduced)
  )
}

# The share of their reference scores above `baseline` that points kept with their
# `target` scores. A share is a share of something only above the baseline: where the
# reference's points scored no better than a worthless point (or there are none), NA.
kept_share <- function(target, reference, baseline = 0) {
  gain <- if (length(reference)) mean(reference) - baseline else NA_real_
  if (isTRUE(gain > 0)) (mean(target) - baseline) / gain else NA_real_
}

# "49.96 vs 100.00": the mean scores a share was measured from, with the decimals that keep
# the share they show (from `baseline`) on the side of `threshold` the measured one is on;
# "50.0 vs 100.0" beside "less than 50 %" read as a contradiction.
guard_scores_text <- function(target, reference, baseline, threshold) {
  below <- kept_share(target, reference, baseline) < threshold
  for (extra in 0:6) {
    shown <- c(guard_num(target, extra), guard_num(reference, extra))
    if (is.na(below)) break
    share <- kept_share(as.numeric(shown[[1]]), as.numeric(shown[[2]]), baseline)
    if (identical(share < threshold, below)) break
  }
  paste(shown, collapse = " vs ")
}

# A share in a decision's words, as a percentage. A threshold (`share` alone) is shown as
# it was set (0.825: "82.5", not "82"); a share measured against `threshold`, with the
# fewest decimals that keep it on its side: 0.4996 against 0.5 reads "49.96", where
# "50 %, less than 50 %" read as a contradiction.
guard_pct <- function(share, threshold = NULL) {
  if (is.null(threshold)) return(format(signif(100 * share, 6)))
  limit <- signif(100 * threshold, 6)
  below <- share < threshold
  for (decimals in 0:8) {
    shown <- formatC(100 * share, format = "f", digits = decimals)
    if ((as.numeric(shown) < limit) == below) return(shown)
  }
  shown
}

# A score in a decision's words: one decimal, as a success rate reads, or three significant
# digits for a score too small for it (a task scored in 1e-7 read "0.0 vs 0.0").
guard_num <- function(x, extra = 0L) {
  if (is.na(x)) return("NA")
  if (abs(x) >= 0.05 || x == 0) formatC(x, format = "f", digits = 1L + extra) else
    format(signif(x, 3L + extra))
}

# The decision's words when the reference's points scored no better than the baseline.
guard_no_share_text <- function(evidence, baseline, source) {
  above <- paste("not above", guard_baseline_words(baseline, source) %||% "zero")
  hint <- if (source == "reference") "" else
    "; for an objective without a natural zero (a negated cost) see dcf_settings(guard_baseline = \"reference\")"
  sprintf("reference distrusted: the transferred points scored %.3g on the reference (their mean), %s, so no share of it says whether they held (they scored %.3g here)%s; design and infill in the whole space",
          evidence$transfer_reference, above, evidence$transfer_target, hint)
}

in_box <- function(unit, box, tolerance = 1e-9) {
  all(unit >= box$lower - tolerance & unit <= box$upper + tolerance)
}

# Before an infill proposal: at each checkpoint, widen the faces of the
# search box that the incumbent sits on. Checkpoints already passed (a resumed
# run) are replayed on the evaluations that were there then.
guard_face_check <- function(ctx) {
  g <- ctx$plan$guard
  records <- Filter(function(r) r$phase != "final", ctx$records)
  n_design <- sum(vapply(records, function(r) r$phase %in% c("init", "transfer"), logical(1)))
  n_infill <- length(records) - n_design
  due <- setdiff(g$checkpoints[g$checkpoints <= n_infill], ctx$guard_done)
  out <- NULL
  for (cp in sort(due)) {
    ctx$guard_done <- c(ctx$guard_done, cp)
    out <- c(out, guard_widen_faces(ctx, records[seq_len(n_design + cp)], cp))
  }
  out
}

guard_widen_faces <- function(ctx, records, checkpoint) {
  box <- ctx$search$box
  full <- unit_box(ctx$space)
  if (isTRUE(all.equal(box, full))) return(NULL)
  ids <- ctx$plan$ids
  best <- best_observed_record(records)$unit[ids]
  width <- box$upper - box$lower
  tol <- ctx$plan$guard$face_tolerance * width
  low <- ids[best <= box$lower + tol & box$lower > full$lower]
  high <- ids[best >= box$upper - tol & box$upper < full$upper]
  if (length(low) + length(high) == 0L) return(NULL)
  new <- box
  new$lower[low] <- pmax(full$lower[low], box$lower[low] - width[low])
  new$upper[high] <- pmin(full$upper[high], box$upper[high] + width[high])
  ctx$search$box <- new
  faces <- c(if (length(low)) paste0(low, " lower"), if (length(high)) paste0(high, " upper"))
  text <- sprintf("after %d infill evaluations the incumbent (%s) sits on the %s face%s of the search box: widened",
                  checkpoint, guard_num(best_observed_record(records)$score),
                  paste(faces, collapse = ", "), if (length(faces) > 1L) "s" else "")
  guard_entry(ctx, check = "face", action = "widen", after = length(records),
            evidence = list(faces = faces, incumbent = unname(best_observed_record(records)$score)),
            text = text)
}

# One decision, taken on the first `after` evaluations, for the details of the
# next evaluation. A check replayed on a rebuilt context (`after` is before its
# last record) restores the search box only: its decision is recorded already,
# with the evaluation it shaped.
guard_entry <- function(ctx, check, action, after, evidence, text) {
  if (after < length(ctx$records)) return(NULL)
  entry <- list(check = check, action = action, after = as.integer(after),
                box = ctx$search$box, evidence = evidence, text = text)
  list(guard = entry)
}

# The guard's decisions of a run, one row each, in order, from its evaluations'
# `iteration` and `details` (the loop's records, or rows read from the memory):
# each decision is stored with the evaluation it shaped. No rows for a run of
# another strategy.
guard_decisions <- function(iteration, details) {
  shaped <- which(vapply(details, function(d) !is.null(d[["guard"]]), logical(1)))
  entries <- lapply(details[shaped], function(d) d[["guard"]])
  text <- function(f) vapply(entries, function(e) as.character(e[[f]]), character(1))
  data.frame(iteration = as.integer(iteration[shaped]),
             after = vapply(entries, function(e) as.integer(e[["after"]]), integer(1)),
             check = text("check"), action = text("action"), text = text("text"))
}

#' The guarded strategy's decisions in a run
#'
#' What an `"auto"` run of [dcf_optimize()] detected and changed, read back
#' from the long-term memory: each decision is stored with the first
#' evaluation it shaped.
#'
#' @param memory A [dcf_memory()].
#' @param run_id A run's id, as in [dcf_runs()].
#' @returns A data frame, one row per decision: `iteration` (the evaluation
#'   that carries it), `after` (the evaluations it was taken on), `check`
#'   (`"trust"`, the screen after the transferred points; `"box"`, after the
#'   initial design, when the screen sent it into the reference's box; or
#'   `"face"`, during the infill), `action` (`"probe"`, the screen passed;
#'   `"trust"` or `"distrust"`; `"widen"`), and `text`, what it saw and did.
#'   The reference was trusted in the end when a row says `"trust"`. No rows
#'   for a run of another strategy.
#' @family optimisation
#' @export
#' @examples
#' \donttest{
#' memory <- dcf_memory("sqlite::memory:")
#' budget <- dcf_budget(init = 10, infill = 2, final = 1)
#' for (s in 1:2) dcf_optimize(landscape_objective("hammer_claw"), task = "claw",
#'   budget = budget, seed = s, memory = memory)
#' run <- dcf_optimize(landscape_objective("hammer_slim"), task = "slim", strategy = "auto",
#'   reference = "claw", budget = budget, seed = 3, memory = memory)
#' dcf_guard_decisions(memory, run$run_id)
#' }
dcf_guard_decisions <- function(memory, run_id) {
  check_memory(memory)
  check_count(run_id, min = 1)
  ev <- memory_run_evaluations(memory, run_id)
  guard_decisions(ev$iteration, ev$details)
}
