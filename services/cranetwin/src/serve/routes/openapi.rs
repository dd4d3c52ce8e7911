//! The OpenAPI 3.1 document, generated from the handlers and wire types.
//! Checked in at `api/openapi.json`; `cranetwin openapi` prints it and a
//! test fails when the two differ.

use axum::http::header;
use axum::response::IntoResponse;
use cranetwin_api::rest;
use serde_json::{json, Value};
use utoipa::OpenApi;

use super::{catalogue, runs, system, twins};

#[derive(OpenApi)]
#[openapi(
    info(title = "cranetwin", description = "Digital twins of cranes on moving vessels. SI units, radians. Errors are application/problem+json naming the offending field. Zenoh keys and payloads: docs/api.md."),
    paths(
        twins::create, twins::list, twins::get_one, twins::update, twins::delete, twins::transfer, twins::feed, twins::feed_raw, twins::live,
        runs::get_one, runs::delete, runs::list_for_twin, runs::list_all, runs::cancel, runs::trajectory, runs::simulate,
        catalogue::models, catalogue::model, catalogue::scenarios,
        system::healthz, system::readyz, system::metrics,
    ),
    components(schemas(
        rest::TwinCreate, rest::TwinUpdate, rest::Twin, rest::TwinList, rest::TwinKeys, rest::TwinState, rest::FeedCounters,
        rest::MotionSource, rest::Planner, rest::PlanningDefaults, rest::SwayReference, rest::Pace,
        rest::TransferRequest, rest::SimulationRequest, rest::RunAccepted, rest::Run, rest::RunList, rest::RunStatus,
        rest::Trajectory, rest::FeedBatch, rest::FeedResult, rest::FeedRejection, rest::Problem, rest::Schematic, rest::LatestState,
    )),
    tags((name = "twins"), (name = "runs"), (name = "system"))
)]
struct ApiDoc;

/// The document, pretty-printed with a final newline.
pub fn openapi_json() -> String {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).unwrap_or_default();
    conventions(&mut doc);
    let mut s = serde_json::to_string_pretty(&doc).unwrap_or_default();
    s.push('\n');
    s
}

const PROBLEM: &str = "#/components/schemas/Problem";

/// What every operation shares, written once here rather than on each
/// handler: errors are `application/problem+json` (the content type the
/// service sends, `error.rs`), a body can be malformed (400) or too large
/// (413), a query malformed (400), and a mutating request needs the bearer
/// token when one is configured (always beyond loopback: 401) and is
/// refused while the service stops (503).
fn conventions(doc: &mut Value) {
    doc["components"]["securitySchemes"] = json!({
        "bearer": {
            "type": "http",
            "scheme": "bearer",
            "description": "Required on mutating requests (POST, PATCH, DELETE) when the service has a token; it always has one when it listens beyond loopback."
        }
    });
    let problem = |description: &str| {
        json!({
            "description": description,
            "content": {"application/problem+json": {"schema": {"$ref": PROBLEM}}}
        })
    };
    let Some(paths) = doc["paths"].as_object_mut() else {
        return;
    };
    for item in paths.values_mut() {
        let Some(item) = item.as_object_mut() else {
            continue;
        };
        for (method, op) in item.iter_mut() {
            let mutating = matches!(method.as_str(), "post" | "patch" | "put" | "delete");
            let has_body = op.get("requestBody").is_some();
            let has_query = op["parameters"]
                .as_array()
                .is_some_and(|ps| ps.iter().any(|p| p["in"] == "query"));
            let Some(responses) = op.get_mut("responses").and_then(Value::as_object_mut) else {
                continue;
            };
            for (code, r) in responses.iter_mut() {
                let Some(content) = r.get_mut("content").and_then(Value::as_object_mut) else {
                    continue;
                };
                if content
                    .get("application/json")
                    .is_some_and(|c| c["schema"]["$ref"] == PROBLEM)
                {
                    if let Some(c) = content.remove("application/json") {
                        content.insert("application/problem+json".into(), c);
                    }
                    if r["description"].as_str().is_none_or(str::is_empty) {
                        r["description"] = json!(default_description(code));
                    }
                }
            }
            let mut add = |code: &str, description: &str| {
                if !responses.contains_key(code) {
                    responses.insert(code.into(), problem(description));
                }
            };
            if has_body {
                add(
                    "400",
                    "The body is not JSON of the expected shape (the field is named when known).",
                );
                add("413", "The body is larger than the service's limit.");
            }
            if has_query {
                add(
                    "400",
                    "The query string is malformed (the parameter is named).",
                );
            }
            if mutating {
                add("401", "A bearer token is required.");
                add("503", "The service is shutting down.");
            }
            if mutating {
                // Optional: the empty requirement is the service on
                // loopback without a token.
                op["security"] = json!([{}, {"bearer": []}]);
            }
        }
    }
}

fn default_description(code: &str) -> &'static str {
    match code {
        "400" => "The request is malformed.",
        "404" => "No such twin, run, model or route.",
        "409" => {
            "The request clashes with the current state (a busy or faulted twin, a finished run)."
        }
        "413" => "The request asks for more than the service's limit.",
        "422" => "A value is unusable; `field` names it.",
        "503" => "The service is not ready or is shutting down.",
        _ => "An error.",
    }
}

pub async fn serve() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/json")], openapi_json())
}
