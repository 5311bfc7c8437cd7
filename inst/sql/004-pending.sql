-- dcf long-term memory, schema version 4: proposals of runs driven from outside (ask/tell).
-- Additive: a new table, nothing else changes. A run asked for a point holds one row here per
-- iteration it was asked; the evaluation itself goes to `evaluations` when it is told, as for
-- any run, so a run driven by ask/tell reads back like one run by dcf_optimize().

CREATE TABLE proposals (
  proposal_id {{id}},
  run_id INTEGER NOT NULL REFERENCES runs (run_id),
  iteration INTEGER NOT NULL,
  phase TEXT NOT NULL CHECK (phase IN ('init', 'transfer', 'infill', 'final')),
  -- The point, as for evaluations: JSON arrays in the order of the task's parameters.
  unit_params TEXT NOT NULL,
  real_params TEXT NOT NULL,
  -- The surrogate's prediction at the point (NULL for initial points), and what the
  -- evaluation records as its proposal details, in the exact codec.
  predicted DOUBLE PRECISION,
  predicted_se DOUBLE PRECISION,
  details TEXT,
  -- 'pending' until told ('told') or given up ('abandoned', recorded as a failed evaluation).
  status TEXT NOT NULL CHECK (status IN ('pending', 'told', 'abandoned')),
  asked_at DOUBLE PRECISION NOT NULL,
  asked_host TEXT,
  asked_pid INTEGER,
  closed_at DOUBLE PRECISION,
  UNIQUE (run_id, iteration)
);

CREATE INDEX proposals_run_status ON proposals (run_id, status);
