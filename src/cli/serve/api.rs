//! The routes: the page's embedded assets and the JSON API (see the parent module for the list).

use std::path::Path as FsPath;
use std::sync::Arc;
use std::time::Instant;

use axum::body::{Body, Bytes};
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::{DefaultBodyLimit, Path, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::{Deserialize, Serialize};

use trackplan::coverage::CoverageSummary;
use trackplan::formats::{plan_file_json, PlanFileOptions};
use trackplan::geo::MissionFormat;
use trackplan::maps::{coverage_map, MapValue};
use trackplan::plan::PathReport;
use trackplan::render::{self, Rgb};
use trackplan::scenario::{to_toml, Preset, RawScenario, DEFAULT_SEED, DEFAULT_STATION_COUNT};

use super::guard::HostGuard;
use super::plans::CancelOnDrop;
use super::state::{au_readout, AppState, Loaded, PlannedScenario, Refused, StationEdit};
use super::MAX_BODY_BYTES;
use crate::cli::input::BudgetArgs;
use trackplan::budgets::default_plan_budget;

/// Longest time budget of one plan, ms (a superseded plan stops at once; this bounds the one that
/// runs).
pub const MAX_PLAN_BUDGET_MS: u64 = 600_000;

const INDEX_HTML: &str = include_str!("web/index.html");
const APP_JS: &str = include_str!("web/app.js");
const STYLE_CSS: &str = include_str!("web/style.css");

/// The server's routes, behind `guard` (the `Host` and `Origin` check).
pub fn router(state: Arc<AppState>, guard: Arc<HostGuard>) -> Router {
    let api: Router = Router::new()
        .route("/", get(|| asset("text/html; charset=utf-8", INDEX_HTML)))
        .route(
            "/app.js",
            get(|| asset("text/javascript; charset=utf-8", APP_JS)),
        )
        .route(
            "/style.css",
            get(|| asset("text/css; charset=utf-8", STYLE_CSS)),
        )
        .route("/api/scenario", get(get_scenario).post(post_scenario))
        .route("/api/coverage", get(get_coverage))
        .route("/api/plan", post(post_plan))
        .route("/api/plan/cancel", post(cancel_plan))
        .route("/api/stations", post(post_stations))
        .route("/api/au", get(get_au))
        .route("/api/download/{file}", get(download))
        .fallback(|| async { ApiError::new(StatusCode::NOT_FOUND, "no such page or endpoint") })
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .with_state(state);
    api.layer(middleware::from_fn(move |req: Request, next: Next| {
        let guard = guard.clone();
        async move {
            match guard.check(req.uri(), req.headers()) {
                Ok(()) => next.run(req).await,
                Err((status, message)) => ApiError::new(status, message).into_response(),
            }
        }
    }))
}

async fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// An error answer: `{"error": message}` with a 4xx (or 5xx) status.
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    message: String,
    superseded: bool,
}

impl ApiError {
    fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
            superseded: false,
        }
    }

    fn bad(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, message)
    }
}

impl From<Refused> for ApiError {
    fn from(r: Refused) -> ApiError {
        ApiError::bad(r.0)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        #[derive(Serialize)]
        struct Body {
            error: String,
            #[serde(skip_serializing_if = "std::ops::Not::not")]
            superseded: bool,
        }
        let mut response = (
            self.status,
            Json(Body {
                error: self.message,
                superseded: self.superseded,
            }),
        )
            .into_response();
        response
            .headers_mut()
            .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
        response
    }
}

type ApiResult<T> = Result<T, ApiError>;

/// The body of a request, refused when over [`MAX_BODY_BYTES`] (413) or unreadable.
fn body_bytes(body: Result<Bytes, BytesRejection>) -> ApiResult<Bytes> {
    body.map_err(|e| {
        let status = e.status();
        if status == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::new(
                status,
                format!("request body: over the limit of {MAX_BODY_BYTES} bytes"),
            )
        } else {
            ApiError::new(status, format!("request body: {}", e.body_text()))
        }
    })
}

/// The media type of a request, without parameters, lower case.
fn media_type(headers: &HeaderMap) -> String {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// A JSON body. Only `application/json` is read, so that a page elsewhere cannot post a form here
/// without the browser asking first (which this server never allows).
fn json_body<T: for<'de> Deserialize<'de>>(
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<T> {
    let body = body_bytes(body)?;
    if media_type(headers) != "application/json" {
        return Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "request body: send it as application/json",
        ));
    }
    serde_json::from_slice(&body).map_err(|e| ApiError::bad(format!("request body: {e}")))
}

async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> ApiResult<T> {
    tokio::task::spawn_blocking(f).await.map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the work failed: {e}"),
        )
    })
}

// ---------------------------------------------------------------------------------------------
// Scenario

#[derive(Serialize)]
struct ScenarioView {
    version: u64,
    toml: String,
    summary: Summary,
}

#[derive(Serialize)]
struct Summary {
    name: String,
    seed: u64,
    area: AreaView,
    aus: usize,
    /// The altitude layers of the map, lowest first (one for a flight at one altitude); the
    /// coverage of layer `k` is `GET /api/coverage?layer=k`.
    layers: Vec<LayerView>,
    uav: UavView,
    flight: FlightView,
    /// The no-fly zones, with their altitude band.
    zones: Vec<ZoneView>,
    /// Every preset (`city` included), and the one loaded if the scenario is a preset's.
    presets: Vec<PresetView>,
    preset: Option<&'static str>,
    /// Whether the radio is cellular (the read-out is then `trackplan probe`'s link budget).
    cellular: bool,
    stations: Vec<StationView>,
    mission: MissionView,
    coverage: CoverageSummary,
    geo: Option<GeoView>,
    limits: Limits,
    /// The tile URL template given with `--tiles`, if any.
    tiles: Option<String>,
}

#[derive(Serialize)]
struct AreaView {
    width_m: f64,
    height_m: f64,
    au_radius_m: f64,
}

#[derive(Serialize)]
struct LayerView {
    altitude_m: f64,
    /// Share of the layer's AUs with a link.
    linked_share: f64,
}

/// The flight model: several layers and speeds make it 3-D.
#[derive(Serialize)]
struct FlightView {
    is_3d: bool,
    speeds_m_per_s: Vec<f64>,
    climb_rate_m_per_s: f64,
    descent_rate_m_per_s: f64,
    battery_wh: Option<f64>,
}

#[derive(Serialize)]
struct ZoneView {
    name: String,
    floor_m: f64,
    /// `None`: no ceiling (every altitude above the floor).
    ceiling_m: Option<f64>,
    polygon_m: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct PresetView {
    name: &'static str,
    about: &'static str,
    /// Whether `bs` and `seed` apply (a random layout).
    random_layout: bool,
}

#[derive(Serialize)]
struct UavView {
    altitude_m: f64,
    speed_m_per_s: f64,
    message_period_s: f64,
    tx_power_dbm: f64,
}

#[derive(Serialize)]
struct StationView {
    index: usize,
    x_m: f64,
    y_m: f64,
    height_m: f64,
    label: Option<String>,
}

#[derive(Serialize)]
struct MissionView {
    origin_m: [f64; 2],
    destination_m: [f64; 2],
    delta: f64,
    /// Centres of the AUs that O and D snap to.
    o_au_m: [f64; 2],
    d_au_m: [f64; 2],
}

/// The area's frame on the globe, for a base map: the origin and metres per degree there.
#[derive(Serialize)]
struct GeoView {
    origin_lat_deg: f64,
    origin_lon_deg: f64,
    /// Metres north per degree of latitude at the origin.
    m_per_deg_lat: f64,
    /// Metres east per degree of longitude at the origin.
    m_per_deg_lon: f64,
}

#[derive(Serialize)]
struct Limits {
    max_body_bytes: usize,
    max_aus: usize,
    default_budget_ms: Option<u64>,
    max_budget_ms: u64,
}

fn summary(l: &Loaded, tiles: Option<&String>) -> Summary {
    let sc = &l.scenario;
    let grid = l.prepared.grid();
    let centre = |p| {
        let c = grid.centre(
            grid.au_containing(p)
                .unwrap_or(trackplan::hex::AuId::new(0)),
        );
        [c.x_m, c.y_m]
    };
    let m = sc.mission();
    Summary {
        name: sc.name().to_string(),
        seed: sc.seed(),
        area: AreaView {
            width_m: sc.area().width_m,
            height_m: sc.area().height_m,
            au_radius_m: sc.area().au_radius_m,
        },
        aus: grid.len(),
        layers: l
            .prepared
            .layers()
            .map(|(altitude_m, map)| LayerView {
                altitude_m,
                linked_share: map.summary().linked_share,
            })
            .collect(),
        flight: {
            let f = sc.flight();
            FlightView {
                is_3d: f.is_3d(),
                speeds_m_per_s: f.speeds_m_per_s.clone(),
                climb_rate_m_per_s: f.climb_rate_m_per_s,
                descent_rate_m_per_s: f.descent_rate_m_per_s,
                battery_wh: f.battery_wh,
            }
        },
        zones: sc
            .flight()
            .zones
            .iter()
            .map(|z| ZoneView {
                name: z.name().to_string(),
                floor_m: z.floor_m(),
                ceiling_m: z.ceiling_m().is_finite().then(|| z.ceiling_m()),
                polygon_m: z.polygon().iter().map(|p| [p.x_m, p.y_m]).collect(),
            })
            .collect(),
        presets: Preset::ALL
            .iter()
            .map(|p| PresetView {
                name: p.name(),
                about: p.about(),
                random_layout: p.has_random_layout(),
            })
            .collect(),
        preset: Preset::ALL
            .iter()
            .map(|p| p.name())
            .find(|n| *n == sc.name()),
        cellular: sc.is_cellular(),
        uav: UavView {
            altitude_m: sc.uav().altitude_m,
            speed_m_per_s: sc.uav().speed_m_per_s,
            message_period_s: sc.uav().message_period_s,
            tx_power_dbm: sc.uav().tx_power.0,
        },
        stations: sc
            .stations()
            .iter()
            .enumerate()
            .map(|(index, s)| StationView {
                index,
                x_m: s.x_m,
                y_m: s.y_m,
                height_m: s.height_m,
                label: s.label.clone(),
            })
            .collect(),
        mission: MissionView {
            origin_m: [m.origin_m.x_m, m.origin_m.y_m],
            destination_m: [m.destination_m.x_m, m.destination_m.y_m],
            delta: m.delta,
            o_au_m: centre(m.origin_m),
            d_au_m: centre(m.destination_m),
        },
        coverage: l.prepared.coverage().summary(),
        geo: sc.plane().map(|plane| {
            // A degree's length from the plane itself, over a small step (the area is small next to
            // the Earth).
            let (lat0, lon0) = (plane.origin_lat_deg(), plane.origin_lon_deg());
            let step = 1e-3;
            let north = plane.to_local(lat0 + step, lon0);
            let east = plane.to_local(lat0, lon0 + step);
            GeoView {
                origin_lat_deg: lat0,
                origin_lon_deg: lon0,
                m_per_deg_lat: north.1 / step,
                m_per_deg_lon: east.0 / step,
            }
        }),
        limits: Limits {
            max_body_bytes: MAX_BODY_BYTES,
            max_aus: super::state::MAX_SERVE_AUS,
            default_budget_ms: default_plan_budget().time_ms,
            max_budget_ms: MAX_PLAN_BUDGET_MS,
        },
        tiles: tiles.cloned(),
    }
}

fn scenario_view(l: &Loaded, tiles: Option<&String>) -> ScenarioView {
    ScenarioView {
        version: l.version,
        toml: to_toml(&l.scenario),
        summary: summary(l, tiles),
    }
}

async fn get_scenario(State(app): State<Arc<AppState>>) -> Json<ScenarioView> {
    Json(scenario_view(&app.current(), app.tiles.as_ref()))
}

/// `POST /api/scenario` as JSON: a preset (with the CLI's defaults) or a TOML text.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioRequest {
    preset: Option<String>,
    bs: Option<usize>,
    seed: Option<u64>,
    toml: Option<String>,
}

async fn post_scenario(
    State(app): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Json<ScenarioView>> {
    let (raw, what) =
        if media_type(&headers) == "application/toml" {
            let body = body_bytes(body)?;
            let text = std::str::from_utf8(&body)
                .map_err(|e| ApiError::bad(format!("scenario: not UTF-8 text: {e}")))?;
            (toml_scenario(text)?, "scenario".to_string())
        } else {
            let req: ScenarioRequest = json_body(&headers, body)?;
            match (req.preset, req.toml) {
                (Some(_), Some(_)) => return Err(ApiError::bad("give preset or toml, not both")),
                (None, Some(text)) => {
                    if req.bs.is_some() || req.seed.is_some() {
                        return Err(ApiError::bad("bs and seed go with a preset"));
                    }
                    (toml_scenario(&text)?, "scenario".to_string())
                }
                (Some(name), None) => {
                    let preset: Preset = name.parse().map_err(|e| ApiError::bad(format!("{e}")))?;
                    let raw = RawScenario::preset(
                        preset,
                        req.bs.unwrap_or(DEFAULT_STATION_COUNT),
                        req.seed.unwrap_or(DEFAULT_SEED),
                    );
                    (raw, format!("preset {}", preset.name()))
                }
                (None, None) => return Err(ApiError::bad(
                    "give a preset ({\"preset\": \"paper\"}) or a scenario ({\"toml\": \"...\"})",
                )),
            }
        };
    let app2 = app.clone();
    let loaded = blocking(move || app2.load(raw, Some(&what))).await??;
    // A plan running on the old scenario is now moot.
    app.plans.supersede();
    Ok(Json(scenario_view(&loaded, app.tiles.as_ref())))
}

fn toml_scenario(text: &str) -> ApiResult<RawScenario> {
    RawScenario::from_toml(text).map_err(|e| ApiError::bad(format!("scenario: {e}")))
}

// ---------------------------------------------------------------------------------------------
// Coverage

/// The loss map, one array per column (AU id order), and the colours of the PNG maps.
#[derive(Serialize)]
struct CoverageView {
    version: u64,
    /// The layer's index and altitude, m.
    layer: usize,
    altitude_m: f64,
    au_radius_m: f64,
    x_m: Vec<f64>,
    y_m: Vec<f64>,
    sinr_db: Vec<f64>,
    p_loss: Vec<f64>,
    /// MCS index; `null`: no link.
    mcs: Vec<Option<usize>>,
    serving_bs: Vec<usize>,
    /// Colour bar ranges, as the PNG maps have them.
    sinr_range: Option<(f64, f64)>,
    loss_range: Option<(f64, f64)>,
    colours: Colours,
}

#[derive(Serialize)]
struct Colours {
    /// Viridis, 256 entries, `#rrggbb`.
    palette: Vec<String>,
    no_link: String,
    planned: String,
    shortest: String,
    shortest_dash: String,
    station: String,
    origin: String,
    destination: String,
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CoverageQuery {
    /// Index of the altitude layer (0, the lowest, by default).
    layer: Option<usize>,
}

async fn get_coverage(
    State(app): State<Arc<AppState>>,
    query: Result<Query<CoverageQuery>, QueryRejection>,
) -> ApiResult<Json<CoverageView>> {
    let Query(q) = query.map_err(|e| ApiError::bad(format!("query: {}", e.body_text())))?;
    let l = app.current();
    let k = q.layer.unwrap_or(0);
    let n = l.prepared.layers().count();
    if k >= n {
        return Err(ApiError::bad(format!(
            "layer: no layer {k}; the scenario has {} (0 to {})",
            trackplan::maps::count(n, "layer"),
            n - 1
        )));
    }
    blocking(move || {
        let (altitude_m, map) = l.prepared.layers().nth(k).expect("checked above");
        let cells = map.cells();
        // The PNG map's colour scale, over this layer's values.
        let range = |v| {
            let mut m = coverage_map(&l.prepared, v, None);
            for (hc, c) in m.cells.iter_mut().zip(cells) {
                hc.value = match v {
                    MapValue::Sinr => c.mcs.map(|_| c.sinr_db),
                    MapValue::Loss => Some(c.p_loss),
                };
            }
            render::colour_bar_range(&m)
        };
        CoverageView {
            version: l.version,
            layer: k,
            altitude_m,
            au_radius_m: l.prepared.grid().au_radius_m(),
            x_m: cells.iter().map(|c| c.x_m).collect(),
            y_m: cells.iter().map(|c| c.y_m).collect(),
            sinr_db: cells.iter().map(|c| c.sinr_db).collect(),
            p_loss: cells.iter().map(|c| c.p_loss).collect(),
            mcs: cells.iter().map(|c| c.mcs).collect(),
            serving_bs: cells.iter().map(|c| c.serving_bs).collect(),
            sinr_range: range(MapValue::Sinr),
            loss_range: range(MapValue::Loss),
            colours: Colours {
                palette: (0..256)
                    .map(|i| hex(render::viridis(f64::from(i) / 255.0)))
                    .collect(),
                no_link: hex(render::NO_LINK_RGB),
                planned: hex(render::PLANNED_RGB),
                shortest: hex(render::SHORTEST_RGB),
                shortest_dash: hex(render::SHORTEST_DASH_RGB),
                station: hex(render::STATION_RGB),
                origin: hex(render::ORIGIN_RGB),
                destination: hex(render::DESTINATION_RGB),
            },
        }
    })
    .await
    .map(Json)
}

// ---------------------------------------------------------------------------------------------
// Plan

/// `POST /api/plan`: each field optional (the scenario's O, D and delta; the budget of `trackplan
/// plan`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanRequest {
    origin_m: Option<[f64; 2]>,
    destination_m: Option<[f64; 2]>,
    delta: Option<f64>,
    budget_ms: Option<u64>,
    budget_labels: Option<u64>,
}

#[derive(Serialize)]
struct PlanView {
    /// Number of this plan request.
    seq: u64,
    /// The loss map it was planned on.
    version: u64,
    status: &'static str,
    /// Whether the answer is proven (optimal or infeasible).
    proven: bool,
    reason: Option<String>,
    delta: f64,
    planned: Option<PathReport>,
    shortest: Option<PathReport>,
    lower_bound_hops: Option<usize>,
    /// Proven lower bound on the time of any path meeting every constraint, s.
    lower_bound_s: Option<f64>,
    /// Whether the plan is a flight (3-D, several speeds, a battery or a gap limit): its paths
    /// carry energy, battery and gap figures and their points altitude, speed and time.
    is_flight: bool,
    stats: StatsView,
    /// O and D as asked, and the centres of their AUs.
    origin_m: [f64; 2],
    destination_m: [f64; 2],
    /// Time in the server from the request read to the answer built, ms.
    server_ms: f64,
}

#[derive(Serialize)]
struct StatsView {
    solve_ms: f64,
    labels: u64,
    iterations: u64,
}

async fn post_plan(
    State(app): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Json<PlanView>> {
    let start = Instant::now();
    let req: PlanRequest = json_body(&headers, body)?;
    let budget = BudgetArgs {
        budget_ms: req.budget_ms,
        budget_labels: req.budget_labels,
    }
    .budget_or(default_plan_budget());
    match budget.time_ms {
        Some(ms) if ms <= MAX_PLAN_BUDGET_MS => {}
        _ => {
            return Err(ApiError::bad(format!(
                "budget_ms: give 1 to {MAX_PLAN_BUDGET_MS} ms; the server needs a time limit"
            )))
        }
    }
    let loaded = app.set_mission(req.origin_m, req.destination_m, req.delta)?;
    // One plan at a time: this request stops the running one, waits for it to end, and runs unless
    // a newer request came in meanwhile (see `plans`).
    let seq = app.plans.supersede();
    let superseded = || ApiError {
        status: StatusCode::CONFLICT,
        message:
            "superseded: a newer plan request (or a cancel) came in; this result was discarded"
                .into(),
        superseded: true,
    };
    let Some(turn) = app.plans.turn(seq).await else {
        return Err(superseded());
    };
    // The plan stops when superseded, and when this request is dropped (its client went away).
    let flag = turn.cancel_flag();
    let budget = budget.with_cancel(flag.clone());
    let gone = CancelOnDrop::new(flag.clone());
    let l2 = loaded.clone();
    let outcome = blocking(move || {
        let _turn = turn;
        let request = l2.request().map_err(|Refused(m)| m);
        // Superseded while the request was built: not started.
        if flag.is_cancelled() {
            return None;
        }
        Some(request.and_then(|r| {
            l2.prepared
                .plan(&r.with_budget(budget))
                .map_err(|e| e.to_string())
        }))
    })
    .await?;
    gone.disarm();
    let plan = match outcome {
        None => return Err(superseded()),
        Some(result) => result.map_err(ApiError::bad)?,
    };
    if !app.plans.is_current(seq) {
        return Err(superseded());
    }
    let mission = loaded.scenario.mission();
    let view = PlanView {
        seq,
        version: loaded.version,
        status: plan.status().as_str(),
        proven: plan.status().is_proven(),
        reason: plan.reason().map(|r| r.to_string()),
        delta: plan.delta(),
        planned: plan.planned().cloned(),
        shortest: plan.shortest().cloned(),
        lower_bound_hops: plan.lower_bound_hops(),
        lower_bound_s: plan.lower_bound_s(),
        is_flight: plan.is_flight(),
        stats: StatsView {
            solve_ms: plan.stats().solve_ms,
            labels: plan.stats().labels,
            iterations: plan.stats().iterations,
        },
        origin_m: [mission.origin_m.x_m, mission.origin_m.y_m],
        destination_m: [mission.destination_m.x_m, mission.destination_m.y_m],
        server_ms: 0.0,
    };
    app.record_plan(
        loaded.version,
        PlannedScenario {
            plan,
            scenario: loaded.scenario.clone(),
        },
    )
    .map_err(|Refused(m)| ApiError::new(StatusCode::CONFLICT, m))?;
    Ok(Json(PlanView {
        server_ms: start.elapsed().as_secs_f64() * 1e3,
        ..view
    }))
}

#[derive(Serialize)]
struct Cancelled {
    /// The plan requests up to this number are discarded.
    cancelled_up_to: u64,
}

/// `POST /api/plan/cancel`: the running plan stops and its result is discarded (the answer to its
/// request says it was superseded).
async fn cancel_plan(State(app): State<Arc<AppState>>) -> Json<Cancelled> {
    let seq = app.plans.supersede();
    Json(Cancelled {
        cancelled_up_to: seq - 1,
    })
}

// ---------------------------------------------------------------------------------------------
// Stations and the AU read-out

async fn post_stations(
    State(app): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> ApiResult<Json<ScenarioView>> {
    let edit: StationEdit = json_body(&headers, body)?;
    let app2 = app.clone();
    let loaded = blocking(move || app2.edit_stations(&edit)).await??;
    app.plans.supersede();
    Ok(Json(scenario_view(&loaded, app.tiles.as_ref())))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AuQuery {
    x_m: f64,
    y_m: f64,
    /// Index of the altitude layer (0 by default).
    layer: Option<usize>,
}

async fn get_au(
    State(app): State<Arc<AppState>>,
    query: Result<Query<AuQuery>, QueryRejection>,
) -> ApiResult<Response> {
    let Query(q) = query.map_err(|e| ApiError::bad(format!("query: {}", e.body_text())))?;
    let l = app.current();
    let readout = au_readout(&l.prepared, q.x_m, q.y_m, q.layer.unwrap_or(0))?;
    Ok(Json(readout).into_response())
}

// ---------------------------------------------------------------------------------------------
// Downloads

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DownloadQuery {
    /// `plan.json`: record the solve time (1, the default, as `trackplan plan --out`) or not (0, as
    /// `--no-timing`).
    timing: Option<u8>,
    /// `mission.*`: the autopilot, as `trackplan plan --firmware` (`px4`, the default, or
    /// `ardupilot`).
    firmware: Option<String>,
    /// `mission.*`: the airframe, as `--vehicle` (`multirotor`, the default, `fixed-wing`, `vtol`).
    vehicle: Option<String>,
}

/// The mission options `trackplan plan --firmware F --vehicle V` builds.
fn mission_options(
    q: &DownloadQuery,
    scenario: &trackplan::scenario::Scenario,
) -> ApiResult<trackplan::geo::MissionOptions> {
    use trackplan::geo::{Firmware, MissionOptions, Vehicle};
    let firmware = match q.firmware.as_deref() {
        None | Some("px4") => Firmware::Px4,
        Some("ardupilot") => Firmware::ArduPilot,
        Some(v) => {
            return Err(ApiError::bad(format!(
                "firmware: give px4 or ardupilot, got {v:?}"
            )))
        }
    };
    let vehicle = match q.vehicle.as_deref() {
        None | Some("multirotor") => Vehicle::Multirotor,
        Some("fixed-wing") => Vehicle::FixedWing,
        Some("vtol") => Vehicle::Vtol,
        Some(v) => {
            return Err(ApiError::bad(format!(
                "vehicle: give multirotor, fixed-wing or vtol, got {v:?}"
            )))
        }
    };
    Ok(MissionOptions {
        firmware,
        vehicle,
        ..trackplan::missions::mission_options(scenario)
    })
}

/// A file name safe in a header: letters, digits, `.`, `-`, `_`.
fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.trim_matches('.').is_empty() {
        "scenario".into()
    } else {
        s
    }
}

fn attachment(content_type: &'static str, file_name: String, body: impl Into<Body>) -> Response {
    let disposition = format!("attachment; filename=\"{file_name}\"");
    let mut r = (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body.into(),
    )
        .into_response();
    if let Ok(v) = HeaderValue::from_str(&disposition) {
        r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
    }
    r
}

async fn download(
    State(app): State<Arc<AppState>>,
    Path(file): Path<String>,
    query: Result<Query<DownloadQuery>, QueryRejection>,
) -> ApiResult<Response> {
    let Query(q) = query.map_err(|e| ApiError::bad(format!("query: {}", e.body_text())))?;
    let l = app.current();
    let no_plan = || {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "no plan yet: plan first (POST /api/plan)",
        )
    };
    match file.as_str() {
        "scenario.toml" => Ok(attachment(
            "application/toml; charset=utf-8",
            format!("{}.toml", file_stem(l.scenario.name())),
            to_toml(&l.scenario),
        )),
        "plan.json" => {
            let timing = match q.timing {
                None | Some(1) => true,
                Some(0) => false,
                Some(v) => return Err(ApiError::bad(format!("timing: give 0 or 1, got {v}"))),
            };
            let p = l.last_plan.as_ref().ok_or_else(no_plan)?;
            let options = PlanFileOptions {
                timing,
                scenario: Some(p.scenario.name()),
                simulation: None,
                legs: None,
            };
            Ok(attachment(
                "application/json",
                format!("{}-plan.json", file_stem(p.scenario.name())),
                plan_file_json(&p.plan, &options),
            ))
        }
        _ if file.starts_with("mission.") => {
            let format = MissionFormat::from_path(FsPath::new(&file))
                .map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.to_string()))?;
            let p = l.last_plan.as_ref().ok_or_else(no_plan)?;
            let plane = p.scenario.plane().ok_or_else(|| {
                ApiError::bad("mission files need a geographic origin: a [geo] table in the scenario")
            })?;
            let planned = p
                .plan
                .planned()
                .filter(|r| !r.path.is_empty())
                .ok_or_else(|| ApiError::bad("there is no planned path to export"))?;
            let name = format!("trackplan {} delta {}", p.scenario.name(), p.plan.delta());
            // The same file as `plan --export` with `--firmware` and `--vehicle`.
            let text = trackplan::missions::mission_file(
                &l.prepared,
                planned,
                &plane,
                format,
                mission_options(&q, &p.scenario)?,
                name,
            )
            .map_err(|e| ApiError::bad(e.to_string()))?
            .text;
            let content_type = match format {
                MissionFormat::Kml => "application/vnd.google-earth.kml+xml",
                MissionFormat::GeoJson => "application/geo+json",
                MissionFormat::QgcPlan => "application/json",
                MissionFormat::Waypoints => "text/plain; charset=utf-8",
            };
            Ok(attachment(
                content_type,
                format!(
                    "{}-mission.{}",
                    file_stem(p.scenario.name()),
                    format.extension()
                ),
                text,
            ))
        }
        "profile.png" => {
            let p = l.last_plan.as_ref().ok_or_else(no_plan)?;
            let profile = trackplan::maps::profile(&l.prepared, &p.plan)
                .ok_or_else(|| ApiError::bad("there is no planned path to draw"))?;
            // The picture of `trackplan plan --profile FILE.png`.
            let png = render::render_profile(&profile, render::Format::Png, 900, 560)
                .map_err(|e| ApiError::bad(e.to_string()))?;
            Ok(attachment(
                "image/png",
                format!("{}-profile.png", file_stem(p.scenario.name())),
                png,
            ))
        }
        "coverage.geojson" => {
            let plane = l.scenario.plane().ok_or_else(|| {
                ApiError::bad("a loss map in GeoJSON needs a geographic origin: a [geo] table in the scenario")
            })?;
            // The file of `trackplan coverage --out FILE.geojson`.
            let text = trackplan::missions::coverage_layer(&l.prepared, &plane, false)
                .map_err(|e| ApiError::bad(e.to_string()))?;
            Ok(attachment(
                "application/geo+json",
                format!("{}-coverage.geojson", file_stem(l.scenario.name())),
                text,
            ))
        }
        "coverage.tif" => {
            // The file of `trackplan coverage --out FILE.tif`: every layer, pixels of a / 2,
            // EPSG:4326 with a geographic origin, else the area's metres.
            let layers: Vec<(f64, &trackplan::coverage::CoverageMap)> =
                l.prepared.layers().collect();
            let plane = l.scenario.plane();
            let pixel_m = l.scenario.area().au_radius_m / 2.0;
            let tif = trackplan::formats::coverage_geotiff(
                &layers,
                l.prepared.grid(),
                plane.as_ref(),
                pixel_m,
            )
            .map_err(|e| ApiError::bad(e.to_string()))?;
            Ok(attachment(
                "image/tiff",
                format!("{}-coverage.tif", file_stem(l.scenario.name())),
                tif,
            ))
        }
        _ => Err(ApiError::new(
            StatusCode::NOT_FOUND,
            format!("no download {file:?}: use scenario.toml, plan.json, profile.png, coverage.geojson, coverage.tif or mission.plan|waypoints|kml|geojson"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn download_names_keep_only_safe_characters() {
        assert_eq!(file_stem("paper"), "paper");
        assert_eq!(file_stem("a b\"/../c"), "a_b__.._c");
        assert_eq!(file_stem(".."), "scenario");
    }
}
