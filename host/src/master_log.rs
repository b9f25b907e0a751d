//! The master log: one [`MasterLogRow`] per task packet that comes off the
//! master board, with the model most recently sent to it. Written next to
//! the haptic device (`mmt-host master-site --log`) or by the one-PC mode
//! (`mmt-host --master-log`); `hil-sim analyze` merges it with the host
//! log, so every master sample of a run is kept (the host acts only on the
//! newest packet of each read).

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use protocol::frame::Decoder;
use protocol::{Model, Packet};

use crate::log::{create_log, LogWriter, MasterLogRow};

pub struct MasterLog {
    w: LogWriter<BufWriter<File>, MasterLogRow>,
    row: MasterLogRow,
    /// Framed bytes from and to the board, for the one-PC mode, which
    /// hands the engine bytes rather than packets.
    from_board: Decoder,
    to_board: Decoder,
    /// Packets of the bytes at hand, kept between calls (no allocation per
    /// tick).
    packets: Vec<Packet>,
}

impl MasterLog {
    /// `None` without a path; an error naming the file if it cannot be
    /// created.
    pub fn create(path: Option<&Path>) -> Result<Option<Self>, String> {
        Ok(create_log::<MasterLogRow>(path)?.map(|w| Self {
            w,
            row: MasterLogRow::default(),
            from_board: Decoder::new(),
            to_board: Decoder::new(),
            packets: Vec::new(),
        }))
    }

    /// A packet from the board at `t` s on this host's clock: a task
    /// packet is a row.
    pub fn board_packet(&mut self, t: f64, p: &Packet) -> io::Result<()> {
        let Packet::MasterToHost(m) = p else {
            return Ok(());
        };
        self.row = MasterLogRow {
            t,
            seq: m.seq,
            t_master_us: m.t_master_us,
            architecture: Some(m.architecture),
            x_task: m.x_task.to_si(),
            f_task: m.f_task.to_si(),
            x_m: m.x_m.to_si(),
            v_m: m.v_m.to_si(),
            ..self.row
        };
        self.w.write(&self.row)
    }

    /// A packet sent to the board: a model is kept for the next rows.
    pub fn sent_packet(&mut self, p: &Packet) {
        let Packet::HostToMaster(h) = p else { return };
        (self.row.x_obj, self.row.k_obj) = match h.model {
            Model::NoObject => (None, None),
            Model::Wall { x_obj } => (Some(x_obj.to_si()), None),
            Model::Spring { x_obj, k } => (Some(x_obj.to_si()), Some(k.to_si())),
        };
        self.row.jump_epoch = Some(h.jump_epoch);
    }

    /// Framed bytes read from the board at `t` s.
    pub fn board_bytes(&mut self, t: f64, bytes: &[u8]) -> io::Result<()> {
        let mut packets = std::mem::take(&mut self.packets);
        self.from_board.feed(bytes, |r| packets.extend(r.ok()));
        let written = packets.iter().try_for_each(|p| self.board_packet(t, p));
        packets.clear();
        self.packets = packets;
        written
    }

    /// Framed bytes written to the board.
    pub fn sent_bytes(&mut self, bytes: &[u8]) {
        let mut packets = std::mem::take(&mut self.packets);
        self.to_board.feed(bytes, |r| packets.extend(r.ok()));
        for p in &packets {
            self.sent_packet(p);
        }
        packets.clear();
        self.packets = packets;
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.w.flush()
    }
}
