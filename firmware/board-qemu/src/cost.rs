//! Instruction counts of the metered ticks: their mean and maximum (and,
//! with `sections`, a histogram and the mean of each phase).

#[cfg(feature = "sections")]
use crate::hio::Line;
use crate::meter;
#[cfg(feature = "sections")]
use crate::script::SPRING_TICK;
use crate::script::TICKS;

/// Figures of a passing run.
pub struct Outcome {
    pub instr_mean: u32,
    pub instr_max: u32,
}

/// Instruction counts of the measured ticks.
pub struct Cost {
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
    pub fn new() -> Self {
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

    pub fn record(&mut self, k: u32, counts: u32) {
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

    pub fn outcome(&self) -> Outcome {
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
    pub fn print(&self) {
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
