//! The simulated network of the two-site link tests: endpoints with
//! deterministic randoms, datagrams delivered after a delay per direction,
//! each site's clock with its own offset from true time. Each test binary
//! uses a part.
#![allow(dead_code)]

use host::net::key::public_of;
use host::net::{Config, Endpoint, PrivateKey, Role, Rx, SiteKeys};
use protocol::datagram::MAX_DATAGRAM;
use protocol::{Architecture, Force, HostToMaster, MasterToHost, Model, Packet, Pos, Vel};
use protocol::{Feedback, Structure, Surface, Vec3};

/// Deterministic randoms (splitmix64), distinct per seed.
pub struct TestEntropy(u64);

impl TestEntropy {
    pub fn fill(&mut self, buf: &mut [u8]) -> Result<(), String> {
        for b in buf.iter_mut() {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            *b = (z ^ (z >> 31)) as u8;
        }
        Ok(())
    }
}

/// The keys of a site whose private key is `own` repeated, accepting the
/// site whose private key is `peer` repeated.
pub fn keys(own: u8, peer: u8) -> SiteKeys {
    let peer = public_of(&PrivateKey::from([peer; 32])).unwrap();
    SiteKeys::new(PrivateKey::from([own; 32]), peer).unwrap()
}

/// Master site 7 and slave site 17, as `Net::pair` has them.
pub const MASTER: u8 = 7;
pub const SLAVE: u8 = 17;

pub fn endpoint(role: Role, keys: SiteKeys, cfg: Config) -> Endpoint {
    Endpoint::new(role, keys, cfg)
}

pub fn up(seq: u16) -> Packet {
    Packet::MasterToHost(MasterToHost {
        seq,
        t_master_us: 1_000 * seq as u32,
        x_task: Vec3::along_x(Pos::from_si(0.0123)),
        f_task: Vec3::along_x(Force::from_si(1.5)),
        x_m: Vec3::along_x(Pos::from_si(0.0124)),
        v_m: Vec3::along_x(Vel::from_si(-0.02)),
        architecture: Architecture::ModelMediated,
    })
}

pub fn down(seq: u16) -> Packet {
    Packet::HostToMaster(HostToMaster {
        seq,
        t_echo_us: 1_000 * seq as u32,
        feedback: Feedback::Model(Model::single(
            Some(Surface::along_x(Pos::from_si(0.05), Structure::Wall)),
            3,
        )),
    })
}

/// Two endpoints on a simulated network: a datagram sent at true time t
/// arrives at t + the delay of its direction. The master site's clock reads
/// true time + `master_offset_us`; the slave site's reads true time.
pub struct Net {
    pub t_us: u64,
    pub m: Endpoint,
    pub s: Endpoint,
    pub master_offset_us: u64,
    pub delay_to_slave_us: u64,
    pub delay_to_master_us: u64,
    /// (arrival true time, to the slave site?, bytes)
    pub in_flight: Vec<(u64, bool, Vec<u8>)>,
    /// Every datagram sent: (to the slave site?, bytes).
    pub tap: Vec<(bool, Vec<u8>)>,
    pub at_master: Vec<Packet>,
    pub at_slave: Vec<Packet>,
    pub seq: u16,
    /// Drop everything sent while set (a cut link).
    pub cut: bool,
    /// Per-datagram impairment: (loss, duplication) probabilities and the
    /// largest extra delay, us, drawn per datagram (reordering).
    pub impair: Option<(f64, f64, u64)>,
    pub rng: TestEntropy,
}

impl Net {
    pub fn new(m: Endpoint, s: Endpoint) -> Self {
        Net {
            t_us: 1_000_000,
            m,
            s,
            master_offset_us: 0,
            delay_to_slave_us: 0,
            delay_to_master_us: 0,
            in_flight: Vec::new(),
            tap: Vec::new(),
            at_master: Vec::new(),
            at_slave: Vec::new(),
            seq: 0,
            cut: false,
            impair: None,
            rng: TestEntropy(99),
        }
    }

    pub fn pair() -> Self {
        Net::new(
            endpoint(
                Role::MasterSite,
                keys(MASTER, SLAVE),
                Config::for_role(Role::MasterSite),
            ),
            endpoint(
                Role::SlaveSite,
                keys(SLAVE, MASTER),
                Config::for_role(Role::SlaveSite),
            ),
        )
    }

    pub fn clock(&self, slave: bool) -> u64 {
        if slave {
            self.t_us
        } else {
            self.t_us + self.master_offset_us
        }
    }

    pub fn send(&mut self, to_slave: bool, bytes: Vec<u8>) {
        let d = if to_slave {
            self.delay_to_slave_us
        } else {
            self.delay_to_master_us
        };
        self.tap.push((to_slave, bytes.clone()));
        if self.cut {
            return;
        }
        let mut copies = 1;
        let mut extra = [0u64; 2];
        if let Some((loss, dup, spread_us)) = self.impair {
            if self.uniform() < loss {
                return;
            }
            if self.uniform() < dup {
                copies = 2;
            }
            for e in &mut extra {
                *e = (self.uniform() * spread_us as f64) as u64;
            }
        }
        for e in &extra[..copies] {
            self.in_flight
                .push((self.t_us + d + e, to_slave, bytes.clone()));
        }
    }

    pub fn uniform(&mut self) -> f64 {
        let mut b = [0u8; 8];
        self.rng.fill(&mut b).unwrap();
        (u64::from_le_bytes(b) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Hand `bytes` to one side now; returns what it made of them.
    pub fn deliver(&mut self, to_slave: bool, bytes: &[u8]) -> Rx {
        let now = self.clock(to_slave);
        let mut reply = [0u8; MAX_DATAGRAM];
        let ep = if to_slave { &mut self.s } else { &mut self.m };
        let rx = ep.receive(now, bytes, &mut reply);
        match rx {
            Rx::Packet(p) if to_slave => self.at_slave.push(p),
            Rx::Packet(p) => self.at_master.push(p),
            Rx::Reply(n) => self.send(!to_slave, reply[..n].to_vec()),
            _ => {}
        }
        rx
    }

    /// One millisecond: deliver what is due, control datagrams, and (if
    /// `data`) one data packet each way.
    pub fn step(&mut self, data: bool) {
        self.t_us += 1_000;
        let t = self.t_us;
        let (due, later): (Vec<_>, Vec<_>) = self.in_flight.drain(..).partition(|d| d.0 <= t);
        self.in_flight = later;
        for (_, to_slave, bytes) in due {
            self.deliver(to_slave, &bytes);
        }
        if data {
            self.seq = self.seq.wrapping_add(1);
        }
        for to_slave in [true, false] {
            let now = self.clock(!to_slave);
            let mut out = [0u8; MAX_DATAGRAM];
            loop {
                let ep = if to_slave { &mut self.m } else { &mut self.s };
                let Some(n) = ep.poll_transmit(now, &mut out) else {
                    break;
                };
                self.send(to_slave, out[..n].to_vec());
            }
            if data {
                let (ep, p) = if to_slave {
                    (&mut self.m, up(self.seq))
                } else {
                    (&mut self.s, down(self.seq))
                };
                if let Ok(n) = ep.seal_packet(now, &p, &mut out) {
                    self.send(to_slave, out[..n].to_vec());
                }
            }
        }
    }

    pub fn run(&mut self, ms: u64, data: bool) {
        for _ in 0..ms {
            self.step(data);
        }
    }

    /// Seal one packet from a side now (not sent).
    pub fn seal_from(&mut self, master: bool, p: &Packet) -> Vec<u8> {
        let now = self.clock(!master);
        let ep = if master { &mut self.m } else { &mut self.s };
        let mut out = [0u8; MAX_DATAGRAM];
        let n = ep.seal_packet(now, p, &mut out).expect("session up");
        out[..n].to_vec()
    }
}
