//! The master device (paper section 5.1: about 0.4 kg, 1 N friction, low
//! impedance) constrained to the rendered axis by a [`Rail`].

use crate::rail::{OutOfReach, Pose, Rail};
use crate::real::Real;
use firmware::config::{check_range, OutOfRange};

/// Velocity after one step of `m dv/dt = f - friction` with Coulomb
/// friction `f_kin` and stiction `f_static` (>= `f_kin`).
///
/// A body at rest stays at rest while `|f| <= f_static`; a moving body is
/// stopped exactly at zero when the friction impulse would reverse it.
/// Without friction (`f_kin = 0`) this is a plain Euler step.
pub fn friction_step<R: Real>(v: R, f: R, m: R, dt: R, f_kin: R, f_static: R) -> R {
    if v == R::ZERO {
        if f.abs() <= f_static {
            return R::ZERO;
        }
        return v + dt * (f - f.signum() * f_kin) / m;
    }
    let v_new = v + dt * (f - v.signum() * f_kin) / m;
    if f_kin > R::ZERO && v_new.signum() != v.signum() {
        // Friction would reverse the motion within this step: stick, and
        // let the next step decide with the static limit.
        return R::ZERO;
    }
    v_new
}

/// Master device plant parameters (paper section 5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct MasterDeviceParams<R = f64> {
    /// Moving mass along the axis, kg (hand mass is added from the operator).
    pub mass: R,
    /// Coulomb friction, N.
    pub friction: R,
    /// Static friction, N (>= friction).
    pub friction_static: R,
    /// Viscous damping, Ns/m.
    pub damping: R,
    /// Start position along the axis, m.
    pub x0: R,
    /// Mechanical end stops at `+-travel`, m (inelastic).
    pub travel: R,
}

impl<R: Real> Default for MasterDeviceParams<R> {
    fn default() -> Self {
        Self {
            mass: R::of(0.4),
            friction: R::ONE,
            friction_static: R::ONE,
            damping: R::ZERO,
            x0: R::ZERO,
            travel: R::of(0.12),
        }
    }
}

impl<R: Real> MasterDeviceParams<R> {
    /// Refuse values the device model cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_range("mass", self.mass.to_f64(), 1e-3, 100.0)?;
        check_range("friction", self.friction.to_f64(), 0.0, 100.0)?;
        check_range("friction_static", self.friction_static.to_f64(), 0.0, 100.0)?;
        check_range("damping", self.damping.to_f64(), 0.0, 1e4)?;
        let travel = self.travel.to_f64();
        check_range("travel", travel, 0.001, 0.2)?;
        check_range("x0", self.x0.to_f64(), -travel, travel)
    }
}

/// The device left its reachable workspace at `x`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfWorkspace<R = f64> {
    pub x: R,
}

/// The master device on its rail. Joint angles come from the rail's
/// inverse kinematics of the 1-DOF position; the motor torques become the
/// axis force by virtual work, held over a control tick.
#[derive(Debug, Clone)]
pub struct MasterDevice<R = f64> {
    pub params: MasterDeviceParams<R>,
    pub rail: Rail<R>,
    /// Total moving mass (device + hand), kg.
    mass: R,
    /// Position along the axis from home, m, and velocity, m/s.
    pub x: R,
    pub v: R,
    pose: Pose<R>,
    /// Axis force of the motors, held over a control tick, N.
    pub f_motor: R,
}

impl<R: Real> MasterDevice<R> {
    pub fn new(
        params: MasterDeviceParams<R>,
        rail: Rail<R>,
        hand_mass: R,
    ) -> Result<Self, OutOfWorkspace<R>> {
        let pose = rail
            .pose_at(params.x0)
            .map_err(|OutOfReach| OutOfWorkspace { x: params.x0 })?;
        Ok(Self {
            params,
            rail,
            mass: params.mass + hand_mass,
            x: params.x0,
            v: R::ZERO,
            pose,
            f_motor: R::ZERO,
        })
    }

    /// Joint angles at the current position (updated by [`Self::update_joints`]).
    pub fn joints(&self) -> [R; 3] {
        self.pose.q
    }

    /// Recompute the joint angles for the current position.
    pub fn update_joints(&mut self) -> Result<(), OutOfWorkspace<R>> {
        self.pose = self
            .rail
            .pose_at(self.x)
            .map_err(|OutOfReach| OutOfWorkspace { x: self.x })?;
        Ok(())
    }

    /// Encoder counts at the current joint angles.
    pub fn encoder_counts(&self) -> [i32; 3] {
        self.rail.counts(&self.pose)
    }

    /// Axis force of joint torques `tau` (Nm) at the current pose, N.
    pub fn axis_force(&self, tau: [R; 3]) -> R {
        self.rail.axis_force(&self.pose, tau)
    }

    /// Set the motor torques (Nm) for the coming tick (no force at a
    /// singular pose, where the rail's Jacobian has no inverse).
    pub fn set_torques(&mut self, tau: [R; 3]) {
        let f = self.axis_force(tau);
        self.f_motor = if f.is_finite() { f } else { R::ZERO };
    }

    /// One physics substep with the hand force `f_hand`.
    pub fn step(&mut self, dt: R, f_hand: R) {
        let p = &self.params;
        let f = self.f_motor + f_hand - p.damping * self.v;
        self.v = friction_step(
            self.v,
            f,
            self.mass,
            dt,
            p.friction,
            p.friction_static.max(p.friction),
        );
        self.x += dt * self.v;
        let lim = p.travel;
        if self.x.abs() > lim {
            self.x = self.x.clamp(-lim, lim);
            self.v = R::ZERO;
        }
    }
}
