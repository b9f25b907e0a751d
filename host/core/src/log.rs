//! The log schema: what `mmt-host` records, one [`LogRow`] per tick in the
//! `--log` CSV, one [`MasterLogRow`] per master task packet in the master
//! log, and one [`Summary`] at exit (stderr line for people, `--summary`
//! JSON for programs), with the CSV reading and writing of those rows. The
//! columns are the fields, by serde; hil-sim reads the same files through
//! these same types.

use std::fmt;
use std::io::{self, Write};
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::executor::Mode;
use crate::model::{Model3, SurfaceModel, MAX_SURFACES};
use crate::vec3::Vec3;
use protocol::Architecture;

/// One tick of the CSV log. SI units; an empty field means "none" (no
/// slave state yet, master link down, no object, controller not stepped).
/// Numbers are written in the shortest form that reads back to the same
/// bits; booleans are 0/1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// Host clock, s.
    pub t: f64,
    /// Newest slave state: position m, velocity m/s, sensor force N.
    pub x_s: Option<f64>,
    pub v_s: Option<f64>,
    pub f_sensor: Option<f64>,
    /// Actuator force commanded this tick, N.
    pub f_cmd: f64,
    /// Master task and state acted on (after the delay); `None` = link down.
    pub x_task: Option<f64>,
    pub f_task: Option<f64>,
    pub x_m: Option<f64>,
    pub v_m: Option<f64>,
    /// Architecture of the master packet acted on (`None` = link down).
    #[serde(with = "arch_name")]
    pub architecture: Option<Architecture>,
    /// Age of the master packet acted on: from its arrival at this host to
    /// this tick, us (the artificial `delay_up` plus the wait for the
    /// tick). Its master state is that of `t - master_age_us` (one PC; two
    /// sites add the link's one-way delay).
    pub master_age_us: Option<u64>,
    /// The board's clock stamp of that packet, us (wraps): the spacing of
    /// the master's samples on its own clock.
    pub t_master_us: Option<u32>,
    /// Surface `x_obj` of the slave's model of the object, m; `None` = no
    /// object.
    pub x_obj: Option<f64>,
    /// Stiffness of the slave's spring model, N/m; `None` = a wall or no
    /// object.
    pub k_obj: Option<f64>,
    pub jump_epoch: u8,
    /// The control law this tick; `None` (`off`) = not stepped (slave silent).
    #[serde(with = "mode_name")]
    pub mode: Option<Mode>,
    pub x_cmd: Option<f64>,
    pub f_e_filtered: Option<f64>,
    #[serde(with = "bit")]
    pub in_contact: bool,
    pub detections: u32,
    pub removals: u32,
    #[serde(with = "bit")]
    pub master_session: bool,
    #[serde(with = "bit")]
    pub slave_session: bool,
    pub master_in: u64,
    pub master_out: u64,
    pub master_bad: u32,
    pub master_lost: u32,
    pub slave_in: u64,
    pub slave_out: u64,
    pub slave_bad: u32,
    pub slave_lost: u32,
    /// Round trip seen by the host, us (the engine's `LinkStats::rtt_us`):
    /// from when the echoed master packet counts as sent (its stamp on
    /// this clock, at most its arrival) to the echo's release.
    pub rtt_us: Option<u64>,
    /// Two sites only (`slave-site`; empty in the one-PC mode and before
    /// the first clock probe came back): the link's clock estimate (the
    /// NTP on-wire method, RFC 5905 section 8), us. Offset = master site
    /// clock minus slave site clock.
    pub link_offset_us: Option<f64>,
    /// Filtered (smallest) round trip of the link, us.
    pub link_round_trip_us: Option<f64>,
    /// One-way delays of the newest probe, slave to master site and back, us.
    pub link_delay_out_us: Option<f64>,
    pub link_delay_back_us: Option<f64>,
    /// Offset jitter over the filter window, us.
    pub link_jitter_us: Option<f64>,
    /// The slave's 3-D model, slot by slot (`s0_` to `s2_`): the surface's
    /// outward unit normal, its offset `n . p` m (free space is
    /// `n . x >= offset`; 1-D: `-x_obj`), a spring's stiffness N/m (empty:
    /// a wall), all empty for a free slot; the slot's jump epoch; and
    /// whether the command is under force control along its normal (hybrid
    /// execution).
    #[serde(default)]
    pub s0_nx: Option<f64>,
    #[serde(default)]
    pub s0_ny: Option<f64>,
    #[serde(default)]
    pub s0_nz: Option<f64>,
    #[serde(default)]
    pub s0_offset: Option<f64>,
    #[serde(default)]
    pub s0_k: Option<f64>,
    #[serde(default)]
    pub s0_epoch: u8,
    #[serde(default, with = "bit")]
    pub s0_force: bool,
    #[serde(default)]
    pub s1_nx: Option<f64>,
    #[serde(default)]
    pub s1_ny: Option<f64>,
    #[serde(default)]
    pub s1_nz: Option<f64>,
    #[serde(default)]
    pub s1_offset: Option<f64>,
    #[serde(default)]
    pub s1_k: Option<f64>,
    #[serde(default)]
    pub s1_epoch: u8,
    #[serde(default, with = "bit")]
    pub s1_force: bool,
    #[serde(default)]
    pub s2_nx: Option<f64>,
    #[serde(default)]
    pub s2_ny: Option<f64>,
    #[serde(default)]
    pub s2_nz: Option<f64>,
    #[serde(default)]
    pub s2_offset: Option<f64>,
    #[serde(default)]
    pub s2_k: Option<f64>,
    #[serde(default)]
    pub s2_epoch: u8,
    #[serde(default, with = "bit")]
    pub s2_force: bool,
    /// The y and z of the tool, the wrist force, the task and the hand (the
    /// columns `x_s`, `f_sensor`, `x_task`, `f_task`, `x_m` hold their x).
    #[serde(default)]
    pub x_s_y: Option<f64>,
    #[serde(default)]
    pub x_s_z: Option<f64>,
    #[serde(default)]
    pub f_sensor_y: Option<f64>,
    #[serde(default)]
    pub f_sensor_z: Option<f64>,
    #[serde(default)]
    pub x_task_y: Option<f64>,
    #[serde(default)]
    pub x_task_z: Option<f64>,
    #[serde(default)]
    pub f_task_y: Option<f64>,
    #[serde(default)]
    pub f_task_z: Option<f64>,
    #[serde(default)]
    pub x_m_y: Option<f64>,
    #[serde(default)]
    pub x_m_z: Option<f64>,
}

impl LogRow {
    /// The slot columns from the model and the slots under force control.
    pub fn set_surfaces(&mut self, m: &Model3, force_slots: [bool; MAX_SURFACES]) {
        (self.s0_force, self.s1_force, self.s2_force) =
            (force_slots[0], force_slots[1], force_slots[2]);
        let cols = [
            (&mut self.s0_nx, &mut self.s0_ny, &mut self.s0_nz),
            (&mut self.s1_nx, &mut self.s1_ny, &mut self.s1_nz),
            (&mut self.s2_nx, &mut self.s2_ny, &mut self.s2_nz),
        ];
        for (slot, (nx, ny, nz)) in m.slots.iter().zip(cols) {
            let n = slot.surface.map(|s| s.normal.0);
            (*nx, *ny, *nz) = (n.map(|n| n[0]), n.map(|n| n[1]), n.map(|n| n[2]));
        }
        let rest = [
            (&mut self.s0_offset, &mut self.s0_k, &mut self.s0_epoch),
            (&mut self.s1_offset, &mut self.s1_k, &mut self.s1_epoch),
            (&mut self.s2_offset, &mut self.s2_k, &mut self.s2_epoch),
        ];
        for (slot, (offset, k, epoch)) in m.slots.iter().zip(rest) {
            *offset = slot.surface.map(|s| s.offset_m);
            *k = slot.surface.and_then(|s| s.k_obj);
            *epoch = slot.epoch;
        }
    }

    /// The slots' surfaces as logged: normal, offset m, spring stiffness
    /// N/m, and each slot's epoch.
    pub fn surfaces(&self) -> Model3 {
        let cols = [
            (
                self.s0_nx,
                self.s0_ny,
                self.s0_nz,
                self.s0_offset,
                self.s0_k,
                self.s0_epoch,
            ),
            (
                self.s1_nx,
                self.s1_ny,
                self.s1_nz,
                self.s1_offset,
                self.s1_k,
                self.s1_epoch,
            ),
            (
                self.s2_nx,
                self.s2_ny,
                self.s2_nz,
                self.s2_offset,
                self.s2_k,
                self.s2_epoch,
            ),
        ];
        let mut m = Model3::default();
        for (slot, (nx, ny, nz, offset, k_obj, epoch)) in m.slots.iter_mut().zip(cols) {
            slot.epoch = epoch;
            slot.surface = match (nx, ny, nz, offset) {
                (Some(x), Some(y), Some(z), Some(offset_m)) => Some(SurfaceModel {
                    normal: Vec3::new(x, y, z),
                    offset_m,
                    k_obj,
                }),
                _ => None,
            };
        }
        m
    }
}

/// One task packet of the master board in the master log (`mmt-host
/// --master-log`, or `mmt-host master-site --log`): the master's state when
/// it came off the haptic device, on the clock of the PC that wrote it (at the master site, the
/// clock whose offset the slave site logs as `link_offset_us`), and the
/// newest model sent to the board by then. SI units.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MasterLogRow {
    /// Clock of the writing PC when the packet came off the board, s.
    pub t: f64,
    pub seq: u16,
    /// The board's own clock stamp, us (wraps).
    pub t_master_us: u32,
    #[serde(with = "arch_name")]
    pub architecture: Option<Architecture>,
    pub x_task: f64,
    pub f_task: f64,
    pub x_m: f64,
    pub v_m: f64,
    /// Newest model sent to the board: `x_obj` m (`None` = no object),
    /// spring stiffness N/m (`None` = a wall), jump epoch (`None` = no
    /// model sent yet).
    pub x_obj: Option<f64>,
    pub k_obj: Option<f64>,
    pub jump_epoch: Option<u8>,
}

/// A row type of a CSV log: its header is derived from its fields.
pub trait CsvRow: Serialize + DeserializeOwned + Default {
    /// The header row (no line end).
    fn csv_header() -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        // Serializing into memory cannot fail.
        let _ = w.serialize(Self::default());
        let bytes = w.into_inner().unwrap_or_default();
        let text = String::from_utf8_lossy(&bytes);
        text.lines().next().unwrap_or_default().to_owned()
    }

    /// Column index of the field `name`, for readers of raw rows.
    fn column(name: &str) -> Option<usize> {
        Self::csv_header().split(',').position(|c| c == name)
    }
}

impl CsvRow for LogRow {}
impl CsvRow for MasterLogRow {}

/// `None` = empty, else the architecture's name.
mod arch_name {
    use protocol::Architecture;
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(a: &Option<Architecture>, s: S) -> Result<S::Ok, S::Error> {
        match a {
            Some(a) => s.serialize_str(a.name()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Architecture>, D::Error> {
        match Option::<String>::deserialize(d)? {
            None => Ok(None),
            Some(s) if s.is_empty() => Ok(None),
            Some(s) => s.parse().map(Some).map_err(D::Error::custom),
        }
    }
}

/// `None` = `off`, else the law's name.
mod mode_name {
    use super::Mode;
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(m: &Option<Mode>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match m {
            None => "off",
            Some(Mode::Position) => "position",
            Some(Mode::Force) => "force",
            Some(Mode::Hold) => "hold",
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Mode>, D::Error> {
        match String::deserialize(d)?.as_str() {
            "off" => Ok(None),
            "position" => Ok(Some(Mode::Position)),
            "force" => Ok(Some(Mode::Force)),
            "hold" => Ok(Some(Mode::Hold)),
            other => Err(D::Error::custom(format!(
                "mode `{other}` is not off, position, force or hold"
            ))),
        }
    }
}

/// Booleans as 0/1, as spreadsheet users expect.
pub mod bit {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(b: &bool, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(u8::from(*b))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
        match u8::deserialize(d)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(D::Error::custom(format!("`{v}` is not 0 or 1"))),
        }
    }
}

/// A `--log` file writer, buffered, header written; `None` without a path.
pub fn create_log<R: CsvRow>(
    path: Option<&Path>,
) -> Result<Option<LogWriter<io::BufWriter<std::fs::File>, R>>, String> {
    let Some(path) = path else {
        return Ok(None);
    };
    let f = std::fs::File::create(path)
        .map_err(|e| format!("cannot create the log {}: {e}", path.display()))?;
    LogWriter::new(io::BufWriter::with_capacity(1 << 16, f))
        .map(Some)
        .map_err(|e| format!("cannot write the log {}: {e}", path.display()))
}

/// A `--log` file as it is written: the header, then a row per tick (or
/// per relayed packet).
pub struct LogWriter<W: Write, R: CsvRow = LogRow> {
    csv: csv::Writer<W>,
    row: std::marker::PhantomData<R>,
}

impl<W: Write, R: CsvRow> LogWriter<W, R> {
    /// Write the header at once, so even a log without ticks names its
    /// columns.
    pub fn new(w: W) -> io::Result<Self> {
        let mut csv = csv::WriterBuilder::new().has_headers(false).from_writer(w);
        csv.write_record(R::csv_header().split(','))?;
        Ok(Self {
            csv,
            row: std::marker::PhantomData,
        })
    }

    pub fn write(&mut self, row: &R) -> io::Result<()> {
        self.csv.serialize(row).map_err(io::Error::other)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.csv.flush()
    }

    /// The underlying writer, flushed.
    pub fn into_inner(self) -> io::Result<W> {
        self.csv.into_inner().map_err(|e| e.into_error())
    }
}

/// Read a host log written by [`LogWriter`] (see [`read_rows`]).
pub fn read_log(path: &Path) -> Result<Vec<LogRow>, String> {
    read_rows(path)
}

/// Read a log of rows `R` written by [`LogWriter`]. A missing file is an
/// empty log; a header without the columns of `R` is an error naming them;
/// a last row cut short (a killed process loses the unflushed
/// end of its log) is left out; any other bad row is an error naming its
/// line.
pub fn read_rows<R: CsvRow>(path: &Path) -> Result<Vec<R>, String> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("reading {}: {e}", path.display())),
    };
    let mut rd = csv::ReaderBuilder::new().flexible(true).from_reader(file);
    let have = rd
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    let missing: Vec<String> = R::csv_header()
        .split(',')
        .filter(|c| !have.iter().any(|h| h == *c))
        .map(str::to_owned)
        .collect();
    if !missing.is_empty() && !have.is_empty() {
        return Err(format!(
            "{}: not this kind of log, its header lacks the columns {}",
            path.display(),
            missing.join(", ")
        ));
    }
    let mut rows = Vec::new();
    let mut bad: Option<String> = None;
    for r in rd.deserialize::<R>() {
        if let Some(e) = bad.take() {
            return Err(e);
        }
        match r {
            Ok(row) => rows.push(row),
            Err(e) => bad = Some(format!("{}: {e}", path.display())),
        }
    }
    Ok(rows)
}

/// Counters of one link at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PeerSummary {
    /// Valid frames received and frames sent.
    pub frames_in: u64,
    pub frames_out: u64,
    /// Refused frames.
    pub bad: u32,
    /// Sequence gaps and repeats of periodic packets received.
    pub lost: u32,
    pub duplicates: u32,
    pub sessions: u32,
    pub refusals: u32,
    /// Port errors, reopens and bytes the port would not take.
    pub port_errors: u32,
    pub reopens: u32,
    pub tx_dropped: u64,
}

/// What `mmt-host` reports at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub elapsed_s: f64,
    pub ticks: u64,
    pub rate_hz: f64,
    /// Ticks that started late (by more than a fifth of a period), and
    /// deadlines given up.
    pub late: u64,
    pub skipped: u64,
    /// Tick lateness against the absolute deadlines, us.
    pub lateness_p50_us: Option<u64>,
    pub lateness_p99_us: Option<u64>,
    pub lateness_max_us: u64,
    pub master: PeerSummary,
    pub slave: PeerSummary,
    pub master_down_ticks: u64,
    pub slave_silent_ticks: u64,
    /// Ticks with no new slave sample (the command held), and samples
    /// never acted on: how much the slave link bunched.
    #[serde(default)]
    pub slave_held_ticks: u64,
    #[serde(default)]
    pub slave_samples_skipped: u64,
    pub rtt_min_us: Option<u64>,
    pub rtt_max_us: Option<u64>,
    /// Two sites only: this site's link and clock (`None` in the one-PC mode).
    #[serde(default)]
    pub site: Option<SiteSummary>,
}

/// What a two-site role reports about its UDP link at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SiteSummary {
    /// Wall clock (Unix time, us) at the instant this site's clock reads 0:
    /// the difference of the two sites' origins is the true clock offset
    /// when both run on one machine.
    pub clock_origin_unix_us: i64,
    /// Datagrams received, by what became of them (accepted, or refused
    /// and why).
    pub accepted: u64,
    pub tampered: u64,
    pub replayed: u64,
    pub stale: u64,
    pub unauthenticated: u64,
    pub malformed: u64,
    pub wrong_key: u64,
    /// Handshakes the rate limit dropped unread (a handshake flood).
    #[serde(default)]
    pub rate_limited: u64,
    pub sessions: u64,
    /// Datagrams sealed and sent, and sends the socket refused.
    pub sent: u64,
    pub send_errors: u64,
    /// Packets relayed (master site: board to link, link to board) or
    /// dropped for want of a session.
    pub relayed_up: u64,
    pub relayed_down: u64,
    pub relay_dropped: u64,
    /// Clock estimate at exit (slave site; `None` before a probe came back):
    /// offset (master site minus slave site clock), filtered round trip,
    /// jitter, us.
    pub offset_us: Option<f64>,
    pub round_trip_us: Option<f64>,
    pub jitter_us: Option<f64>,
}

impl SiteSummary {
    /// Datagrams received, whatever became of them.
    pub fn received(&self) -> u64 {
        self.accepted
            + self.tampered
            + self.replayed
            + self.stale
            + self.unauthenticated
            + self.malformed
            + self.wrong_key
            + self.rate_limited
    }
}

impl Summary {
    /// Write as JSON to `path`.
    pub fn write_json(&self, path: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        std::fs::write(path, text + "\n").map_err(|e| format!("writing {}: {e}", path.display()))
    }

    /// Read a file written by [`Summary::write_json`].
    pub fn read_json(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The stderr line: `mmt-host: summary key=value ...` (`-` = none).
impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let opt = |v: Option<u64>| v.map_or("-".to_owned(), |v| v.to_string());
        write!(
            f,
            "mmt-host: summary elapsed_s={:.3} ticks={} rate_hz={:.2} late={} skipped={} \
             lateness_p50_us={} lateness_p99_us={} lateness_max_us={}",
            self.elapsed_s,
            self.ticks,
            self.rate_hz,
            self.late,
            self.skipped,
            opt(self.lateness_p50_us),
            opt(self.lateness_p99_us),
            self.lateness_max_us
        )?;
        for (n, p) in [("master", &self.master), ("slave", &self.slave)] {
            write!(
                f,
                " {n}_in={} {n}_out={} {n}_bad={} {n}_lost={} {n}_duplicates={} \
                 {n}_sessions={} {n}_refusals={} {n}_port_errors={} {n}_reopens={} \
                 {n}_tx_dropped={}",
                p.frames_in,
                p.frames_out,
                p.bad,
                p.lost,
                p.duplicates,
                p.sessions,
                p.refusals,
                p.port_errors,
                p.reopens,
                p.tx_dropped
            )?;
        }
        write!(
            f,
            " master_down_ticks={} slave_silent_ticks={} slave_held_ticks={} \
             slave_samples_skipped={} rtt_min_us={} rtt_max_us={}",
            self.master_down_ticks,
            self.slave_silent_ticks,
            self.slave_held_ticks,
            self.slave_samples_skipped,
            opt(self.rtt_min_us),
            opt(self.rtt_max_us)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_back_bit_for_bit_under_its_header() {
        let mut model = Model3::default();
        model.slots[1].epoch = 3;
        model.slots[1].surface = Some(SurfaceModel {
            normal: Vec3::new(-0.6, 0.0, 0.8),
            offset_m: -0.0123,
            k_obj: Some(600.0),
        });
        let mut row = LogRow {
            t: 0.001234,
            x_s: Some(0.1 + 0.2),
            f_cmd: -1.0 / 3.0,
            mode: Some(Mode::Hold),
            architecture: Some(Architecture::PositionForce),
            master_age_us: Some(150_321),
            t_master_us: Some(u32::MAX),
            k_obj: Some(612.5),
            in_contact: true,
            rtt_us: Some(151_000),
            link_offset_us: Some(-1234.5),
            x_m_z: Some(-0.0321),
            f_task_y: Some(0.1 + 0.2),
            ..LogRow::default()
        };
        row.set_surfaces(&model, [false, true, false]);
        assert_eq!(row.surfaces(), model);
        let dir = std::env::temp_dir().join(format!("host-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.csv");
        let mut w = LogWriter::new(std::fs::File::create(&path).unwrap()).unwrap();
        w.write(&row).unwrap();
        w.flush().unwrap();
        drop(w);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next(), Some(LogRow::csv_header().as_str()));
        // The one-axis columns, the slots', then the y and z of five vectors.
        assert_eq!(LogRow::csv_header().split(',').count(), 37 + 21 + 10);
        assert_eq!(read_log(&path).unwrap(), vec![row]);
        // A row cut short by a kill is left out.
        std::fs::write(&path, format!("{text}0.002,0.1,")).unwrap();
        assert_eq!(read_log(&path).unwrap(), vec![row]);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_master_site_row_reads_back_and_names_its_architecture() {
        let rows = [
            MasterLogRow::default(),
            MasterLogRow {
                t: 1.25,
                seq: 65535,
                t_master_us: u32::MAX,
                architecture: Some(Architecture::ModelMediated),
                f_task: 3.5,
                x_obj: Some(0.0123),
                k_obj: Some(200.0),
                jump_epoch: Some(255),
                ..MasterLogRow::default()
            },
        ];
        let path = std::env::temp_dir().join(format!("host-master-log-{}.csv", std::process::id()));
        let mut w = LogWriter::new(std::fs::File::create(&path).unwrap()).unwrap();
        for r in &rows {
            w.write(r).unwrap();
        }
        w.flush().unwrap();
        drop(w);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.lines().nth(2).unwrap().contains(",model-mediated,"));
        assert_eq!(read_rows::<MasterLogRow>(&path).unwrap(), rows);
        // A host log is not a master-site log: the error names the file.
        std::fs::write(&path, LogRow::csv_header() + "\n1,2\n").unwrap();
        let err = read_rows::<MasterLogRow>(&path).unwrap_err();
        assert!(err.contains("host-master-log"), "{err}");
        let _ = std::fs::remove_file(path);
    }
}
