//! Model jumps stay contained across the operating envelope (paper section
//! 4; the envelope the `hil-sim sweep` files under `scenarios/sweeps/`
//! map): the shipped fig2d script (hard wall, touched once, secretly
//! removed at 7 s) with one plant or operator number at a time moved to an
//! edge of the envelope, and at every corner of it.
//!
//! Each point must meet the sweeps' envelope requirements: one detection
//! per surface touched, one removal per object removed, the detection
//! within `dx0` of the true surface, no master force in free motion (under
//! the paper claim's bound) and a stable run.

mod fig2d;

use std::thread;

use hil_sim::metrics::{compute, Metrics};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::EnvElement;
use hil_sim::scenario::Scenario;
use hil_sim::sweep::table::failures;

/// One point of the envelope; `None` keeps the shipped value.
#[derive(Debug, Clone, Copy, Default)]
struct Point {
    /// Slave arm viscous damping, Ns/m (5-60).
    damping: Option<f64>,
    /// Wrist sensor noise, N rms (0-1.0).
    noise: Option<f64>,
    /// One-way delays up and down, ms (round trip 0-1000).
    delay_ms: Option<(f64, f64)>,
    /// Wall stiffness, N/m (5e3-3e5).
    wall_k: Option<f64>,
    /// Hand stiffness, N/m (200-2000); the hand's targets beyond the wall
    /// are scaled by 500 N/m / this, so its push stays what it was.
    hand_k: Option<f64>,
    /// Approach speed of the hand target to 5 cm, m/s (0.05-0.5).
    approach: Option<f64>,
}

const WALL_X: f64 = 0.03;
const SHIPPED_HAND_K: f64 = 500.0;

fn scenario(p: Point) -> Scenario {
    let mut s = fig2d::fig2d();
    if let Some(d) = p.damping {
        s.slave.damping = d;
    }
    if let Some(n) = p.noise {
        s.slave.sensor_noise = n;
    }
    if let Some((up, down)) = p.delay_ms {
        (s.controller.delay_ms_up, s.controller.delay_ms_down) = (up, down);
    }
    if let Some(k) = p.wall_k {
        for e in &mut s.environment {
            if let EnvElement::Wall { stiffness, .. } = e {
                *stiffness = k;
            }
        }
    }
    if let Some(k) = p.hand_k {
        s.operator.stiffness = k;
        for w in &mut s.operator.trajectory {
            if w[1] > WALL_X {
                w[1] = WALL_X + (w[1] - WALL_X) * SHIPPED_HAND_K / k;
            }
        }
    }
    if let Some(v) = p.approach {
        fig2d::set_approach_speed(&mut s, v);
    }
    s.validate().expect("envelope point is a valid scenario");
    s
}

fn run_all(points: &[Point]) -> Vec<Metrics> {
    let workers = thread::available_parallelism().map_or(2, |n| n.get());
    let chunk = points.len().div_ceil(workers).max(1);
    thread::scope(|sc| {
        let handles: Vec<_> = points
            .chunks(chunk)
            .map(|c| {
                sc.spawn(move || {
                    c.iter()
                        .map(|&p| compute(&run_lockstep(&scenario(p)).expect("lockstep run")))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker"))
            .collect()
    })
}

/// The containment claims, the sweeps' envelope requirements
/// (`hil_sim::sweep::table::failures`) on the shipped script (one object,
/// touched once and removed). Fast approaches are `actuator_limits.rs`'s.
fn assert_contained(p: &Point, m: &Metrics) {
    let missed: Vec<&str> = failures(m, &scenario(*p));
    assert!(missed.is_empty(), "{missed:?} missed at {p:?}: {m:?}");
    assert_eq!(m.real_contacts, 1, "contacts needing a model {p:?}");
    assert_eq!(m.objects_removed, 1, "objects removed {p:?}");
    assert!(m.detection_surface_error.is_some(), "a detection {p:?}");
    assert!(
        m.free_space_samples > 0,
        "free motion after the removal {p:?}"
    );
    assert!(!m.diverged, "diverged {p:?}");
}

#[test]
fn every_edge_of_the_envelope_keeps_jumps_contained() {
    let nominal = Point::default();
    let edges = [
        Point {
            damping: Some(5.0),
            ..nominal
        },
        Point {
            damping: Some(60.0),
            ..nominal
        },
        Point {
            noise: Some(0.0),
            ..nominal
        },
        Point {
            noise: Some(1.0),
            ..nominal
        },
        Point {
            delay_ms: Some((0.0, 0.0)),
            ..nominal
        },
        Point {
            delay_ms: Some((500.0, 500.0)),
            ..nominal
        },
        Point {
            delay_ms: Some((0.0, 500.0)),
            ..nominal
        },
        Point {
            delay_ms: Some((500.0, 0.0)),
            ..nominal
        },
        Point {
            wall_k: Some(5e3),
            ..nominal
        },
        Point {
            wall_k: Some(3e5),
            ..nominal
        },
        Point {
            hand_k: Some(200.0),
            ..nominal
        },
        Point {
            hand_k: Some(2000.0),
            ..nominal
        },
        Point {
            approach: Some(0.05),
            ..nominal
        },
    ];
    for (p, m) in edges.iter().zip(run_all(&edges)) {
        assert_contained(p, &m);
    }
}

#[test]
fn every_corner_of_the_envelope_keeps_jumps_contained() {
    let mut corners = Vec::new();
    for bits in 0..32u32 {
        let pick = |bit: u32, lo: f64, hi: f64| Some(if bits & (1 << bit) == 0 { lo } else { hi });
        corners.push(Point {
            damping: pick(0, 5.0, 60.0),
            noise: pick(1, 0.0, 1.0),
            delay_ms: pick(2, 0.0, 500.0).map(|d| (d, d)),
            wall_k: pick(3, 5e3, 3e5),
            hand_k: pick(4, 200.0, 2000.0),
            approach: None,
        });
    }
    for (p, m) in corners.iter().zip(run_all(&corners)) {
        assert_contained(p, &m);
    }
}
