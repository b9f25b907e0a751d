//! The master log: one [`MasterLogRow`] per task packet that comes off the
//! master board, with the model most recently sent to it. Written next to
//! the haptic device (`mmt-host master-site --log`) or by the one-PC mode
//! (`mmt-host --master-log`, from the packets the engine decoded), and
//! recorded by `--mcap`; `hil-sim analyze` merges it with the host log, so
//! every master sample of a run is kept (the host acts only on the newest
//! packet of each read).

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use protocol::{Feedback, HostToMaster, MasterToHost};
use slave_core::log::{create_log, LogWriter, MasterLogRow};
use slave_core::model::Model3;

/// The rows of the master log as packets come and go.
#[derive(Debug, Default)]
pub struct MasterRows {
    row: MasterLogRow,
}

impl MasterRows {
    /// A task packet from the board at `t` s on this host's clock: its row.
    pub fn task_packet(&mut self, t: f64, m: &MasterToHost) -> MasterLogRow {
        self.row = MasterLogRow {
            t,
            seq: m.seq,
            t_master_us: m.t_master_us,
            architecture: Some(m.architecture),
            x_task: m.x_task.x.to_si(),
            f_task: m.f_task.x.to_si(),
            x_m: m.x_m.x.to_si(),
            v_m: m.v_m.x.to_si(),
            ..self.row
        };
        self.row
    }

    /// A model packet sent to the board: its model is kept for the next
    /// rows.
    pub fn model_sent(&mut self, h: &HostToMaster) {
        if let Feedback::Model(m) = &h.feedback {
            let model = Model3::from_wire(m).along_x();
            self.row.x_obj = model.x_obj();
            self.row.k_obj = model.k_obj();
            self.row.jump_epoch = Some(m.jump_count());
        }
    }
}

/// The master log's CSV file.
pub struct MasterLog {
    w: LogWriter<BufWriter<File>, MasterLogRow>,
}

impl MasterLog {
    /// `None` without a path; an error naming the file if it cannot be
    /// created.
    pub fn create(path: Option<&Path>) -> Result<Option<Self>, String> {
        Ok(create_log::<MasterLogRow>(path)?.map(|w| Self { w }))
    }

    pub fn write(&mut self, row: &MasterLogRow) -> io::Result<()> {
        self.w.write(row)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.w.flush()
    }
}
