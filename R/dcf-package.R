#' dcf: a long-term memory for Bayesian optimization of robot behaviours
#'
#' dcf gives a robot, or anything with expensive, noisy parameters to tune, a
#' long-term memory for its Bayesian optimization. Start with [dcf_optimize()];
#' the memory is opened with [dcf_memory()].
#'
#' @section Options:
#' * `dcf.verbose` (or the environment variable `DCF_VERBOSE`): `FALSE` silences dcf's
#'   informational messages.
#' * `dcf.cache_dir`: where the simulator keeps prepared parts (convex decompositions,
#'   looks), by default the user's cache directory for dcf.
#' * `dcf.python`: the Python that reticulate uses, `/usr/bin/python3` by default.
#' * `dcf.torch_threads`: the threads torch may use for PointNet ([dcf_embed()]).
#' * `dcf.heartbeat_every` (10 s): how often [dcf_heartbeat()] writes at most.
#' * `dcf.memory.busy_timeout` (30000 ms), `dcf.memory.reconnect` (3 tries) and
#'   `dcf.memory.hold` (300 s): how long a SQLite write waits for the lock, how often a
#'   lost connection is reopened, and how long a run holds an evaluation while the memory
#'   is out of reach (see [dcf_memory()]).
#' * `dcf.memory.retries` (4): more tries, with back-off, of an idempotent read or write
#'   that failed in a way that may pass.
#' * `dcf.experiment.poll` (2 s): how often [dcf_experiment()] looks again at units that
#'   other processes hold.
#'
#' @keywords internal
"_PACKAGE"

# Package-level state lives in one environment: the lazily loaded Python
# modules and anything else that must be created once per session.
the <- new.env(parent = emptyenv())

# mlr's regr.km learner fits DiceKriging::km() with rgenoud's optimiser
# (optim.method = "gen"); mlr loads them by name at train time, so they are
# imports of dcf although dcf's own code never calls them.
#' @importFrom DiceKriging km
#' @importFrom rgenoud genoud
NULL
