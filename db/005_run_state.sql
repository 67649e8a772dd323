-- Schema version 5: runs that execute away from the catalogue (Slurm array tasks) write their
-- state into their run directory (state.json); `caldera sync` ingests it. state_sequence is
-- the sequence number of the last state ingested (version 6 adds its digest, which decides);
-- slurm_restarts counts the task's requeues.
ALTER TABLE runs ADD COLUMN state_sequence INTEGER NOT NULL DEFAULT 0;
ALTER TABLE runs ADD COLUMN slurm_restarts INTEGER;
