//! The one error type of the store. Each variant says which assumption
//! broke, so the REST layer can map it to a status code without reading
//! messages: `NotFound` → 404, `Conflict` → 409, `Invalid` → 400/422 naming
//! the field, [`StoreError::is_busy`] → 503, everything else → 500.

/// Why a store operation failed. Nothing that a caller passes in panics the
/// store; bad input comes back as `Invalid` and changes nothing.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// No `what` (`"twin"`, `"run"`) with this id.
    #[error("{what} '{id}' not found")]
    NotFound { what: &'static str, id: String },

    /// The request is well formed but clashes with the stored state: an id
    /// that already exists, a run that has already finished, a twin that is
    /// running.
    #[error("conflict: {0}")]
    Conflict(String),

    /// A caller-supplied value is unusable; `field` names it as the API
    /// names it (`"limit"`, `"channels"`, `"spec_json"`).
    #[error("invalid {field}: {reason}")]
    Invalid { field: &'static str, reason: String },

    /// Stored data that the store itself could not have written (an unknown
    /// state string, a sample blob of the wrong length): the file was edited
    /// by hand or damaged.
    #[error("corrupt store data: {0}")]
    Corrupt(String),

    /// The batching writer task is gone (shut down, or its runtime ended).
    #[error("the store writer has shut down")]
    WriterClosed,

    #[error("database: {0}")]
    Database(#[from] sqlx::Error),

    #[error("migrations: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
}

impl StoreError {
    /// The database stayed locked by another writer for the whole busy
    /// timeout (SQLite's `SQLITE_BUSY` or `SQLITE_LOCKED`, in any of their
    /// extended forms), or no pooled connection came free in time: nothing
    /// was written, and the same request may succeed later.
    pub fn is_busy(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::PoolTimedOut) => true,
            StoreError::Database(sqlx::Error::Database(db)) => db
                .code()
                .and_then(|c| c.parse::<i64>().ok())
                // The primary result code is the low byte of an extended one.
                .is_some_and(|c| matches!(c & 0xff, 5 | 6)),
            _ => false,
        }
    }

    pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> Self {
        StoreError::Invalid {
            field,
            reason: reason.into(),
        }
    }

    pub(crate) fn not_found(what: &'static str, id: &str) -> Self {
        StoreError::NotFound {
            what,
            id: id.to_owned(),
        }
    }
}

/// A unique-key violation is the caller's conflict, not a database failure.
pub(crate) fn map_unique(e: sqlx::Error, what: &str, id: &str) -> StoreError {
    match &e {
        sqlx::Error::Database(db) if db.is_unique_violation() => {
            StoreError::Conflict(format!("{what} '{id}' already exists"))
        }
        _ => StoreError::Database(e),
    }
}
