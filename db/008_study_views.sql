-- Schema version 8: the views name every study of a run. `study` stays the first study to
-- catalogue the run; `studies` lists all of them (study_runs), sorted and joined by commas.
-- Select a study's runs through study_runs, not by `study`, which misses the runs another study
-- catalogued first:
--   SELECT * FROM run_table WHERE id IN (SELECT run_id FROM study_runs WHERE study = 'X')
DROP VIEW run_values;
CREATE VIEW run_values AS
  SELECT r.id AS run_id, r.study,
         (SELECT group_concat(study, ',') FROM
            (SELECT study FROM study_runs WHERE run_id = r.id ORDER BY study)) AS studies,
         r.status, 'parameter' AS what, p.key AS name, p.value AS value
    FROM runs r JOIN parameters p ON p.run_id = r.id
  UNION ALL
  SELECT r.id, r.study,
         (SELECT group_concat(study, ',') FROM
            (SELECT study FROM study_runs WHERE run_id = r.id ORDER BY study)),
         r.status, 'metric', m.name, m.value
    FROM runs r JOIN metrics m ON m.run_id = r.id;
-- run_table is built by caldera itself (its columns follow the catalogue's names): dropped here,
-- it is built again with its `studies` column in the same transaction, after the last migration.
DROP VIEW IF EXISTS run_table;
