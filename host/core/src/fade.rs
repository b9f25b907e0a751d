//! The bumpless offsets of task execution (paper section 4.3): a value that
//! fades to zero along a half cosine, so neither it nor its slope steps at
//! the start.

use crate::vec3::Vec3;

/// A value that fades from `start` to zero over `duration` s.
#[derive(Debug, Clone, Copy)]
pub struct Fade {
    start: f64,
    elapsed: f64,
    duration: f64,
}

impl Fade {
    /// Nothing to fade.
    pub const ZERO: Fade = Fade {
        start: 0.0,
        elapsed: 0.0,
        duration: 1.0,
    };

    /// A fade from `value` (0 if not finite) over `duration` s.
    pub fn start(value: f64, duration: f64) -> Fade {
        Fade {
            start: if value.is_finite() { value } else { 0.0 },
            elapsed: 0.0,
            duration: duration.max(1e-6),
        }
    }

    /// The value now.
    pub fn value(&self) -> f64 {
        if self.elapsed >= self.duration {
            0.0
        } else {
            let u = self.elapsed / self.duration;
            self.start * 0.5 * (1.0 + (std::f64::consts::PI * u).cos())
        }
    }

    /// Let `dt` s pass.
    pub fn advance(&mut self, dt: f64) {
        if self.elapsed < self.duration {
            self.elapsed += dt;
        }
    }
}

/// Three fades at once, one per axis of the device frame (or per slot).
#[derive(Debug, Clone, Copy)]
pub struct Fades(pub [Fade; 3]);

impl Fades {
    /// Nothing to fade.
    pub const ZERO: Fades = Fades([Fade::ZERO; 3]);

    /// Each component of `value` fades over `duration` s.
    pub fn start(value: Vec3, duration: f64) -> Fades {
        Fades(value.0.map(|v| Fade::start(v, duration)))
    }

    /// The values now.
    pub fn value(&self) -> Vec3 {
        Vec3(self.0.map(|f| f.value()))
    }

    /// Let `dt` s pass.
    pub fn advance(&mut self, dt: f64) {
        for f in &mut self.0 {
            f.advance(dt);
        }
    }
}
