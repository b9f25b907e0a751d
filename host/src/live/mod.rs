//! `--foxglove ADDR:PORT`: the live view. A small server of the Foxglove
//! WebSocket protocol ([`protocol`]) for Foxglove and PlotJuggler: the
//! channels of the `--mcap` recording at the full 1 kHz, and a
//! `foxglove.SceneUpdate` 3-D scene on `/scene` at 50 Hz ([`scene`]).
//!
//! Nothing here can hold up the control tick: the loop hands its row to a
//! bounded queue and never waits ([`LiveServer::push`]; rows that find it
//! full are dropped and counted); the [`hub`] thread splits rows into
//! messages and queues them per viewer, dropping what a slow viewer's
//! queue cannot take; each viewer has its own thread ([`client`]) and is
//! dropped when a send blocks for a second. [`taps`] feeds a loop's rows
//! to this and the `--mcap` recording.

pub mod client;
pub mod hub;
pub mod protocol;
pub mod scene;
pub mod taps;

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use tungstenite::handshake::server::{Request, Response};
use tungstenite::http::HeaderValue;

use crate::mcap::rows::Row;
use crate::pacing::ThreadPolicy;
use client::Out;
use hub::{Hub, HubStats};

/// Rows the loop's queue holds: a second at 1 kHz (both logs).
const QUEUE_ROWS: usize = 2048;

/// Messages a viewer's queue holds: about a tenth of a second of every
/// channel.
const VIEWER_QUEUE: usize = 1024;

/// What the live view did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveStats {
    pub hub: HubStats,
    /// Rows the loop's queue could not take.
    pub rows_dropped: u64,
}

/// The live view server.
pub struct LiveServer {
    tx: Option<SyncSender<Row>>,
    dropped: u64,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    hub: Option<JoinHandle<HubStats>>,
    accept: Option<JoinHandle<()>>,
}

/// Bytes the kernel may hold for a viewer: a few tens of milliseconds of
/// every channel, so a viewer that falls behind is decimated at once
/// rather than shown seconds-old data.
#[cfg(unix)]
const SEND_BUFFER_BYTES: libc::c_int = 64 * 1024;

/// Cap the kernel's send buffer of `s` at [`SEND_BUFFER_BYTES`].
#[cfg(unix)]
fn cap_send_buffer(s: &TcpStream) {
    use std::os::fd::AsRawFd;
    let v = SEND_BUFFER_BYTES;
    // SAFETY: a valid socket descriptor and an int option of its size;
    // failure leaves the default buffer, which only decimates later.
    unsafe {
        libc::setsockopt(
            s.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDBUF,
            (&v as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        );
    }
}

#[cfg(not(unix))]
fn cap_send_buffer(_: &TcpStream) {}

/// Accept the WebSocket handshake, choosing the Foxglove subprotocol.
fn handshake(s: TcpStream) -> Option<tungstenite::WebSocket<TcpStream>> {
    s.set_nonblocking(false).ok()?;
    cap_send_buffer(&s);
    s.set_nodelay(true).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
    let choose = |req: &Request, mut resp: Response| {
        let offered = req
            .headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.split(',').any(|p| p.trim() == protocol::SUBPROTOCOL));
        if offered {
            resp.headers_mut().insert(
                "Sec-WebSocket-Protocol",
                HeaderValue::from_static(protocol::SUBPROTOCOL),
            );
        }
        Ok(resp)
    };
    let ws = tungstenite::accept_hdr(s, choose).ok()?;
    client::serving_timeouts(ws.get_ref()).ok()?;
    Some(ws)
}

/// Accept viewers until `stop`, each on its own thread.
fn accept_loop(l: TcpListener, viewers: SyncSender<SyncSender<Out>>, stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::Relaxed) {
        match l.accept() {
            Ok((s, _)) => {
                let Some(ws) = handshake(s) else { continue };
                let (tx, rx) = mpsc::sync_channel(VIEWER_QUEUE);
                if viewers.send(tx).is_err() {
                    return;
                }
                std::thread::spawn(move || client::serve(ws, rx));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

impl LiveServer {
    /// Serve on `addr` (`ADDR:PORT`), the hub and the viewers' threads
    /// scheduled by `policy`; `None` without an address.
    pub fn start(addr: Option<&str>, policy: ThreadPolicy) -> Result<Option<Self>, String> {
        let Some(addr) = addr else { return Ok(None) };
        let err = |e: &dyn std::fmt::Display| format!("--foxglove {addr}: {e}");
        let l = TcpListener::bind(addr).map_err(|e| err(&e))?;
        l.set_nonblocking(true).map_err(|e| err(&e))?;
        let local = l.local_addr().map_err(|e| err(&e))?;
        let hub = Hub::new()?;
        let (tx, rows): (SyncSender<Row>, Receiver<Row>) = mpsc::sync_channel(QUEUE_ROWS);
        let (vtx, vrx) = mpsc::sync_channel(16);
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        Ok(Some(Self {
            tx: Some(tx),
            dropped: 0,
            addr: local,
            stop,
            hub: Some(std::thread::spawn(move || {
                policy.apply();
                hub.run(rows, vrx)
            })),
            // The viewers' threads are started by this one: same policy.
            accept: Some(std::thread::spawn(move || {
                policy.apply();
                accept_loop(l, vtx, s)
            })),
        }))
    }

    /// The address served (the port chosen when `ADDR:0` was given).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Queue `row` for the viewers; never waits.
    pub fn push(&mut self, row: Row) {
        let Some(tx) = &self.tx else {
            self.dropped += 1;
            return;
        };
        match tx.try_send(row) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            Err(TrySendError::Disconnected(_)) => {
                self.dropped += 1;
                self.tx = None;
            }
        }
    }

    /// Stop serving; say on stderr, after `who:`, what was served.
    pub fn finish(mut self, who: &str) -> LiveStats {
        self.tx = None;
        self.stop.store(true, Ordering::Relaxed);
        let stats = self
            .hub
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if let Some(a) = self.accept.take() {
            let _ = a.join();
        }
        eprintln!(
            "{who}: live view on {}: {} viewers, {} rows dropped (queue full), {} messages \
             dropped for slow viewers",
            self.addr, stats.viewers, self.dropped, stats.dropped_for_viewers
        );
        LiveStats {
            hub: stats,
            rows_dropped: self.dropped,
        }
    }
}
