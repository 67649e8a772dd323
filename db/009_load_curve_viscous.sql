-- Schema version 9: each load-curve sample keeps the artificial viscosity's work so far
-- (J/m), beside the trapdoor's and gravity's. NULL for the samples of runs catalogued before
-- it, and of a lowering resumed from a checkpoint that did not keep it.
ALTER TABLE load_curve ADD COLUMN work_viscous REAL;
