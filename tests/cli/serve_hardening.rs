//! `trackplan serve` under abuse, through the real binary on loopback: running out of descriptors,
//! slow clients, requests naming another host, and a flood of plan requests. After each, the server
//! must still be running and answering, and its resident memory must stay within the bound the
//! server's docs state (`src/cli/serve/net.rs`).
//!
//! Every loop here is bounded and every wait has a limit that only turns a hang into a failure.

use crate::common;

use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::TcpStream;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::BIN;
use serde_json::{json, Value};

/// Peak resident memory of a server on a small scenario, KiB: the bound of `src/cli/serve/net.rs`
/// with next to no map (the runtime, 256 connections of 128 KiB, 8 requests of 2 MiB and their
/// answers).
const SMALL_RSS_BOUND_KIB: u64 = 128 * 1024;
/// The same on the 61,000-AU scenario of the plan flood: the map and its planning instance (twice),
/// and one plan at a time.
const LARGE_RSS_BOUND_KIB: u64 = 384 * 1024;

/// A running `trackplan serve --port 0`, killed on drop.
struct Server {
    child: Child,
    port: u16,
}

impl Server {
    /// Starts the server with `args`; `nofile`: the soft and hard limit on open files to start it
    /// under.
    fn start(args: &[&str], nofile: Option<u64>) -> Server {
        let mut cmd = Command::new(BIN);
        cmd.arg("serve")
            .args(["--port", "0"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        if let Some(n) = nofile {
            // SAFETY: setrlimit is async-signal-safe; the closure allocates nothing.
            unsafe {
                cmd.pre_exec(move || {
                    let lim = libc::rlimit {
                        rlim_cur: n as libc::rlim_t,
                        rlim_max: n as libc::rlim_t,
                    };
                    if libc::setrlimit(libc::RLIMIT_NOFILE, &lim) == 0 {
                        Ok(())
                    } else {
                        Err(std::io::Error::last_os_error())
                    }
                });
            }
        }
        let mut child = cmd.spawn().expect("start trackplan serve");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .expect("the server's first line");
        let port = line
            .split("http://127.0.0.1:")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no URL in {line:?}"));
        Server { child, port }
    }

    fn host(&self) -> String {
        format!("127.0.0.1:{}", self.port)
    }

    fn connect(&self) -> TcpStream {
        let s = TcpStream::connect(("127.0.0.1", self.port)).expect("connect to the server");
        s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
        s
    }

    /// Sends `head` (the request line and headers, without the blank line) and `body`; returns the
    /// status and the body of the answer.
    fn raw(&self, head: &str, body: &[u8]) -> (u16, Vec<u8>) {
        let mut s = self.connect();
        let text = format!(
            "{head}\r\nConnection: close\r\nContent-Length: {}\r\n\r\n",
            body.len()
        );
        s.write_all(text.as_bytes()).unwrap();
        s.write_all(body).unwrap();
        read_answer(&mut s).unwrap_or_else(|e| panic!("{head}: no answer: {e}"))
    }

    fn get(&self, path: &str) -> (u16, Vec<u8>) {
        self.raw(
            &format!("GET {path} HTTP/1.1\r\nHost: {}", self.host()),
            b"",
        )
    }

    /// Fails unless the process still runs and answers `GET /api/scenario`.
    fn assert_alive(&mut self, after: &str) {
        if let Some(status) = self.child.try_wait().unwrap() {
            panic!("after {after}, the server exited: {status}");
        }
        let (status, body) = self.get("/api/scenario");
        assert_eq!(
            status,
            200,
            "after {after}: {}",
            String::from_utf8_lossy(&body)
        );
    }

    /// The server's peak resident memory so far, KiB.
    fn peak_rss_kib(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .expect("VmHWM in /proc/PID/status")
    }

    fn assert_memory_bounded(&self, after: &str, bound_kib: u64) {
        let peak = self.peak_rss_kib();
        println!("after {after}: peak resident memory {} MiB", peak / 1024);
        assert!(
            peak <= bound_kib,
            "after {after}: peak resident memory {peak} KiB, over the bound of {bound_kib} KiB"
        );
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Reads one HTTP answer to the end of the connection: (status, body).
fn read_answer(s: &mut TcpStream) -> std::io::Result<(u16, Vec<u8>)> {
    let mut raw = Vec::new();
    s.read_to_end(&mut raw)?;
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .ok_or_else(|| std::io::Error::new(ErrorKind::UnexpectedEof, "no HTTP answer"))?;
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let status = head
        .get(9..12)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| std::io::Error::new(ErrorKind::InvalidData, head.clone()))?;
    let mut body = raw[split + 4..].to_vec();
    if head.contains("transfer-encoding: chunked") {
        body = dechunk(&body);
    }
    Ok((status, body))
}

fn dechunk(mut body: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(eol) = body.windows(2).position(|w| w == b"\r\n") {
        let size = std::str::from_utf8(&body[..eol])
            .ok()
            .and_then(|s| usize::from_str_radix(s.trim(), 16).ok())
            .unwrap_or(0);
        if size == 0 || body.len() < eol + 4 + size {
            break;
        }
        out.extend_from_slice(&body[eol + 2..eol + 2 + size]);
        body = &body[eol + 4 + size..];
    }
    out
}

/// Waits until the server closes `s` (a read returns 0 or fails), at most `limit`; returns how long
/// it took, or `None` if it stayed open. Sends `drip` (one byte a second) meanwhile when given.
fn time_to_close(s: &mut TcpStream, limit: Duration, drip: Option<u8>) -> Option<Duration> {
    let start = Instant::now();
    s.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
    let mut buf = [0u8; 4096];
    while start.elapsed() < limit {
        match s.read(&mut buf) {
            Ok(0) => return Some(start.elapsed()),
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return Some(start.elapsed()),
        }
        if let Some(b) = drip {
            if s.write_all(&[b]).is_err() {
                return Some(start.elapsed());
            }
        }
    }
    None
}

fn demo() -> [&'static str; 6] {
    ["--preset", "demo", "--bs", "5", "--seed", "7"]
}

// ---------------------------------------------------------------------------------------------
// 1. Descriptors and slow clients

#[test]
fn the_server_outlives_running_out_of_descriptors() {
    // 128 descriptors, and more idle connections than that: once the process could not accept any
    // more, axum's accept loop panicked and the server exited.
    let mut server = Server::start(&demo(), Some(128));
    let idle: Vec<TcpStream> = (0..150).map(|_| server.connect()).collect();
    // Give the server time to accept them all (or fail to).
    std::thread::sleep(Duration::from_secs(2));
    server.assert_alive("150 idle connections under a limit of 128 descriptors");
    // A client that sends requests is served while the idle ones are still open.
    for _ in 0..5 {
        server.assert_alive("requests beside the idle connections");
    }
    drop(idle);
    server.assert_alive("the idle connections closed");
    server.assert_memory_bounded("150 idle connections", SMALL_RSS_BOUND_KIB);
}

#[test]
fn connections_beyond_the_cap_push_out_the_idle_ones() {
    // Under the default limit the cap is 256 connections: 400 idle ones are more than it, and a
    // client that sends requests is still answered.
    let mut server = Server::start(&demo(), None);
    let idle: Vec<TcpStream> = (0..400).map(|_| server.connect()).collect();
    std::thread::sleep(Duration::from_secs(1));
    server.assert_alive("400 idle connections");
    // The oldest were closed to make room: reading them ends.
    let mut first = idle.into_iter().next().unwrap();
    assert!(
        time_to_close(&mut first, Duration::from_secs(30), None).is_some(),
        "the oldest idle connection is still open"
    );
    server.assert_memory_bounded("400 idle connections", SMALL_RSS_BOUND_KIB);
}

#[test]
fn slow_clients_are_cut_off() {
    let mut server = Server::start(&demo(), None);
    let limit = Duration::from_secs(40);

    // A head that never ends, one byte a second: closed after the header timeout (10 s).
    let mut slow_head = server.connect();
    write!(
        slow_head,
        "GET /api/scenario HTTP/1.1\r\nHost: {}\r\nX-Slow: ",
        server.host()
    )
    .unwrap();
    let took = time_to_close(&mut slow_head, limit, Some(b'a'))
        .expect("a head sent one byte a second was not cut off within 40 s");
    println!("slow head closed after {took:?}");

    // A connection that sends nothing at all.
    let mut silent = server.connect();
    let took = time_to_close(&mut silent, limit, None)
        .expect("a silent connection was not closed within 40 s");
    println!("silent connection closed after {took:?}");

    // A body announced and never sent: answered (400) or closed after the body timeout (20 s).
    let mut no_body = server.connect();
    write!(
        no_body,
        "POST /api/plan HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{{",
        server.host()
    )
    .unwrap();
    no_body.set_read_timeout(Some(limit)).unwrap();
    match read_answer(&mut no_body) {
        Ok((status, body)) => assert_eq!(status, 400, "{}", String::from_utf8_lossy(&body)),
        Err(e) => assert!(
            !matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut),
            "a missing body kept the request open for 40 s"
        ),
    }
    server.assert_alive("slow clients");
    server.assert_memory_bounded("slow clients", SMALL_RSS_BOUND_KIB);
}

// ---------------------------------------------------------------------------------------------
// 6. The Host check

#[test]
fn an_address_other_than_loopback_needs_the_names_it_answers_to() {
    // Without --allow-host, --host 0.0.0.0 is refused before anything is bound.
    let mut child = Command::new(BIN)
        .args(["serve", "--port", "0", "--host", "0.0.0.0"])
        .args(demo())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("serve --host 0.0.0.0 without --allow-host is still serving after 30 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--host 0.0.0.0: give the names clients will use"),
        "{stderr}"
    );
    // A name that is not a host name.
    let (code, _, stderr) = common::run(&[
        "serve",
        "--host",
        "0.0.0.0",
        "--allow-host",
        "http://plans.test",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--allow-host \"http://plans.test\""),
        "{stderr}"
    );
}

#[test]
fn only_the_allowed_names_are_answered_whatever_their_case() {
    let mut server = Server::start(
        &[
            "--preset",
            "demo",
            "--bs",
            "5",
            "--allow-host",
            "Plans.Test,other.test",
        ],
        None,
    );
    let port = server.port;
    let get = |host: &str| {
        server
            .raw(&format!("GET /api/scenario HTTP/1.1\r\nHost: {host}"), b"")
            .0
    };
    assert_eq!(get(&format!("plans.test:{port}")), 200);
    assert_eq!(get(&format!("PLANS.TEST:{port}")), 200);
    assert_eq!(get(&format!("other.test:{port}")), 200);
    assert_eq!(get(&format!("LocalHost:{port}")), 200);
    // A DNS name of someone else's that points here.
    assert_eq!(get(&format!("evil.example:{port}")), 403);
    // Two Host headers: neither is taken, whichever comes first.
    let two = |a: &str, b: &str| {
        server
            .raw(
                &format!("GET /api/scenario HTTP/1.1\r\nHost: {a}\r\nHost: {b}"),
                b"",
            )
            .0
    };
    assert_eq!(two(&format!("127.0.0.1:{port}"), "evil.example"), 400);
    assert_eq!(two("evil.example", &format!("127.0.0.1:{port}")), 400);
    // Origin: the server's own page only, once.
    let post = |origins: &[String]| {
        let mut head = format!(
            "POST /api/plan/cancel HTTP/1.1\r\nHost: plans.test:{port}\r\nContent-Type: application/json"
        );
        for o in origins {
            head.push_str(&format!("\r\nOrigin: {o}"));
        }
        server.raw(&head, b"{}").0
    };
    assert_eq!(post(&[format!("http://PLANS.test:{port}")]), 200);
    assert_eq!(post(&["http://evil.example".into()]), 403);
    assert_eq!(
        post(&[
            format!("http://plans.test:{port}"),
            "http://evil.example".into()
        ]),
        400
    );
    // An absolute URI naming another host than Host.
    let (status, _) = server.raw(
        &format!("GET http://evil.example/api/scenario HTTP/1.1\r\nHost: 127.0.0.1:{port}"),
        b"",
    );
    assert_eq!(status, 400);
    server.assert_alive("refused hosts");
}

// ---------------------------------------------------------------------------------------------
// 7. A flood of plan requests

#[test]
fn a_flood_of_plan_requests_runs_one_plan_and_answers_the_last() {
    // About 61,000 AUs, where a plan at delta 0.95 takes far longer than 0.1 s.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    std::fs::write(
        &path,
        "[area]\nwidth_m = 1000.0\nheight_m = 1000.0\nau_radius_m = 2.5\n[mission]\ndelta = 0.95\n[stations]\nrandom = { count = 200 }\n",
    )
    .unwrap();
    let mut server = Server::start(&[path.to_str().unwrap()], None);
    let start = Instant::now();
    let mut clients = Vec::new();
    for k in 0..30 {
        // The last asks for a short budget; the others would run for ten minutes each.
        let budget = if k == 29 { 2_000 } else { 600_000 };
        let port = server.port;
        let host = server.host();
        clients.push(std::thread::spawn(move || {
            let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
            let body = json!({"budget_ms": budget, "delta": 0.95}).to_string();
            write!(
                s,
                "POST /api/plan HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\nConnection: close\r\nContent-Length: {}\r\n\r\n{body}",
                body.len()
            )
            .unwrap();
            let sent = start.elapsed();
            let answer = read_answer(&mut s);
            (answer, sent, start.elapsed())
        }));
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut superseded = 0;
    let mut sent_and_answered = Vec::new();
    for (k, c) in clients.into_iter().enumerate() {
        let (answer, sent, at) = c.join().unwrap();
        sent_and_answered.push((sent, at));
        let (status, body) = answer.unwrap_or_else(|e| {
            panic!("plan request {k}: no answer within 60 s ({e}): superseded plans run on")
        });
        let v: Value = serde_json::from_slice(&body).unwrap();
        if k == 29 {
            assert_eq!(status, 200, "the newest request: {v}");
            println!("the newest plan answered {at:?} after the first request");
        } else if status == 409 {
            assert_eq!(v["superseded"], true, "request {k}: {v}");
            superseded += 1;
        } else {
            // A plan that ended before the next request came in is answered: nothing ran on.
            assert_eq!(status, 200, "request {k}: {v}");
        }
    }
    println!("{superseded} of 29 earlier requests superseded");
    // How long a superseded request waited for its answer after the next one was sent: the time
    // the plan running took to stop (measured, not asserted).
    let stop = sent_and_answered
        .windows(2)
        .map(|w| w[0].1.saturating_sub(w[1].0))
        .max()
        .unwrap();
    println!("longest wait of a superseded request after the next was sent: {stop:?}");
    server.assert_alive("a flood of plan requests");
    server.assert_memory_bounded("a flood of plan requests", LARGE_RSS_BOUND_KIB);
}
