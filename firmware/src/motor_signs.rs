//! Motor mounting signs: a joint whose motor pushes against the encoder's
//! positive direction gets its torque negated before the drive, so the
//! core's convention (torque positive in the direction of increasing
//! counts, see [`crate::board`]) holds on any wiring.

use crate::board::MotorDrive;

/// A [`MotorDrive`] with per-joint sign inversion.
pub struct SignedMotors<M> {
    inner: M,
    invert: [bool; 3],
}

impl<M: MotorDrive> SignedMotors<M> {
    pub fn new(inner: M, invert: [bool; 3]) -> Self {
        Self { inner, invert }
    }

    pub fn inner(&self) -> &M {
        &self.inner
    }

    pub fn inner_mut(&mut self) -> &mut M {
        &mut self.inner
    }
}

impl<M: MotorDrive> MotorDrive for SignedMotors<M> {
    type Error = M::Error;

    fn set_torques(&mut self, torques_unm: [i32; 3]) -> Result<(), M::Error> {
        let mut t = torques_unm;
        for (tj, &inv) in t.iter_mut().zip(self.invert.iter()) {
            if inv {
                *tj = tj.saturating_neg();
            }
        }
        self.inner.set_torques(t)
    }
}
