-- dcf long-term memory, schema version 3: who owns a run, and claims on the units of work of
-- experiments shared by several processes or machines. Additive only: older runs keep NULL
-- owners (no token: any write of theirs is refused, a resume takes them over).

-- The owner of a running run: host and pid (already in runs), the process's start time
-- (tells a live process from a dead one whose pid was reused) and a random token that every
-- write checks in the statement that writes. A resume takes the run over by compare-and-set
-- on the token.
ALTER TABLE runs ADD COLUMN owner_token TEXT;

ALTER TABLE runs ADD COLUMN owner_started TEXT;

-- One row per unit of work of an experiment (a run, or a bounds reduction), inserted by the
-- process that takes the unit: the primary key makes the claim atomic. A claim whose owner is
-- gone (same host: dead process; any host: no heartbeat for the lease) is taken over by
-- compare-and-set on the token.
CREATE TABLE claims (
  unit_key TEXT PRIMARY KEY,
  experiment TEXT NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('claimed', 'done')),
  owner_token TEXT NOT NULL,
  host TEXT,
  pid INTEGER,
  owner_started TEXT,
  claimed_at DOUBLE PRECISION NOT NULL,
  heartbeat_at DOUBLE PRECISION NOT NULL,
  run_id INTEGER,
  takeovers INTEGER NOT NULL DEFAULT 0
);

CREATE INDEX claims_experiment ON claims (experiment, status);
