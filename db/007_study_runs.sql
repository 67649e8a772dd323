-- Schema version 7: which studies each run belongs to. A run is one set of physics parameters,
-- so two studies that plan the same run share its row in `runs`, whose `study` is the first
-- that catalogued it; this table also holds every later study that planned it (`caldera run`
-- or `caldera submit`, a cache hit included). `study = X` in a query, `caldera status X` and
-- `caldera sync X` select a study's runs through it. Before this version only the first study
-- was kept, so an older catalogue's runs start with that one.
CREATE TABLE study_runs (
  study   TEXT NOT NULL,
  run_id  TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  PRIMARY KEY (study, run_id)
) WITHOUT ROWID;
CREATE INDEX study_runs_by_run ON study_runs (run_id);
INSERT INTO study_runs (study, run_id) SELECT study, id FROM runs;
-- A new run's first study, whoever inserts it: a process of an older caldera that opened the
-- catalogue before this migration still adds runs without knowing this table.
CREATE TRIGGER study_runs_first AFTER INSERT ON runs BEGIN
  INSERT OR IGNORE INTO study_runs (study, run_id) VALUES (NEW.study, NEW.id);
END;
