-- Schema version 2: where a run executed under Slurm, its job and array task ids (provenance).
ALTER TABLE runs ADD COLUMN slurm_job TEXT;
ALTER TABLE runs ADD COLUMN slurm_task INTEGER;
