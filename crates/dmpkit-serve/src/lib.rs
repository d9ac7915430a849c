//! `dmp serve`: a local web page to draw a demonstration, learn it, drag its start, goal
//! and obstacles, change τ and play the movement with a goal switch or a hold — all
//! computed by `dmpkit` behind a small JSON API ([`api`]); the page only draws and sends
//! requests.
//!
//! ```text
//! GET  /                  the page (index.html, app.js, style.css embedded in the binary)
//! POST /api/learn         demonstration + options → model file, fit, (rollout)
//! POST /api/rollout       model + dmp-rollout options → columns, forcing term, kernels
//! POST /api/rollout/csv   the same → the CSV `dmp rollout` writes
//! POST /api/animate       the same + {from, until} → the samples of one animation frame
//! GET  /api/limits        the server's size limits
//! ```
//!
//! Any model file loads as a [`dmpkit::Primitive`]: a Cartesian pose model is learned
//! (`kind` `cartesian`, `cartesian-rhythmic`) and rolled out with 7-value `start`/`goal`
//! (`x,y,z,qw,qx,qy,qz`), `obstacle` (`x,y,z` and a radius, on the position), `goal_at`
//! (7-value poses), `goal_filter` and `hold` as `dmp rollout` runs them
//! ([`api::PoseEvents`], which the command line calls too), answering the columns
//! `dmp rollout` writes by name.
//!
//! Errors answer `{"error": "<one line>"}` with status 400 (bad input; the message is the
//! command line's), 413 (over a size limit), 404 or 405.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

pub mod api;

use std::net::SocketAddr;
use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use serde_json::json;
use tokio::sync::Semaphore;

/// The server's bounds on what one request may ask for.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Limits {
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Largest number of DOFs of a demonstration or model.
    pub max_dofs: usize,
    /// Largest number of kernels per DOF of a model (learned or loaded).
    pub max_kernels: usize,
    /// Largest demonstration: samples on the learning grid × DOFs.
    pub max_demo_values: usize,
    /// Largest rollout: samples × DOFs.
    pub max_rollout_values: usize,
    /// Largest number of obstacles, and of goal switches, in one rollout.
    pub max_events: usize,
    /// Computations running at once (more requests wait for a turn).
    pub max_concurrent: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_body_bytes: 4 << 20,
            max_dofs: 16,
            max_kernels: 1000,
            max_demo_values: 2_000_000,
            max_rollout_values: 400_000,
            max_events: 1000,
            max_concurrent: 8,
        }
    }
}

struct App {
    limits: Limits,
    permits: Semaphore,
}

const INDEX_HTML: &str = include_str!("../web/index.html");
const APP_JS: &str = include_str!("../web/app.js");
const STYLE_CSS: &str = include_str!("../web/style.css");

/// The router: the page's assets and the JSON API, with `limits` applied.
pub fn router(limits: Limits) -> Router {
    let app = Arc::new(App {
        permits: Semaphore::new(limits.max_concurrent.max(1)),
        limits: limits.clone(),
    });
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", INDEX_HTML) }),
        )
        .route(
            "/index.html",
            get(|| async { asset("text/html; charset=utf-8", INDEX_HTML) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", APP_JS) }),
        )
        .route(
            "/style.css",
            get(|| async { asset("text/css; charset=utf-8", STYLE_CSS) }),
        )
        .route("/api/limits", get(limits_handler))
        .route("/api/learn", post(learn_handler))
        .route("/api/rollout", post(rollout_handler))
        .route("/api/rollout/csv", post(rollout_csv_handler))
        .route("/api/animate", post(animate_handler))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(limits.max_body_bytes))
        .with_state(app)
}

/// Serves [`router`] on `addr` until the process ends, on a runtime of its own; `ready`
/// is called with the bound address (port 0 picks a free one) before the first request.
pub fn serve(
    addr: SocketAddr,
    limits: Limits,
    ready: impl FnOnce(SocketAddr),
) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_io()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr).await?;
        ready(listener.local_addr()?);
        serve_on(listener, limits).await
    })
}

/// Serves [`router`] on a bound listener (for tests: bind `127.0.0.1:0` and read its
/// address).
pub async fn serve_on(listener: tokio::net::TcpListener, limits: Limits) -> std::io::Result<()> {
    use axum::serve::ListenerExt;
    // answers go out at once (no Nagle delay between the head and the body)
    let listener = listener.tap_io(|tcp| {
        let _ = tcp.set_nodelay(true);
    });
    axum::serve(listener, router(limits)).await
}

fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

fn error_response(status: u16, message: &str) -> Response {
    let code = StatusCode::from_u16(status).unwrap_or(StatusCode::BAD_REQUEST);
    json_response(code, &json!({ "error": message }))
}

fn json_response(code: StatusCode, v: &serde_json::Value) -> Response {
    (
        code,
        [(header::CONTENT_TYPE, "application/json")],
        v.to_string(),
    )
        .into_response()
}

async fn not_found(method: Method, uri: Uri) -> Response {
    error_response(404, &format!("no such endpoint: {method} {}", uri.path()))
}

async fn method_not_allowed(method: Method, uri: Uri) -> Response {
    error_response(
        405,
        &format!(
            "{method} is not allowed on {} (see README: dmp serve)",
            uri.path()
        ),
    )
}

async fn limits_handler(State(app): State<Arc<App>>) -> Response {
    json_response(StatusCode::OK, &json!(app.limits))
}

/// Runs one API function, at most `max_concurrent` at once.
async fn compute(
    app: Arc<App>,
    body: Result<Bytes, BytesRejection>,
    f: fn(&[u8], &Limits) -> Result<api::Reply, api::ApiError>,
) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => {
            let status = e.status().as_u16();
            let msg = if status == 413 {
                format!(
                    "request: body larger than this server takes ({} bytes)",
                    app.limits.max_body_bytes
                )
            } else {
                format!("request: cannot read the body: {e}")
            };
            return error_response(if status == 413 { 413 } else { 400 }, &msg);
        }
    };
    let Ok(_permit) = app.permits.acquire().await else {
        return error_response(503, "server shutting down");
    };
    // computed in place (no hand-off to another thread and back: a few ms on a busy
    // machine); on the multi-threaded runtime the worker's other tasks move elsewhere
    let multi_thread = tokio::runtime::Handle::current().runtime_flavor()
        == tokio::runtime::RuntimeFlavor::MultiThread;
    let run = || f(&body, &app.limits);
    let result = if multi_thread {
        tokio::task::block_in_place(run)
    } else {
        run()
    };
    match result {
        Ok(api::Reply::Json(v)) => json_response(StatusCode::OK, &v),
        Ok(api::Reply::Csv(text)) => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"rollout.csv\"",
                ),
            ],
            text,
        )
            .into_response(),
        Err(e) => error_response(e.status, &e.message),
    }
}

async fn learn_handler(
    State(app): State<Arc<App>>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    compute(app, body, |b, l| api::learn(b, l).map(api::Reply::Json)).await
}

async fn rollout_handler(
    State(app): State<Arc<App>>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    compute(app, body, |b, l| api::rollout(b, l).map(api::Reply::Json)).await
}

async fn rollout_csv_handler(
    State(app): State<Arc<App>>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    compute(app, body, |b, l| {
        api::rollout_csv(b, l).map(api::Reply::Csv)
    })
    .await
}

async fn animate_handler(
    State(app): State<Arc<App>>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    compute(app, body, |b, l| api::animate(b, l).map(api::Reply::Json)).await
}
