#!/usr/bin/env bash
# Installs everything dcf needs on Debian 12 with R 4.2.2: system packages and Debian's
# r-cran-* binaries through apt, the rest from CRAN. Idempotent: on a ready machine it only
# checks and returns in seconds. It never upgrades R's recommended packages (Matrix >= 1.7
# needs R >= 4.4), because install.packages() is only asked for packages that are missing.
set -euo pipefail

apt_packages=(
  # Python side: PointNet (torch), the planner (numpy), tests of the statistics (scipy).
  python3 python3-numpy python3-scipy python3-torch python3-pytest python3-dev python3-optuna
  # Shared memory server and the client library RPostgres builds against.
  postgresql libpq-dev
  # Vignettes.
  pandoc
  # R packages Debian ships as binaries.
  r-cran-mlr r-cran-paramhelpers r-cran-bbmisc r-cran-parallelmap r-cran-checkmate
  r-cran-data.table r-cran-lhs r-cran-dbi r-cran-rsqlite r-cran-reticulate r-cran-testthat
  r-cran-ggplot2 r-cran-rgenoud r-cran-withr r-cran-cli r-cran-future r-cran-future.apply
  r-cran-progressr r-cran-roxygen2 r-cran-knitr r-cran-rmarkdown r-cran-jsonlite
  r-cran-digest r-cran-rlang r-cran-glue r-cran-optparse r-cran-rcmdcheck r-cran-bit64
  r-cran-blob r-cran-hms r-cran-lubridate r-cran-plogr r-cran-rcpp r-cran-rcpparmadillo
  r-cran-backports r-cran-rcolorbrewer r-cran-plot3d r-cran-misc3d r-cran-callr
  r-cran-processx r-cran-ps r-cran-patchwork r-cran-scales r-cran-tibble
)

missing_apt=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing_apt+=("$p")
done
if [ ${#missing_apt[@]} -gt 0 ]; then
  echo "dcf setup: installing ${#missing_apt[@]} Debian packages"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    "${missing_apt[@]}"
fi

# CRAN packages that Debian 12 lacks, from the package repository this machine's R is
# configured with (getOption("repos"), set in Rprofile.site or ~/.Rprofile: hence R without
# --vanilla for this step). dependencies = NA: Depends, Imports and LinkingTo only, and only
# the ones not installed yet, so nothing already present is upgraded.
Rscript - <<'REOF'
cran <- c("DiceKriging", "smoof", "mlrMBO", "cmaes", "RPostgres", "DiceOptim")
missing <- cran[!vapply(cran, requireNamespace, logical(1), quietly = TRUE)]
if (length(missing) > 0) {
  repos <- getOption("repos")
  repos <- repos[!is.na(repos) & nzchar(repos) & repos != "@CRAN@"]
  if (length(repos) == 0) {
    stop(call. = FALSE,
         "dcf setup: R has no package repository configured, so it can't install ",
         paste(missing, collapse = ", "), ".\n",
         "Set one with options(repos = c(CRAN = \"<your CRAN mirror>\")) in ",
         "/etc/R/Rprofile.site or ~/.Rprofile, or install those packages yourself.")
  }
  message("dcf setup: installing from ", paste(names(repos), collapse = ", "), ": ",
          paste(missing, collapse = ", "))
  lib <- .libPaths()[1]
  install.packages(missing, lib = lib, repos = repos, dependencies = NA, Ncpus = 2,
                   quiet = TRUE)
  still <- missing[!vapply(missing, requireNamespace, logical(1), quietly = TRUE)]
  if (length(still) > 0) stop("could not install: ", paste(still, collapse = ", "))
}
REOF
echo "dcf setup: dependencies ready"
