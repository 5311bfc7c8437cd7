# Ranking known objects by their distance to a query in the space of global shape
# features: the core of dcf_similar(), kept free of Python and of the memory.

# `query`: numeric vector, or NULL for an object known by its label only; `features`: matrix
# with one named row per candidate, all NA for a candidate without a shape; `labels`: one
# label per row (NA when unknown). `by = "label"` puts the candidates that share
# `query_label` first, each group ordered by distance. A candidate with no distance (no
# shape, or a query without one) can only be ranked by its label: it comes last of the
# query's label (all of it, for a query without a shape), in the order of names, and is
# left out elsewhere. Ties are broken by name
# so that the ranking is deterministic. Returns a data frame `name`, `distance`, `label`.
rank_by_distance <- function(query, features, labels, by = c("shape", "label"), k = 1L,
                             query_label = NA_character_) {
  by <- arg_match_dcf(by)
  if (nrow(features) == 0L) {
    return(data.frame(name = character(), distance = numeric(), label = character()))
  }
  if (!is.null(query) && length(query) != ncol(features)) {
    dcf_abort("The query has {length(query)} features, the candidates {ncol(features)}.",
              class = "argument")
  }
  distance <- if (is.null(query)) rep(NA_real_, nrow(features))
              else sqrt(rowSums(sweep(features, 2, query)^2))
  names <- rownames(features)
  same <- if (by == "label") !is.na(labels) & !is.na(query_label) & labels == query_label
          else rep(FALSE, length(distance))
  # Ties by name in byte order: the session's collation (which differs between locales)
  # would let two robots pick different references for one memory.
  ord <- order(!same, is.na(distance), distance, names, method = "radix")
  ord <- ord[same[ord] | !is.na(distance[ord])]
  if (is.finite(k)) ord <- utils::head(ord, k)
  data.frame(name = names[ord], distance = unname(distance[ord]),
             label = as.character(labels[ord]), stringsAsFactors = FALSE)
}
