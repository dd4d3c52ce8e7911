//! The fleet dashboard: a single-page web app served from the binary itself
//! (`/` and `/dashboard/*`), with no CDN and no separate server: vessel
//! networks are often offline. Its files live in
//! `services/cranetwin/dashboard/` and are compiled in with
//! `include_str!`; the app talks only to the public REST and SSE API, so
//! anything it shows a script can fetch too.

use axum::extract::Path;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

/// The dashboard's files: name, content type, text.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/app.js"),
    ),
    (
        "api.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/api.js"),
    ),
    (
        "util.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/util.js"),
    ),
    (
        "plot.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/plot.js"),
    ),
    (
        "schematic.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/schematic.js"),
    ),
    (
        "fleet.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/fleet.js"),
    ),
    (
        "twin.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/twin.js"),
    ),
    (
        "run.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/run.js"),
    ),
    (
        "runs.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/runs.js"),
    ),
    (
        "compare.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/compare.js"),
    ),
    (
        "create.js",
        "text/javascript; charset=utf-8",
        include_str!("../../../dashboard/create.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../../dashboard/style.css"),
    ),
];

const INDEX: &str = include_str!("../../../dashboard/index.html");

fn page(content_type: &'static str, body: &'static str) -> Response {
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    // The files change with the binary: revalidate, never serve stale.
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'",
        ),
    );
    r
}

/// `GET /`: the app's page.
pub async fn index() -> Response {
    page("text/html; charset=utf-8", INDEX)
}

/// `GET /dashboard/{file}`: its scripts and styles.
pub async fn asset(Path(file): Path<String>) -> Response {
    match ASSETS.iter().find(|(name, _, _)| *name == file) {
        Some((_, content_type, body)) => page(content_type, body),
        None => (StatusCode::NOT_FOUND, "no such dashboard file").into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::ASSETS;

    /// A file added to `dashboard/` and not to [`ASSETS`] would be a
    /// module the page cannot load.
    #[test]
    fn every_dashboard_file_is_served() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("dashboard");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            if name == "index.html" {
                continue;
            }
            assert!(
                ASSETS.iter().any(|(served, _, _)| *served == name),
                "dashboard/{name} is not in ASSETS"
            );
        }
    }
}
