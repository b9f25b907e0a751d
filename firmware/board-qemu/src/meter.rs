//! SysTick as an instruction counter.
//!
//! Under `-icount shift=0` QEMU advances virtual time by 2^0 = 1 ns per
//! executed instruction, and the MPS2's SysTick runs on the 25 MHz core
//! clock (CLKSOURCE = 1), so one SysTick count is 40 ns = 40 instructions.
//! [`calibrate`] checks that factor at every run by timing a loop of
//! `subs; bne` (exactly 2 instructions per iteration) for two lengths: the
//! difference removes the fixed cost of the measurement itself.

use cortex_m::peripheral::{syst::SystClkSource, SYST};

/// Instructions per SysTick count under `-icount shift=0` (checked by [`calibrate`]).
pub const INSTR_PER_COUNT: u32 = 40;

/// Core clock of the MPS2 (SYSCLK), Hz.
pub const CORE_HZ: u32 = 25_000_000;

/// Current SysTick value (counts down).
#[inline(always)]
pub fn now() -> u32 {
    SYST::get_current()
}

/// Executes exactly `2 * n` instructions (`n >= 1`).
#[inline(always)]
fn spin(n: u32) {
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, {0}, #1",
            "bne 2b",
            inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

/// SysTick counts from reading `t0` to reading `t1` while it runs free
/// (reload 0xFF_FFFF, the calibration's and the section meters'): it counts
/// down and wraps in 24 bits.
#[inline(always)]
pub fn counts_between(t0: u32, t1: u32) -> u32 {
    t0.wrapping_sub(t1) & 0x00FF_FFFF
}

#[inline(never)]
fn counts_for(n: u32) -> u32 {
    let t0 = now();
    spin(n);
    let t1 = now();
    counts_between(t0, t1)
}

/// Outcome of [`calibrate`].
pub struct Calibration {
    /// Instructions added by the second loop length.
    pub instructions: u32,
    /// SysTick counts they took.
    pub counts: u32,
}

impl Calibration {
    /// True when the counts match [`INSTR_PER_COUNT`] within one count of
    /// quantisation at each end.
    pub fn ok(&self) -> bool {
        let expected = self.instructions / INSTR_PER_COUNT;
        self.counts.abs_diff(expected) <= 2
    }
}

/// Times two known instruction sequences with SysTick free-running over
/// its full 24-bit range (no wrap within a measurement).
pub fn calibrate(syst: &mut SYST) -> Calibration {
    syst.disable_interrupt();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
    const N1: u32 = 10_000;
    const N2: u32 = 210_000;
    let c1 = counts_for(N1);
    let c2 = counts_for(N2);
    syst.disable_counter();
    Calibration {
        instructions: 2 * (N2 - N1),
        counts: c2.wrapping_sub(c1),
    }
}

/// SysTick counts from reading `c0` to reading `c1` within one 1 kHz
/// period. SysTick raises its exception on reaching 0, holds 0 for one
/// count, then reloads: a period reads 0, RELOAD, RELOAD - 1, ..., 1.
pub fn elapsed(c0: u32, c1: u32) -> u32 {
    let pos = |c: u32| if c == 0 { 0 } else { RELOAD + 1 - c };
    pos(c1).wrapping_sub(pos(c0))
}

/// Reload value of the 1 kHz tick.
const RELOAD: u32 = CORE_HZ / 1000 - 1;

/// Starts the 1 kHz control tick: SysTick reloads every `CORE_HZ / 1000`
/// counts and raises its exception.
pub fn start_1khz(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}
