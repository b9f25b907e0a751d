//! Helpers shared by the test binaries that run `mmt-host` as a process.

use std::collections::HashMap;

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
