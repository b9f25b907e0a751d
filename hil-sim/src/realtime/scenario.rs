//! A real-time scenario file: a lockstep [`Scenario`] (checked by its own
//! loader) plus the `[faults]` ([`crate::faults`]), `[realtime]` and, for
//! the two-site deployment, `[network]` ([`super::network`]) tables.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::network::NetworkSpec;
use crate::faults::{FaultConfig, FaultError};
use crate::scenario::{Scenario, ScenarioError};

/// How `mmt-host` is deployed against the emulated boards.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Deployment {
    /// One `mmt-host` with both boards (the one-PC mode).
    #[default]
    OnePc,
    /// `mmt-host master-site` on the master board and `mmt-host
    /// slave-site` on the slave board, a UDP relay on loopback between them.
    TwoSite,
}

/// The `[realtime]` table of a scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealtimeSpec {
    /// Baud rate passed to `mmt-host` (a pty carries bytes at any rate).
    pub baud: u32,
    /// Longest wait for both handshakes after `mmt-host` starts, s.
    pub startup_timeout: f64,
    /// `one-pc` (default) or `two-site`.
    pub deployment: Deployment,
    /// Two sites: seconds between re-keys (`mmt-host --rekey-interval`);
    /// unset, the sites' default (120 s, longer than most runs).
    pub rekey_interval_s: Option<f64>,
}

impl Default for RealtimeSpec {
    fn default() -> Self {
        Self {
            baud: 460_800,
            startup_timeout: 5.0,
            deployment: Deployment::OnePc,
            rekey_interval_s: None,
        }
    }
}

impl RealtimeSpec {
    /// Check the ranges, naming the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if !(self.startup_timeout.is_finite() && (0.1..=60.0).contains(&self.startup_timeout)) {
            return Err(ScenarioError::Invalid {
                key: "realtime.startup_timeout".into(),
                reason: format!(
                    "must be between 0.1 and 60 s (got {})",
                    self.startup_timeout
                ),
            });
        }
        if let Some(v) = self.rekey_interval_s {
            host::site::rekey_interval_us(v).map_err(|e| ScenarioError::Invalid {
                key: "realtime.rekey_interval_s".into(),
                reason: e.replace("--rekey-interval: ", ""),
            })?;
            if self.deployment != Deployment::TwoSite {
                return Err(ScenarioError::Invalid {
                    key: "realtime.rekey_interval_s".into(),
                    reason: "re-keys the two-site link: needs deployment = \"two-site\"".into(),
                });
            }
        }
        if self.baud == 0 {
            return Err(ScenarioError::Invalid {
                key: "realtime.baud".into(),
                reason: "must be positive".into(),
            });
        }
        Ok(())
    }
}

/// A scenario for a real-time run: the lockstep [`Scenario`] plus the
/// `[faults]` and `[realtime]` tables.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeScenario {
    pub scenario: Scenario,
    pub faults: FaultConfig,
    pub realtime: RealtimeSpec,
    /// The two-site network (`[network]`; only with `deployment = "two-site"`).
    pub network: NetworkSpec,
}

impl RealtimeScenario {
    /// The lockstep twin of this scenario: with two sites, the network's
    /// constant delays become the controller's (jitter, loss and attacks
    /// have no lockstep counterpart).
    pub fn lockstep_twin(&self) -> Scenario {
        let mut s = self.scenario.clone();
        if self.realtime.deployment == Deployment::TwoSite {
            s.controller.delay_ms_up += self.network.up.delay_ms;
            s.controller.delay_ms_down += self.network.down.delay_ms;
        }
        s
    }

    /// The injected round trip of the network, us (0 in the one-PC mode).
    pub fn network_round_trip_us(&self) -> f64 {
        match self.realtime.deployment {
            Deployment::OnePc => 0.0,
            Deployment::TwoSite => (self.network.up.delay_ms + self.network.down.delay_ms) * 1e3,
        }
    }

    /// Parse a scenario text: `[faults]` and `[realtime]` are taken out, the
    /// rest must be a valid [`Scenario`].
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_str_in(text, Path::new(""))
    }

    /// Parse a scenario text read from a file in `dir` (a MuJoCo model path
    /// is relative to it).
    pub fn from_toml_str_in(text: &str, dir: &Path) -> Result<Self, ScenarioError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ScenarioError::Parse(e.to_string()))?;
        let has_extra = ["faults", "realtime", "network"]
            .iter()
            .any(|k| table.contains_key(*k));
        let faults: FaultConfig = match table.remove("faults") {
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[faults]: {e}")))?,
            None => FaultConfig::default(),
        };
        let realtime: RealtimeSpec = match table.remove("realtime") {
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[realtime]: {e}")))?,
            None => RealtimeSpec::default(),
        };
        let has_network = table.contains_key("network");
        let network: NetworkSpec = match table.remove("network") {
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[network]: {e}")))?,
            None => NetworkSpec::default(),
        };
        // Without the extra tables the file itself is a lockstep scenario,
        // and its errors point at its own lines.
        let scenario = if has_extra {
            let rest = toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))?;
            Scenario::from_toml_str_in(&rest, dir)?
        } else {
            Scenario::from_toml_str_in(text, dir)?
        };
        faults
            .validate()
            .map_err(|FaultError { key, reason }| ScenarioError::Invalid { key, reason })?;
        realtime.validate()?;
        let invalid = |key: &str, reason: &str| ScenarioError::Invalid {
            key: key.into(),
            reason: reason.into(),
        };
        match realtime.deployment {
            Deployment::OnePc if has_network => {
                return Err(invalid(
                    "network",
                    "needs [realtime] deployment = \"two-site\"",
                ))
            }
            Deployment::TwoSite if faults.kill_host_at.is_some() => {
                return Err(invalid(
                    "faults.kill_host_at",
                    "kills the one-PC mmt-host; not available with two sites",
                ))
            }
            Deployment::TwoSite if !(faults.up.is_clean() && faults.down.is_clean()) => {
                return Err(invalid(
                    "faults.up",
                    "with two sites the master link is the network: use [network.up] and \
                     [network.down]",
                ))
            }
            _ => {}
        }
        network
            .validate()
            .map_err(|FaultError { key, reason }| ScenarioError::Invalid { key, reason })?;
        Ok(Self {
            scenario,
            faults,
            realtime,
            network,
        })
    }

    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::from_toml_str_in(&text, dir).map_err(|e| match e {
            ScenarioError::Parse(m) => ScenarioError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// The real-time scenarios shipped in `hil-sim/scenarios/realtime/`.
    pub fn builtin() -> Vec<(&'static str, &'static str)> {
        vec![
            (
                "rt-clean",
                include_str!("../../scenarios/realtime/clean.toml"),
            ),
            (
                "rt-jitter",
                include_str!("../../scenarios/realtime/jitter.toml"),
            ),
            (
                "rt-loss10",
                include_str!("../../scenarios/realtime/loss10.toml"),
            ),
            (
                "rt-burst",
                include_str!("../../scenarios/realtime/burst.toml"),
            ),
            (
                "rt-garbage",
                include_str!("../../scenarios/realtime/garbage.toml"),
            ),
            (
                "rt-cut200",
                include_str!("../../scenarios/realtime/cut200.toml"),
            ),
            (
                "rt-host-restart",
                include_str!("../../scenarios/realtime/host-restart.toml"),
            ),
            (
                "rt-corner",
                include_str!("../../scenarios/realtime/corner.toml"),
            ),
            (
                "two-site-clean",
                include_str!("../../scenarios/realtime/two-site-clean.toml"),
            ),
            (
                "two-site-150ms",
                include_str!("../../scenarios/realtime/two-site-150ms.toml"),
            ),
            (
                "two-site-loss10",
                include_str!("../../scenarios/realtime/two-site-loss10.toml"),
            ),
            (
                "two-site-attack",
                include_str!("../../scenarios/realtime/two-site-attack.toml"),
            ),
            (
                "two-site-corner",
                include_str!("../../scenarios/realtime/two-site-corner.toml"),
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_realtime_scenarios_parse() {
        for (id, text) in RealtimeScenario::builtin() {
            let rs = RealtimeScenario::from_toml_str(text).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(rs.scenario.id, id);
        }
    }

    #[test]
    fn fault_tables_are_checked_with_their_key() {
        let base = "id = \"x\"\nduration = 1.0\n";
        let e = RealtimeScenario::from_toml_str(&format!("{base}[faults.up]\nloss = 2.0\n"))
            .unwrap_err();
        assert!(e.to_string().contains("faults.up.loss"), "{e}");
        let e =
            RealtimeScenario::from_toml_str(&format!("{base}[faults]\nkill = 1.0\n")).unwrap_err();
        assert!(e.to_string().contains("kill"), "{e}");
        let e =
            RealtimeScenario::from_toml_str(&format!("{base}[realtime]\nbaud = 0\n")).unwrap_err();
        assert!(e.to_string().contains("realtime.baud"), "{e}");
        for bad in ["0.5", "4000.0"] {
            let text =
                format!("{base}[realtime]\ndeployment = \"two-site\"\nrekey_interval_s = {bad}\n");
            let e = RealtimeScenario::from_toml_str(&text).unwrap_err();
            assert!(e.to_string().contains("realtime.rekey_interval_s"), "{e}");
        }
        let e =
            RealtimeScenario::from_toml_str(&format!("{base}[realtime]\nrekey_interval_s = 2.0\n"))
                .unwrap_err();
        assert!(e.to_string().contains("two-site"), "{e}");
        let e = RealtimeScenario::from_toml_str(&format!("{base}bogus = 1\n")).unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
    }

    #[test]
    fn host_config_round_trips_through_toml() {
        let rs = RealtimeScenario::from_toml_str(
            "id = \"x\"\nduration = 1.0\n[controller]\ndelay_ms_up = 75\nt_fade = 0.12\n",
        )
        .unwrap();
        let text = toml::to_string(&rs.scenario.controller).unwrap();
        let back = slave_core::config::Config::from_toml_str(&text).unwrap();
        assert_eq!(back, rs.scenario.controller);
    }
}
