//! `trackplan serve`: a local web page to plan interactively, and the small JSON API behind it.
//!
//! The server (axum's routes on hyper, on a small tokio runtime) binds to 127.0.0.1 by default and
//! serves one page whose assets are embedded in the binary (no CDN, works offline). Its connections
//! have deadlines and a cap below the descriptor limit (`net`); it answers only requests naming it
//! (`guard`: loopback names, or those of `--allow-host`); one plan runs at a time (`plans`). Every
//! request is validated as the CLI validates the same value (the same messages, as `{"error": ...}`
//! with a 4xx status); no endpoint reads a path, and the server writes no file: downloads are
//! answers to GET requests.
//!
//! - `GET /api/scenario`: the scenario as TOML and a summary; `POST /api/scenario`: a new one, as
//!   TOML (`application/toml`) or `{"preset", "bs", "seed"}` / `{"toml"}` (`application/json`);
//! - `GET /api/coverage?value=sinr|loss`: every AU (centre, SINR, loss, MCS, serving station) and the
//!   colours of the PNG maps;
//! - `POST /api/plan`: O, D, delta and budget; the planned and shortest paths with their figures. It
//!   runs on a blocking thread; a newer plan request (or `POST /api/plan/cancel`) stops it;
//! - `POST /api/stations`: add, move or remove a station (the loss map is recomputed);
//! - `GET /api/au?x_m=..&y_m=..`: the link budget of the AU under a point;
//! - `GET /api/download/scenario.toml`, `plan.json` (the bytes of `trackplan plan --out`),
//!   `mission.plan|waypoints|kml|geojson` (with a `[geo]` origin).

mod api;
mod guard;
mod net;
mod plans;
mod state;

use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::Args;

use super::input::ScenarioInput;
use trackplan::scenario::{Preset, RawScenario, DEFAULT_SEED, DEFAULT_STATION_COUNT};

pub use state::{AppState, Loaded};

/// Largest request body (a scenario file), bytes.
pub const MAX_BODY_BYTES: usize = 2 * 1024 * 1024;

#[derive(Args, Debug)]
pub struct ServeArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Port to listen on (0: any free port). The URL is printed on start.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to bind. The default serves this machine only; any other address lets the network
    /// load scenarios and run plans, and needs --allow-host.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub host: IpAddr,
    /// The names (or addresses) clients use to reach the server, as their Host header gives them;
    /// requests naming anything else are refused. Required with a --host other than loopback; on
    /// loopback, added to 127.0.0.1, localhost and [::1]. Repeat the flag or separate names with
    /// commas.
    #[arg(long, value_name = "NAME", value_delimiter = ',')]
    pub allow_host: Vec<String>,
    /// Open the page in a browser (with xdg-open, if installed).
    #[arg(long)]
    pub open: bool,
    /// Base map tile URL template for scenarios with a [geo] origin, with {z}, {x}, {y} (for example
    /// OpenStreetMap's). Off by default: the page fetches no tile unless given one.
    #[arg(long, value_name = "URL")]
    pub tiles: Option<String>,
}

/// Runs the server until the process is stopped.
pub fn serve(a: &ServeArgs) -> Result<()> {
    if let Some(t) = &a.tiles {
        check_tile_template(t).map_err(super::files::bad)?;
    }
    check_hosts(a.host, &a.allow_host).map_err(super::files::bad)?;
    // Without a scenario or a preset, the `paper` preset (as `trackplan scenario` does).
    let (raw, what) = match (&a.input.scenario, a.input.preset) {
        (None, None) => (
            RawScenario::preset(Preset::Paper, DEFAULT_STATION_COUNT, DEFAULT_SEED),
            "preset paper".to_string(),
        ),
        (Some(p), _) => (a.input.raw()?, p.display().to_string()),
        (None, Some(p)) => (a.input.raw()?, format!("preset {}", p.name())),
    };
    let loaded = Loaded::new(raw, Some(&what), 1).map_err(|e| super::files::bad(e.0))?;
    let summary = format!(
        "scenario {}, {}, {} AUs",
        loaded.scenario.name(),
        trackplan::maps::count(loaded.scenario.stations().len(), "station"),
        loaded.prepared.grid().len()
    );
    let state = Arc::new(AppState::new(loaded, a.tiles.clone()));
    let descriptors = net::raise_descriptor_limit();
    let limits = net::Limits::for_descriptors(descriptors);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(8)
        .enable_io()
        .enable_time()
        .build()
        .context("cannot start the server's runtime")?;
    runtime.block_on(async move {
        let addr = SocketAddr::new(a.host, a.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .with_context(|| format!("cannot listen on {addr}"))?;
        let local = listener.local_addr()?;
        // The page's address: this one on loopback, else the first name the server answers to.
        let url = match (local.ip(), a.allow_host.first()) {
            (ip, Some(name)) if !ip.is_loopback() => {
                let name = match name.parse::<std::net::Ipv6Addr>() {
                    Ok(v6) => format!("[{v6}]"),
                    Err(_) => name.clone(),
                };
                format!("http://{name}:{}/", local.port())
            }
            (IpAddr::V6(ip), _) => format!("http://[{ip}]:{}/", local.port()),
            (IpAddr::V4(ip), _) => format!("http://{ip}:{}/", local.port()),
        };
        let loopback: &[&str] = if local.ip().is_loopback() {
            &guard::LOOPBACK_NAMES
        } else {
            &[]
        };
        let names = loopback
            .iter()
            .copied()
            .chain(a.allow_host.iter().map(String::as_str));
        let guard = Arc::new(guard::HostGuard::new(names, local.port()));
        let mut out = std::io::stdout();
        writeln!(out, "trackplan serve: {url} ({summary}); Ctrl-C stops")?;
        out.flush()?;
        if !a.host.is_loopback() {
            eprintln!(
                "trackplan serve: listening on {}: anyone who reaches it as {} can load scenarios and run plans",
                a.host,
                guard.allowed().join(", ")
            );
        }
        if a.open {
            open_browser(&url);
        }
        let app = api::router(state, guard);
        net::serve(listener, app, limits).await;
        Ok(())
    })
}

/// A server on an address other than loopback needs the names it answers to (else any page could
/// reach it through a DNS name of its own that points here); each must be a host name or address.
fn check_hosts(host: IpAddr, allow_host: &[String]) -> Result<(), String> {
    for name in allow_host {
        guard::check_name(name)?;
    }
    if !host.is_loopback() && allow_host.is_empty() {
        return Err(format!(
            "--host {host}: give the names clients will use to reach the server with --allow-host NAME,... (for example --allow-host {}), so that requests naming other hosts are refused",
            if host.is_unspecified() { "plans.lan".to_string() } else { host.to_string() }
        ));
    }
    Ok(())
}

/// A tile URL template must be http(s) and name `{z}`, `{x}` and `{y}`.
fn check_tile_template(t: &str) -> Result<(), String> {
    if !(t.starts_with("https://") || t.starts_with("http://")) {
        return Err(format!("--tiles {t}: give an http:// or https:// URL"));
    }
    for part in ["{z}", "{x}", "{y}"] {
        if !t.contains(part) {
            return Err(format!("--tiles {t}: the template needs {part}"));
        }
    }
    Ok(())
}

/// Opens `url` with xdg-open when it is on the PATH; otherwise says to open it by hand.
fn open_browser(url: &str) {
    let found = std::env::var_os("PATH")
        .map(|paths| std::env::split_paths(&paths).any(|d| d.join("xdg-open").is_file()))
        .unwrap_or(false);
    let opened = found
        && std::process::Command::new("xdg-open")
            .arg(url)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .is_ok();
    if !opened {
        eprintln!("trackplan serve: no xdg-open here; open {url} in a browser");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_templates_need_a_scheme_and_the_three_placeholders() {
        assert!(check_tile_template("https://tile.example.org/{z}/{x}/{y}.png").is_ok());
        assert!(check_tile_template("file:///etc/{z}/{x}/{y}").is_err());
        let err = check_tile_template("https://t.example.org/{z}/{x}.png").unwrap_err();
        assert!(err.ends_with("needs {y}"), "{err}");
    }

    #[test]
    fn an_address_other_than_loopback_needs_allowed_names() {
        let any = IpAddr::V4(Ipv4Addr::UNSPECIFIED);
        let err = check_hosts(any, &[]).unwrap_err();
        assert!(err.starts_with("--host 0.0.0.0: give the names"), "{err}");
        assert!(check_hosts(any, &["plans.lan".into()]).is_ok());
        assert!(check_hosts(IpAddr::V4(Ipv4Addr::LOCALHOST), &[]).is_ok());
        let err = check_hosts(any, &["http://plans.lan".into()]).unwrap_err();
        assert!(
            err.starts_with("--allow-host \"http://plans.lan\""),
            "{err}"
        );
    }
}
