//! The signals some metrics need that a simulated run has and the logs of
//! a real run (`hil-sim analyze`) do not, and which metrics each is for.

use serde::Serialize;

/// A signal some metrics need that a simulated run has and the logs of a
/// real run (`hil-sim analyze`) do not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// The operator's hand force `f_hand`.
    HandForce,
    /// The true surface `x_env` of the environment.
    TrueSurface,
    /// The environment's true stiffness.
    TrueStiffness,
    /// The model rendered at the master (surface, stiffness, jump
    /// rendering), the board's internal state.
    RenderedModel,
    /// The master force `F_m` (the board sends it only as `-F_task`, which
    /// it equals in the model-mediated architecture, paper 2.4).
    MasterForce,
    /// The slave's count of model structure changes.
    StructureCount,
    /// The framed size of each packet.
    FrameBytes,
    /// Simulated time apart from the wall clock.
    SimulatedTime,
}

impl Input {
    /// Why a real run's logs lack it.
    pub fn why(self) -> &'static str {
        match self {
            Input::HandForce => "the operator's hand force is known only in simulation",
            Input::TrueSurface => "the true surface x_env is known only in simulation",
            Input::TrueStiffness => "the environment's stiffness is known only in simulation",
            Input::RenderedModel => {
                "the model rendered at the master (surface, stiffness, jump rendering) \
                 is the board's internal state; no log carries it"
            }
            Input::MasterForce => {
                "the board does not send F_m; only in the model-mediated architecture \
                 does it equal -F_task (paper 2.4), which the logs carry"
            }
            Input::StructureCount => "the slave's model structure changes are not logged",
            Input::FrameBytes => "the logs count packets, not their framed sizes",
            Input::SimulatedTime => "a real run has no simulated time apart from the wall clock",
        }
    }
}

/// The metrics (JSON keys) each [`Input`] is needed for; every other
/// metric comes from signals that every log has.
pub const NEEDS: &[(Input, &[&str])] = &[
    (Input::HandForce, &["force_scale_hand"]),
    (
        Input::TrueSurface,
        &[
            "objects_removed",
            "real_contacts",
            "detections_per_contact",
            "removals_per_removal",
            "detection_surface_error",
        ],
    ),
    (Input::TrueStiffness, &["true_stiffness"]),
    (
        Input::RenderedModel,
        &[
            "model_energy_jumps",
            "model_energy_updates",
            "spring_rendered_time",
        ],
    ),
    (
        Input::MasterForce,
        &[
            "stable",
            "free_space_force_rms",
            "force_scale",
            "contact_force_error_rms",
            "contact_force_oscillation",
            "felt_stiffness",
            "max_master_force",
            "max_force_rate",
            "saturation_max",
            "oscillation_rms_max",
        ],
    ),
    (Input::StructureCount, &["structure_changes"]),
    (
        Input::FrameBytes,
        &["frame_bytes_max_up", "frame_bytes_max_down"],
    ),
    (Input::SimulatedTime, &["sim_speed"]),
];

/// The metrics a run without the signals `missing` cannot give, each with
/// the reason (in key order of [`NEEDS`]).
pub fn not_available(missing: &[Input]) -> Vec<(&'static str, &'static str)> {
    NEEDS
        .iter()
        .filter(|(i, _)| missing.contains(i))
        .flat_map(|(i, keys)| keys.iter().map(move |k| (*k, i.why())))
        .collect()
}
