//! Helpers shared by the test binaries that run `mmt-host` as a process.

use protocol::{Architecture, DeviceKind, MasterToHost, Packet, Pos, SlaveState, Vec3};
use std::collections::HashMap;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `mmt-host` binary of this build.
pub const BIN: &str = env!("CARGO_BIN_EXE_mmt-host");

/// Start `mmt-host` with `args`, stderr captured.
pub fn start_host(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start mmt-host")
}

/// Wait for the host to exit by itself (or kill it after `limit` and fail
/// with its stderr).
pub fn wait_host(mut child: Child, limit: Duration) -> Output {
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "mmt-host did not stop within {limit:?}:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().expect("output")
}

/// The `key=value` pairs of the summary line `mmt-host` (or one of its
/// roles) prints on stderr at exit; `prefix` starts that line.
pub fn summary_line(stderr: &str, prefix: &str) -> HashMap<String, String> {
    let line = stderr
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in:\n{stderr}"));
    line.split_whitespace()
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect()
}

/// The number under `key` in a summary.
pub fn num(s: &HashMap<String, String>, key: &str) -> f64 {
    s.get(key)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("summary has no number `{key}`: {s:?}"))
}

/// A scripted board's periodic packet number `seq`, stamped `t_us` on its
/// clock: the master at rest 10 mm out, or the slave's tool there.
pub fn periodic_packet(kind: DeviceKind, seq: u16, t_us: u32) -> Packet {
    match kind {
        DeviceKind::Master => Packet::MasterToHost(MasterToHost {
            seq,
            t_master_us: t_us,
            x_task: Vec3::along_x(Pos::from_si(0.01)),
            f_task: Vec3::ZERO,
            x_m: Vec3::along_x(Pos::from_si(0.01)),
            v_m: Vec3::ZERO,
            architecture: Architecture::ModelMediated,
        }),
        DeviceKind::Slave => Packet::SlaveState(SlaveState {
            seq,
            t_slave_us: t_us,
            x_s: Vec3::along_x(Pos::from_si(0.01)),
            v_s: Vec3::ZERO,
            f_sensor: Vec3::ZERO,
        }),
    }
}
