//! Master-board self-test on a Cortex-M4 under QEMU (mps2-an386).
//!
//! The real `firmware::Board` (encoders, `protocol` decoder, `MasterCore`,
//! `J^T`, PWM motors, framed replies) runs at 1 kHz from SysTick against a
//! simulated PHANToM-style device on a rail ([`plant`]) and a scripted host
//! ([`peer`]) over an in-memory UART. The operator's hand pulls the device
//! from free space 10 mm into a host-side wall. The run checks the physics
//! (no force in free space, contact force `Kp_m * penetration`, no pass
//! through the wall), counts the instructions of every tick with SysTick,
//! and prints one line:
//! `selftest ok ticks=.. instr_per_tick_mean=.. instr_per_tick_max=.. flash_bytes=.. ram_bytes=..`
//! then exits 0 (or prints `selftest FAILED: ...` and exits 1).
#![no_std]
#![no_main]

mod hio;
mod hw;
mod image;
mod meter;
mod peer;
mod plant;
#[cfg(feature = "sections")]
mod sections;
mod vectors;

use core::sync::atomic::{compiler_fence, AtomicU32, Ordering};
use cortex_m_rt::{entry, exception};
use firmware::board::{Board, BoardError, PwmDirMotors};
use firmware::config::BoardConfig;
use firmware::core::MasterCore;
use firmware::emulated::{EmulatedEncoders, EmulatedPin, EmulatedPwm};
use firmware::kinematics::Phantom;
use hio::{failure, Line};
use hw::{Serial, MAX_DUTY};
use plant::{Plant, PlantParams};
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::MAX_FRAME;
use protocol::Pos;

/// 2 simulated seconds at 1 kHz.
const TICKS: u32 = 2000;
const PERIOD_US: u32 = 1000;
/// Host-side wall, um from the home position along the rendered axis.
const WALL_UM: i32 = 15_000;
/// The hand's target ends this far beyond the wall, m.
const HAND_PAST_WALL: f32 = 0.010;
/// The hand starts moving at this time, s, at this speed, m/s.
const HAND_START: f32 = 0.2;
const HAND_SPEED: f32 = 0.05;
/// Steady contact is judged over the last this many ticks.
const STEADY_TICKS: u32 = 200;
/// Plant integration steps per control period.
const SUBSTEPS: u32 = 10;

const PLANT: PlantParams = PlantParams {
    mass: 0.4,
    b_device: 1.0,
    k_hand: 300.0,
    b_hand: 10.0,
};

type Motors = PwmDirMotors<EmulatedPwm, EmulatedPin>;
pub(crate) type MasterBoard = Board<Phantom, EmulatedEncoders, Motors, Serial>;

static SYSTICKS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    SYSTICKS.fetch_add(1, Ordering::Relaxed);
}

/// Waits until the SysTick count differs from `last`; returns it.
///
/// Busy-waits on RAM instead of sleeping in `wfi`: under `-icount` an idle
/// CPU lets virtual time run with the host's wall clock, which would make
/// the tick's phase (and a rare overrun) depend on the host's load. Busy,
/// virtual time is the instruction count and every run is identical.
fn wait_tick(last: u32) -> u32 {
    loop {
        let t = SYSTICKS.load(Ordering::Relaxed);
        if t != last {
            return t;
        }
    }
}

/// The measured region: exactly one firmware tick.
#[inline(never)]
fn firmware_tick(board: &mut MasterBoard, now_us: u32) -> Result<(), &'static str> {
    board.tick(now_us).map_err(|e| match e {
        BoardError::Encoder(_) => "encoder read failed",
        BoardError::Motor(_) => "motor drive failed",
        BoardError::Serial(_) => "serial transmit buffer overflowed",
    })
}

/// Joint torques (Nm) the motors produce, from the PWM duty and direction
/// pins (the inverse of `firmware::board`'s documented mapping:
/// `tau = duty / max_duty * torque_limit`, positive iff the pin is high).
fn motor_torques(board: &mut MasterBoard, limit: [f32; 3]) -> [f32; 3] {
    let (pwm, dir) = board.motors_mut().channels();
    let mut t = [0.0; 3];
    for j in 0..3 {
        let mag = pwm[j].duty as f32 / MAX_DUTY as f32 * limit[j];
        t[j] = if dir[j].high { mag } else { -mag };
    }
    t
}

fn hand_position(t: f32, wall: f32) -> f32 {
    let end = wall + HAND_PAST_WALL;
    ((t - HAND_START).max(0.0) * HAND_SPEED).min(end)
}

/// Figures of a passing run.
struct Outcome {
    instr_mean: u32,
    instr_max: u32,
}

fn mn(f: f32) -> i32 {
    plant::round(f * 1000.0)
}

fn um(x: f32) -> i32 {
    plant::round(x * 1e6)
}

fn run(
    board: &mut MasterBoard,
    cfg: &BoardConfig,
    syst: &mut cortex_m::peripheral::SYST,
) -> Outcome {
    let params = MASTER_PARAMS;
    let kp = params.kp_m.to_si() as f32;
    let wall = WALL_UM as f32 * 1e-6;
    let Ok(mut plant) = Plant::new(cfg, PLANT) else {
        failure("the home pose is out of the arm's reach").fail();
    };
    let mut peer = peer::Peer::new(params, Pos::from_raw(WALL_UM));

    let mut counts_sum: u64 = 0;
    let mut counts_max: u32 = 0;
    let mut counts_max_tick = 0u32;
    // Histogram of tick costs in 40-instruction bins (feature sections).
    #[cfg(feature = "sections")]
    let mut hist = [0u32; 160];
    let mut free_force_max: f32 = 0.0;
    let mut free_ticks = 0u32;
    let mut pen_max: f32 = 0.0;
    let (mut f_sum, mut pen_sum, mut hand_sum) = (0.0f32, 0.0f32, 0.0f32);
    let (mut f_lo, mut f_hi) = (f32::MAX, f32::MIN);
    let mut session_tick = None;
    let mut last_frame = [0u8; MAX_FRAME];
    let mut last_frame_len = 0;

    meter::start_1khz(syst);
    let mut last = SYSTICKS.load(Ordering::Relaxed);
    for k in 0..TICKS {
        let now = wait_tick(last);
        if now != last.wrapping_add(1) {
            failure("a period was missed before tick ").u32(k).fail();
        }
        last = now;
        let now_us = k * PERIOD_US;

        compiler_fence(Ordering::SeqCst);
        let c0 = meter::now();
        compiler_fence(Ordering::SeqCst);
        let r = firmware_tick(core::hint::black_box(&mut *board), now_us);
        compiler_fence(Ordering::SeqCst);
        let c1 = meter::now();
        compiler_fence(Ordering::SeqCst);
        if SYSTICKS.load(Ordering::Relaxed) != now {
            failure("firmware tick overran its 1 ms period at tick ")
                .u32(k)
                .fail();
        }
        if let Err(e) = r {
            failure(e).str(" at tick ").u32(k).fail();
        }
        let counts = meter::elapsed(c0, c1);
        counts_sum += counts as u64;
        if counts > counts_max {
            counts_max = counts;
            counts_max_tick = k;
        }
        #[cfg(feature = "sections")]
        {
            hist[(counts as usize).min(159)] += 1;
        }

        // The motors act on the plant for the next period.
        let tau = motor_torques(board, cfg.torque_limit);
        let f_axis = plant.axis_force(tau);
        let t = k as f32 * 1e-3;
        let y_hand = hand_position(t, wall);
        let pen = plant.y - wall;
        if pen < -1e-4 {
            free_force_max = free_force_max.max(f_axis.abs());
            free_ticks += 1;
        }
        pen_max = pen_max.max(pen);
        if k >= TICKS - STEADY_TICKS {
            f_sum += f_axis;
            pen_sum += pen;
            hand_sum += plant.hand_force(y_hand);
            f_lo = f_lo.min(f_axis);
            f_hi = f_hi.max(f_axis);
        }
        if plant.step(tau, y_hand, 1e-3, SUBSTEPS).is_err() {
            failure("the device left its workspace at tick ")
                .u32(k)
                .fail();
        }
        board.encoders_mut().counts = plant.counts();

        // The host reads what the master sent and answers for the next tick.
        let mut bytes = [0u8; 128];
        let n = board.serial_mut().tx.pop(&mut bytes);
        peer.receive(&bytes[..n]);
        if session_tick.is_none() && peer.ack().is_some_and(|a| a.accepted) {
            session_tick = Some(k);
        }
        let mut frame = [0u8; MAX_FRAME];
        if let Some(f) = peer.send(now_us + PERIOD_US, &mut frame) {
            if board.serial_mut().rx.push(f) != f.len() {
                failure("serial receive buffer overflowed at tick ")
                    .u32(k)
                    .fail();
            }
            last_frame_len = f.len();
            last_frame[..last_frame_len].copy_from_slice(f);
        }
    }
    #[cfg(feature = "sections")]
    if let Some(m) = peer.last_master {
        sections::report(
            board,
            syst,
            TICKS * PERIOD_US,
            protocol::Packet::MasterToHost(m),
            &last_frame[..last_frame_len],
        );
    }
    #[cfg(not(feature = "sections"))]
    let _ = (last_frame, last_frame_len);

    // The session opened within the first few ticks.
    match session_tick {
        Some(k) if k < 5 => {}
        _ => failure("no accepted HelloAck in the first 5 ticks").fail(),
    }
    // Link: every master packet after the handshake arrived in order,
    // nothing refused on either side, round trip = one period.
    if peer.seq_gaps != 0 || peer.unexpected != 0 || board.decoder().stats().bad() != 0 {
        failure("link errors: master seq gaps ")
            .u32(peer.seq_gaps)
            .str(", unexpected packets ")
            .u32(peer.unexpected)
            .str(", frames refused by the board ")
            .u32(board.decoder().stats().bad())
            .fail();
    }
    let tel = board.core().telemetry();
    if tel.rtt_us != Some(PERIOD_US) {
        failure("round trip is not one period: ")
            .i32(tel.rtt_us.map_or(-1, |r| r as i32))
            .fail();
    }
    // No force in free space (paper eq. 4: x_proxy = x_m off the object).
    const FREE_TOL: f32 = 0.005;
    if free_ticks < 300 || free_force_max > FREE_TOL {
        failure("free-space force up to ")
            .i32(mn(free_force_max))
            .str(" mN over ")
            .u32(free_ticks)
            .str(" ticks (limit 5 mN, at least 300 ticks)")
            .fail();
    }
    // The device never passes through the wall: the deepest penetration
    // stays within 2 mm.
    if pen_max > 0.002 {
        failure("penetration reached ")
            .i32(um(pen_max))
            .str(" um")
            .fail();
    }
    // Steady contact: F = -Kp_m * penetration (paper eq. 4), the hand's
    // push balances it, and the force has settled.
    let n = STEADY_TICKS as f32;
    let (f, pen, hand) = (f_sum / n, pen_sum / n, hand_sum / n);
    let expected = -kp * pen;
    // 5 mN is about two PWM duty steps at the 0.14 m lever; 0.1% covers
    // the fixed-point J^T and the encoder quantisation.
    let tol = 0.001 * expected.abs() + 0.005;
    if pen < 1e-4 || (f - expected).abs() > tol || (f + hand).abs() > tol || f_hi - f_lo > 0.01 {
        failure("steady contact: force ")
            .i32(mn(f))
            .str(" mN, Kp_m * penetration ")
            .i32(mn(expected))
            .str(" mN (penetration ")
            .i32(um(pen))
            .str(" um), hand ")
            .i32(mn(hand))
            .str(" mN, force range ")
            .i32(mn(f_hi - f_lo))
            .str(" mN")
            .fail();
    }
    // The task sent to the host is the hand's push into the model
    // (paper section 2.4): F_task = Kp_m (x_m - x_proxy) = -F_m.
    let f_task = peer.last_master.map_or(0, |m| m.f_task.raw());
    #[cfg(feature = "sections")]
    {
        Line::new()
            .str("slowest tick ")
            .u32(counts_max_tick)
            .str(" instr=")
            .u32(counts_max * meter::INSTR_PER_COUNT)
            .print();
        for (c, &n) in hist.iter().enumerate() {
            if n > 0 {
                Line::new()
                    .str("hist instr=")
                    .u32(c as u32 * meter::INSTR_PER_COUNT)
                    .str(" ticks=")
                    .u32(n)
                    .print();
            }
        }
    }
    #[cfg(not(feature = "sections"))]
    let _ = counts_max_tick;
    #[cfg(feature = "sections")]
    Line::new()
        .str("physics free_ticks=")
        .u32(free_ticks)
        .str(" free_force_max_uN=")
        .i32(plant::round(free_force_max * 1e6))
        .str(" pen_max_um=")
        .i32(um(pen_max))
        .str(" steady_force_uN=")
        .i32(plant::round(f * 1e6))
        .str(" kp_pen_uN=")
        .i32(plant::round(expected * 1e6))
        .str(" hand_uN=")
        .i32(plant::round(hand * 1e6))
        .str(" range_uN=")
        .i32(plant::round((f_hi - f_lo) * 1e6))
        .str(" pen_um=")
        .i32(um(pen))
        .str(" f_task_mN=")
        .i32(f_task)
        .print();
    if ((f_task as f32 * 1e-3) + f).abs() > tol {
        failure("F_task ")
            .i32(f_task)
            .str(" mN differs from the contact force ")
            .i32(mn(-f))
            .str(" mN")
            .fail();
    }
    Outcome {
        // 32-bit arithmetic (2000 ticks * < 25000 counts * 40 < 2^32): a
        // 64-bit division would link a ~1 KB library routine.
        instr_mean: (u32::try_from(counts_sum)
            .unwrap_or(u32::MAX)
            .saturating_mul(meter::INSTR_PER_COUNT)
            .saturating_add(TICKS / 2))
            / TICKS,
        instr_max: counts_max * meter::INSTR_PER_COUNT,
    }
}

#[entry]
fn main() -> ! {
    image::paint_stack();
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        failure("core peripherals already taken").fail()
    };
    let cal = meter::calibrate(&mut cp.SYST);
    if !cal.ok() {
        failure("SysTick does not count one per 40 instructions: ")
            .u32(cal.instructions)
            .str(" instructions took ")
            .u32(cal.counts)
            .str(" counts (run under -icount shift=0)")
            .fail()
    }

    let cfg = BoardConfig::default();
    let mut limit_unm = [0u32; 3];
    for (l, &t) in limit_unm.iter_mut().zip(&cfg.torque_limit) {
        *l = plant::round(t.abs() * 1e6).unsigned_abs();
    }
    let motors = PwmDirMotors::new(
        [EmulatedPwm::new(MAX_DUTY); 3],
        Default::default(),
        limit_unm,
    );
    let core = MasterCore::new(&cfg, Phantom::new(&cfg));
    // The board state lives in .bss like on a real board, so the static
    // RAM figure covers it.
    let Some(board) = cortex_m::singleton!(
        : MasterBoard = Board::new(core, EmulatedEncoders::default(), motors, Serial::new())
    ) else {
        failure("board already constructed").fail()
    };

    let o = run(board, &cfg, &mut cp.SYST);
    // Static RAM plus the deepest stack the run reached (painted stack).
    let ram = image::static_ram_bytes() + image::stack_peak_bytes();
    #[cfg(feature = "sections")]
    Line::new()
        .str("memory static_ram=")
        .u32(image::static_ram_bytes() as u32)
        .str(" stack_peak=")
        .u32(image::stack_peak_bytes() as u32)
        .str(" board_state=")
        .u32(core::mem::size_of::<MasterBoard>() as u32)
        .print();
    Line::new()
        .str("selftest ok ticks=")
        .u32(TICKS)
        .str(" instr_per_tick_mean=")
        .u32(o.instr_mean)
        .str(" instr_per_tick_max=")
        .u32(o.instr_max)
        .str(" flash_bytes=")
        .u32(image::flash_bytes() as u32)
        .str(" ram_bytes=")
        .u32(ram as u32)
        .print();
    hio::exit(true)
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    failure("panic").fail()
}
