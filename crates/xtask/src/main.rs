//! Project automation: `cargo xtask test` runs everything CI runs; `cargo xtask bench` the benchmarks.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod imports;
mod web;

const WASM_TARGET: &str = "wasm32-unknown-unknown";
/// The wasm32 build of the engine, whichever toolchain runs it.
const WASM_BUILD_ARGS: [&str; 6] = [
    "build",
    "-p",
    "stewart-model",
    "--release",
    "--target",
    WASM_TARGET,
];
/// The release build of every target, linted (see `linted_cargo`); the tests then reuse all of it.
const LINTED_BUILD_ARGS: [&str; 5] = [
    "build",
    "--workspace",
    "--all-targets",
    "--profile",
    TEST_PROFILE,
];
/// The profile the tests build and run in (Cargo.toml's `[profile.ci]`: release, dependencies at
/// opt-level 1).
pub const TEST_PROFILE: &str = "ci";
/// The variable that makes egui_kittest write snapshots instead of comparing them.
const SNAPSHOT_UPDATE_VAR: &str = "UPDATE_SNAPSHOTS";
/// Crates that must never appear in the model crate's dependency tree.
const UI_CRATES: [&str; 6] = ["egui", "eframe", "wgpu", "winit", "web-sys", "egui_plot"];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("explore") => explore(args.get(1).map(String::as_str)),
        Some("bench") => bench(args.iter().any(|a| a == "--quick")),
        Some("wasm") => wasm_check(),
        Some("imports") => imports::check(&root()),
        Some("serve") => web::serve(),
        Some("web") => web::build_web().map(|_| ()),
        Some("publish") => web::publish(args.get(1).map(PathBuf::from)),
        Some("e2e") => web::browser_tests(),
        Some("wasm-size") => web::check_wasm_size(),
        _ => Err(
            "usage: cargo xtask <test | explore [SEED] | serve | web | publish [DIR] | e2e | wasm-size | bench [--quick] | wasm | imports>"
                .to_owned(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    c.current_dir(root());
    c
}

/// Cargo with clippy as the compiler of the workspace's own crates, warnings as errors: the release
/// build that the tests run is linted while it compiles, so the dependencies are built once (a
/// separate `cargo clippy` builds all of them again in check mode, about nine minutes on two cores).
/// Every release build of the workspace in `cargo xtask test` goes through this, so none rebuilds.
fn linted_cargo() -> Command {
    let mut c = cargo();
    c.env("RUSTC_WORKSPACE_WRAPPER", clippy_driver())
        // How `cargo clippy -- -D warnings` hands its arguments to clippy-driver.
        .env(
            "CLIPPY_ARGS",
            "-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__",
        );
    c
}

/// clippy-driver beside the cargo that runs this (rustup's toolchain directory), else from PATH.
fn clippy_driver() -> PathBuf {
    let beside = std::env::var_os("CARGO")
        .map(PathBuf::from)
        .and_then(|c| c.parent().map(|d| d.join("clippy-driver")))
        .filter(|p| p.is_file());
    beside.unwrap_or_else(|| PathBuf::from("clippy-driver"))
}

fn run(what: &str, cmd: &mut Command) -> Result<(), String> {
    println!("xtask: {what}");
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// `cargo test --workspace --profile ci`, without UPDATE_SNAPSHOTS: egui_kittest rewrites the
/// reference images instead of comparing with them when it is set, and the tests must compare.
fn test_command() -> Command {
    let mut cmd = linted_cargo();
    cmd.args(["test", "--workspace", "--profile", TEST_PROFILE])
        .env_remove(SNAPSHOT_UPDATE_VAR);
    cmd
}

/// Runs the workspace tests, echoing their output, and closes with one `N passed, N failed` line.
fn run_tests() -> Result<(), String> {
    use std::io::{BufRead as _, BufReader};
    println!("xtask: cargo test (workspace, profile ci, linted by clippy)");
    let mut child = test_command()
        .stdout(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("cargo test: cannot start: {e}"))?;
    let (mut passed, mut failed) = (0u64, 0u64);
    if let Some(stdout) = child.stdout.take() {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            println!("{line}");
            if let Some(rest) = line.strip_prefix("test result: ") {
                for part in rest.split(['.', ';']) {
                    let mut words = part.split_whitespace();
                    if let (Some(n), Some(kind)) = (words.next(), words.next()) {
                        let n: u64 = n.parse().unwrap_or(0);
                        match kind {
                            "passed" => passed += n,
                            "failed" => failed += n,
                            _ => {}
                        }
                    }
                }
            }
        }
    }
    let status = child.wait().map_err(|e| format!("cargo test: {e}"))?;
    println!("tests: {passed} passed, {failed} failed");
    if status.success() && passed > 0 {
        Ok(())
    } else {
        Err(format!(
            "cargo test failed ({status}, {passed} passed, {failed} failed)"
        ))
    }
}

fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

fn test() -> Result<(), String> {
    if let Some(v) = std::env::var_os(SNAPSHOT_UPDATE_VAR) {
        println!(
            "xtask: ignoring {SNAPSHOT_UPDATE_VAR}={} (cleared for the test run: the snapshots are \
             compared, not rewritten; run `cargo test` yourself to update them)",
            v.to_string_lossy()
        );
    }
    // The rendered UI snapshots need a Vulkan driver: lavapipe renders on the CPU.
    web::ensure_apt(&["mesa-vulkan-drivers"], "the rendered UI snapshots")?;
    run(
        "cargo fmt --check",
        cargo().args(["fmt", "--all", "--", "--check"]),
    )?;
    run(
        "clippy: build all targets (profile ci), warnings are errors",
        linted_cargo().args(LINTED_BUILD_ARGS),
    )?;
    imports::check(&root())?;
    run_tests()?;
    model_has_no_ui_dependency()?;
    // The engine's wasm32 build is part of the browser build (the app depends on it), so it is
    // not built a second time on its own here; `cargo xtask wasm` builds it alone.
    web::browser_tests()?;
    println!("xtask: all checks passed");
    Ok(())
}

/// The property tests on new cases: CI draws them from a fixed seed (`proptest_config` in each
/// test binary), this from `SEED` or one drawn from the clock, printed first so a failure can be
/// replayed with `cargo xtask explore SEED`.
fn explore(seed: Option<&str>) -> Result<(), String> {
    let seed: u64 = match seed {
        Some(s) => s
            .parse()
            .map_err(|_| format!("explore: the seed must be a whole number, not '{s}'"))?,
        None => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64),
    };
    println!("xtask: exploring with PROPTEST_RNG_SEED={seed} (replay: cargo xtask explore {seed})");
    let mut cmd = test_command();
    cmd.env("PROPTEST_RNG_SEED", seed.to_string());
    run(
        &format!("cargo test with PROPTEST_RNG_SEED={seed}"),
        &mut cmd,
    )
}

fn model_has_no_ui_dependency() -> Result<(), String> {
    println!("xtask: the model crate has no UI dependency");
    let tree = output(cargo().args([
        "tree",
        "-p",
        "stewart-model",
        "-e",
        "normal",
        "--prefix",
        "none",
    ]))
    .ok_or("cargo tree failed")?;
    for line in tree.lines() {
        let name = line.split_whitespace().next().unwrap_or("");
        if UI_CRATES.contains(&name) {
            return Err(format!("stewart-model depends on the UI crate {name}"));
        }
    }
    Ok(())
}

/// Builds the model crate for wasm32 (it must stay buildable without the app).
fn wasm_check() -> Result<(), String> {
    let toolchain = ensure_wasm_toolchain()?;
    let mut cmd = match toolchain {
        web::WasmToolchain::Rustup => cargo(),
        web::WasmToolchain::Debian => {
            let mut c = Command::new("/usr/bin/cargo");
            c.current_dir(root());
            c
        }
    };
    toolchain.configure(&mut cmd);
    run("build stewart-model for wasm32", cmd.args(WASM_BUILD_ARGS))
}

/// rustup's wasm32 target if present or quickly installable, else Debian's rustc-web with the std
/// built from source (see shared/docs/toolchain.md), installed when missing.
fn ensure_wasm_toolchain() -> Result<web::WasmToolchain, String> {
    let installed = output(Command::new("rustup").args(["target", "list", "--installed"]))
        .is_some_and(|t| t.lines().any(|l| l.trim() == WASM_TARGET));
    if installed {
        return Ok(web::WasmToolchain::Rustup);
    }
    if debian_toolchain_present() {
        return Ok(web::WasmToolchain::Debian);
    }
    if try_rustup_target() {
        return Ok(web::WasmToolchain::Rustup);
    }
    ensure_debian_wasm_toolchain()?;
    Ok(web::WasmToolchain::Debian)
}

fn try_rustup_target() -> bool {
    println!("xtask: trying `rustup target add {WASM_TARGET}` (60 s at most)");
    Command::new("timeout")
        .args(["60", "rustup", "target", "add", WASM_TARGET])
        .status()
        .is_ok_and(|s| s.success())
}

fn debian_toolchain_present() -> bool {
    Path::new("/usr/bin/rustc").exists()
        && Path::new("/usr/bin/cargo").exists()
        && output(Command::new("/usr/bin/rustc").args(["--print", "sysroot"])).is_some_and(|s| {
            Path::new(s.trim())
                .join("lib/rustlib/src/rust/library")
                .exists()
        })
}

fn ensure_debian_wasm_toolchain() -> Result<(), String> {
    if debian_toolchain_present() {
        return Ok(());
    }
    web::ensure_apt(
        &[
            "rustc-web",
            "cargo-web",
            "rust-web-src",
            "rust-web-llvm",
            "lld-22",
        ],
        &format!("a wasm32 standard library (or `rustup target add {WASM_TARGET}`)"),
    )
}

fn bench(quick: bool) -> Result<(), String> {
    run(
        "build the stewart CLI (release)",
        cargo().args(["build", "--release", "-p", "stewart-cli"]),
    )?;
    let mut criterion = cargo();
    criterion.args(["bench", "-p", "stewart-model", "--bench", "engine"]);
    if quick {
        criterion.args(["--", "--quick"]);
    }
    run("criterion benchmarks", &mut criterion)?;
    run(
        "compare with scipy.signal.lsim and python-control",
        Command::new("bash")
            .current_dir(root())
            .arg("scripts/bench_python.sh"),
    )?;
    run(
        "compare the vector fit with scikit-rf's VectorFitting",
        Command::new("bash")
            .current_dir(root())
            .arg("scripts/vf_compare.sh"),
    )?;
    run(
        "compare the calibration with scipy's least_squares around lsim",
        Command::new("bash")
            .current_dir(root())
            .arg("scripts/calibrate_compare.sh"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_test_run_clears_update_snapshots() {
        let cmd = test_command();
        let cleared = cmd
            .get_envs()
            .any(|(k, v)| k == SNAPSHOT_UPDATE_VAR && v.is_none());
        assert!(cleared, "cargo test would inherit {SNAPSHOT_UPDATE_VAR}");
        let args: Vec<_> = cmd.get_args().collect();
        assert_eq!(args, ["test", "--workspace", "--profile", "ci"]);
    }

    #[test]
    fn the_wasm_size_budget_is_enforced() {
        let at = |gz: u64| format!("{{\"wasm_bytes\": 7120000, \"wasm_gzip_bytes\": {gz}}}\n");
        assert!(web::wasm_size_verdict(&at(2_490_000)).is_ok());
        assert!(web::wasm_size_verdict(&at(2_800_000)).is_ok());
        let over = web::wasm_size_verdict(&at(2_800_001))
            .err()
            .unwrap_or_default();
        assert!(over.contains("over its budget"), "{over}");
        // Not measured (gzip missing writes 0) or no file content: a failure, not a pass.
        assert!(web::wasm_size_verdict(&at(0)).is_err());
        assert!(web::wasm_size_verdict("{}").is_err());
        assert!(web::wasm_size_verdict("").is_err());
    }
}
