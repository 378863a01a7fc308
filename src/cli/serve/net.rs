//! The server's connections: an accept loop that never stops on an error, a cap on open connections
//! below the descriptor limit, and deadlines on every phase of a connection in which the client, not
//! the server, is the one to act.
//!
//! | phase | ends when | limit |
//! | --- | --- | --- |
//! | waiting for a request's head (new or kept-alive connection) | the head is read | [`HEADER_READ_TIMEOUT`] from the first wait (hyper's `header_read_timeout`) |
//! | reading a request's body | the body is read | [`BODY_TIMEOUT`] from the handler's start |
//! | in the handler (a plan may run for its budget) | the answer is built | none here: the handler's own (the plan's budget) |
//! | writing the answer | the last byte is handed to the socket | no byte for [`STALL_TIMEOUT`], or [`WRITE_TIMEOUT`] in all |
//!
//! At most [`Limits::max_connections`] connections are open at once (half the descriptor limit, at
//! most [`MAX_CONNECTIONS`]). When a new connection comes in at the cap, the oldest connection that
//! has no request in progress (waiting for a head, or kept alive) is closed to make room, so that
//! idle connections cannot lock out a client that sends requests; when every connection has a
//! request in progress, the new one waits in the listen queue. At most [`Limits::max_requests`]
//! requests are in progress at once (from the head read to the last byte of the answer); the others
//! wait for their turn. An error from `accept` (such as running out of descriptors) is reported on
//! stderr, at most once every few seconds, and accepting goes on after a short pause.
//!
//! ## Memory
//!
//! What the server holds is bounded by these limits. Its resident memory is at most about
//!
//! - the program and its runtime (about 10 MB);
//! - the scenario: its loss map and planning instance (about 0.6 KB per AU), twice while an edit
//!   computes the next one;
//! - the connections: [`MAX_CONNECTIONS`] x 2 x [`CONNECTION_BUFFER_BYTES`] (32 MiB);
//! - the requests in progress: [`MAX_REQUESTS`] x (a body of at most 2 MiB + its answer; the largest,
//!   the coverage, is about 52 bytes per AU, twice that while it is serialized);
//! - one plan (see `plans.rs`): the planner's search, within its time budget.
//!
//! Measured on 61,677 AUs (200 stations): 44 MB at start, 125 MB at the peak of 24 coverage requests
//! at once, 195 MB at the peak of a plan; on the 986-AU demo, under 16 MB with 400 idle connections.
//! `tests/cli/serve_hardening.rs` checks the peak against 128 MiB (demo) and 384 MiB (61,677 AUs; 30
//! plan requests 0.1 s apart, which reached 600 MB with eight plans at once).

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::body::{Body, Bytes};
use axum::http::{Request, Response};
use axum::Router;
use http_body::Frame;
use hyper::body::Incoming;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, OwnedSemaphorePermit, Semaphore};

/// Longest wait for a request's head (the request line and headers), from the moment the server
/// starts waiting for it: on a new connection and on a kept-alive one between requests.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);
/// Longest time to receive a request's body (at most the server's 2 MiB), from the handler's start.
pub const BODY_TIMEOUT: Duration = Duration::from_secs(20);
/// Longest time without a byte written while an answer is being written.
pub const STALL_TIMEOUT: Duration = Duration::from_secs(20);
/// Longest time to write one answer, from the handler's end.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(120);
/// Most open connections, whatever the descriptor limit.
pub const MAX_CONNECTIONS: usize = 256;
/// Most requests in progress at once.
pub const MAX_REQUESTS: usize = 8;
/// Largest read buffer of a connection (also the largest request head), and the most bytes of an
/// answer queued in it before the socket takes them, bytes.
pub const CONNECTION_BUFFER_BYTES: usize = 64 * 1024;
/// Descriptors kept for the server itself (runtime, standard streams, the listener, a browser).
const RESERVED_DESCRIPTORS: u64 = 32;
/// How often a connection checks its deadlines.
const TICK: Duration = Duration::from_millis(500);

/// The limits of one server.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most open connections.
    pub max_connections: usize,
    /// Most requests in progress.
    pub max_requests: usize,
}

impl Limits {
    /// The limits for a process that may open `descriptors` files: half of what is left after
    /// [`RESERVED_DESCRIPTORS`], at least 1, at most [`MAX_CONNECTIONS`].
    pub fn for_descriptors(descriptors: u64) -> Limits {
        let half = descriptors.saturating_sub(RESERVED_DESCRIPTORS) / 2;
        Limits {
            max_connections: usize::try_from(half)
                .unwrap_or(usize::MAX)
                .clamp(1, MAX_CONNECTIONS),
            max_requests: MAX_REQUESTS,
        }
    }
}

/// Raises the soft limit on open files towards what [`MAX_CONNECTIONS`] needs (never above the hard
/// limit, never lowers it) and returns the soft limit in force.
pub fn raise_descriptor_limit() -> u64 {
    let wanted = 2 * MAX_CONNECTIONS as u64 + RESERVED_DESCRIPTORS;
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit only read and write the struct passed to them.
    #[allow(clippy::unnecessary_cast)] // rlim_t is not u64 everywhere
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) != 0 {
            return 1024;
        }
        let cur = lim.rlim_cur as u64;
        let max = lim.rlim_max as u64;
        if cur < wanted && cur < max {
            let raised = libc::rlimit {
                rlim_cur: wanted.min(max) as libc::rlim_t,
                rlim_max: lim.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                return wanted.min(max);
            }
        }
        cur
    }
}

// ---------------------------------------------------------------------------------------------
// The state of one connection

/// What a connection is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// No request in progress: waiting for a head (new, kept alive, or one being received).
    Idle = 0,
    /// A request is in the handler (or waits for its turn, or its body is being read).
    Handling = 1,
    /// The answer is being written.
    Writing = 2,
}

/// Shared between a connection's task, its requests and the accept loop.
struct Conn {
    phase: AtomicU8,
    /// When the phase began, ms since the registry's start.
    phase_since_ms: AtomicU64,
    /// When a byte was last read or written, ms since the registry's start.
    last_io_ms: AtomicU64,
    /// Set once when the accept loop closes this connection to make room.
    evicting: AtomicBool,
    evict: Notify,
    clock: Instant,
}

impl Conn {
    fn new(clock: Instant) -> Conn {
        let now = ms_since(clock);
        Conn {
            phase: AtomicU8::new(Phase::Idle as u8),
            phase_since_ms: AtomicU64::new(now),
            last_io_ms: AtomicU64::new(now),
            evicting: AtomicBool::new(false),
            evict: Notify::new(),
            clock,
        }
    }

    fn phase(&self) -> Phase {
        match self.phase.load(Ordering::SeqCst) {
            0 => Phase::Idle,
            1 => Phase::Handling,
            _ => Phase::Writing,
        }
    }

    fn set_phase(&self, p: Phase) {
        self.phase_since_ms
            .store(ms_since(self.clock), Ordering::SeqCst);
        self.phase.store(p as u8, Ordering::SeqCst);
    }

    fn touched(&self) {
        self.last_io_ms
            .store(ms_since(self.clock), Ordering::Relaxed);
    }

    /// Why the connection is to be closed now, if it is.
    fn expired(&self) -> Option<&'static str> {
        let now = ms_since(self.clock);
        let since =
            |t: &AtomicU64| Duration::from_millis(now.saturating_sub(t.load(Ordering::SeqCst)));
        match self.phase() {
            Phase::Writing if since(&self.last_io_ms) > STALL_TIMEOUT => Some("stalled answer"),
            Phase::Writing if since(&self.phase_since_ms) > WRITE_TIMEOUT => Some("slow answer"),
            // hyper's header timeout ends these first; this is its backstop.
            Phase::Idle if since(&self.last_io_ms) > 2 * HEADER_READ_TIMEOUT => Some("idle"),
            _ => None,
        }
    }
}

fn ms_since(clock: Instant) -> u64 {
    u64::try_from(clock.elapsed().as_millis()).unwrap_or(u64::MAX)
}

/// The open connections, oldest first.
struct Registry {
    clock: Instant,
    next_id: AtomicU64,
    conns: Mutex<BTreeMap<u64, Arc<Conn>>>,
}

impl Registry {
    fn add(&self) -> (u64, Arc<Conn>) {
        let id = self.next_id.fetch_add(1, Ordering::SeqCst);
        let conn = Arc::new(Conn::new(self.clock));
        self.lock().insert(id, conn.clone());
        (id, conn)
    }

    fn remove(&self, id: u64) {
        self.lock().remove(&id);
    }

    /// Asks the oldest connection without a request in progress to close; false when there is none.
    fn evict_oldest_idle(&self) -> bool {
        let conns = self.lock();
        for conn in conns.values() {
            if conn.phase() == Phase::Idle && !conn.evicting.swap(true, Ordering::SeqCst) {
                conn.evict.notify_one();
                return true;
            }
        }
        false
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<u64, Arc<Conn>>> {
        self.conns.lock().unwrap_or_else(|e| e.into_inner())
    }
}

// ---------------------------------------------------------------------------------------------
// The accept loop

/// Serves `app` on `listener` until the process is stopped. Never returns: an accept error is
/// reported and accepting goes on.
pub async fn serve(listener: TcpListener, app: Router, limits: Limits) {
    let registry = Arc::new(Registry {
        clock: Instant::now(),
        next_id: AtomicU64::new(0),
        conns: Mutex::new(BTreeMap::new()),
    });
    let connections = Arc::new(Semaphore::new(limits.max_connections));
    let requests = Arc::new(Semaphore::new(limits.max_requests));
    let mut builder = http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(HEADER_READ_TIMEOUT)
        .max_buf_size(CONNECTION_BUFFER_BYTES)
        .keep_alive(true);
    let builder = Arc::new(builder);
    let mut errors = ErrorReport::default();
    loop {
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                errors.report(&e);
                // Out of descriptors: make one free, then let the queue wait a little.
                if matches!(e.raw_os_error(), Some(libc::EMFILE | libc::ENFILE)) {
                    registry.evict_oldest_idle();
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let permit = match connections.clone().try_acquire_owned() {
            Ok(p) => p,
            Err(_) => {
                registry.evict_oldest_idle();
                match connections.clone().acquire_owned().await {
                    Ok(p) => p,
                    Err(_) => continue,
                }
            }
        };
        let _ = stream.set_nodelay(true);
        let (id, conn) = registry.add();
        tokio::spawn(run_connection(
            stream,
            app.clone(),
            builder.clone(),
            conn,
            requests.clone(),
            permit,
            registry.clone(),
            id,
        ));
    }
}

#[allow(clippy::too_many_arguments)]
async fn run_connection(
    stream: TcpStream,
    app: Router,
    builder: Arc<http1::Builder>,
    conn: Arc<Conn>,
    requests: Arc<Semaphore>,
    _permit: OwnedSemaphorePermit,
    registry: Arc<Registry>,
    id: u64,
) {
    let io = TokioIo::new(Tracked {
        inner: stream,
        conn: conn.clone(),
    });
    let service_conn = conn.clone();
    let service = hyper::service::service_fn(move |req: Request<Incoming>| {
        handle(req, app.clone(), service_conn.clone(), requests.clone())
    });
    let connection = builder.serve_connection(io, service);
    tokio::pin!(connection);
    let mut tick = tokio::time::interval(TICK);
    loop {
        tokio::select! {
            _ = connection.as_mut() => break,
            _ = conn.evict.notified() => break,
            _ = tick.tick() => {
                if conn.expired().is_some() {
                    break;
                }
            }
        }
    }
    registry.remove(id);
}

/// One request: waits for its turn, gives the handler a body with a deadline, and hands back an
/// answer that keeps the turn until its last byte is written.
async fn handle(
    req: Request<Incoming>,
    mut app: Router,
    conn: Arc<Conn>,
    requests: Arc<Semaphore>,
) -> Result<Response<Body>, Infallible> {
    let phase = PhaseGuard::new(conn);
    let turn = requests.acquire_owned().await.ok();
    let req = req.map(|body| TimedBody {
        inner: body,
        deadline: Box::pin(tokio::time::sleep(BODY_TIMEOUT)),
    });
    let response = tower_service::Service::call(&mut app, req)
        .await
        .unwrap_or_else(|never| match never {});
    phase.conn.set_phase(Phase::Writing);
    Ok(response.map(|inner| {
        Body::new(ChunkedBody {
            inner,
            rest: Bytes::new(),
            _turn: turn,
            _phase: phase,
        })
    }))
}

/// Marks a request in progress on its connection, and the connection idle again when dropped.
struct PhaseGuard {
    conn: Arc<Conn>,
}

impl PhaseGuard {
    fn new(conn: Arc<Conn>) -> PhaseGuard {
        conn.set_phase(Phase::Handling);
        PhaseGuard { conn }
    }
}

impl Drop for PhaseGuard {
    fn drop(&mut self) {
        self.conn.set_phase(Phase::Idle);
    }
}

/// A request body that fails once [`BODY_TIMEOUT`] has passed.
struct TimedBody {
    inner: Incoming,
    deadline: Pin<Box<tokio::time::Sleep>>,
}

impl http_body::Body for TimedBody {
    type Data = Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        if let Poll::Ready(frame) = Pin::new(&mut self.inner).poll_frame(cx) {
            return Poll::Ready(frame.map(|f| f.map_err(Into::into)));
        }
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Some(Err(format!(
                "not received within {} s",
                BODY_TIMEOUT.as_secs()
            )
            .into()))),
            Poll::Pending => Poll::Pending,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

/// An answer handed to hyper in pieces of at most [`CONNECTION_BUFFER_BYTES`], so that hyper asks
/// for the next one only when the socket has taken the last; holds the request's turn until then.
struct ChunkedBody {
    inner: Body,
    rest: Bytes,
    _turn: Option<OwnedSemaphorePermit>,
    _phase: PhaseGuard,
}

impl http_body::Body for ChunkedBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        if self.rest.is_empty() {
            match Pin::new(&mut self.inner).poll_frame(cx) {
                Poll::Ready(Some(Ok(frame))) => match frame.into_data() {
                    Ok(data) => self.rest = data,
                    Err(frame) => return Poll::Ready(Some(Ok(frame))),
                },
                other => return other,
            }
        }
        let n = self.rest.len().min(CONNECTION_BUFFER_BYTES);
        let piece = self.rest.split_to(n);
        Poll::Ready(Some(Ok(Frame::data(piece))))
    }

    fn is_end_stream(&self) -> bool {
        self.rest.is_empty() && self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        let mut hint = self.inner.size_hint();
        let rest = self.rest.len() as u64;
        hint.set_lower(hint.lower() + rest);
        if let Some(upper) = hint.upper() {
            hint.set_upper(upper + rest);
        }
        hint
    }
}

/// A socket that records when it last moved a byte.
struct Tracked {
    inner: TcpStream,
    conn: Arc<Conn>,
}

impl AsyncRead for Tracked {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        if buf.filled().len() > before {
            self.conn.touched();
        }
        r
    }
}

impl AsyncWrite for Tracked {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write(cx, buf);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.conn.touched();
        }
        r
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.conn.touched();
        }
        r
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}

/// Reports accept errors on stderr: the first at once, then at most one line every 5 s with the
/// number seen meanwhile.
#[derive(Default)]
struct ErrorReport {
    last: Option<Instant>,
    unreported: u64,
}

impl ErrorReport {
    fn report(&mut self, e: &io::Error) {
        let due = self
            .last
            .is_none_or(|t| t.elapsed() >= Duration::from_secs(5));
        if due {
            let more = match self.unreported {
                0 => String::new(),
                n => format!(" ({n} more since the last report)"),
            };
            eprintln!("trackplan serve: cannot accept a connection: {e}{more}; still serving");
            self.last = Some(Instant::now());
            self.unreported = 0;
        } else {
            self.unreported += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_connection_cap_is_half_the_free_descriptors_within_bounds() {
        assert_eq!(Limits::for_descriptors(128).max_connections, 48);
        assert_eq!(
            Limits::for_descriptors(20_000).max_connections,
            MAX_CONNECTIONS
        );
        assert_eq!(Limits::for_descriptors(10).max_connections, 1);
        // At the cap, with one more accepted socket and the reserve, the limit is not reached.
        for limit in [64u64, 128, 256, 1024] {
            let cap = Limits::for_descriptors(limit).max_connections as u64;
            assert!(cap + 1 + RESERVED_DESCRIPTORS / 2 < limit, "{limit}");
        }
    }

    #[test]
    fn an_idle_connection_is_evicted_before_a_busy_one_and_the_oldest_first() {
        let registry = Registry {
            clock: Instant::now(),
            next_id: AtomicU64::new(0),
            conns: Mutex::new(BTreeMap::new()),
        };
        let (_, busy) = registry.add();
        busy.set_phase(Phase::Handling);
        let (_, old) = registry.add();
        let (_, new) = registry.add();
        assert!(registry.evict_oldest_idle());
        assert!(old.evicting.load(Ordering::SeqCst));
        assert!(!busy.evicting.load(Ordering::SeqCst));
        assert!(!new.evicting.load(Ordering::SeqCst));
        assert!(registry.evict_oldest_idle());
        assert!(new.evicting.load(Ordering::SeqCst));
        assert!(!registry.evict_oldest_idle());
    }
}
