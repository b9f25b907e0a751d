//! Master-board self-test on a Cortex-M4 under QEMU (mps2-an386).
//!
//! The real `firmware::Board` (encoders, `protocol` decoder, `MasterCore`,
//! `J^T`, PWM motors, framed replies) runs at 1 kHz from SysTick against a
//! simulated PHANToM-style device on a rail ([`plant`]) and a scripted host
//! ([`peer`]) over an in-memory UART. The operator's hand pulls the device
//! from free space 10 mm into a host-side corner of three walls (the
//! proxy at their vertex, see [`peer`]), which the host then turns into
//! three 600 N/m springs (a jump of every surface). The run checks the physics (no force in free
//! space, contact force `Kp_m * penetration` on the wall and `k *
//! penetration` on the spring, no pass through the wall, the change of
//! model rendered without a force step), counts the instructions of every
//! tick with SysTick, and prints one line:
//! `selftest ok ticks=.. instr_per_tick_mean=.. instr_per_tick_max=.. flash_bytes=.. ram_bytes=..`
//! then exits 0 (or prints `selftest FAILED: ...` and exits 1).
#![no_std]
#![no_main]

mod cost;
mod hio;
mod hw;
mod image;
mod meter;
mod peer;
mod physics;
mod plant;
mod script;
#[cfg(feature = "sections")]
mod sections;
mod sim;
mod vectors;

use core::sync::atomic::{compiler_fence, AtomicU32, Ordering};
use cortex_m_rt::{entry, exception};
use cost::{Cost, Outcome};
use firmware::board::{Board, BoardError};
use firmware::config::BoardConfig;
use firmware::emulated::{EmulatedEncoders, EmulatedPwm};
use firmware::kinematics::Phantom;
use hio::{failure, Line};
use hw::{MasterBoard, Serial, MAX_DUTY};
use physics::Physics;
use protocol::defaults::MASTER_PARAMS;
use script::{PERIOD_US, TICKS};
use sim::Sim;

static SYSTICKS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    SYSTICKS.fetch_add(1, Ordering::Relaxed);
}

/// Feature `trace`: the ticks run back to back, without waiting for
/// SysTick, so an instruction trace (`profile.sh`) holds the ticks and not
/// the idle spinning between them (a million instructions a period under
/// `-icount shift=0`). Tick timing is then neither checked nor reported.
const BACK_TO_BACK: bool = cfg!(feature = "trace");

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

/// Waits for the next SysTick period, runs one metered firmware tick and
/// returns its SysTick counts and the period count it ran in.
fn metered_tick(board: &mut MasterBoard, last: u32, k: u32) -> (u32, u32) {
    let now = if BACK_TO_BACK {
        last.wrapping_add(1)
    } else {
        wait_tick(last)
    };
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
    if !BACK_TO_BACK && SYSTICKS.load(Ordering::Relaxed) != now {
        failure("firmware tick overran its 1 ms period at tick ")
            .u32(k)
            .fail();
    }
    if let Err(e) = r {
        failure(e).str(" at tick ").u32(k).fail();
    }
    (meter::elapsed(c0, c1), now)
}

/// The default device, without the 1-D special case's centering spring:
/// the scripted model is three surfaces, which hold the hand themselves.
fn config() -> BoardConfig {
    BoardConfig {
        centering: false,
        ..BoardConfig::default()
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
    // The in-memory UART: a static with a constant initialiser lives in
    // .bss, where building one at run time would zero its 2 x 128 bytes in
    // code.
    static mut UART: Serial = Serial::new();
    let cfg = &config();
    let board = cortex_m::singleton!(
        : MasterBoard = Board::from_config(
            cfg,
            Phantom::new(cfg),
            EmulatedEncoders::default(),
            [EmulatedPwm::new(MAX_DUTY); 3],
            Default::default(),
            // SAFETY: `singleton!` evaluates this at most once, so this is
            // the only reference to UART ever made.
            unsafe { &mut *core::ptr::addr_of_mut!(UART) },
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

    let cfg = config();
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
    if BACK_TO_BACK {
        Line::new().str("trace ok ticks=").u32(TICKS).print();
        hio::exit(true)
    }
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
