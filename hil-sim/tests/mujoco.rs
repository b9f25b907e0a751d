//! The MuJoCo slave: the claims on physics nobody here wrote (with the
//! cargo feature `mujoco`), and without it the refusal that says how to
//! enable it. The real-time run against `mmt-host` is `#[ignore]`d (wall
//! clock) and runs in the MuJoCo CI step with `--ignored`, on its own after
//! the others (the lockstep runs would load it), after `cargo build
//! --release -p host --bin mmt-host` (or with `MMT_HOST_BIN`).

use hil_sim::mujoco_report::scenario_files;
use hil_sim::scenario::Scenario;

#[cfg(not(feature = "mujoco"))]
#[test]
fn mujoco_scenarios_are_refused_saying_how_to_enable_them() {
    use hil_sim::scenario::ScenarioError;
    for (id, path) in scenario_files() {
        match Scenario::load(&path) {
            Err(ScenarioError::Invalid { key, reason }) => {
                assert_eq!(key, "slave.mujoco", "{id}");
                assert!(
                    reason.contains("--features mujoco") && reason.contains("mujoco-env.sh"),
                    "{id}: {reason}"
                );
            }
            other => panic!("{id}: {other:?}"),
        }
    }
}

#[cfg(feature = "mujoco")]
mod with_mujoco {
    use super::*;
    use hil_sim::metrics::{self, Metrics};
    use hil_sim::mujoco::check;
    use hil_sim::mujoco_report::targets;
    use hil_sim::runner::run_lockstep;

    fn load(id: &str) -> Scenario {
        let (_, path) = scenario_files()
            .into_iter()
            .find(|(i, _)| *i == id)
            .expect("shipped");
        Scenario::load(&path).unwrap_or_else(|e| panic!("{id}: {e}"))
    }

    #[test]
    fn the_shipped_mujoco_runs_hold_every_claim() {
        let runs: Vec<(String, Metrics)> = std::thread::scope(|sc| {
            let handles: Vec<_> = scenario_files()
                .into_iter()
                .map(|(id, _)| {
                    sc.spawn(move || {
                        let trace = run_lockstep(&load(id)).unwrap_or_else(|e| panic!("{id}: {e}"));
                        (id.to_string(), metrics::compute(&trace))
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("run"))
                .collect()
        });
        let claims = targets(&runs);
        for c in &claims {
            println!("{:5} {:34} {}", c.held, c.key, c.measured);
        }
        let failed: Vec<_> = claims.iter().filter(|c| !c.held).map(|c| &c.key).collect();
        assert!(failed.is_empty(), "not held: {failed:?}");
    }

    /// One MuJoCo scene in real time: the arm paced by the wall clock,
    /// the real `mmt-host` over pseudo-terminals, both at real-time
    /// priority as a real-time run is meant to be run (where that is
    /// refused, at normal priority with a warning); the claims measured on
    /// that run, and its agreement with lockstep printed.
    #[test]
    #[ignore = "wall clock: run alone with --ignored"]
    fn the_wall_removal_in_real_time_holds_every_claim() {
        use hil_sim::realtime::{
            compare, find_host_bin, run_realtime, RealtimeOptions, RealtimeScenario,
        };
        let s = load("mujoco-wall-removed-150ms");
        let rs = RealtimeScenario {
            scenario: s.clone(),
            faults: Default::default(),
            realtime: Default::default(),
            network: Default::default(),
        };
        let opts = RealtimeOptions {
            host_bin: find_host_bin().unwrap_or_else(|e| panic!("{e}")),
            work_dir: std::env::temp_dir()
                .join(format!("hil-sim-mujoco-rt-{}", std::process::id())),
            rt_priority: Some(10),
            mcap: false,
            foxglove: None,
        };
        let r = run_realtime(&rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", s.id));
        assert_eq!(r.trace.samples.len(), 9500, "one sample per board tick");
        let m = metrics::compute(&r.trace);
        let lm = metrics::compute(&run_lockstep(&s).expect("lockstep run"));
        let rows = compare(&m, &lm);
        let agree = rows.iter().filter(|r| r.held).count();
        println!(
            "real time against lockstep: {agree} of {} metrics agree",
            rows.len()
        );
        for r in rows.iter().filter(|r| !r.held) {
            println!("real time against lockstep: differs: {r:?}");
        }
        let claims = targets(&[(s.id.clone(), m)]);
        for c in &claims {
            println!("real time: {:5} {:34} {}", c.held, c.key, c.measured);
        }
        // The spring claim has no spring here.
        let failed: Vec<_> = claims
            .iter()
            .filter(|c| !c.held && c.key != "mujoco-spring-stiffness")
            .map(|c| &c.key)
            .collect();
        assert!(failed.is_empty(), "not held in real time: {failed:?}");
    }

    #[test]
    fn without_a_sensor_the_tool_contacts_are_the_wrist_force() {
        // The corner with the wrist sensor left out: the board sums the
        // contact forces on the tool's geoms instead, and the run still
        // takes on both surfaces, stays stable and renders them 1:1.
        let mut s = load("mujoco-corner");
        s.mujoco.as_mut().expect("mujoco").force_sensor = None;
        let m = metrics::compute(&run_lockstep(&s).expect("run"));
        println!(
            "no sensor: {:?}, stable {}, force scale {:?}",
            hil_sim::spatial_report::one_per_surface(&m),
            m.stable,
            m.force_scale
        );
        assert!(m.stable);
        assert!(hil_sim::spatial_report::one_per_surface(&m).1);
        let k = m.force_scale.expect("force scale");
        assert!(
            (k - 1.0).abs() <= hil_sim::mujoco_report::FORCE_SCALE_TOL,
            "{k}"
        );
    }

    #[test]
    fn a_run_is_the_same_for_a_scenario_and_seed() {
        let mut s = load("mujoco-wall-removed-150ms");
        s.duration = 1.5;
        let fp = |s: &Scenario| {
            let t = run_lockstep(s).expect("run");
            t.samples
                .iter()
                .map(|p| format!("{p:?}"))
                .collect::<Vec<_>>()
        };
        assert_eq!(fp(&s), fp(&s));
    }

    #[test]
    fn the_wrist_sensor_reads_the_force_on_the_wall() {
        let s = load("mujoco-wall-removed-150ms");
        let c = check::check(s.mujoco.as_ref().expect("mujoco"), &s.slave).expect("check");
        print!("{}", check::render(&c));
        // At rest in free space the tool's weight is taken out.
        assert!(c.free_space_sensor_n.norm() < 0.05, "{c:?}");
        let wall = &c.surfaces[0];
        let presses = wall.presses.as_ref().expect("the tool reaches the wall");
        for p in presses {
            // Static press: the contact holds the commanded force but for
            // what the joints' friction takes (under 1 N at the tool here),
            // and the sensor reads the contact, along the normal, into
            // the wall.
            assert!((p.contact_n - p.force_n).abs() < 1.0, "{p:?}");
            assert!((p.sensor_n - p.contact_n).abs() < 0.1, "{p:?}");
        }
        assert!(wall.stiffness_n_per_m.expect("slope") > 5_000.0, "{wall:?}");
    }

    #[test]
    fn a_bad_model_table_is_refused_by_key() {
        let mut s = load("mujoco-corner");
        let spec = s.mujoco.as_mut().expect("mujoco");
        spec.tool_site = "no_such_site".into();
        let e = run_lockstep(&s).expect_err("refused").to_string();
        assert!(
            e.contains("slave.mujoco.tool_site") && e.contains("no_such_site"),
            "{e}"
        );
        let mut s = load("mujoco-corner");
        s.mujoco.as_mut().expect("mujoco").force_sensor = Some("tool_site".into());
        let e = run_lockstep(&s).expect_err("refused").to_string();
        assert!(e.contains("slave.mujoco.force_sensor"), "{e}");
        let mut s = load("mujoco-corner");
        s.mujoco.as_mut().expect("mujoco").model = "/nonexistent/scene.xml".into();
        let e = run_lockstep(&s).expect_err("refused").to_string();
        assert!(
            e.contains("slave.mujoco.model") && e.contains("/nonexistent"),
            "{e}"
        );
    }
}
