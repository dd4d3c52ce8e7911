-- cranetwin store, version 1: twins, runs and the samples of each run.
--
-- Portability: the SQL is meant to run unchanged on PostgreSQL except for
-- BLOB (BYTEA there). 64-bit integers are spelled BIGINT and floats DOUBLE
-- PRECISION because PostgreSQL's INTEGER and REAL are 32-bit; SQLite maps
-- both names to its INTEGER and REAL storage classes. No SQLite-only
-- features (no STRICT, WITHOUT ROWID, AUTOINCREMENT, json1 functions);
-- connection settings (WAL, synchronous, foreign keys) are PRAGMAs set at
-- connect time in store/mod.rs, not here.
--
-- Times are BIGINT milliseconds since the Unix epoch, UTC.
-- JSON columns (*_json) are TEXT, checked to be JSON by the store; their
-- schema belongs to the service, so changing it needs no migration.

CREATE TABLE twins (
    -- Caller-chosen id; also a Zenoh key chunk (cranetwin/<vessel>/<id>/...).
    id TEXT NOT NULL PRIMARY KEY,
    name TEXT NOT NULL,
    vessel TEXT NOT NULL,
    -- The twin's whole configuration: model, motion source, wind, controller.
    spec_json TEXT NOT NULL,
    state TEXT NOT NULL CHECK (state IN ('idle', 'running', 'faulted')),
    -- Set exactly when state = 'faulted' (enforced by the store).
    fault_reason TEXT,
    created_at BIGINT NOT NULL,
    updated_at BIGINT NOT NULL
);

-- list_twins filters by vessel (and state) and pages in creation order.
CREATE INDEX twins_by_vessel ON twins (vessel, created_at, id);
CREATE INDEX twins_by_created ON twins (created_at, id);

CREATE TABLE runs (
    id TEXT NOT NULL PRIMARY KEY,
    -- NULL for one-off simulations, and for transfers whose twin was
    -- deleted: a run is self-contained (config_json), so it outlives its twin.
    twin_id TEXT REFERENCES twins (id) ON DELETE SET NULL,
    kind TEXT NOT NULL CHECK (kind IN ('transfer', 'simulation')),
    -- Snapshot of everything needed to repeat the run, with seed.
    config_json TEXT NOT NULL,
    -- u64 seed stored bit for bit as a signed 64-bit integer.
    seed BIGINT NOT NULL,
    -- JSON array of channel names, "t_s" first: the width of every sample row.
    columns_json TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN
        ('queued', 'running', 'finished', 'faulted', 'cancelled', 'stopped', 'interrupted')),
    fault_reason TEXT,
    created_at BIGINT NOT NULL,
    started_at BIGINT,
    finished_at BIGINT,
    metrics_json TEXT,
    -- Rows committed so far; updated in the same transaction as the rows.
    sample_count BIGINT NOT NULL DEFAULT 0,
    -- Last committed t_s (progress), then the final simulated time.
    simulated_s DOUBLE PRECISION NOT NULL DEFAULT 0
);

-- The runs of a twin, newest first; also serves ON DELETE SET NULL.
CREATE INDEX runs_by_twin ON runs (twin_id, created_at, id);
-- mark_interrupted at start-up and list_runs by status.
CREATE INDEX runs_by_status ON runs (status, created_at, id);
CREATE INDEX runs_by_created ON runs (created_at, id);

-- A run's samples in chunks: one row per run per writer commit (about
-- 250 ms of samples). data is row_count rows of width(columns_json) f64,
-- little-endian, row-major; the first value of each row is t_s, and t_s
-- never decreases along (seq, row). See store/samples.rs for why.
CREATE TABLE sample_chunks (
    run_id TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    -- 0, 1, 2, ... per run, in recording order.
    seq BIGINT NOT NULL,
    t_first_s DOUBLE PRECISION NOT NULL,
    t_last_s DOUBLE PRECISION NOT NULL,
    row_count BIGINT NOT NULL CHECK (row_count > 0),
    data BLOB NOT NULL,
    PRIMARY KEY (run_id, seq)
);

-- Time-window fetch: the chunks overlapping [from, to] are those with
-- t_last_s >= from and t_first_s <= to. Both bounds are in the index, so
-- the window is found from the index alone and only its chunks are read.
CREATE INDEX sample_chunks_by_time ON sample_chunks (run_id, t_last_s, t_first_s);
