//! The re-keys inside a two-site run, seen from the master device. A re-key
//! must leave no gap in the 1 kHz stream: the master site sends on the new
//! session once the answer arrives while the old one still carries the
//! slave site's datagrams, so nothing the operator feels may change at that
//! instant. Measured here: the run times at which the relay handed the
//! master site a handshake answer (each a new session there), and the
//! largest step of the master motor force between two ticks within a
//! window around each, against the largest between any two other ticks.

use serde::Serialize;

use crate::trace::Sample;

/// A tick counts as across a re-key from this long before the answer
/// reached the master site (the `Hello` and its answer in flight) ...
pub const BEFORE_S: f64 = 0.010;
/// ... to a round trip and this long after it (the slave site switches on
/// the master site's first datagram on the new session, and a gap would
/// show within the board's watchdog time).
pub const AFTER_S: f64 = 0.050;

/// The re-keys of a run and the master force steps across them.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RekeyFigures {
    /// Run times of the re-keys, s.
    pub at_s: Vec<f64>,
    /// Largest |f_m(k) - f_m(k-1)| over the ticks across a re-key, N
    /// (`None` without a re-key).
    pub step_across_n: Option<f64>,
    /// The same over all the other ticks of the run, N.
    pub step_elsewhere_n: f64,
}

impl RekeyFigures {
    /// The target: no force step at a re-key larger than one elsewhere.
    pub fn held(&self) -> bool {
        self.step_across_n
            .is_none_or(|s| s <= self.step_elsewhere_n)
    }

    /// The report lines.
    pub fn markdown(&self) -> String {
        let Some(across) = self.step_across_n else {
            return "\nRe-keys: none inside the run.\n".to_string();
        };
        let at: Vec<String> = self.at_s.iter().map(|t| format!("{t:.3}")).collect();
        format!(
            "\nRe-keys: {} inside the run (at {} s); largest master force step across one \
             {across:.4} N, between any two other ticks {:.4} N ({}).\n",
            self.at_s.len(),
            at.join(", "),
            self.step_elsewhere_n,
            if self.held() { "held" } else { "NOT held" }
        )
    }
}

/// The figures of `samples` with re-keys at run times `rekeys_us` on a
/// link of `round_trip_s`; answers before run time 0 opened the first
/// session and are no re-keys.
pub fn rekey_figures(samples: &[Sample], rekeys_us: &[u64], round_trip_s: f64) -> RekeyFigures {
    let at_s: Vec<f64> = rekeys_us
        .iter()
        .map(|&u| u as f64 * 1e-6)
        .filter(|&t| t > 0.0)
        .collect();
    let across = |t: f64| {
        at_s.iter()
            .any(|&r| t >= r - BEFORE_S && t <= r + round_trip_s + AFTER_S)
    };
    let (mut step_across, mut step_elsewhere) = (None::<f64>, 0.0f64);
    for w in samples.windows(2) {
        let step = (w[1].f_m - w[0].f_m).abs();
        if across(w[1].t) {
            step_across = Some(step_across.map_or(step, |s| s.max(step)));
        } else {
            step_elsewhere = step_elsewhere.max(step);
        }
    }
    RekeyFigures {
        step_across_n: step_across.or((!at_s.is_empty()).then_some(0.0)),
        at_s,
        step_elsewhere_n: step_elsewhere,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(f_m: impl Fn(f64) -> f64) -> Vec<Sample> {
        (0..1000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                Sample {
                    t,
                    f_m: f_m(t),
                    ..Sample::default()
                }
            })
            .collect()
    }

    #[test]
    fn a_step_at_a_rekey_is_caught_and_one_elsewhere_is_not_blamed_on_it() {
        let step_at = |at: f64, n: f64| move |t: f64| if t >= at { n } else { 0.0 };
        let f = rekey_figures(&run(step_at(0.5, 2.0)), &[480_000], 0.0);
        assert_eq!((f.step_across_n, f.step_elsewhere_n), (Some(2.0), 0.0));
        assert!(!f.held());
        let f = rekey_figures(&run(step_at(0.9, 2.0)), &[480_000], 0.0);
        assert_eq!((f.step_across_n, f.step_elsewhere_n), (Some(0.0), 2.0));
        assert!(f.held());
    }

    #[test]
    fn the_first_session_is_no_rekey() {
        let f = rekey_figures(&run(|t| t), &[0], 0.0);
        assert!(f.at_s.is_empty() && f.step_across_n.is_none() && f.held());
        assert!(f.markdown().contains("none"));
    }
}
