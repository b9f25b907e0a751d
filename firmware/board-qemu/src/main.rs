//! Master-board self-test on a Cortex-M4 under QEMU (mps2-an386).
//!
//! The real `firmware::Board` (encoders, `protocol` decoder, `MasterCore`,
//! `J^T`, PWM motors, framed replies) runs at 1 kHz from SysTick against a
//! simulated PHANToM-style device on a rail ([`plant`]) and a scripted host
//! ([`peer`]) over an in-memory UART. The operator's hand pulls the device
//! from free space 10 mm into a host-side wall, which the host then turns
//! into a 600 N/m spring. The run checks the physics (no force in free
//! space, contact force `Kp_m * penetration` on the wall and `k *
//! penetration` on the spring, no pass through the wall, the change of
//! model rendered without a force step), counts the instructions of every
//! tick with SysTick, and prints one line:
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
use firmware::emulated::{EmulatedEncoders, EmulatedPin, EmulatedPwm};
use firmware::kinematics::Phantom;
use hio::{failure, Line};
use hw::{Serial, MAX_DUTY};
use micromath::F32Ext;
use plant::{Plant, PlantParams};
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::MAX_FRAME;
use protocol::{Pos, SpringStiffness};

/// 3.5 simulated seconds at 1 kHz.
const TICKS: u32 = 3500;
/// From this tick the host's model is a spring of `SPRING_K` N/m at the
/// wall's surface (a change of structure, paper 4.2).
const SPRING_TICK: u32 = 2000;
const SPRING_K: u16 = 600;
const PERIOD_US: u32 = 1000;
/// Host-side wall, um from the home position along the rendered axis.
const WALL_UM: i32 = 15_000;
/// The hand's target ends this far beyond the wall, m.
const HAND_PAST_WALL: f32 = 0.010;
/// The hand starts moving at this time, s, at this speed, m/s.
const HAND_START: f32 = 0.2;
const HAND_SPEED: f32 = 0.05;
/// Steady contact is judged over the last this many ticks of each model.
const STEADY_TICKS: u32 = 200;
/// Plant integration steps per control period.
const SUBSTEPS: u32 = 10;
/// `t_move` of the session, ticks.
const T_MOVE_TICKS: u32 = MASTER_PARAMS.t_move.to_us() / PERIOD_US;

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
/// pins (the inverse of `firmware::board`'s documented mapping).
fn motor_torques(board: &mut MasterBoard) -> [f32; 3] {
    board.motors_mut().torques_unm().map(|t| t as f32 * 1e-6)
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

/// Nearest integer (micromath: no libm, no soft-float doubles).
fn round(x: f32) -> i32 {
    x.round() as i32
}

fn mn(f: f32) -> i32 {
    round(f * 1000.0)
}

fn um(x: f32) -> i32 {
    round(x * 1e6)
}

/// Instruction counts of the measured ticks.
struct Cost {
    sum: u64,
    max: u32,
    max_tick: u32,
    /// Counts of the ticks from `SPRING_TICK` on (the spring model).
    #[cfg(feature = "sections")]
    spring_sum: u64,
    /// Histogram of tick costs in 40-instruction bins.
    #[cfg(feature = "sections")]
    hist: [u32; 160],
}

impl Cost {
    fn new() -> Self {
        Self {
            sum: 0,
            max: 0,
            max_tick: 0,
            #[cfg(feature = "sections")]
            spring_sum: 0,
            #[cfg(feature = "sections")]
            hist: [0; 160],
        }
    }

    fn record(&mut self, k: u32, counts: u32) {
        self.sum += counts as u64;
        if counts > self.max {
            self.max = counts;
            self.max_tick = k;
        }
        #[cfg(feature = "sections")]
        {
            self.hist[(counts as usize).min(159)] += 1;
            if k >= SPRING_TICK {
                self.spring_sum += counts as u64;
            }
        }
    }

    fn outcome(&self) -> Outcome {
        Outcome {
            // 32-bit arithmetic (3500 ticks * < 25000 counts * 40 < 2^32): a
            // 64-bit division would link a ~1 KB library routine.
            instr_mean: (u32::try_from(self.sum)
                .unwrap_or(u32::MAX)
                .saturating_mul(meter::INSTR_PER_COUNT)
                .saturating_add(TICKS / 2))
                / TICKS,
            instr_max: self.max * meter::INSTR_PER_COUNT,
        }
    }

    #[cfg(feature = "sections")]
    fn print(&self) {
        Line::new()
            .str("slowest tick ")
            .u32(self.max_tick)
            .str(" instr=")
            .u32(self.max * meter::INSTR_PER_COUNT)
            .print();
        let mean = |sum: u64, n: u32| (sum as u32).saturating_mul(meter::INSTR_PER_COUNT) / n;
        Line::new()
            .str("mean instr wall_phase=")
            .u32(mean(self.sum - self.spring_sum, SPRING_TICK))
            .str(" spring_phase=")
            .u32(mean(self.spring_sum, TICKS - SPRING_TICK))
            .print();
        for (c, &n) in self.hist.iter().enumerate() {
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
}

/// Waits for the next SysTick period, runs one metered firmware tick and
/// returns its SysTick counts and the period count it ran in.
fn metered_tick(board: &mut MasterBoard, last: u32, k: u32) -> (u32, u32) {
    let now = wait_tick(last);
    if now != last.wrapping_add(1) {
        failure("a period was missed before tick ").u32(k).fail();
    }
    compiler_fence(Ordering::SeqCst);
    let c0 = meter::now();
    compiler_fence(Ordering::SeqCst);
    let r = firmware_tick(core::hint::black_box(&mut *board), k * PERIOD_US);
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
    (meter::elapsed(c0, c1), now)
}

/// Steady contact over a window of ticks: sums and range.
#[derive(Clone, Copy)]
struct Window {
    f_sum: f32,
    pen_sum: f32,
    hand_sum: f32,
    f_lo: f32,
    f_hi: f32,
}

/// Steady-contact means and tolerance (all printed by `sections`).
#[cfg_attr(not(feature = "sections"), allow(dead_code))]
struct Steady {
    f: f32,
    pen: f32,
    hand: f32,
    expected: f32,
    range: f32,
    tol: f32,
}

impl Window {
    const fn new() -> Self {
        Self {
            f_sum: 0.0,
            pen_sum: 0.0,
            hand_sum: 0.0,
            f_lo: f32::MAX,
            f_hi: f32::MIN,
        }
    }

    fn record(&mut self, f_axis: f32, pen: f32, hand: f32) {
        self.f_sum += f_axis;
        self.pen_sum += pen;
        self.hand_sum += hand;
        self.f_lo = self.f_lo.min(f_axis);
        self.f_hi = self.f_hi.max(f_axis);
    }

    /// Steady contact at `F = -k * penetration` (paper eq. 4 for the wall,
    /// `k = Kp_m`; the spring model for `k < Kp_m`), balanced by the hand.
    fn check(&self, what: &str, k: f32) -> Steady {
        let n = STEADY_TICKS as f32;
        let (f, pen, hand) = (self.f_sum / n, self.pen_sum / n, self.hand_sum / n);
        let expected = -k * pen;
        // 5 mN is about two PWM duty steps at the 0.14 m lever; 0.1% covers
        // the fixed-point J^T and the encoder quantisation.
        let tol = 0.001 * expected.abs() + 0.005;
        let range = self.f_hi - self.f_lo;
        if pen < 1e-4 || (f - expected).abs() > tol || (f + hand).abs() > tol || range > 0.01 {
            failure("steady contact on the ")
                .str(what)
                .str(": force ")
                .i32(mn(f))
                .str(" mN, k * penetration ")
                .i32(mn(expected))
                .str(" mN (penetration ")
                .i32(um(pen))
                .str(" um), hand ")
                .i32(mn(hand))
                .str(" mN, force range ")
                .i32(mn(range))
                .str(" mN")
                .fail();
        }
        Steady {
            f,
            pen,
            hand,
            expected,
            range,
            tol,
        }
    }
}

/// What the plant saw: free-space force, penetration, steady contact on
/// the wall and on the spring, and the force's steps at the change.
struct Physics {
    free_force_max: f32,
    free_ticks: u32,
    pen_max: f32,
    wall: Window,
    spring: Window,
    prev_f: f32,
    /// Largest change of force between two ticks while the change of
    /// model is rendered (`t_move` and as long again).
    change_step_max: f32,
}

impl Physics {
    fn new() -> Self {
        Self {
            free_force_max: 0.0,
            free_ticks: 0,
            pen_max: 0.0,
            wall: Window::new(),
            spring: Window::new(),
            prev_f: 0.0,
            change_step_max: 0.0,
        }
    }

    fn record(&mut self, k: u32, f_axis: f32, pen: f32, hand: f32) {
        if pen < -1e-4 {
            self.free_force_max = self.free_force_max.max(f_axis.abs());
            self.free_ticks += 1;
        }
        if k < SPRING_TICK {
            self.pen_max = self.pen_max.max(pen);
        }
        if (SPRING_TICK - STEADY_TICKS..SPRING_TICK).contains(&k) {
            self.wall.record(f_axis, pen, hand);
        }
        if k >= TICKS - STEADY_TICKS {
            self.spring.record(f_axis, pen, hand);
        }
        if (SPRING_TICK..SPRING_TICK + 2 * T_MOVE_TICKS).contains(&k) {
            self.change_step_max = self.change_step_max.max((f_axis - self.prev_f).abs());
        }
        self.prev_f = f_axis;
    }

    /// No force in free space, no pass through the wall, steady contact on
    /// the wall and on the spring, and no force step at the change.
    fn check(&self, kp: f32) -> (Steady, Steady) {
        // No force in free space (paper eq. 4: x_proxy = x_m off the object).
        const FREE_TOL: f32 = 0.005;
        if self.free_ticks < 300 || self.free_force_max > FREE_TOL {
            failure("free-space force up to ")
                .i32(mn(self.free_force_max))
                .str(" mN over ")
                .u32(self.free_ticks)
                .str(" ticks (limit 5 mN, at least 300 ticks)")
                .fail();
        }
        // The deepest penetration of the wall stays within 2 mm.
        if self.pen_max > 0.002 {
            failure("penetration reached ")
                .i32(um(self.pen_max))
                .str(" um")
                .fail();
        }
        let wall = self.wall.check("wall", kp);
        let spring = self.spring.check("spring", SPRING_K as f32);
        // Switched at once, the force would step by (Kp_m - k) times the
        // wall's penetration (2.3 N here); rendered as a jump it moves by
        // at most 1% of that per tick.
        let step_limit = 0.01 * (kp - SPRING_K as f32) * wall.pen;
        if self.change_step_max > step_limit {
            failure("the change to the spring stepped the force by ")
                .i32(mn(self.change_step_max))
                .str(" mN in one tick (limit ")
                .i32(mn(step_limit))
                .str(" mN)")
                .fail();
        }
        (wall, spring)
    }

    #[cfg(feature = "sections")]
    fn print(&self, w: &Steady, s: &Steady, f_task_mn: (i32, i32)) {
        let un = |x: f32| round(x * 1e6);
        Line::new()
            .str("physics free_ticks=")
            .u32(self.free_ticks)
            .str(" free_force_max_uN=")
            .i32(un(self.free_force_max))
            .str(" pen_max_um=")
            .i32(um(self.pen_max))
            .str(" change_step_max_uN=")
            .i32(un(self.change_step_max))
            .print();
        for (what, st, f_task) in [("wall", w, f_task_mn.0), ("spring", s, f_task_mn.1)] {
            Line::new()
                .str("physics ")
                .str(what)
                .str(" steady_force_uN=")
                .i32(un(st.f))
                .str(" k_pen_uN=")
                .i32(un(st.expected))
                .str(" hand_uN=")
                .i32(un(st.hand))
                .str(" range_uN=")
                .i32(un(st.range))
                .str(" pen_um=")
                .i32(um(st.pen))
                .str(" f_task_mN=")
                .i32(f_task)
                .print();
        }
    }
}

/// The world around the board: the device and hand, and the host.
struct Sim {
    plant: Plant,
    peer: peer::Peer,
    wall: f32,
    session_tick: Option<u32>,
    /// `F_task` the master sent at the end of the wall phase, mN.
    wall_f_task_mn: i32,
    /// The newest frame the host sent (for the `sections` profile).
    #[cfg(feature = "sections")]
    last_frame: [u8; MAX_FRAME],
    #[cfg(feature = "sections")]
    last_frame_len: usize,
}

impl Sim {
    fn new(cfg: &BoardConfig) -> Self {
        let Ok(plant) = Plant::new(cfg, PLANT) else {
            failure("the home pose is out of the arm's reach").fail();
        };
        Self {
            plant,
            peer: peer::Peer::new(
                MASTER_PARAMS,
                Pos::from_raw(WALL_UM),
                (SPRING_TICK * PERIOD_US, SpringStiffness::from_raw(SPRING_K)),
            ),
            wall: WALL_UM as f32 * 1e-6,
            session_tick: None,
            wall_f_task_mn: 0,
            #[cfg(feature = "sections")]
            last_frame: [0; MAX_FRAME],
            #[cfg(feature = "sections")]
            last_frame_len: 0,
        }
    }

    /// The motors act on the plant for the next period; the encoders read
    /// where it ends.
    fn step_plant(&mut self, board: &mut MasterBoard, k: u32, physics: &mut Physics) {
        let tau = motor_torques(board);
        let f_axis = self.plant.axis_force(tau);
        let y_hand = hand_position(k as f32 * 1e-3, self.wall);
        let pen = self.plant.y - self.wall;
        physics.record(k, f_axis, pen, self.plant.hand_force(y_hand));
        if self.plant.step(tau, y_hand, 1e-3, SUBSTEPS).is_err() {
            failure("the device left its workspace at tick ")
                .u32(k)
                .fail();
        }
        board.encoders_mut().counts = self.plant.counts();
    }

    /// The host reads what the master sent and answers for the next tick.
    fn exchange(&mut self, board: &mut MasterBoard, k: u32) {
        let mut bytes = [0u8; 128];
        let n = board.serial_mut().tx.pop(&mut bytes);
        self.peer.receive(&bytes[..n]);
        if self.session_tick.is_none() && self.peer.ack().is_some_and(|a| a.accepted) {
            self.session_tick = Some(k);
        }
        if k == SPRING_TICK - 1 {
            self.wall_f_task_mn = self.peer.last_master.map_or(0, |m| m.f_task.raw());
        }
        let mut frame = [0u8; MAX_FRAME];
        if let Some(f) = self.peer.send((k + 1) * PERIOD_US, &mut frame) {
            if board.serial_mut().rx.push(f) != f.len() {
                failure("serial receive buffer overflowed at tick ")
                    .u32(k)
                    .fail();
            }
            #[cfg(feature = "sections")]
            {
                self.last_frame_len = f.len();
                self.last_frame[..f.len()].copy_from_slice(f);
            }
        }
    }

    /// The session opened within the first few ticks; every master packet
    /// after the handshake arrived in order, nothing was refused on either
    /// side, and the round trip is one period.
    fn check_link(&self, board: &MasterBoard) {
        match self.session_tick {
            Some(k) if k < 5 => {}
            _ => failure("no accepted HelloAck in the first 5 ticks").fail(),
        }
        let peer = &self.peer;
        let refused = board.decoder().stats().bad();
        if peer.seq_gaps != 0 || peer.unexpected != 0 || refused != 0 {
            failure("link errors: master seq gaps ")
                .u32(peer.seq_gaps)
                .str(", unexpected packets ")
                .u32(peer.unexpected)
                .str(", frames refused by the board ")
                .u32(refused)
                .fail();
        }
        let rtt = board.core().telemetry().rtt_us;
        if rtt != Some(PERIOD_US) {
            failure("round trip is not one period: ")
                .i32(rtt.map_or(-1, |r| r as i32))
                .fail();
        }
    }

    /// The task sent to the host is the hand's push into the model (paper
    /// section 2.4): `F_task = Kp_m (x_m - x_proxy) = -F_m`, on the wall and
    /// on the spring. Returns both, mN.
    fn check_task(&self, wall: &Steady, spring: &Steady) -> (i32, i32) {
        let f_task = self.peer.last_master.map_or(0, |m| m.f_task.raw());
        for (f_task, s) in [(self.wall_f_task_mn, wall), (f_task, spring)] {
            if ((f_task as f32 * 1e-3) + s.f).abs() > s.tol {
                failure("F_task ")
                    .i32(f_task)
                    .str(" mN differs from the contact force ")
                    .i32(mn(-s.f))
                    .str(" mN")
                    .fail();
            }
        }
        (self.wall_f_task_mn, f_task)
    }
}

fn run(
    board: &mut MasterBoard,
    cfg: &BoardConfig,
    syst: &mut cortex_m::peripheral::SYST,
) -> Outcome {
    let kp = MASTER_PARAMS.kp_m.to_si() as f32;
    let mut sim = Sim::new(cfg);
    let mut cost = Cost::new();
    let mut physics = Physics::new();
    meter::start_1khz(syst);
    let mut last = SYSTICKS.load(Ordering::Relaxed);
    for k in 0..TICKS {
        let (counts, now) = metered_tick(board, last, k);
        last = now;
        cost.record(k, counts);
        sim.step_plant(board, k, &mut physics);
        sim.exchange(board, k);
    }
    #[cfg(feature = "sections")]
    if let Some(m) = sim.peer.last_master {
        sections::report(
            board,
            syst,
            TICKS * PERIOD_US,
            protocol::Packet::MasterToHost(m),
            &sim.last_frame[..sim.last_frame_len],
        );
    }
    sim.check_link(board);
    let (wall, spring) = physics.check(kp);
    let _f_task_mn = sim.check_task(&wall, &spring);
    #[cfg(feature = "sections")]
    {
        cost.print();
        physics.print(&wall, &spring, _f_task_mn);
    }
    cost.outcome()
}

/// The board under test, for the default configuration. Its state lives in
/// .bss like on a real board, so the static RAM figure covers it; it is
/// built in a frame of its own, which keeps `main`'s frame small (short
/// stack-relative instructions). The configuration is a constant here, so
/// its SI -> fixed-point conversions fold at compile time.
#[inline(never)]
fn master_board() -> &'static mut MasterBoard {
    let cfg = &BoardConfig::default();
    let board = cortex_m::singleton!(
        : MasterBoard = Board::from_config(
            cfg,
            Phantom::new(cfg),
            EmulatedEncoders::default(),
            [EmulatedPwm::new(MAX_DUTY); 3],
            Default::default(),
            Serial::new(),
        )
    );
    let Some(board) = board else {
        failure("board already constructed").fail()
    };
    board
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
    let board = master_board();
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
