//! What the store keeps, as Rust values: twins, runs, and the enums of their
//! states. The SQL row shapes (`*Row`) stay private to the store so that the
//! public records carry typed states and parsed channel lists, and a
//! PostgreSQL port only changes the rows.
//!
//! Times are `i64` milliseconds since the Unix epoch, UTC (`*_ms`). Integers
//! mean the same thing in SQLite and PostgreSQL (`BIGINT`), sort and compare
//! without date functions (which differ between the two), and cost no
//! parsing; [`rfc3339_utc`] formats them for the API.

use std::fmt;
use std::str::FromStr;

use super::error::StoreError;

/// Longest name, vessel or id the store accepts; keeps rows and Zenoh keys
/// small and is far above anything an operator types.
pub const MAX_NAME_LEN: usize = 128;

/// Largest page `list_twins` / `list_runs` return: a bigger request is a
/// client mistake, not a reason to load the whole table.
pub const MAX_PAGE: u32 = 1000;

macro_rules! text_enum {
    ($(#[$doc:meta])* $name:ident { $($variant:ident => $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name { $($variant),+ }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The text stored in the database and used on the wire.
            pub fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($text => Ok($name::$variant),)+
                    _ => Err(format!(
                        "unknown {} '{}' (one of: {})",
                        stringify!($name),
                        s,
                        [$($text),+].join(", ")
                    )),
                }
            }
        }
    };
}

text_enum!(
    /// What a twin is doing. A faulted twin keeps its reason until it is set
    /// back to idle.
    TwinState { Idle => "idle", Running => "running", Faulted => "faulted" }
);

text_enum!(
    /// A transfer runs on a standing twin; a simulation is a one-off
    /// scenario with no twin (`twin_id` NULL).
    RunKind { Transfer => "transfer", Simulation => "simulation" }
);

text_enum!(
    /// A run's life: `queued → running → {finished, faulted, cancelled,
    /// stopped}`; `queued` may also end directly (cancelled before it
    /// started). `interrupted` is set only by [`Store::mark_interrupted`]
    /// for runs the process did not finish (a crash).
    ///
    /// [`Store::mark_interrupted`]: super::Store::mark_interrupted
    RunStatus {
        Queued => "queued",
        Running => "running",
        Finished => "finished",
        Faulted => "faulted",
        Cancelled => "cancelled",
        Stopped => "stopped",
        Interrupted => "interrupted",
    }
);

impl RunStatus {
    /// A run in a terminal status never changes again.
    pub fn is_terminal(self) -> bool {
        !matches!(self, RunStatus::Queued | RunStatus::Running)
    }

    /// The statuses a run in `self` may move to.
    pub fn may_become(self, next: RunStatus) -> bool {
        match self {
            RunStatus::Queued => next != RunStatus::Queued,
            RunStatus::Running => next.is_terminal(),
            _ => false,
        }
    }
}

/// A standing twin. `spec_json` is the twin's whole configuration (model,
/// motion source, wind, controller, planning defaults) as JSON; the store
/// checks only that it is JSON and keeps it byte for byte, so the service
/// owns its schema and can evolve it without a migration.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinRecord {
    pub id: String,
    pub name: String,
    pub vessel: String,
    pub spec_json: String,
    pub state: TwinState,
    /// Set exactly when `state` is `Faulted`.
    pub fault_reason: Option<String>,
    pub created_at_ms: i64,
    pub updated_at_ms: i64,
}

/// A twin to create; it starts `idle`. `id` is chosen by the caller (see
/// [`new_id`](super::new_id)) so that ids can be made on any node.
#[derive(Debug, Clone)]
pub struct NewTwin {
    pub id: String,
    pub name: String,
    pub vessel: String,
    pub spec_json: String,
}

/// Changes to a twin; `None` leaves a field as it is. `fault_reason` goes
/// with `state`: it must be `Some` when `state` is `Some(Faulted)` and
/// `None` otherwise (a state change clears an old reason).
#[derive(Debug, Clone, Default)]
pub struct TwinUpdate {
    pub name: Option<String>,
    pub vessel: Option<String>,
    pub spec_json: Option<String>,
    pub state: Option<TwinState>,
    pub fault_reason: Option<String>,
}

/// `list_twins` filter and page. Twins come oldest first (creation time,
/// then id), so pages are stable while twins are added.
#[derive(Debug, Clone)]
pub struct TwinFilter {
    pub vessel: Option<String>,
    pub state: Option<TwinState>,
    pub limit: u32,
    pub offset: u64,
}

impl Default for TwinFilter {
    fn default() -> Self {
        TwinFilter {
            vessel: None,
            state: None,
            limit: 100,
            offset: 0,
        }
    }
}

/// A run, as stored. `config_json` is a snapshot of everything needed to
/// repeat it (twin spec, scenario, planner, pace); with `seed` the run is
/// bit-for-bit repeatable, and it stays meaningful after its twin is
/// deleted.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub id: String,
    /// The twin the run ran on, kept after the twin is deleted; `None` for
    /// a simulation, and for a transfer whose twin was deleted before the
    /// store kept the id (migration 0003).
    pub twin_id: Option<String>,
    /// A transfer whose twin has been deleted (a twin created later under
    /// the same id is another twin).
    pub twin_deleted: bool,
    pub kind: RunKind,
    pub config_json: String,
    pub seed: u64,
    /// The sample channels, `t_s` first; every stored row has this width.
    pub columns: Vec<String>,
    pub status: RunStatus,
    pub fault_reason: Option<String>,
    pub created_at_ms: i64,
    pub started_at_ms: Option<i64>,
    pub finished_at_ms: Option<i64>,
    pub metrics_json: Option<String>,
    /// Rows committed so far (kept in the same transaction as the rows).
    pub sample_count: u64,
    /// Simulated time reached: the last committed `t_s`, or the value
    /// given when the run finished.
    pub simulated_s: f64,
}

/// A run to create, `queued` (waiting for a worker) or already `running`.
#[derive(Debug, Clone)]
pub struct NewRun {
    pub id: String,
    pub twin_id: Option<String>,
    pub kind: RunKind,
    pub config_json: String,
    pub seed: u64,
    pub columns: Vec<String>,
    pub status: RunStatus,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub struct RunFinish {
    /// A terminal status other than `interrupted` (that one is
    /// [`Store::mark_interrupted`](super::Store::mark_interrupted)'s).
    pub status: RunStatus,
    /// Required for `faulted`; not allowed for `finished`.
    pub fault_reason: Option<String>,
    pub metrics_json: Option<String>,
    pub simulated_s: f64,
}

/// `list_runs` filter and page. Runs come newest first (creation time,
/// then id).
#[derive(Debug, Clone)]
pub struct RunFilter {
    /// Only the runs of the twin that has this id now.
    pub twin_id: Option<String>,
    /// Only the runs made on a twin of this id, the twin deleted or not
    /// (and a twin created since under the id).
    pub ran_on_twin_id: Option<String>,
    pub status: Option<RunStatus>,
    pub kind: Option<RunKind>,
    pub limit: u32,
    pub offset: u64,
}

impl Default for RunFilter {
    fn default() -> Self {
        RunFilter {
            twin_id: None,
            ran_on_twin_id: None,
            status: None,
            kind: None,
            limit: 100,
            offset: 0,
        }
    }
}

// ---------------------------------------------------------------------------
// Rows as SQL returns them.

#[derive(sqlx::FromRow)]
pub(crate) struct TwinRow {
    id: String,
    name: String,
    vessel: String,
    spec_json: String,
    state: String,
    fault_reason: Option<String>,
    created_at: i64,
    updated_at: i64,
}

/// The column list matching [`TwinRow`], for `SELECT` and `RETURNING`.
pub(crate) const TWIN_COLUMNS: &str =
    "id, name, vessel, spec_json, state, fault_reason, created_at, updated_at";

impl TryFrom<TwinRow> for TwinRecord {
    type Error = StoreError;
    fn try_from(r: TwinRow) -> Result<Self, StoreError> {
        Ok(TwinRecord {
            state: parse_stored(&r.state, "twin state", &r.id)?,
            id: r.id,
            name: r.name,
            vessel: r.vessel,
            spec_json: r.spec_json,
            fault_reason: r.fault_reason,
            created_at_ms: r.created_at,
            updated_at_ms: r.updated_at,
        })
    }
}

#[derive(sqlx::FromRow)]
pub(crate) struct RunRow {
    id: String,
    twin_id: Option<String>,
    twin_deleted: bool,
    kind: String,
    config_json: String,
    seed: i64,
    columns_json: String,
    status: String,
    fault_reason: Option<String>,
    created_at: i64,
    started_at: Option<i64>,
    finished_at: Option<i64>,
    metrics_json: Option<String>,
    sample_count: i64,
    simulated_s: f64,
}

/// The column list matching [`RunRow`], for `SELECT` and `RETURNING`. The
/// run names the twin it ran on (`ran_on_twin_id`, never cleared); the
/// foreign key `twin_id`, set to NULL when the twin is deleted, says
/// whether that twin is still there.
pub(crate) const RUN_COLUMNS: &str = "id, ran_on_twin_id AS twin_id, \
     (kind = 'transfer' AND twin_id IS NULL) AS twin_deleted, kind, config_json, seed, \
     columns_json, status, fault_reason, created_at, started_at, finished_at, metrics_json, \
     sample_count, simulated_s";

impl TryFrom<RunRow> for RunRecord {
    type Error = StoreError;
    fn try_from(r: RunRow) -> Result<Self, StoreError> {
        Ok(RunRecord {
            kind: parse_stored(&r.kind, "run kind", &r.id)?,
            status: parse_stored(&r.status, "run status", &r.id)?,
            columns: parse_columns_json(&r.columns_json, &r.id)?,
            seed: seed_from_sql(r.seed),
            sample_count: u64::try_from(r.sample_count).map_err(|_| {
                StoreError::Corrupt(format!("run '{}': negative sample_count", r.id))
            })?,
            id: r.id,
            twin_id: r.twin_id,
            twin_deleted: r.twin_deleted,
            config_json: r.config_json,
            fault_reason: r.fault_reason,
            created_at_ms: r.created_at,
            started_at_ms: r.started_at,
            finished_at_ms: r.finished_at,
            metrics_json: r.metrics_json,
            simulated_s: r.simulated_s,
        })
    }
}

pub(crate) fn parse_stored<T: FromStr<Err = String>>(
    s: &str,
    what: &str,
    id: &str,
) -> Result<T, StoreError> {
    s.parse()
        .map_err(|e| StoreError::Corrupt(format!("{what} of '{id}': {e}")))
}

pub(crate) fn parse_columns_json(json: &str, run_id: &str) -> Result<Vec<String>, StoreError> {
    serde_json::from_str(json)
        .map_err(|e| StoreError::Corrupt(format!("columns_json of run '{run_id}': {e}")))
}

/// Seeds are `u64` (what RNGs take); SQL has only signed 64-bit integers,
/// so the bits are stored as `i64` and read back unchanged. A seed above
/// `i64::MAX` therefore reads as negative in a SQL shell.
pub(crate) fn seed_to_sql(seed: u64) -> i64 {
    seed as i64
}

fn seed_from_sql(seed: i64) -> u64 {
    seed as u64
}

// ---------------------------------------------------------------------------
// Validation: every caller-supplied value is checked before any SQL runs.

/// Ids and vessels become Zenoh key chunks (`cranetwin/<vessel>/<twin>/…`),
/// so they obey the key-chunk rule of the api crate.
pub(crate) fn check_key(field: &'static str, value: &str) -> Result<(), StoreError> {
    if cranetwin_api::bus::is_key_chunk(value) {
        Ok(())
    } else {
        Err(StoreError::invalid(
            field,
            format!("'{value}' must be 1 to 128 characters of A-Z a-z 0-9 - _ ."),
        ))
    }
}

pub(crate) fn check_name(field: &'static str, value: &str) -> Result<(), StoreError> {
    if value.trim().is_empty() {
        return Err(StoreError::invalid(field, "must not be empty"));
    }
    if value.chars().count() > MAX_NAME_LEN {
        return Err(StoreError::invalid(
            field,
            format!("longer than {MAX_NAME_LEN} characters"),
        ));
    }
    if value.chars().any(char::is_control) {
        return Err(StoreError::invalid(field, "contains control characters"));
    }
    Ok(())
}

/// The store keeps JSON opaque but refuses text that is not JSON at all, so
/// every reader can parse what it gets back.
pub(crate) fn check_json(field: &'static str, value: &str) -> Result<(), StoreError> {
    serde_json::from_str::<serde::de::IgnoredAny>(value)
        .map(|_| ())
        .map_err(|e| StoreError::invalid(field, format!("not JSON: {e}")))
}

/// Channel names: `t_s` first, unique, and safe in a CSV header (no comma,
/// quote, whitespace or control character), so the CSV needs no quoting.
pub(crate) fn check_columns(columns: &[String]) -> Result<(), StoreError> {
    match columns.first() {
        Some(first) if first == "t_s" => {}
        _ => {
            return Err(StoreError::invalid(
                "columns",
                "the first column must be t_s",
            ))
        }
    }
    for (i, c) in columns.iter().enumerate() {
        if c.is_empty()
            || c.len() > MAX_NAME_LEN
            || !c
                .chars()
                .all(|ch| ch.is_ascii_graphic() && ch != ',' && ch != '"')
        {
            return Err(StoreError::invalid(
                "columns",
                format!(
                    "'{c}' must be 1 to {MAX_NAME_LEN} printable ASCII characters without , or \""
                ),
            ));
        }
        if columns[..i].contains(c) {
            return Err(StoreError::invalid(
                "columns",
                format!("'{c}' appears twice"),
            ));
        }
    }
    Ok(())
}

/// A fault reason goes with the faulted state and only with it.
pub(crate) fn check_twin_fault(
    state: TwinState,
    fault_reason: Option<&str>,
) -> Result<(), StoreError> {
    match (state, fault_reason) {
        (TwinState::Faulted, None) => Err(StoreError::invalid(
            "fault_reason",
            "a faulted twin needs a reason",
        )),
        (TwinState::Faulted, Some(r)) if r.trim().is_empty() => {
            Err(StoreError::invalid("fault_reason", "must not be empty"))
        }
        (TwinState::Faulted, Some(_)) => Ok(()),
        (_, Some(_)) => Err(StoreError::invalid(
            "fault_reason",
            format!("only a faulted twin has a reason, not a {state} one"),
        )),
        (_, None) => Ok(()),
    }
}

/// Runs: `faulted` needs a reason, `finished` (and the live statuses) may
/// not have one; `cancelled`, `stopped` and `interrupted` may say why.
pub(crate) fn check_run_fault(
    status: RunStatus,
    fault_reason: Option<&str>,
) -> Result<(), StoreError> {
    match (status, fault_reason) {
        (RunStatus::Faulted, None) => Err(StoreError::invalid(
            "fault_reason",
            "a faulted run needs a reason",
        )),
        (RunStatus::Faulted, Some(r)) if r.trim().is_empty() => {
            Err(StoreError::invalid("fault_reason", "must not be empty"))
        }
        (RunStatus::Queued | RunStatus::Running | RunStatus::Finished, Some(_)) => Err(
            StoreError::invalid("fault_reason", format!("a {status} run has no reason")),
        ),
        _ => Ok(()),
    }
}

pub(crate) fn check_page(limit: u32, offset: u64) -> Result<(i64, i64), StoreError> {
    if limit > MAX_PAGE {
        return Err(StoreError::invalid(
            "limit",
            format!("{limit} is above the maximum page of {MAX_PAGE}"),
        ));
    }
    let offset = i64::try_from(offset).map_err(|_| StoreError::invalid("offset", "too large"))?;
    Ok((i64::from(limit), offset))
}

/// Total count from SQL (`COUNT(*)`, never negative).
pub(crate) fn count_from_sql(n: i64) -> u64 {
    u64::try_from(n).unwrap_or(0)
}

// ---------------------------------------------------------------------------
// Time.

/// Now, in milliseconds since the Unix epoch (UTC). A clock before 1970
/// reads as 0 rather than failing.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

/// `ms` since the epoch as RFC 3339 in UTC with milliseconds,
/// `2025-06-01T12:00:00.000Z` (proleptic Gregorian; days from civil by
/// H. Hinnant's algorithm, valid for every `i64` the store writes).
pub fn rfc3339_utc(ms: i64) -> String {
    let days = ms.div_euclid(86_400_000);
    let ms_of_day = ms.rem_euclid(86_400_000);
    // civil_from_days (Hinnant): shift the era to start on 0000-03-01.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (h, rem) = (ms_of_day / 3_600_000, ms_of_day % 3_600_000);
    let (m, rem) = (rem / 60_000, rem % 60_000);
    let (s, milli) = (rem / 1000, rem % 1000);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}.{milli:03}Z")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enums_round_trip_through_text() {
        for s in TwinState::ALL {
            assert_eq!(s.as_str().parse::<TwinState>().unwrap(), *s);
        }
        for s in RunStatus::ALL {
            assert_eq!(s.as_str().parse::<RunStatus>().unwrap(), *s);
        }
        for k in RunKind::ALL {
            assert_eq!(k.as_str().parse::<RunKind>().unwrap(), *k);
        }
        let e = "paused".parse::<TwinState>().unwrap_err();
        assert!(e.contains("paused") && e.contains("idle"), "{e}");
    }

    #[test]
    fn run_status_transitions() {
        use RunStatus::*;
        assert!(Queued.may_become(Running));
        assert!(Queued.may_become(Cancelled));
        assert!(Running.may_become(Finished));
        assert!(!Running.may_become(Queued));
        assert!(!Finished.may_become(Running));
        assert!(!Interrupted.may_become(Finished));
    }

    #[test]
    fn columns_are_checked() {
        let cols = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert!(check_columns(&cols(&["t_s", "x_m"])).is_ok());
        assert!(check_columns(&cols(&[])).is_err());
        assert!(check_columns(&cols(&["x_m", "t_s"])).is_err());
        assert!(check_columns(&cols(&["t_s", "x_m", "x_m"])).is_err());
        assert!(check_columns(&cols(&["t_s", "a,b"])).is_err());
        assert!(check_columns(&cols(&["t_s", "a b"])).is_err());
    }

    #[test]
    fn seeds_keep_all_64_bits() {
        for seed in [0, 1, u64::MAX, 1 << 63, 12345] {
            assert_eq!(seed_from_sql(seed_to_sql(seed)), seed);
        }
    }

    #[test]
    fn rfc3339_against_known_instants() {
        // Independent values: `date -u -d @SECONDS +%FT%T`.
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(rfc3339_utc(951_782_400_000), "2000-02-29T00:00:00.000Z");
        assert_eq!(rfc3339_utc(1_748_779_200_123), "2025-06-01T12:00:00.123Z");
        assert_eq!(rfc3339_utc(-1), "1969-12-31T23:59:59.999Z");
        assert_eq!(rfc3339_utc(4_102_444_800_000), "2100-01-01T00:00:00.000Z");
    }
}
