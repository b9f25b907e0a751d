//! Cycle counts of the tick (DWT CYCCNT), summarised once a second.

/// Tick cost over the current second.
#[derive(Debug, Clone, Copy, Default)]
pub struct CycleStats {
    sum: u64,
    max: u32,
    n: u32,
}

impl CycleStats {
    pub fn record(&mut self, cycles: u32) {
        self.sum += cycles as u64;
        self.max = self.max.max(cycles);
        self.n += 1;
    }

    /// Mean and maximum since the last call, then starts over.
    pub fn take(&mut self) -> (u32, u32) {
        let mean = if self.n == 0 {
            0
        } else {
            (self.sum / self.n as u64) as u32
        };
        let out = (mean, self.max);
        *self = Self::default();
        out
    }
}
