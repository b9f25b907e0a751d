//! Anti-replay window of RFC 4303 section 3.4.3: the highest counter
//! accepted so far and a bitmap of the `WIDTH` counters at and below it.
//! A counter above the top is new; one inside the window is new if its bit
//! is clear; one below the window is too old. The caller checks first and
//! marks a counter only after its datagram authenticated, so a forged
//! datagram never moves the window.

/// Counters the window spans: 1024 datagrams are 1.02 s at 1 kHz, so
/// reordering by up to a second is still accepted.
pub const WIDTH: u64 = 1024;
const WORDS: usize = (WIDTH / 64) as usize;

/// Why a counter was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// Seen before, inside the window.
    Duplicate,
    /// Below the window (or 0, which no sealed datagram carries).
    TooOld,
}

/// Bit `c % WIDTH` records counter `c`, for `top - WIDTH < c <= top`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplayWindow {
    top: u64,
    bits: [u64; WORDS],
}

impl Default for ReplayWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl ReplayWindow {
    /// Nothing received yet.
    pub fn new() -> Self {
        ReplayWindow {
            top: 0,
            bits: [0; WORDS],
        }
    }

    /// Highest counter marked so far (0: none).
    pub fn top(&self) -> u64 {
        self.top
    }

    fn bit(c: u64) -> (usize, u64) {
        let i = c % WIDTH;
        ((i / 64) as usize, 1u64 << (i % 64))
    }

    /// Would `counter` be new? Changes nothing.
    pub fn check(&self, counter: u64) -> Result<(), Refused> {
        if counter == 0 {
            return Err(Refused::TooOld);
        }
        if counter > self.top {
            return Ok(());
        }
        if self.top - counter >= WIDTH {
            return Err(Refused::TooOld);
        }
        let (w, m) = Self::bit(counter);
        if self.bits[w] & m != 0 {
            Err(Refused::Duplicate)
        } else {
            Ok(())
        }
    }

    /// Mark `counter` received (after [`check`](Self::check) passed and
    /// the datagram authenticated).
    pub fn mark(&mut self, counter: u64) {
        if self.check(counter).is_err() {
            return;
        }
        if counter > self.top {
            if counter - self.top >= WIDTH {
                self.bits = [0; WORDS];
            } else {
                for c in self.top + 1..=counter {
                    let (w, m) = Self::bit(c);
                    self.bits[w] &= !m;
                }
            }
            self.top = counter;
        }
        let (w, m) = Self::bit(counter);
        self.bits[w] |= m;
    }
}
