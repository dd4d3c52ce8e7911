-- cranetwin store, version 3: a run keeps the id of the twin it ran on
-- after that twin is deleted.
--
-- runs.twin_id references twins (id) ON DELETE SET NULL: it names the twin
-- while the twin exists, and deleting the twin cut its runs loose, so that
-- neither a run's document nor a listing by twin could say any more which
-- twin a run had run on. ran_on_twin_id is the same id, never cleared: the
-- run's document names it, and GET /runs?twin_id= filters on it, so it
-- finds a deleted twin's runs. twin_id stays the foreign key: the runs of
-- the twin that exists now (GET /twins/{id}/runs, which does not give a
-- twin created under a deleted twin's id the old twin's runs), NULL once
-- the twin is gone (the document's twin_deleted), and the check that a
-- twin being deleted has no run queued or running.
--
-- Runs whose twin was deleted before this migration keep NULL: their twin
-- id is gone. Portability as in 0001.

ALTER TABLE runs ADD COLUMN ran_on_twin_id TEXT;

UPDATE runs SET ran_on_twin_id = twin_id WHERE twin_id IS NOT NULL;

-- GET /runs?twin_id= pages the runs made on one twin id, newest first.
CREATE INDEX runs_by_ran_on_twin ON runs (ran_on_twin_id, created_at, id);
