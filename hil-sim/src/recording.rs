//! A run's samples as an MCAP recording (`hil-sim run --mcap FILE`, and
//! `hil-sim realtime`'s `<id>.mcap` beside `<id>.csv`), through the host's
//! writer ([`host::mcap`]): the columns of [`Sample`] on the topics
//! `/master`, `/slave`, `/task`, `/model` and `/jumps`, time-stamped on the
//! run's clock (simulated time in lockstep), one message per tick on each.

use std::path::Path;

use host::mcap::{Layout, Recording};

use crate::trace::Sample;

/// The samples of a run.
pub static TRACE: Layout = Layout {
    row: "trace",
    prefix: "",
    time: "t_s",
    topics: &[
        (
            "/master",
            &[
                "x_hand_ref",
                "f_hand",
                "x_m_",
                "v_m_",
                "f_m_",
                "x_proxy",
                "watchdog",
            ],
        ),
        ("/task", &["x_task", "f_task"]),
        (
            "/model",
            &[
                "x_obj",
                "k_master",
                "k_estimate",
                "jump_rendering",
                "detections",
                "removals",
                "structure_changes",
            ],
        ),
    ],
    fallback: "/slave",
    jumps: &["detections", "removals", "structure_changes"],
};

/// Write `samples` as a recording at `path`.
pub fn write_file(path: &Path, samples: &[Sample]) -> Result<(), String> {
    let mut rec = Recording::create(path)?;
    let id = rec.add_stream::<Sample>(&TRACE)?;
    for s in samples {
        rec.write(id, s)?;
    }
    rec.finish()
}

/// The samples of the recording at `path`.
pub fn read_file(path: &Path) -> Result<Vec<Sample>, String> {
    host::mcap::read_rows(path, TRACE.row)
}
