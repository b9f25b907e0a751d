//! Choice of the model structure per contact (beyond
//! the paper's section 5 and conclusion): a rigid wall (the paper's model)
//! or a spring `k (x - x_obj)` estimated online by recursive least squares
//! with forgetting ([`crate::stiffness`], Ljung and Soderstrom 1983).
//!
//! Every contact begins as the paper's wall (placed by the detection). Once
//! the stiffness estimate is trusted (its standard deviation below
//! `spring_confidence` of its value) the structure of that object is chosen
//! once: `spring` always takes the spring, `auto` takes a wall above
//! `auto_threshold * Kp_m` (what the master can render) and a spring below,
//! with hysteresis against the choice of the previous contact. The choice is
//! not revisited until the next detection, so it never flips during one
//! contact; the change from wall to spring is a model jump for the master.

use crate::config::{Config, ModelChoice};
use crate::stiffness::{SpringEstimate, StiffnessEstimator, StiffnessSettings};

/// Fewest estimator updates before the structure is chosen.
pub const MIN_UPDATES: u32 = 150;

/// Under this many contact thresholds a touch is light: the master's spring
/// is renewed in the narrow band (little stored energy to disturb).
pub const LIGHT_TOUCH: f64 = 2.0;
/// Under a firmer push the renewal band is this many times wider.
pub const HEAVY_BAND: f64 = 4.0;

/// What one firm-contact sample did to the structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// Nothing decided or nothing changed.
    Unchanged,
    /// The object was just taken for a spring (a change of structure).
    BecameSpring,
    /// The object was just confirmed as a wall (no change of structure).
    StaysWall,
}

/// Structure selection and the spring estimate of the present object.
#[derive(Debug, Clone)]
pub struct ModelSelector {
    choice: ModelChoice,
    threshold: f64,
    hysteresis: f64,
    confidence: f64,
    est: StiffnessEstimator,
    /// Structure of the present object chosen.
    decided: bool,
    /// The present object is a spring.
    spring: bool,
    /// Whether the previous chosen object was a wall (hysteresis).
    previous_wall: Option<bool>,
    /// The spring sent to the master: the estimate at the choice, renewed
    /// only when the estimate leaves the band around it (every renewal
    /// costs the master a passive but felt change, see below).
    current: Option<SpringEstimate>,
    /// Relative band of that renewal (stiffness, and force at the present
    /// depth), and the force under which it applies, N.
    band: f64,
    light_force: f64,
    mount: f64,
    /// The master renders the change of structure over `t_move` (paper
    /// 4.2); renewals sent meanwhile join that jump. Time since the
    /// choice in firm contact, s.
    t_move: f64,
    since_choice: f64,
}

impl ModelSelector {
    pub fn new(cfg: &Config) -> Self {
        let mount = if cfg.tool_mount_stiffness > 0.0 {
            cfg.tool_mount_stiffness
        } else {
            f64::INFINITY
        };
        ModelSelector {
            choice: cfg.model,
            threshold: cfg.auto_threshold_n_per_m(),
            hysteresis: cfg.auto_hysteresis,
            confidence: cfg.spring_confidence,
            est: StiffnessEstimator::new(StiffnessSettings {
                forgetting: cfg.spring_forgetting,
                min_step: cfg.spring_min_step,
                mount_stiffness: mount,
                ..StiffnessSettings::default()
            }),
            decided: cfg.model == ModelChoice::Wall,
            spring: false,
            previous_wall: None,
            current: None,
            band: cfg.spring_update_band,
            light_force: LIGHT_TOUCH * cfg.f_threshold,
            mount,
            t_move: cfg.t_move,
            since_choice: 0.0,
        }
    }

    /// A detection: a new object with its surface at `x_obj`, a wall
    /// until its structure is chosen; the estimator starts again.
    pub fn on_detection(&mut self, x_obj: f64) {
        self.est.reset(x_obj);
        self.decided = self.choice == ModelChoice::Wall;
        self.spring = false;
    }

    /// A removal: no object.
    pub fn on_removal(&mut self) {
        self.decided = self.choice == ModelChoice::Wall;
        self.spring = false;
    }

    /// One sample in firm contact with the present object: arm position and
    /// velocity, m and m/s, contact force, N, time since the last, s. The wall model skips the estimator altogether,
    /// so the paper's experiments run unchanged.
    pub fn update(&mut self, (x_arm, v_arm): (f64, f64), f: f64, dt: f64) -> Choice {
        if self.choice == ModelChoice::Wall {
            return Choice::Unchanged;
        }
        self.est.update(x_arm, v_arm, f);
        // The master keeps a stiffness increase force-continuous by moving
        // its surface and ramps a decrease: both take energy out of the hand,
        // about (F^2 / 2k) times the relative change at force F. So the
        // spring is renewed only when the estimate leaves a band around it,
        // a band HEAVY_BAND times wider under a firm push,
        // except while the master still renders the change of structure.
        if let (true, Some(e), Some(sent)) = (self.spring, self.est.estimate(), self.current) {
            let x_tool = x_arm - f / self.mount;
            let force = |m: &SpringEstimate| m.k * (x_tool - m.x_obj).max(0.0);
            let f_sent = force(&sent);
            let off = ((e.k - sent.k).abs() / sent.k)
                .max((force(&e) - f_sent).abs() / f_sent.max(self.light_force));
            self.since_choice += dt;
            let joins_jump = self.since_choice < self.t_move;
            let band = if f > self.light_force && !joins_jump {
                HEAVY_BAND * self.band
            } else {
                self.band
            };
            if off > band {
                self.current = Some(e);
            }
        }
        if self.decided {
            return Choice::Unchanged;
        }
        let Some(e) = self.trusted() else {
            return Choice::Unchanged;
        };
        self.decided = true;
        let wall = match self.choice {
            ModelChoice::Spring => false,
            _ => {
                let band = match self.previous_wall {
                    Some(true) => 1.0 - self.hysteresis,
                    Some(false) => 1.0 + self.hysteresis,
                    None => 1.0,
                };
                e.k > self.threshold * band
            }
        };
        self.previous_wall = Some(wall);
        self.spring = !wall;
        self.current = Some(e);
        self.since_choice = 0.0;
        if wall {
            Choice::StaysWall
        } else {
            Choice::BecameSpring
        }
    }

    /// The estimate once it is trusted.
    fn trusted(&self) -> Option<SpringEstimate> {
        self.est
            .estimate()
            .filter(|e| e.updates >= MIN_UPDATES && self.est.k_sigma() < self.confidence * e.k)
    }

    /// The spring model of the present object, when it is one.
    pub fn spring(&self) -> Option<SpringEstimate> {
        self.current.filter(|_| self.spring)
    }

    /// The newest stiffness estimate (any structure), N/m.
    pub fn k_estimate(&self) -> Option<f64> {
        (self.choice != ModelChoice::Wall)
            .then(|| self.est.estimate())
            .flatten()
            .map(|e| e.k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Press an object of stiffness `k` (surface at 3 cm, rigid mount) from
    /// 0 to 1 cm deep and back over a second at 1 kHz, and return the
    /// choices made.
    fn press(sel: &mut ModelSelector, k: f64) -> Vec<Choice> {
        sel.on_detection(0.03);
        (0..1000)
            .map(|n| {
                let t = n as f64 * 1e-3;
                let w = std::f64::consts::PI;
                let depth = 0.005 * (1.0 - (w * t * 2.0).cos());
                let v = 0.005 * 2.0 * w * (w * t * 2.0).sin();
                sel.update((0.03 + depth, v), k * depth, 1e-3)
            })
            .filter(|c| *c != Choice::Unchanged)
            .collect()
    }

    fn selector(model: ModelChoice) -> ModelSelector {
        ModelSelector::new(&Config {
            model,
            tool_mount_stiffness: 0.0,
            ..Config::default()
        })
    }

    #[test]
    fn auto_takes_a_soft_object_for_a_spring_and_a_stiff_one_for_a_wall() {
        let mut sel = selector(ModelChoice::Auto);
        assert_eq!(press(&mut sel, 600.0), vec![Choice::BecameSpring]);
        let k = sel.spring().expect("a spring").k;
        assert!((k / 600.0 - 1.0).abs() < 0.03, "{k}");
        // 10x Kp_m: a wall, and never a spring.
        assert_eq!(press(&mut sel, 40_000.0), vec![Choice::StaysWall]);
        assert!(sel.spring().is_none());
    }

    #[test]
    fn the_wall_model_never_estimates() {
        let mut sel = selector(ModelChoice::Wall);
        assert!(press(&mut sel, 600.0).is_empty());
        assert!(sel.k_estimate().is_none() && sel.spring().is_none());
    }

    #[test]
    fn the_choice_has_hysteresis_between_contacts() {
        let cfg = Config::default();
        let threshold = cfg.auto_threshold_n_per_m();
        let mut sel = selector(ModelChoice::Auto);
        // From a wall, 0.9 of the threshold is still a wall (band 0.8).
        press(&mut sel, 2.0 * threshold);
        assert_eq!(press(&mut sel, 0.9 * threshold), vec![Choice::StaysWall]);
        // Below the band it is a spring; from a spring 1.1 stays a spring.
        assert_eq!(press(&mut sel, 0.5 * threshold), vec![Choice::BecameSpring]);
        assert_eq!(press(&mut sel, 1.1 * threshold), vec![Choice::BecameSpring]);
    }

    #[test]
    fn the_structure_does_not_flip_during_one_contact() {
        let mut sel = selector(ModelChoice::Auto);
        press(&mut sel, 600.0);
        // The same contact goes on against something far stiffer: still a
        // spring (its stiffness renewed), until the next detection.
        for n in 0..2000 {
            let depth = 0.01 + 1e-4 * (n as f64 * 0.01).sin();
            let c = sel.update((0.03 + depth, 0.0), 40_000.0 * depth, 1e-3);
            assert_eq!(c, Choice::Unchanged);
            assert!(sel.spring().is_some());
        }
    }
}
