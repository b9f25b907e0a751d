//! Instruction cost of each part of the firmware tick, measured on copies
//! of the board's state after the self-test (feature `sections`).

use crate::hio::Line;
use crate::hw::MasterBoard;
use crate::meter::{self, INSTR_PER_COUNT};
use core::hint::black_box;
use cortex_m::peripheral::SYST;
use embedded_io::{Read, ReadReady, Write};
use firmware::board::MotorDrive;
use firmware::fixed::{div1000_round, sincos};
use firmware::kinematics::Kinematics;
use firmware::master::TickInput;
use protocol::frame::{encode, Decoder, Frame, CRC};
use protocol::Packet;

const REPS: u32 = 64;

/// Prints the mean instructions of `f` over `REPS` calls (loop overhead
/// included: a few instructions per call).
fn show(name: &str, mut f: impl FnMut()) {
    let t0 = meter::now();
    for _ in 0..REPS {
        f();
    }
    let t1 = meter::now();
    let instr = meter::counts_between(t0, t1) * INSTR_PER_COUNT / REPS;
    Line::new()
        .str("section ")
        .str(name)
        .str(" instr=")
        .u32(instr)
        .print();
}

/// `last_tx`: the newest packet the master sent; `last_rx`: the newest
/// frame (delimiter included) the host sent to the master.
pub fn report(
    board: &mut MasterBoard,
    syst: &mut SYST,
    now_us: u32,
    last_tx: Packet,
    last_rx: &[u8],
) {
    syst.disable_interrupt();
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    let counts = board.encoders_mut().counts;

    let mut kin = board.core().kinematics().clone();
    show("kinematics_forward", || {
        black_box(kin.forward(black_box(counts)));
    });
    show("kinematics_jt", || {
        black_box(kin.jt(black_box([1_000_000, -2_500_000, 300_000])));
    });
    show("sincos", || {
        black_box(sincos(black_box(0x1234_5678)));
    });
    show("div1000_round", || {
        black_box(div1000_round(black_box(-2_790_123)));
    });
    let mut core = board.core().clone();
    let mut t = now_us;
    show("core_tick_no_rx", || {
        t += 1000;
        black_box(core.tick(&TickInput {
            now_us: t,
            encoders: counts,
            rx: None,
        }));
    });
    geometry();
    let hello = Packet::Hello(protocol::Hello {
        version: protocol::PROTOCOL_VERSION,
        architecture: protocol::Architecture::ModelMediated,
        params: protocol::defaults::MASTER_PARAMS,
    });
    let mut fresh = board.core().clone();
    show("core_receive_hello", || {
        fresh.receive(t, Ok(black_box(hello)));
    });
    show("motors_set_torques", || {
        let m = board.motors_mut();
        let _ = black_box(m.set_torques(black_box([100_000, -2_000_000, 30_000])));
    });

    codec(last_tx, last_rx);
    serial_and_pipeline(board, now_us, last_tx, last_rx);
    // Last: it changes the board's model.
    turned_corner(board, now_us, last_rx);
}

/// The costliest tick the script does not play, on the board itself: the
/// hand inside all three surfaces, every slot jumps at once to a new
/// normal (the corner turned 120 deg about its axis, each slot taking the
/// next one's surface), so the tick turns three normals and builds new
/// geometry with the hand inside all of it. One whole `Board::tick`
/// (decode to reply), measured once: to one SysTick count, 40
/// instructions.
fn turned_corner(board: &mut MasterBoard, now_us: u32, last_rx: &[u8]) {
    use protocol::{Feedback, SurfaceSlot};
    let Some(Packet::HostToMaster(mut h)) = decode_frame(last_rx) else {
        return;
    };
    let Feedback::Model(m) = h.feedback else {
        return;
    };
    let mut turned = m;
    for (k, slot) in turned.slots.iter_mut().enumerate() {
        *slot = SurfaceSlot {
            epoch: m.slots[k].epoch.wrapping_add(1),
            surface: m.slots[(k + 1) % m.slots.len()].surface,
        };
    }
    h.feedback = Feedback::Model(turned);
    h.seq = h.seq.wrapping_add(1);
    board
        .serial_mut()
        .rx
        .push(Frame::encode(&Packet::HostToMaster(h)).as_bytes());
    let t0 = meter::now();
    let _ = black_box(board.tick(now_us + 1000));
    let t1 = meter::now();
    Line::new()
        .str("section board_tick_corner_turned_hand_inside instr=")
        .u32(meter::counts_between(t0, t1) * INSTR_PER_COUNT)
        .print();
}

/// What a change of the corner's normals costs: the three normals, the
/// free space without its lines and vertex (what a tick pays when the
/// hand is in free space), and whole (when the hand is already inside all
/// three surfaces and the proxy needs every line and the vertex at once).
fn geometry() {
    use firmware::spatial::{FreeSpace, Nm3, Surface, UnitNormal};
    let n = crate::peer::CORNER_Q14;
    let s: [Surface; 3] = core::array::from_fn(|k| Surface {
        normal: UnitNormal::from_q14(n[k]).unwrap_or(UnitNormal::MINUS_X),
        point: Nm3::ZERO,
    });
    show("unit_normal_from_q14", || {
        black_box(UnitNormal::from_q14(black_box(n[1])));
    });
    show("freespace_start_corner", || {
        black_box(FreeSpace::start(black_box(&s)));
    });
    show("freespace_new_corner", || {
        black_box(FreeSpace::new(black_box(&s)));
    });
    // The hand 0.7 mm beyond the vertex, on the axis: the proxy at the
    // vertex, and over two of the three surfaces on their line (what a
    // jump of the third asks, see `Surfaces::hand_along`).
    let mut space = FreeSpace::new(&s);
    let x = Nm3([700_000, 0, 0]);
    show("proxy_vertex_hinted", || {
        black_box(space.proxy_from(black_box(x), 0b111));
    });
    show("proxy_line_of_two_hinted", || {
        black_box(space.proxy_within(black_box(x), 0b110, 0b111));
    });
}

/// The frame codec's parts: encode, streaming decode, CRC, postcard.
fn codec(last_tx: Packet, last_rx: &[u8]) {
    show("frame_encode_master_to_host", || {
        let mut out = [0u8; protocol::frame::MAX_FRAME];
        black_box(encode(black_box(&last_tx), &mut out).map(|f| f.len()).ok());
    });
    show("decoder_feed_host_to_master", || {
        let mut d = Decoder::new();
        let mut ok = false;
        d.feed(black_box(last_rx), |r| ok = r.is_ok());
        black_box(ok);
    });
    show("frame_decode_host_to_master", || {
        let mut d = Decoder::new();
        for &b in black_box(last_rx) {
            black_box(d.push(b));
        }
    });
    // The same frame split into its data bytes and its delimiter.
    let (mut body_sum, mut delim_sum) = (0u32, 0u32);
    for _ in 0..REPS {
        let mut d = Decoder::new();
        let mut got = None;
        let t0 = meter::now();
        for &b in black_box(&last_rx[..last_rx.len() - 1]) {
            got = d.push(b).or(got);
        }
        let t1 = meter::now();
        got = d.push(black_box(0)).or(got);
        let t2 = meter::now();
        black_box(got);
        body_sum += meter::counts_between(t0, t1);
        delim_sum += meter::counts_between(t1, t2);
    }
    for (name, sum) in [
        ("decoder_push_data_bytes", body_sum),
        ("decoder_push_delimiter", delim_sum),
    ] {
        Line::new()
            .str("section ")
            .str(name)
            .str(" instr=")
            .u32(sum * INSTR_PER_COUNT / REPS)
            .print();
    }
    show("decoder_new", || {
        black_box(Decoder::new());
    });
    let mut d = Decoder::new();
    let mut i = 0u32;
    show("decoder_push_data_byte", || {
        i += 1;
        if i.is_multiple_of(32) {
            d.reset();
        }
        black_box(d.push(black_box(0x55)));
    });

    // The decoder's last two stages (after the streaming COBS decode):
    // CRC and postcard on the received packet's payload.
    let mut raw = [0u8; 64];
    let rx_packet = decode_frame(last_rx);
    let n = rx_packet
        .and_then(|p| postcard::to_slice(&p, &mut raw).ok().map(|s| s.len()))
        .unwrap_or(0);
    show("crc16_host_to_master_payload", || {
        black_box(CRC.checksum(black_box(&raw[..n])));
    });
    show("postcard_deserialize_host_to_master", || {
        black_box(postcard::take_from_bytes::<Packet>(black_box(&raw[..n])).ok());
    });
}

/// The simulated UART (the HAL's share of the tick), then the stages.
fn serial_and_pipeline(board: &mut MasterBoard, now_us: u32, last_tx: Packet, last_rx: &[u8]) {
    let mut enc = [0u8; 64];
    let m = postcard::to_slice(&last_tx, &mut enc)
        .map(|s| s.len())
        .unwrap_or(0);
    show("serial_rx_frame", || {
        let s = board.serial_mut();
        s.rx.push(last_rx);
        let mut buf = [0u8; 64];
        while s.read_ready().unwrap_or(false) {
            let n = s.read(&mut buf).unwrap_or(0);
            black_box(&buf[..n]);
        }
    });
    show("serial_tx_frame", || {
        let s = board.serial_mut();
        let _ = s.write_all(black_box(last_rx));
        let mut buf = [0u8; 64];
        black_box(s.tx.pop(&mut buf));
    });
    pipeline(board, now_us, last_tx, last_rx);
    Line::new()
        .str("section sizes master_to_host_payload_bytes=")
        .u32(m as u32)
        .str(" host_to_master_frame_bytes=")
        .u32(last_rx.len() as u32)
        .print();
}

/// The stages of `Board::tick` in order (as `firmware::board` does them),
/// each timed, on a copy of the core fed fresh host frames (next sequence
/// numbers) for `REPS` ticks; the stages add up to the whole tick.
fn pipeline(board: &mut MasterBoard, now_us: u32, last_tx: Packet, last_rx: &[u8]) {
    let Some(Packet::HostToMaster(h)) = decode_frame(last_rx) else {
        return;
    };
    let Packet::MasterToHost(m) = last_tx else {
        return;
    };
    let mut core = board.core().clone();
    let mut decoder = Decoder::new();
    const STAGES: usize = 7;
    let names = [
        "encoders_read",
        "serial_drain_decode",
        "core_receive",
        "core_tick",
        "motors_set_torques",
        "frame_encode",
        "serial_write",
    ];
    let mut sum = [0u32; STAGES];
    for i in 0..REPS {
        let t = now_us + (i + 1) * 1000;
        let reply = Packet::HostToMaster(protocol::HostToMaster {
            seq: h.seq.wrapping_add(i as u16 + 1),
            t_echo_us: m.t_master_us.wrapping_add(i * 1000),
            ..h
        });
        let frame = Frame::encode(&reply);
        board.serial_mut().rx.push(frame.as_bytes());
        let mut c = [0u32; STAGES + 1];
        c[0] = meter::now();
        let enc = black_box(board.encoders_mut().counts);
        c[1] = meter::now();
        let s = board.serial_mut();
        let mut got = None;
        while s.read_ready().unwrap_or(false) {
            let k = decoder
                .read_with(|room| s.read(room), |r| got = Some(r))
                .unwrap_or(0);
            if k == 0 {
                break;
            }
        }
        c[2] = meter::now();
        if let Some(r) = black_box(got) {
            core.receive(t, r);
        }
        c[3] = meter::now();
        let out = core.tick(&TickInput {
            now_us: t,
            encoders: enc,
            rx: None,
        });
        c[4] = meter::now();
        let _ = board.motors_mut().set_torques(out.torques);
        c[5] = meter::now();
        let mut tx = [0u8; protocol::frame::MAX_FRAME];
        let tx_len = match out.tx {
            Some(p) => protocol::frame::encode(&p, &mut tx).map_or(0, |f| f.len()),
            None => 0,
        };
        c[6] = meter::now();
        let _ = board.serial_mut().write_all(&tx[..tx_len]);
        c[7] = meter::now();
        for k in 0..STAGES {
            sum[k] += meter::counts_between(c[k], c[k + 1]);
        }
        let mut sink = [0u8; 64];
        board.serial_mut().tx.pop(&mut sink);
    }
    let mut total = 0;
    for (name, &s) in names.iter().zip(&sum) {
        let instr = s * INSTR_PER_COUNT / REPS;
        total += instr;
        Line::new()
            .str("stage ")
            .str(name)
            .str(" instr=")
            .u32(instr)
            .print();
    }
    Line::new().str("stage total instr=").u32(total).print();
}

/// The packet in a whole frame.
fn decode_frame(frame: &[u8]) -> Option<Packet> {
    let mut d = Decoder::new();
    let mut got = None;
    d.feed(frame, |r| got = r.ok());
    got
}
