//! The browser app's toolchain, release build (Trunk, the CSP hash), a static file
//! server on 127.0.0.1, and the headless-Chromium end-to-end tests.

use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::Command;

use base64::Engine as _;
use sha2::Digest as _;

use crate::{output, root, run};

const TRUNK_VERSION: &str = "0.21.14";
/// The gzipped wasm's budget: at most 2.8 MB, the limit issue 10 sets for the app with the docking
/// test (it was 2.5 MB before the docking section entered the scenario). The size is deterministic
/// for a given source and toolchain, so exceeding it fails `cargo xtask test`; the timings are only
/// reported.
pub const WASM_GZIP_BUDGET_BYTES: u64 = 2_800_000;
const WASM_BINDGEN_VERSION: &str = "0.2.130";

/// Which compiler builds wasm32.
pub enum WasmToolchain {
    /// rustup's, with the wasm32 target installed.
    Rustup,
    /// Debian's rustc-web, with the std built from source.
    Debian,
}

impl WasmToolchain {
    /// Sets the environment a wasm32 build needs on `cmd`.
    pub fn configure(&self, cmd: &mut Command) {
        if let Self::Debian = self {
            let path = format!("/usr/bin:{}", std::env::var("PATH").unwrap_or_default());
            cmd.env("PATH", path)
                .env("RUSTC", "/usr/bin/rustc")
                .env("RUSTC_BOOTSTRAP", "1")
                .env("CARGO_UNSTABLE_BUILD_STD", "std,panic_abort")
                .env_remove("RUSTUP_TOOLCHAIN")
                .env_remove("CARGO");
        }
    }
}

fn cargo_bin(name: &str) -> PathBuf {
    let home = std::env::var("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cargo")
        });
    home.join("bin").join(name)
}

fn has_version(program: &Path, version: &str) -> bool {
    output(Command::new(program).arg("--version")).is_some_and(|v| v.contains(version))
}

fn is_root() -> bool {
    output(Command::new("id").arg("-u")).is_some_and(|u| u.trim() == "0")
}

/// Installs Debian packages that are missing (as root); a clear error otherwise.
pub fn ensure_apt(packages: &[&str], why: &str) -> Result<(), String> {
    let missing: Vec<&str> = packages
        .iter()
        .copied()
        .filter(|p| {
            !output(Command::new("dpkg-query").args(["-W", "-f=${Status}", p]))
                .is_some_and(|s| s.contains("install ok installed"))
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    if !is_root() || !Path::new("/usr/bin/apt-get").exists() {
        return Err(format!(
            "{why} needs the Debian packages {} (apt-get install them)",
            missing.join(" ")
        ));
    }
    run(
        "apt-get update",
        Command::new("apt-get").args(["update", "-qq"]),
    )?;
    run(
        &format!("apt-get install {}", missing.join(" ")),
        Command::new("apt-get")
            .env("DEBIAN_FRONTEND", "noninteractive")
            .args(["install", "-y", "-qq"])
            .args(&missing),
    )
}

/// Trunk and wasm-bindgen-cli at the versions the lock file needs, installed once.
fn ensure_web_tools() -> Result<(PathBuf, PathBuf), String> {
    let trunk = cargo_bin("trunk");
    if !has_version(&trunk, TRUNK_VERSION) {
        run(
            &format!("cargo install trunk {TRUNK_VERSION} (about 8 minutes, once)"),
            Command::new("cargo").args([
                "install",
                "trunk",
                "--version",
                TRUNK_VERSION,
                "--locked",
            ]),
        )?;
    }
    let bindgen = cargo_bin("wasm-bindgen");
    if !has_version(&bindgen, WASM_BINDGEN_VERSION) {
        // Without --locked: its lock file names a dependency version the registry does not have.
        run(
            &format!(
                "cargo install wasm-bindgen-cli {WASM_BINDGEN_VERSION} (about 3 minutes, once)"
            ),
            Command::new("cargo").args([
                "install",
                "wasm-bindgen-cli",
                "--version",
                WASM_BINDGEN_VERSION,
            ]),
        )?;
    }
    Ok((trunk, bindgen))
}

/// The CLI that the test build made (the browser checks compare with it).
fn stewart_cli() -> PathBuf {
    root()
        .join("target")
        .join(crate::TEST_PROFILE)
        .join("stewart")
}

/// Builds the release web app into dist/ with Trunk, then puts the loader's hash into the CSP.
pub fn build_web() -> Result<PathBuf, String> {
    let toolchain = crate::ensure_wasm_toolchain()?;
    let (trunk, _) = ensure_web_tools()?;
    let mut cmd = Command::new(&trunk);
    cmd.current_dir(root()).args(["build", "--release"]);
    toolchain.configure(&mut cmd);
    run("trunk build --release", &mut cmd)?;
    let dist = root().join("dist");
    let wasm = find_wasm(&dist)?;
    // No wasm-opt: Debian's binaryen 108 rewrites this module (reference types) into one Chromium
    // rejects, and the size profile (opt-level z, fat LTO, stripped) already meets the budget.
    let raw = std::fs::metadata(&wasm).map(|m| m.len()).unwrap_or(0);
    let gz = gzip_size(&wasm);
    println!(
        "xtask: wasm {:.2} MB raw, {} gzipped",
        mb(raw),
        gz.map_or_else(|| "?".to_owned(), |g| format!("{:.2} MB", mb(g)))
    );
    let sizes = format!(
        "{{\"wasm_bytes\": {raw}, \"wasm_gzip_bytes\": {}}}\n",
        gz.unwrap_or(0)
    );
    let _ = std::fs::create_dir_all(root().join("target/e2e"));
    let size_file = wasm_size_file();
    std::fs::write(&size_file, sizes).map_err(|e| format!("{}: {e}", size_file.display()))?;
    insert_csp_hash(&dist.join("index.html"))?;
    Ok(dist)
}

fn wasm_size_file() -> PathBuf {
    root().join("target/e2e/wasm-size.json")
}

/// Reads what `build_web` wrote to target/e2e/wasm-size.json and fails when the gzipped wasm is
/// over its budget, or was not measured.
pub fn check_wasm_size() -> Result<(), String> {
    let path = wasm_size_file();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let verdict = wasm_size_verdict(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("xtask: {verdict}");
    Ok(())
}

/// The budget applied to the text of wasm-size.json: a line to print, or why it fails.
pub fn wasm_size_verdict(text: &str) -> Result<String, String> {
    let gz = json_u64(text, "wasm_gzip_bytes")
        .filter(|&g| g > 0)
        .ok_or_else(|| format!("no gzipped wasm size in {text:?}"))?;
    if gz > WASM_GZIP_BUDGET_BYTES {
        return Err(format!(
            "the wasm is {gz} bytes ({:.3} MB) gzipped, over its budget of {WASM_GZIP_BUDGET_BYTES} \
             bytes ({:.1} MB)",
            mb(gz),
            mb(WASM_GZIP_BUDGET_BYTES)
        ));
    }
    Ok(format!(
        "wasm {gz} bytes ({:.3} MB) gzipped, within its budget of {:.1} MB",
        mb(gz),
        mb(WASM_GZIP_BUDGET_BYTES)
    ))
}

/// The unsigned integer after `"key":` in a flat JSON object.
fn json_u64(text: &str, key: &str) -> Option<u64> {
    let quoted = format!("\"{key}\"");
    let rest = &text[text.find(&quoted)? + quoted.len()..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let end = rest
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

#[allow(clippy::cast_precision_loss)]
fn mb(bytes: u64) -> f64 {
    bytes as f64 / 1e6
}

fn gzip_size(path: &Path) -> Option<u64> {
    let out = Command::new("gzip")
        .args(["-9", "-c"])
        .arg(path)
        .output()
        .ok()?;
    out.status.success().then_some(out.stdout.len() as u64)
}

fn find_wasm(dist: &Path) -> Result<PathBuf, String> {
    std::fs::read_dir(dist)
        .map_err(|e| format!("{}: {e}", dist.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "wasm"))
        .ok_or_else(|| "trunk produced no .wasm in dist/".to_owned())
}

/// Replaces CSP_SCRIPT_HASH in the page's Content-Security-Policy with the sha256 of every inline
/// script Trunk wrote, so the policy allows exactly those and nothing else inline.
fn insert_csp_hash(index: &Path) -> Result<(), String> {
    let html = std::fs::read_to_string(index).map_err(|e| format!("{}: {e}", index.display()))?;
    let mut hashes = Vec::new();
    let mut rest = html.as_str();
    while let Some(start) = rest.find("<script") {
        let tag_end = rest[start..]
            .find('>')
            .map(|i| start + i + 1)
            .ok_or("unclosed <script")?;
        let tag = &rest[start..tag_end];
        let close = rest[tag_end..]
            .find("</script>")
            .map(|i| tag_end + i)
            .ok_or("no </script>")?;
        if !tag.contains("src=") {
            let body = &rest[tag_end..close];
            let digest = sha2::Sha256::digest(body.as_bytes());
            hashes.push(format!(
                "'sha256-{}'",
                base64::engine::general_purpose::STANDARD.encode(digest)
            ));
        }
        rest = &rest[close..];
    }
    let html = html.replace("CSP_SCRIPT_HASH", &hashes.join(" "));
    std::fs::write(index, html).map_err(|e| format!("{}: {e}", index.display()))
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("css") => "text/css",
        _ => "application/octet-stream",
    }
}

fn handle(mut stream: TcpStream, dist: &Path) {
    let mut reader = BufReader::new(match stream.try_clone() {
        Ok(s) => s,
        Err(_) => return,
    });
    let mut request_line = String::new();
    if reader.read_line(&mut request_line).is_err() {
        return;
    }
    // Drain the headers.
    let mut line = String::new();
    while reader.read_line(&mut line).is_ok_and(|n| n > 2) {
        line.clear();
    }
    let path = request_line.split_whitespace().nth(1).unwrap_or("/");
    let path = path.split(['?', '#']).next().unwrap_or("/");
    let relative = path.trim_start_matches('/');
    // A directory serves its index.html, as static hosts do (the app on a sub-path).
    let file = if relative.is_empty() {
        dist.join("index.html")
    } else {
        dist.join(relative)
    };
    let file = if file.is_dir() {
        file.join("index.html")
    } else {
        file
    };
    let safe = !relative.split('/').any(|c| c == "..");
    let (status, body, ctype) = match (safe, std::fs::File::open(&file)) {
        (true, Ok(mut f)) => {
            let mut body = Vec::new();
            if f.read_to_end(&mut body).is_ok() {
                ("200 OK", body, content_type(&file))
            } else {
                (
                    "500 Internal Server Error",
                    b"read error".to_vec(),
                    "text/plain",
                )
            }
        }
        _ => ("404 Not Found", b"not found".to_vec(), "text/plain"),
    };
    let header = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(header.as_bytes());
    let _ = stream.write_all(&body);
}

/// Serves `dist` on 127.0.0.1:`port` (0 picks a free port) in a background thread; returns the port.
pub fn spawn_server(dist: PathBuf, port: u16) -> Result<u16, String> {
    let listener = TcpListener::bind(("127.0.0.1", port))
        .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))?;
    let port = listener.local_addr().map_err(|e| e.to_string())?.port();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let dist = dist.clone();
            std::thread::spawn(move || handle(stream, &dist));
        }
    });
    Ok(port)
}

/// Copies a directory tree (the built app) to `to`, replacing what was there.
pub fn copy_tree(from: &Path, to: &Path) -> Result<(), String> {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).map_err(|e| format!("{}: {e}", to.display()))?;
    for entry in std::fs::read_dir(from).map_err(|e| format!("{}: {e}", from.display()))? {
        let entry = entry.map_err(|e| e.to_string())?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(|e| format!("{}: {e}", src.display()))?;
        }
    }
    Ok(())
}

/// `cargo xtask publish [DIR]`: the folder a teacher copies to any static host (default
/// `target/publish/stewart-dock`): the release build with relative paths, so it works from any
/// sub-path, and the service worker that keeps it running offline after the first visit.
pub fn publish(dir: Option<PathBuf>) -> Result<(), String> {
    let dist = build_web()?;
    let out = dir.unwrap_or_else(|| root().join("target/publish/stewart-dock"));
    copy_tree(&dist, &out)?;
    let files = std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0);
    println!(
        "xtask: the app is in {} ({files} files). Copy that folder to any static web host, at any \
         path (for example https://example.edu/courses/dynamics/stewart-dock/); it needs no server \
         code, and after the first visit it also runs offline.",
        out.display()
    );
    Ok(())
}

/// `cargo xtask serve`: build and serve on http://127.0.0.1:8080/ until interrupted.
pub fn serve() -> Result<(), String> {
    let dist = build_web()?;
    let port = spawn_server(dist, 8080)?;
    println!("xtask: Stewart Dock is served at http://127.0.0.1:{port}/ (Ctrl-C to stop)");
    loop {
        std::thread::park();
    }
}

/// The browser tests: build, serve on a free port, run the Playwright script in headless Chromium.
pub fn browser_tests() -> Result<(), String> {
    ensure_apt(&["chromium"], "the browser tests")?;
    let dist = build_web()?;
    // The published folder on a sub-path of another site, as a teacher would host it.
    let site = root().join("target/e2e/site");
    copy_tree(&dist, &site.join("courses/dynamics/stewart-dock"))?;
    let site_port = spawn_server(site, 0)?;
    let port = spawn_server(dist, 0)?;
    let e2e = root().join("tests/e2e");
    if !e2e.join("node_modules/playwright-core").exists()
        || !e2e.join("node_modules/@axe-core/playwright").exists()
    {
        run(
            "npm ci (playwright-core, @axe-core/playwright)",
            Command::new("npm")
                .current_dir(&e2e)
                .args(["ci", "--no-audit", "--no-fund"]),
        )?;
    }
    run(
        "build the stewart CLI (the same build as the tests', so nothing rebuilds)",
        crate::linted_cargo().args(crate::LINTED_BUILD_ARGS),
    )?;
    let link = output(Command::new(stewart_cli()).args([
        "link", "--set", "k4=12345", "--set", "m3=9.5", "--view", "time",
    ]))
    .ok_or("stewart link failed")?;
    let modal = output(
        Command::new(stewart_cli())
            .args(["modal", "--json", "--set", "k4=12345", "--set", "m3=9.5"]),
    )
    .ok_or("stewart modal failed")?;
    let dock_sets = [
        "--set",
        "delay_s=0.012",
        "--set",
        "closing_velocity_m_s=0.08",
    ];
    let dock = output(
        Command::new(stewart_cli())
            .args(["dock", "--json"])
            .args(dock_sets),
    )
    .ok_or("stewart dock failed")?;
    let dock_map = output(
        Command::new(stewart_cli())
            .args([
                "dock",
                "--json",
                "--map",
                "delay_s=0:0.03:41",
                "--map",
                "contact_stiffness_n_per_m=1e4:1e6:31:log",
            ])
            .args(dock_sets),
    )
    .ok_or("stewart dock --map failed")?;
    // The same map with the prediction compensating (the browser's compensated map against it).
    let dock_map_predicted = output(
        Command::new(stewart_cli())
            .args([
                "dock",
                "--json",
                "--compensation",
                "prediction",
                "--map",
                "delay_s=0:0.03:41",
                "--map",
                "contact_stiffness_n_per_m=1e4:1e6:31:log",
            ])
            .args(dock_sets),
    )
    .ok_or("stewart dock --compensation prediction --map failed")?;
    let out_dir = root().join("target/e2e");
    let _ = std::fs::create_dir_all(&out_dir);
    // A synthetic test the browser loads through its file input, and the CLI's calibration of it.
    let cal_csv = out_dir.join("bench-test.csv");
    output(Command::new(stewart_cli()).args([
        "calibrate",
        "--synthesize",
        &cal_csv.to_string_lossy(),
        "--true",
        "c1=2.6e4,k4=5.8e4",
        "--experiment",
        "chirp:1000,1,30,1.6",
        "--outputs",
        "x1,a1",
        "--noise-fraction",
        "0.02",
        "--seed",
        "11",
    ]))
    .ok_or("stewart calibrate --synthesize failed")?;
    let cal = output(Command::new(stewart_cli()).args([
        "calibrate",
        "--input",
        &cal_csv.to_string_lossy(),
        "--free",
        "c1,k4",
        "--json",
    ]))
    .ok_or("stewart calibrate failed")?;
    let browser = run(
        "browser tests (headless Chromium, Playwright)",
        Command::new("node")
            .current_dir(&e2e)
            .arg("run.mjs")
            .env("APP_URL", format!("http://127.0.0.1:{port}/"))
            .env(
                "SUBPATH_URL",
                format!("http://127.0.0.1:{site_port}/courses/dynamics/stewart-dock/"),
            )
            .env("CLI_LINK", link.trim())
            .env("CLI_MODAL", modal.trim())
            .env("CLI_DOCK", dock.trim())
            .env("CLI_DOCK_MAP", dock_map.trim())
            .env("CLI_DOCK_MAP_PREDICTION", dock_map_predicted.trim())
            .env("CLI_CAL", cal.trim())
            .env("CAL_CSV", &cal_csv)
            .env("OUT_DIR", &out_dir)
            .env("CHROMIUM", "/usr/bin/chromium"),
    );
    // The same page driven as a person drives it: real wheel, keys, clicks and touches.
    let person = run(
        "browser tests as a person (real wheel, key, click and touch events)",
        Command::new("node")
            .current_dir(&e2e)
            .arg("person.mjs")
            .env("APP_URL", format!("http://127.0.0.1:{port}/"))
            .env("OUT_DIR", &out_dir)
            .env("CHROMIUM", "/usr/bin/chromium"),
    );
    // Screen readers, the keyboard alone, axe-core, reduced motion and narrow screens.
    let access = run(
        "browser accessibility tests (axe-core, keyboard only, reduced motion)",
        Command::new("node")
            .current_dir(&e2e)
            .arg("access.mjs")
            .env("APP_URL", format!("http://127.0.0.1:{port}/"))
            .env("OUT_DIR", &out_dir)
            .env("STEWART_CLI", stewart_cli())
            .env("CHROMIUM", "/usr/bin/chromium"),
    );
    // The size budget is a gate like the browser checks; all are reported before failing.
    let size = check_wasm_size();
    let errors: Vec<String> = [browser, person, access, size]
        .into_iter()
        .filter_map(Result::err)
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("; "))
    }
}
