-- caldera catalogue, schema version 1: runs, their typed parameters, metrics, load curves and
-- checkpoints. Applied by `caldera` under PRAGMA user_version; see db/README.md.

CREATE TABLE runs (
  id            TEXT PRIMARY KEY,          -- hash of the canonical physics parameters
  study         TEXT NOT NULL,             -- study.name
  study_file    TEXT NOT NULL,             -- the study file as given
  status        TEXT NOT NULL DEFAULT 'pending'
                CHECK (status IN ('pending', 'running', 'interrupted', 'failed', 'done')),
  run_dir       TEXT NOT NULL,             -- directory of its results and checkpoints
  results_file  TEXT,                      -- results.h5, once written
  error         TEXT,                      -- why a failed or interrupted run stopped
  attempts      INTEGER NOT NULL DEFAULT 0,
  created_at    TEXT NOT NULL,             -- UTC, ISO 8601
  started_at    TEXT,
  ended_at      TEXT,
  heartbeat_at  TEXT,                      -- refreshed while running
  host          TEXT,                      -- where it runs or ran
  pid           INTEGER,
  threads       INTEGER,
  stage         TEXT,                      -- progress of a running run
  delta         REAL,
  fraction      REAL,
  git_commit    TEXT,                      -- provenance of the build that ran it
  git_dirty     INTEGER,
  build_type    TEXT,
  compiler      TEXT,
  libraries     TEXT,
  code_version  TEXT
);
CREATE INDEX runs_study ON runs (study, status);

-- One row per resolved parameter. `value` has no declared type, hence no affinity: it keeps the
-- type it was stored with, REAL for reals (30.0 stays 30.0), INTEGER for integers and booleans,
-- TEXT for names and lists, and numbers compare as numbers.
CREATE TABLE parameters (
  run_id  TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  key     TEXT NOT NULL,
  value,
  kind    TEXT NOT NULL CHECK (kind IN ('real', 'integer', 'boolean', 'text', 'list')),
  PRIMARY KEY (run_id, key)
) WITHOUT ROWID;
CREATE INDEX parameters_by_value ON parameters (key, value, run_id);

CREATE TABLE metrics (
  run_id  TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  name    TEXT NOT NULL,
  value   REAL,
  unit    TEXT NOT NULL DEFAULT '',
  position INTEGER NOT NULL DEFAULT 0,  -- the order the run reported them in
  PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
CREATE INDEX metrics_by_value ON metrics (name, value, run_id);

-- The F_y(delta) load curve, one row per sample.
CREATE TABLE load_curve (
  run_id         TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  sample         INTEGER NOT NULL,
  delta          REAL NOT NULL,
  fy             REAL NOT NULL,
  kinetic        REAL,
  work_trapdoor  REAL,
  work_gravity   REAL,
  time           REAL,
  step           INTEGER,
  PRIMARY KEY (run_id, sample)
) WITHOUT ROWID;

CREATE TABLE checkpoints (
  run_id      TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  path        TEXT NOT NULL,
  step        INTEGER NOT NULL,
  sha256      TEXT NOT NULL,
  created_at  TEXT NOT NULL,
  PRIMARY KEY (run_id, path)
) WITHOUT ROWID;

-- Long form, one row per run and parameter or metric: what pandas pivots.
CREATE VIEW run_values AS
  SELECT r.id AS run_id, r.study, r.status, 'parameter' AS what, p.key AS name, p.value AS value
    FROM runs r JOIN parameters p ON p.run_id = r.id
  UNION ALL
  SELECT r.id, r.study, r.status, 'metric', m.name, m.value
    FROM runs r JOIN metrics m ON m.run_id = r.id;
