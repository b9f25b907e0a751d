//! Helpers of the test binaries that run `hil-sim` as a user does.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Run the `hil-sim` binary with `args`.
pub fn hil_sim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hil-sim"))
        .args(args)
        .output()
        .expect("the hil-sim binary runs")
}

/// Process output as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A path `name` in this test binary's own scratch folder `dir`.
pub fn tmp_in(dir: &str, name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}
