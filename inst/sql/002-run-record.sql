-- dcf long-term memory, schema version 2: what a run's record lacked.
-- * objective: the id of the dcf_objective() the run optimised (e.g. "landscape:hammer_claw"),
--   beside its trials per evaluation;
-- * notes: what the run's plan and its end noted (transfer points clamped, bounds reduced on
--   the fly, a final model that failed to fit), a JSON array of strings in the exact codec.
-- Runs recorded before version 2 keep NULL in both.
ALTER TABLE runs ADD COLUMN objective TEXT;
ALTER TABLE runs ADD COLUMN notes TEXT;
