//! A scripted host peer (not a controller): opens the session with a
//! `Hello`, then answers every master packet with a `HostToMaster` that
//! carries a corner of three walls, from a given time three springs at
//! the same surfaces (each slot's epoch moves on: a jump, a change of
//! structure), and echoes the master's timestamp.
//!
//! The corner: three planes through the point `wall` on the rendered axis
//! (the task frame's `x`), their normals 30 deg off `-x` and 120 deg
//! apart around it, so free space is a cone and the hand on the axis
//! beyond `wall` has its proxy at the vertex, all three in contact: the
//! force is `Kp_m` (or a spring's `k`) times the penetration along the
//! axis, as for one wall.

use protocol::frame::{encode, Decoder, MAX_FRAME};
use protocol::{
    Architecture, Feedback, Hello, HelloAck, HostToMaster, MasterParams, MasterToHost, Model,
    Packet, Pos, SpringStiffness, Structure, Surface, SurfaceSlot, UnitNormal, PROTOCOL_VERSION,
};

/// The corner's normals, Q14: `(-cos 30, sin 30 cos p, sin 30 sin p)` for
/// `p` = 0, 120, 240 deg.
pub const CORNER_Q14: [[i16; 3]; 3] = [
    [-14189, 8192, 0],
    [-14189, -4096, 7094],
    [-14189, -4096, -7094],
];

/// Hello retry period of the host (contracts: every 100 ms until acked).
const HELLO_PERIOD_US: u32 = 100_000;

pub struct Peer {
    params: MasterParams,
    wall: Pos,
    /// From this time (us) the model is a spring of this stiffness.
    spring_from_us: u32,
    spring_k: SpringStiffness,
    decoder: Decoder,
    ack: Option<HelloAck>,
    last_hello_us: Option<u32>,
    seq: u16,
    /// Newest master packet received.
    pub last_master: Option<MasterToHost>,
    pub master_packets: u32,
    /// Master sequence numbers that did not follow their predecessor.
    pub seq_gaps: u32,
    /// Anything else the master sent (refused frames, unexpected packets).
    pub unexpected: u32,
}

impl Peer {
    pub fn new(params: MasterParams, wall: Pos, spring: (u32, SpringStiffness)) -> Self {
        Self {
            params,
            wall,
            spring_from_us: spring.0,
            spring_k: spring.1,
            decoder: Decoder::new(),
            ack: None,
            last_hello_us: None,
            seq: 0,
            last_master: None,
            master_packets: 0,
            seq_gaps: 0,
            unexpected: 0,
        }
    }

    /// The corner at `wall`, every slot at `epoch`.
    fn corner(&self, structure: Structure, epoch: u8) -> Model {
        let x_obj = self.wall.raw() as i64;
        Model {
            slots: CORNER_Q14.map(|q| {
                let normal = UnitNormal::from_q14(q).unwrap_or(UnitNormal::MINUS_X);
                // n . (x_obj, 0, 0), um, rounded.
                let offset = Pos::from_raw(((q[0] as i64 * x_obj + (1 << 13)) >> 14) as i32);
                SurfaceSlot {
                    epoch,
                    surface: Some(Surface {
                        normal,
                        offset,
                        structure,
                    }),
                }
            }),
        }
    }

    pub fn ack(&self) -> Option<HelloAck> {
        self.ack
    }

    /// Takes the bytes the master sent during this period.
    #[inline(never)]
    pub fn receive(&mut self, bytes: &[u8]) {
        // Byte by byte: the board's `Decoder::read_with` is the one on the
        // measured path; a second chunked copy would only add flash.
        for &b in bytes {
            match self.decoder.push(b) {
                None => {}
                Some(Ok(Packet::HelloAck(a))) => self.ack = Some(a),
                Some(Ok(Packet::MasterToHost(m))) => {
                    if let Some(prev) = self.last_master {
                        if m.seq != prev.seq.wrapping_add(1) {
                            self.seq_gaps += 1;
                        }
                    }
                    self.last_master = Some(m);
                    self.master_packets += 1;
                }
                Some(_) => self.unexpected += 1,
            }
        }
    }

    /// The frame to send to the master at `now_us`, if any.
    #[inline(never)]
    pub fn send<'a>(&mut self, now_us: u32, out: &'a mut [u8; MAX_FRAME]) -> Option<&'a [u8]> {
        let packet = match (self.ack, self.last_master) {
            (Some(a), Some(m)) if a.accepted => {
                self.seq = self.seq.wrapping_add(1);
                let (structure, epoch) = if now_us < self.spring_from_us {
                    (Structure::Wall, 1)
                } else {
                    (Structure::Spring { k: self.spring_k }, 2)
                };
                Packet::HostToMaster(HostToMaster {
                    seq: self.seq,
                    t_echo_us: m.t_master_us,
                    feedback: Feedback::Model(self.corner(structure, epoch)),
                })
            }
            (Some(a), _) if a.accepted => return None,
            _ => {
                let due = self
                    .last_hello_us
                    .is_none_or(|t| now_us.wrapping_sub(t) >= HELLO_PERIOD_US);
                if !due {
                    return None;
                }
                self.last_hello_us = Some(now_us);
                Packet::Hello(Hello {
                    version: PROTOCOL_VERSION,
                    architecture: Architecture::ModelMediated,
                    params: self.params,
                })
            }
        };
        encode(&packet, out).ok()
    }
}
