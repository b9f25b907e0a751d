//! 16-bit hardware encoder counters extended to the `i32` joint counts the
//! core expects (timers in encoder mode are 16 bits wide on many MCUs and
//! can wrap between ticks on a fast joint).
//!
//! Each read takes the signed 16-bit difference to the previous raw value,
//! so the count is exact as long as a joint moves less than 2^15 counts
//! between two reads (32.7 M counts/s at 1 kHz: 15 rev/s at the default
//! 2^21 counts per revolution). The first raw value is count 0: the device
//! must be in its home pose at power-up.

use crate::board::Encoders;
use ::core::convert::Infallible;

/// One wrapping 16-bit counter extended to `i32`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CountExtender16 {
    last: u16,
    count: i32,
}

impl CountExtender16 {
    /// `raw` (the counter's value now) becomes count 0.
    pub const fn new(raw: u16) -> Self {
        Self {
            last: raw,
            count: 0,
        }
    }

    /// The extended count for the counter's value `raw` now.
    pub fn update(&mut self, raw: u16) -> i32 {
        let step = raw.wrapping_sub(self.last) as i16;
        self.last = raw;
        self.count = self.count.wrapping_add(step as i32);
        self.count
    }

    pub const fn count(&self) -> i32 {
        self.count
    }
}

/// The raw values of three hardware counters (a 32-bit timer contributes
/// its low 16 bits; the extension is the same).
pub trait RawCounters {
    fn raw(&mut self) -> [u16; 3];
}

/// Three extended counters as the core's [`Encoders`], each with a sign so
/// that positive counts are the joint's positive direction whatever way
/// the encoder is mounted.
pub struct ExtendedEncoders<R> {
    raw: R,
    ext: [CountExtender16; 3],
    invert: [bool; 3],
}

impl<R: RawCounters> ExtendedEncoders<R> {
    /// The counters' current values become count 0 (the home pose).
    pub fn new(mut raw: R, invert: [bool; 3]) -> Self {
        let r = raw.raw();
        Self {
            raw,
            ext: r.map(CountExtender16::new),
            invert,
        }
    }

    pub fn raw_mut(&mut self) -> &mut R {
        &mut self.raw
    }
}

impl<R: RawCounters> Encoders for ExtendedEncoders<R> {
    type Error = Infallible;

    fn read(&mut self) -> Result<[i32; 3], Infallible> {
        let r = self.raw.raw();
        let mut out = [0; 3];
        for j in 0..3 {
            let c = self.ext[j].update(r[j]);
            out[j] = if self.invert[j] { c.wrapping_neg() } else { c };
        }
        Ok(out)
    }
}
