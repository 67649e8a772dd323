-- Schema version 3: every parameter key and metric name in the catalogue, kept as runs are
-- added, so that resolving a name in a query does not scan every parameter row.
CREATE TABLE names (
  what  TEXT NOT NULL CHECK (what IN ('parameter', 'metric')),
  name  TEXT NOT NULL,
  PRIMARY KEY (what, name)
) WITHOUT ROWID;
INSERT OR IGNORE INTO names (what, name) SELECT DISTINCT 'parameter', key FROM parameters;
INSERT OR IGNORE INTO names (what, name) SELECT DISTINCT 'metric', name FROM metrics;
