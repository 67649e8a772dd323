-- Schema version 4: scene.symmetry was added after runs had been catalogued without it. Such a
-- run is a full box (the key's default, "full"; the key enters a run's id only where it is set
-- otherwise, so the run keeps its id): give it the parameter row a run catalogued now has, so
-- that grouping or filtering by scene.symmetry sees it.
INSERT INTO parameters (run_id, key, value, kind)
  SELECT id, 'scene.symmetry', 'full', 'text' FROM runs
  WHERE id NOT IN (SELECT run_id FROM parameters WHERE key = 'scene.symmetry');
INSERT OR IGNORE INTO names (what, name) VALUES ('parameter', 'scene.symmetry');
