//! Proof that `protocol`, `firmware` and `plant` (without its `alloc` and
//! `std` features) are `no_std` with every dependency: `nostd-check/` is a
//! `#![no_std] #![no_main]` binary with its own panic handler linking all
//! three. If `std` enters the graph the build fails with a
//! duplicate `panic_impl` lang item; the second test shows that it does.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn build(manifest: &Path) -> Output {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    Command::new(cargo)
        .arg("build")
        .arg("--manifest-path")
        .arg(manifest)
        .env("CARGO_TARGET_DIR", root().join("target/nostd-check"))
        .output()
        .expect("cargo runs")
}

#[test]
fn protocol_firmware_and_plant_link_without_std() {
    let out = build(&root().join("nostd-check/Cargo.toml"));
    assert!(
        out.status.success(),
        "no_std proof failed to build:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_proof_fails_when_std_sneaks_in() {
    let dir = std::env::temp_dir().join(format!("mmt-nostd-neg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("check/src")).unwrap();
    std::fs::create_dir_all(dir.join("uses-std/src")).unwrap();
    // A dependency that links std, as any crate without #![no_std] does.
    std::fs::write(
        dir.join("uses-std/Cargo.toml"),
        "[package]\nname = \"uses-std\"\nversion = \"0.1.0\"\nedition = \"2021\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("uses-std/src/lib.rs"),
        "pub fn f() -> std::string::String { std::string::String::new() }\n",
    )
    .unwrap();
    let src = root().join("nostd-check");
    let abs = std::fs::canonicalize(root()).unwrap();
    let manifest = std::fs::read_to_string(src.join("Cargo.toml"))
        .unwrap()
        .replace("path = \"../", &format!("path = \"{}/", abs.display()))
        .replace(
            "[dependencies]\n",
            "[dependencies]\nuses-std = { path = \"../uses-std\" }\n",
        );
    std::fs::write(dir.join("check/Cargo.toml"), manifest).unwrap();
    std::fs::copy(src.join("build.rs"), dir.join("check/build.rs")).unwrap();
    if src.join("Cargo.lock").exists() {
        std::fs::copy(src.join("Cargo.lock"), dir.join("check/Cargo.lock")).unwrap();
    }
    let main = std::fs::read_to_string(src.join("src/main.rs"))
        .unwrap()
        .replace(
            "extern crate firmware;",
            "extern crate firmware;\nextern crate uses_std;",
        );
    std::fs::write(dir.join("check/src/main.rs"), main).unwrap();

    let out = build(&dir.join("check/Cargo.toml"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(!out.status.success(), "a std dependency went unnoticed");
    assert!(
        stderr.contains("duplicate lang item") && stderr.contains("panic_impl"),
        "failed for another reason:\n{stderr}"
    );
}
