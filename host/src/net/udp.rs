//! The link endpoint on a non-blocking UDP socket. The master site sends
//! to a fixed peer; the slave site listens and answers whoever last sent
//! an authentic datagram of the current session, so a master site that
//! moves (restart, new port, NAT rebinding) is followed without operator
//! action, and a forged source address moves nothing.

use super::key::Psk;
use super::session::{Config, Counters, Endpoint, Entropy, OsEntropy, Role, Rx, SendError};
use protocol::datagram::{Kind, MAX_DATAGRAM};
use protocol::Packet;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

/// One end of the two-site link on a socket.
pub struct UdpLink {
    socket: UdpSocket,
    endpoint: Endpoint,
    peer: Option<SocketAddr>,
    epoch: Instant,
    send_errors: u64,
    sent: u64,
}

impl UdpLink {
    /// The master site: an ephemeral local port, sending to `peer`.
    pub fn master_site(peer: SocketAddr, psk: Psk, cfg: Config) -> io::Result<Self> {
        let any: SocketAddr = if peer.is_ipv4() {
            "0.0.0.0:0".parse().expect("literal address")
        } else {
            "[::]:0".parse().expect("literal address")
        };
        let socket = UdpSocket::bind(any)?;
        Self::on_socket(
            socket,
            Role::MasterSite,
            Some(peer),
            psk,
            cfg,
            Box::new(OsEntropy),
        )
    }

    /// The slave site, listening on `listen`.
    pub fn slave_site(listen: SocketAddr, psk: Psk, cfg: Config) -> io::Result<Self> {
        let socket = UdpSocket::bind(listen)?;
        Self::on_socket(socket, Role::SlaveSite, None, psk, cfg, Box::new(OsEntropy))
    }

    /// Either role on a socket the caller bound.
    pub fn on_socket(
        socket: UdpSocket,
        role: Role,
        peer: Option<SocketAddr>,
        psk: Psk,
        cfg: Config,
        entropy: Box<dyn Entropy + Send>,
    ) -> io::Result<Self> {
        socket.set_nonblocking(true)?;
        Ok(UdpLink {
            socket,
            endpoint: Endpoint::new(role, psk, cfg, entropy),
            peer,
            epoch: Instant::now(),
            send_errors: 0,
            sent: 0,
        })
    }

    /// Count this side's link clock from `epoch` (for example the start of
    /// the host log, so probe times and log times share one clock).
    pub fn with_epoch(mut self, epoch: Instant) -> Self {
        self.epoch = epoch;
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

    /// Receive everything waiting (authentic packets go to `packets`),
    /// answer handshakes and probes, then send the control datagrams due.
    pub fn poll(&mut self, packets: &mut Vec<Packet>) -> io::Result<()> {
        let mut buf = [0u8; 2048];
        let mut reply = [0u8; MAX_DATAGRAM];
        loop {
            let (n, from) = match self.socket.recv_from(&mut buf) {
                Ok(r) => r,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                // ICMP port unreachable from an earlier send: not ours to act on.
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(e),
            };
            let now = self.now_us();
            let rx = self.endpoint.receive(now, &buf[..n], &mut reply);
            let sealed = buf[0] != Kind::Hello as u8;
            if rx != Rx::Refused && sealed && self.endpoint.role() == Role::SlaveSite {
                self.peer = Some(from);
            }
            match rx {
                Rx::Packet(p) => packets.push(p),
                Rx::Reply(m) => self.send_to(&reply[..m], from),
                Rx::Authentic | Rx::Refused => {}
            }
        }
        if let Some(peer) = self.peer {
            let mut out = [0u8; MAX_DATAGRAM];
            while let Some(m) = self.endpoint.poll_transmit(self.now_us(), &mut out) {
                self.send_to(&out[..m], peer);
            }
        }
        Ok(())
    }
}
