//! The HTTP surface: `/api/v1` (twins, transfers, runs, simulations,
//! feeds, live streams), `/healthz`, `/readyz`, `/metrics`, the OpenAPI
//! document. Request parsing goes through [`ApiJson`] and [`ApiQuery`] so
//! that every malformed input comes back as problem+json naming its field.

mod catalogue;
mod dashboard;
mod extract;
mod openapi;
mod runs;
mod streamed;
mod system;
mod twins;

use std::sync::Arc;

use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{header, Method};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;

pub use extract::{ApiJson, ApiQuery};
pub use openapi::openapi_json;

use super::error::ApiError;
use super::AppState;

pub type AppStateRef = Arc<AppState>;

pub fn router(state: AppStateRef) -> Router {
    let api = Router::new()
        .route("/twins", post(twins::create).get(twins::list))
        .route(
            "/twins/{id}",
            get(twins::get_one)
                .patch(twins::update)
                .delete(twins::delete),
        )
        .route("/twins/{id}/transfers", post(twins::transfer))
        .route("/twins/{id}/runs", get(runs::list_for_twin))
        .route("/twins/{id}/feed", post(twins::feed))
        .route("/twins/{id}/feed/raw", post(twins::feed_raw))
        .route("/twins/{id}/live", get(twins::live))
        .route("/runs", get(runs::list_all))
        .route("/runs/{id}", get(runs::get_one).delete(runs::delete))
        .route("/runs/{id}/cancel", post(runs::cancel))
        .route("/runs/{id}/trajectory", get(runs::trajectory))
        .route("/simulations", post(runs::simulate))
        .route("/models", get(catalogue::models))
        .route("/models/{kind}", get(catalogue::model))
        .route("/scenarios", get(catalogue::scenarios))
        .route("/openapi.json", get(openapi::serve));
    let limit = state.config.max_body_bytes;
    Router::new()
        .nest("/api/v1", api)
        .route("/", get(dashboard::index))
        .route("/dashboard/{file}", get(dashboard::asset))
        .route("/healthz", get(system::healthz))
        .route("/readyz", get(system::readyz))
        .route("/metrics", get(system::metrics))
        .fallback(not_found)
        .layer(middleware::map_response(method_not_allowed))
        .layer(middleware::from_fn_with_state(state.clone(), guard))
        .layer(DefaultBodyLimit::max(limit))
        .with_state(state)
}

async fn not_found(req: Request) -> ApiError {
    ApiError::NotFound {
        what: "route",
        id: req.uri().path().to_string(),
    }
}

/// axum answers a known route asked with another method by an empty 405;
/// this gives it the problem+json body of every other error (axum adds the
/// `Allow` header after this layer).
async fn method_not_allowed(r: axum::response::Response) -> axum::response::Response {
    if r.status() != axum::http::StatusCode::METHOD_NOT_ALLOWED
        || r.headers().contains_key(axum::http::header::CONTENT_TYPE)
    {
        return r;
    }
    ApiError::MethodNotAllowed(
        "this route does not take this method; the Allow header lists those it takes".into(),
    )
    .into_response()
}

/// Mutating requests need the bearer token when one is configured (always
/// beyond loopback); nothing new starts while the service stops.
async fn guard(State(state): State<AppStateRef>, req: Request, next: Next) -> Response {
    let mutating = !matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    if mutating {
        if let Some(token) = &state.config.token {
            let given = req
                .headers()
                .get(header::AUTHORIZATION)
                .and_then(|v| v.to_str().ok())
                // The scheme is case-insensitive (RFC 9110, 11.1).
                .and_then(|v| v.split_once(' '))
                .filter(|(scheme, _)| scheme.eq_ignore_ascii_case("bearer"))
                .map(|(_, t)| t.trim_start());
            if !given.is_some_and(|g| constant_time_eq(g.as_bytes(), token.as_bytes())) {
                return ApiError::Unauthorized.into_response();
            }
        }
        if state.stopping.load(std::sync::atomic::Ordering::Acquire) {
            return ApiError::Unavailable.into_response();
        }
    }
    next.run(req).await
}

/// The page size of a list request: 100 unless given, at most the store's
/// page limit.
fn page_limit(limit: Option<u32>) -> Result<u32, ApiError> {
    let limit = limit.unwrap_or(100);
    if (1..=cranetwin_store::MAX_PAGE).contains(&limit) {
        Ok(limit)
    } else {
        Err(ApiError::invalid(
            "limit",
            format!("1 to {}", cranetwin_store::MAX_PAGE),
        ))
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}
