//! The configuration: paper defaults, the shipped example, and refusals that
//! name the key and the reason.

use protocol::{Architecture, Force};
use slave_core::config::{Config, ConfigError};

const EXAMPLE: &str = include_str!("../../examples/mmt-host.toml");

#[test]
fn defaults_are_the_papers_values() {
    let c = Config::default();
    assert_eq!(c.architecture, Architecture::ModelMediated);
    // Table 1.
    assert_eq!(
        (c.kp_s, c.kv_s, c.k_task, c.g_v, c.m_d, c.kp_m),
        (2000.0, 10.0, 250.0, 20.0, 7.0, 4000.0)
    );
    assert_eq!((c.dx0, c.t_move, c.t_fade), (0.004, 0.5, 0.3));
    // Section 5.1.
    assert_eq!((c.f_threshold, c.lambda_hz, c.arm_mass), (1.0, 10.0, 7.0));
    assert!((c.lambda() - 62.831_853).abs() < 1e-5);
    assert_eq!((c.delay_ms_up, c.delay_ms_down), (0.0, 0.0));
    c.validate().unwrap();
}

#[test]
fn example_file_lists_every_key_with_the_default() {
    let from_file = Config::from_toml_str(EXAMPLE).unwrap();
    assert_eq!(from_file, Config::default());
    // Every serialised key appears in the example, so it documents them all.
    let keys = toml::to_string(&Config::default()).unwrap();
    for line in keys.lines() {
        let key = line.split('=').next().unwrap().trim();
        assert!(
            EXAMPLE.lines().any(|l| l.starts_with(&format!("{key} "))),
            "example file lacks `{key}`"
        );
    }
}

#[test]
fn empty_text_gives_defaults_and_integers_are_accepted() {
    assert_eq!(Config::from_toml_str("").unwrap(), Config::default());
    let c = Config::from_toml_str("kp_s = 1500\ndelay_ms_up = 75\ndelay_ms_down = 75").unwrap();
    assert_eq!(c.kp_s, 1500.0);
    assert_eq!((c.delay_up_us(), c.delay_down_us()), (75_000, 75_000));
}

#[test]
fn architecture_names() {
    for (name, arch) in [
        ("model-mediated", Architecture::ModelMediated),
        ("position-position", Architecture::PositionPosition),
        ("position-force", Architecture::PositionForce),
    ] {
        let c = Config::from_toml_str(&format!("architecture = \"{name}\"")).unwrap();
        assert_eq!(c.architecture, arch);
        let back = toml::to_string(&c).unwrap();
        assert!(back.contains(&format!("architecture = \"{name}\"")));
    }
    let e = Config::from_toml_str("architecture = \"force-force\"").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("force-force") && msg.contains("architecture"),
        "{msg}"
    );
    // The refusal lists the accepted names.
    for name in Architecture::NAMES {
        assert!(msg.contains(name), "{msg}");
    }
}

fn refused(text: &str) -> (Option<&'static str>, String) {
    match Config::from_toml_str(text) {
        Ok(c) => panic!("accepted {text:?}: {c:?}"),
        Err(e) => (e.key(), e.to_string()),
    }
}

#[test]
fn unknown_key_is_refused_by_name() {
    let (_, msg) = refused("kp_x = 2000.0");
    assert!(
        msg.contains("unknown field") && msg.contains("kp_x"),
        "{msg}"
    );
}

#[test]
fn wrong_type_is_refused_by_name() {
    let (_, msg) = refused("kp_s = \"stiff\"");
    assert!(msg.contains("kp_s"), "{msg}");
}

#[test]
fn negative_gains_are_refused_by_name() {
    for key in [
        "k_task", "kp_s", "kv_s", "g_v", "kp_m", "kp_pp", "kv_pp", "alpha",
    ] {
        let (k, msg) = refused(&format!("{key} = -1.0"));
        assert_eq!(k, Some(key), "{msg}");
        assert!(msg.contains(key) && msg.contains("-1"), "{msg}");
    }
    let (_, msg) = refused("kp_s = -1.0");
    assert!(msg.contains("negative"), "{msg}");
}

#[test]
fn zero_times_and_masses_are_refused_by_name() {
    for key in [
        "t_fade",
        "t_move",
        "t_switch",
        "m_d",
        "arm_mass",
        "f_threshold",
    ] {
        let (k, msg) = refused(&format!("{key} = 0.0"));
        assert_eq!(k, Some(key), "{msg}");
        assert!(msg.contains("greater than zero"), "{msg}");
    }
}

#[test]
fn delay_over_ten_seconds_is_refused() {
    let (k, msg) = refused("delay_ms_up = 10001.0");
    assert_eq!(k, Some("delay_ms_up"));
    assert!(msg.contains("10000") && msg.contains("10001"), "{msg}");
    let (k, _) = refused("delay_ms_down = -5.0");
    assert_eq!(k, Some("delay_ms_down"));
    Config::from_toml_str("delay_ms_up = 10000.0").unwrap();
}

#[test]
fn non_finite_values_are_refused() {
    for text in ["kp_s = nan", "g_v = inf", "dx0 = -inf", "lambda_hz = nan"] {
        let (k, msg) = refused(text);
        let key = text.split(' ').next().unwrap();
        assert_eq!(k, Some(key), "{msg}");
        assert!(msg.contains("finite") || msg.contains("between"), "{msg}");
    }
}

#[test]
fn filter_above_nyquist_is_refused() {
    let (k, msg) = refused("force_lpf_hz = 600.0");
    assert_eq!(k, Some("force_lpf_hz"), "{msg}");
}

#[test]
fn validate_refuses_a_struct_built_in_code() {
    let c = Config {
        t_fade: 0.0,
        ..Config::default()
    };
    let e = c.validate().unwrap_err();
    assert!(
        matches!(e, ConfigError::Invalid { key: "t_fade", .. }),
        "{e}"
    );
}

#[test]
fn load_names_a_missing_file() {
    let e = Config::load("/nonexistent/mmt.toml").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/mmt.toml"), "{e}");
}

#[test]
fn master_params_are_the_shared_table_in_wire_units() {
    let p = Config::default().master_params();
    // The firmware starts from the same table, so a host with the default
    // configuration changes nothing when its Hello arrives.
    assert_eq!(p, protocol::defaults::MASTER_PARAMS);
    assert_eq!(p.kp_m.raw(), 4_000_000); // 4000 N/m in mN/m
    assert_eq!(
        (p.t_move.raw(), p.t_fade.raw(), p.watchdog.raw()),
        (500, 300, 50)
    );
    assert_eq!(p.alpha.raw(), 100);
    assert_eq!((p.kp_pp.raw(), p.kv_pp.raw()), (1_500_000, 20_000));
    assert_eq!(p.f_max, Force::from_si(20.0));
}

#[test]
fn the_largest_accepted_values_fit_the_handshake_unsaturated() {
    let c = Config::from_toml_str(
        "kp_m = 4000000.0\nkp_pp = 4000000.0\nkv_pp = 4000000.0\nwatchdog_ms = 60000\nalpha = 10.0\nt_move = 10.0\nt_fade = 10.0",
    )
    .unwrap();
    let p = c.master_params();
    assert_eq!(p.kp_m.to_si(), 4.0e6);
    assert_eq!((p.kp_pp.to_si(), p.kv_pp.to_si()), (4.0e6, 4.0e6));
    assert_eq!(p.watchdog.raw(), 60_000);
    assert_eq!(p.alpha.to_si(), 10.0);
    assert_eq!((p.t_move.to_si(), p.t_fade.to_si()), (10.0, 10.0));
    for (text, key) in [
        ("kp_m = 4000001.0", "kp_m"),
        ("watchdog_ms = 60001", "watchdog_ms"),
        ("alpha = 10.001", "alpha"),
    ] {
        let (k, msg) = refused(text);
        assert_eq!(k, Some(key), "{msg}");
    }
}

#[test]
fn model_structure_is_wall_by_default_and_named_in_toml() {
    use slave_core::config::ModelChoice;
    assert_eq!(Config::default().model, ModelChoice::Wall);
    for (name, want) in [
        ("wall", ModelChoice::Wall),
        ("spring", ModelChoice::Spring),
        ("auto", ModelChoice::Auto),
    ] {
        let cfg = Config::from_toml_str(&format!("model = \"{name}\"")).unwrap();
        assert_eq!(cfg.model, want);
    }
    let (_, msg) = refused("model = \"sprung\"");
    assert!(msg.contains("model") && msg.contains("sprung"), "{msg}");
    // The auto threshold is tied to what the master renders.
    let cfg = Config::from_toml_str("kp_m = 3000.0\nauto_threshold = 0.5").unwrap();
    assert_eq!(cfg.auto_threshold_n_per_m(), 1500.0);
}

#[test]
fn estimator_keys_out_of_range_are_refused_by_name() {
    for (key, bad) in [
        ("spring_forgetting", "0.5"),
        ("spring_forgetting", "1.5"),
        ("spring_min_step", "-1.0"),
        ("tool_mount_stiffness", "-5.0"),
        ("spring_confidence", "0.0"),
        ("spring_update_band", "2.0"),
        ("auto_threshold", "0.0"),
        ("auto_hysteresis", "1.0"),
    ] {
        let (k, msg) = refused(&format!("{key} = {bad}"));
        assert_eq!(k, Some(key), "{msg}");
    }
}

#[test]
fn the_arm_limits_are_validated_by_name() {
    for (text, key) in [
        ("max_speed = 0.0", "max_speed"),
        ("max_speed = -0.3", "max_speed"),
        ("max_speed = 11.0", "max_speed"),
        ("max_speed = nan", "max_speed"),
        ("max_accel = 0.0", "max_accel"),
        ("max_accel = inf", "max_accel"),
    ] {
        let (k, msg) = refused(text);
        assert_eq!(k, Some(key), "{text}: {msg}");
    }
    // 7 kg at 7.5 m/s^2 takes 52.5 N of the 50 N actuator: nothing would
    // be left to the position law.
    let (k, msg) = refused("max_accel = 7.5");
    assert_eq!(k, Some("max_accel"), "{msg}");
    assert!(msg.contains("slave_force_limit"), "{msg}");
    let c = Config::from_toml_str("max_speed = 0.5\nmax_accel = 6.0").unwrap();
    assert_eq!((c.max_speed, c.max_accel), (0.5, 6.0));
}
