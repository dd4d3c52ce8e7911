//! The service layer's one error type and its one mapping to HTTP:
//! `application/problem+json` (RFC 9457) with the offending field named.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use cranetwin_api::rest::Problem;

use cranetwin_store::StoreError;

#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// The request is well formed JSON but a value is unusable.
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    /// The body is not JSON of the expected shape.
    #[error("{reason}")]
    Malformed {
        field: Option<String>,
        reason: String,
    },
    #[error("{what} '{id}' not found")]
    NotFound { what: &'static str, id: String },
    /// The request clashes with the current state (a busy twin).
    #[error("{0}")]
    Conflict(String),
    #[error("a bearer token is required")]
    Unauthorized,
    #[error("{0}")]
    TooLarge(String),
    #[error("the service is shutting down")]
    Unavailable,
    /// A shared resource is taken for now: worth retrying (503 with
    /// `Retry-After`).
    #[error("{0}")]
    Busy(String),
    /// The client holds as many connections as it may: `429` with
    /// `Retry-After`, answered by the listener before the router.
    #[error("{0}")]
    TooManyConnections(String),
    #[error("{0}")]
    MethodNotAllowed(String),
    #[error("{0}")]
    Internal(String),
}

impl ApiError {
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ApiError::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub fn not_found(what: &'static str, id: &str) -> Self {
        ApiError::NotFound {
            what,
            id: id.to_string(),
        }
    }

    fn status(&self) -> StatusCode {
        match self {
            ApiError::Invalid { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::Malformed { .. } => StatusCode::BAD_REQUEST,
            ApiError::NotFound { .. } => StatusCode::NOT_FOUND,
            ApiError::Conflict(_) => StatusCode::CONFLICT,
            ApiError::Unauthorized => StatusCode::UNAUTHORIZED,
            ApiError::TooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::Unavailable | ApiError::Busy(_) => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::TooManyConnections(_) => StatusCode::TOO_MANY_REQUESTS,
            ApiError::MethodNotAllowed(_) => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    pub fn problem(&self) -> Problem {
        let status = self.status();
        let (kind, field) = match self {
            ApiError::Invalid { field, .. } => ("invalid-field", Some(field.clone())),
            ApiError::Malformed { field, .. } => ("malformed-request", field.clone()),
            ApiError::NotFound { .. } => ("not-found", None),
            ApiError::Conflict(_) => ("conflict", None),
            ApiError::Unauthorized => ("unauthorized", None),
            ApiError::TooLarge(_) => ("too-large", None),
            ApiError::Unavailable => ("unavailable", None),
            ApiError::Busy(_) => ("busy", None),
            ApiError::TooManyConnections(_) => ("too-many-connections", None),
            ApiError::MethodNotAllowed(_) => ("method-not-allowed", None),
            ApiError::Internal(_) => ("internal", None),
        };
        Problem {
            type_: format!("https://cranetwin.dev/problems/{kind}"),
            title: status.canonical_reason().unwrap_or("error").to_string(),
            status: status.as_u16(),
            detail: self.to_string(),
            field,
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotFound { what, id } => ApiError::NotFound { what, id },
            StoreError::Conflict(m) => ApiError::Conflict(m),
            StoreError::Invalid { field, reason } => ApiError::invalid(field, reason),
            StoreError::WriterClosed => ApiError::Unavailable,
            // Another process holds the database's write lock (a backup, an
            // operator's sqlite3 shell): nothing was written, retry later.
            other if other.is_busy() => ApiError::Busy(format!(
                "the database is busy, nothing was changed: {other}"
            )),
            other => ApiError::Internal(other.to_string()),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        let retry_later = matches!(self, ApiError::Busy(_) | ApiError::TooManyConnections(_));
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut r = (status, body).into_response();
        r.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        if retry_later {
            r.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        if status == StatusCode::UNAUTHORIZED {
            r.headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        r
    }
}
