-- Schema version 6: the SHA-256 of the last run-directory record `caldera sync` ingested. A
-- record is taken in whenever it differs from that one, so a run directory that starts over
-- (its records numbered from 1 again) is still seen.
ALTER TABLE runs ADD COLUMN state_digest TEXT;
