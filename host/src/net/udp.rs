//! The link endpoint on a non-blocking UDP socket. The master site sends
//! to a fixed peer; the slave site listens and answers whoever last sent
//! an authentic datagram of the current session, so a master site that
//! moves (restart, new port, NAT rebinding) is followed without operator
//! action, and a forged source address moves nothing.
//!
//! The loop comes first: one [`UdpLink::poll`] reads at most
//! [`RX_BUDGET`] datagrams (the rest wait in the socket, or the kernel
//! drops them when its buffer is full), and hands at most
//! [`HANDSHAKES_PER_SOURCE_PER_S`] handshake datagrams a second per source
//! address to the handshake worker thread, through its bounded queue; the
//! worker does all Diffie-Hellman work and sends the cookie replies of a
//! flood. A flood therefore costs each tick a bounded time whatever its
//! rate, and a handshake costs it none.

use super::batch::{recv_batch, Buffers, BATCH, BUF_LEN};
use super::handshake::Bucket;
use super::key::SiteKeys;
use super::session::{Config, Counters, Endpoint, Role, Rx, SendError};
use protocol::datagram::{Kind, MAX_DATAGRAM};
use protocol::Packet;
use std::collections::HashMap;
use std::io;
use std::net::IpAddr;
use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

/// Datagrams one poll reads at most: 1 kHz brings one or two a tick; the
/// rest of the budget bounds what a flood costs a tick (each datagram a
/// share of a batched receive call and at most one AEAD open or one
/// `mac1`; handshake work is queued for the worker thread). 256 a tick
/// drain what one local sender reaches (about 210,000 datagrams a second)
/// at about 0.3 ms a tick, so the socket buffer never fills and the honest
/// stream loses nothing; 128 a tick let it fill and kept all but 0.4% of
/// the honest datagrams out.
pub const RX_BUDGET: usize = 256;
/// Handshakes taken per second from one source address.
pub const HANDSHAKES_PER_SOURCE_PER_S: u32 = 4;
/// Source addresses whose handshake rate is tracked (forgotten when full).
const SOURCES: usize = 1024;

/// One end of the two-site link on a socket.
pub struct UdpLink {
    socket: UdpSocket,
    per_source: HashMap<IpAddr, Bucket>,
    bufs: Box<Buffers>,
    endpoint: Endpoint,
    peer: Option<SocketAddr>,
    epoch: Instant,
    send_errors: u64,
    sent: u64,
}

impl UdpLink {
    /// The master site: an ephemeral local port, sending to `peer`.
    pub fn master_site(peer: SocketAddr, keys: SiteKeys, cfg: Config) -> io::Result<Self> {
        let any: SocketAddr = if peer.is_ipv4() {
            "0.0.0.0:0".parse().expect("literal address")
        } else {
            "[::]:0".parse().expect("literal address")
        };
        let socket = UdpSocket::bind(any)?;
        Self::on_socket(socket, Role::MasterSite, Some(peer), keys, cfg)
    }

    /// The slave site, listening on `listen`.
    pub fn slave_site(listen: SocketAddr, keys: SiteKeys, cfg: Config) -> io::Result<Self> {
        let socket = UdpSocket::bind(listen)?;
        Self::on_socket(socket, Role::SlaveSite, None, keys, cfg)
    }

    /// Either role on a socket the caller bound.
    pub fn on_socket(
        socket: UdpSocket,
        role: Role,
        peer: Option<SocketAddr>,
        keys: SiteKeys,
        cfg: Config,
    ) -> io::Result<Self> {
        socket.set_nonblocking(true)?;
        let epoch = Instant::now();
        let mut endpoint =
            Endpoint::new(role, keys, cfg).with_handshake_thread(socket.try_clone().ok())?;
        endpoint.set_wall_origin(unix_us_at(epoch));
        Ok(UdpLink {
            socket,
            per_source: HashMap::new(),
            bufs: Box::new([[0; BUF_LEN]; BATCH]),
            endpoint,
            peer,
            epoch,
            send_errors: 0,
            sent: 0,
        })
    }

    /// Count this side's link clock from `epoch` (for example the start of
    /// the host log, so probe times and log times share one clock).
    pub fn with_epoch(mut self, epoch: Instant) -> Self {
        self.epoch = epoch;
        self.endpoint.set_wall_origin(unix_us_at(epoch));
        self
    }

    /// The bound address.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// This side's clock for the link: us since the link was made.
    pub fn now_us(&self) -> u64 {
        self.epoch.elapsed().as_micros() as u64
    }

    /// The endpoint (session, counters, clock estimate, notices).
    pub fn endpoint(&self) -> &Endpoint {
        &self.endpoint
    }

    /// Operator messages, each once.
    pub fn take_notices(&mut self) -> Vec<String> {
        self.endpoint.take_notices()
    }

    /// The per-kind counters.
    pub fn counters(&self) -> Counters {
        self.endpoint.counters()
    }

    /// Datagrams the OS refused to send.
    pub fn send_errors(&self) -> u64 {
        self.send_errors
    }

    /// Block until a datagram is waiting or `timeout` has passed (the
    /// socket is non-blocking again afterwards).
    pub fn wait_readable(&self, timeout: std::time::Duration) -> io::Result<()> {
        if timeout.is_zero() {
            return Ok(());
        }
        self.socket.set_nonblocking(false)?;
        self.socket.set_read_timeout(Some(timeout))?;
        let mut b = [0u8; 1];
        let r = self.socket.peek_from(&mut b);
        self.socket.set_nonblocking(true)?;
        match r {
            Ok(_) => Ok(()),
            // Nothing came, or a signal (Ctrl-C) woke us: the caller decides.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(())
            }
            // ICMP port unreachable from an earlier send: `poll` skips it.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }

    /// Datagrams the OS took.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// This side's clock origin: the link clock reads 0 at `epoch`.
    pub fn epoch(&self) -> Instant {
        self.epoch
    }

    fn send_to(&mut self, bytes: &[u8], to: SocketAddr) {
        match self.socket.send_to(bytes, to) {
            Ok(_) => self.sent += 1,
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => self.send_errors += 1,
            Err(_) => self.send_errors += 1,
        }
    }

    /// Seal and send `packet` to the peer.
    pub fn send(&mut self, packet: &Packet) -> Result<(), SendError> {
        let Some(peer) = self.peer else {
            return Err(SendError::NoSession);
        };
        let mut out = [0u8; MAX_DATAGRAM];
        let n = self.endpoint.seal_packet(self.now_us(), packet, &mut out)?;
        self.send_to(&out[..n], peer);
        Ok(())
    }

    /// Act on the datagram in receive buffer `i`, `n` bytes from `from`.
    fn take(&mut self, i: usize, n: usize, from: SocketAddr, packets: &mut Vec<Packet>) {
        let mut reply = [0u8; MAX_DATAGRAM];
        let now = self.now_us();
        let b0 = self.bufs[i][0];
        let handshake = n > 0
            && [Kind::Hello, Kind::HelloReply, Kind::Cookie]
                .iter()
                .any(|&k| b0 == k as u8);
        if handshake && !self.handshake_allowed(from, now) {
            self.endpoint.count_rate_limited();
            return;
        }
        let bytes = &self.bufs[i][..n.min(BUF_LEN)];
        let rx = self
            .endpoint
            .receive_from(now, bytes, Some(from), &mut reply);
        if rx != Rx::Refused && !handshake && self.endpoint.role() == Role::SlaveSite {
            self.peer = Some(from);
        }
        match rx {
            Rx::Packet(p) => packets.push(p),
            // A handshake answer, to a source not yet authenticated, is
            // never longer than what came: no amplification.
            Rx::Reply(m) if !handshake || m <= n => self.send_to(&reply[..m], from),
            Rx::Reply(_) | Rx::Authentic | Rx::Refused | Rx::Queued => {}
        }
    }

    /// May a handshake from `from` be worked on now? At most
    /// [`HANDSHAKES_PER_SOURCE_PER_S`] per source.
    fn handshake_allowed(&mut self, from: SocketAddr, now_us: u64) -> bool {
        if self.per_source.len() >= SOURCES && !self.per_source.contains_key(&from.ip()) {
            self.per_source.clear();
        }
        self.per_source
            .entry(from.ip())
            .or_insert_with(|| Bucket::new(HANDSHAKES_PER_SOURCE_PER_S, now_us))
            .take(now_us)
    }

    /// Send what the handshake worker finished: a `HelloReply` to the
    /// `Hello`'s source (never longer than the `Hello`: no amplification),
    /// a `Hello` to the peer.
    fn send_handshakes(&mut self) {
        let mut out = [0u8; MAX_DATAGRAM];
        while let Some((n, to)) = self.endpoint.poll_handshake(self.now_us(), &mut out) {
            if let Some(to) = to.or(self.peer) {
                self.send_to(&out[..n], to);
            }
        }
    }

    /// Receive up to [`RX_BUDGET`] datagrams (authentic packets go to
    /// `packets`), answer handshakes and probes, then send the control
    /// datagrams due.
    pub fn poll(&mut self, packets: &mut Vec<Packet>) -> io::Result<()> {
        self.send_handshakes();
        let mut read = 0;
        while read < RX_BUDGET {
            let mut got = [(0usize, None); BATCH];
            let k = match recv_batch(&self.socket, &mut self.bufs, &mut got) {
                Ok(k) => k,
                // ICMP port unreachable from an earlier send: not ours to act on.
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {
                    read += 1;
                    continue;
                }
                Err(e) => return Err(e),
            };
            for (i, &(n, from)) in got[..k].iter().enumerate() {
                if let Some(from) = from {
                    self.take(i, n, from, packets);
                }
            }
            read += k;
            if k < BATCH {
                break;
            }
        }
        self.send_handshakes();
        if let Some(peer) = self.peer {
            let mut out = [0u8; MAX_DATAGRAM];
            while let Some(m) = self.endpoint.poll_transmit(self.now_us(), &mut out) {
                self.send_to(&out[..m], peer);
            }
        }
        Ok(())
    }
}

/// Unix time (us) at which `epoch` was.
pub fn unix_us_at(epoch: Instant) -> u64 {
    let since = epoch.elapsed();
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default()
        .saturating_sub(since)
        .as_micros() as u64
}
