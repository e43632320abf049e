//! `cargo xtask <command>`: the workspace's automation.
//!
//! - `test`: everything CI runs, on a fresh clone — installs the cross targets, then format and
//!   lint checks, host tests (unit, integration, doc, benchmarks in test mode), release cross
//!   builds of the firmware-side crates for Cortex-M4F, Cortex-M0+ and Cortex-M3, and the
//!   link-time check that `validate` and `step` (f32 and fixed point) keep no panic path
//!   (`boards/no-panic-check`).
//! - `bench`: the criterion benchmarks of `fw-core`'s step.
//! - `c-firmware`: only `test`'s C-ABI step (build `libfw_core_c.a`, link the C closed loop
//!   with `arm-none-eabi-gcc`, run it on QEMU; the tools must be installed, as `test` does).
//! - `firmware-report`: build the Cortex-M4F and the FPU-less firmware and write
//!   `firmware-report.md` in the target directory (instructions per step, f32 on the M4F and fixed point on
//!   Cortex-M3/M0+; flash/RAM, stack high-water marks).
//!
//! `test` also builds the QEMU firmware (`boards/qemu-m4f`) and runs the processor-in-the-loop
//! agreement test: host-sim's closed-loop streams replayed on the emulated MCU must reproduce the
//! host's `f32` outputs byte for byte; then the lock-step closed loop through the firmware
//! (`tests/tests/qemu_closed_loop.rs`, ignored in a plain `cargo test`, run here with
//! `--ignored`): host-sim's plant driven by the ARM binary must give the in-process trace bit
//! for bit; then the drive side of the link (`tests/tests/qemu_link.rs`, `drive_link`: the
//! watchdog against a stalled, killed or corrupting host, frame storms, the deployment split
//! against its replay). It installs what that needs: `qemu-system-arm` (Debian), the `llvm-tools` rustup
//! component, `flip-link`, and for host-sim's SDP certificate the system OpenBLAS
//! (`libopenblas-dev`, Debian). The fixed-point (`Q32`) controller gets the same treatment without an
//! FPU (`boards/qemu-nofpu`, built for Cortex-M3 and Cortex-M0+, run on QEMU's Cortex-M3
//! `mps2-an385`): its outputs must equal the host's `Q32` outputs to the bit.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Cross targets every firmware-side crate must build for: Cortex-M4F, Cortex-M0+, Cortex-M3.
const TARGETS: &[&str] = &["thumbv7em-none-eabihf", "thumbv6m-none-eabi", "thumbv7m-none-eabi"];

/// The FPU-less firmware's targets (`boards/qemu-nofpu`, fixed point).
const NOFPU_TARGETS: &[&str] = &["thumbv7m-none-eabi", "thumbv6m-none-eabi"];

/// QEMU's Cortex-M3 machine, which runs both FPU-less builds (ARMv6-M is a subset of ARMv7-M).
const NOFPU_MACHINE: &[&str] = &["-cpu", "cortex-m3", "-machine", "mps2-an385"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// The workspace's target directory as cargo resolves it (`CARGO_TARGET_DIR`, `build.target-dir`
/// in a cargo config, or `./target`): `cargo metadata`'s `target_directory`, asked once. Every
/// path xtask builds into or reads from is under it, so a set `CARGO_TARGET_DIR` is honoured
/// end to end (the C-ABI firmware link finds `libfw_core_c.a` where cargo put it).
fn target_dir() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| match resolve_target_dir() {
        Ok(dir) => dir,
        Err(e) => {
            eprintln!("xtask: {e}; using {}", root().join("target").display());
            root().join("target")
        }
    })
    .clone()
}

/// Ask `cargo metadata` for the target directory.
fn resolve_target_dir() -> Result<PathBuf, String> {
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .output()
        .map_err(|e| format!("cargo metadata: cannot start: {e}"))?;
    if !out.status.success() {
        return Err(format!("cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
    }
    target_directory_of(&String::from_utf8_lossy(&out.stdout))
        .ok_or_else(|| "cargo metadata: no target_directory in its output".to_string())
}

/// The `"target_directory"` string of `cargo metadata`'s JSON (JSON string escapes decoded).
fn target_directory_of(json: &str) -> Option<PathBuf> {
    let key = "\"target_directory\"";
    let rest = json[json.find(key)? + key.len()..].trim_start().strip_prefix(':')?.trim_start().strip_prefix('"')?;
    let mut out = String::new();
    let mut chars = rest.chars();
    loop {
        match chars.next()? {
            '"' => return Some(PathBuf::from(out)),
            '\\' => match chars.next()? {
                'n' => out.push('\n'),
                't' => out.push('\t'),
                'r' => out.push('\r'),
                'b' => out.push('\u{8}'),
                'f' => out.push('\u{c}'),
                'u' => {
                    let hex: String = chars.by_ref().take(4).collect();
                    out.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
                }
                c => out.push(c),
            },
            c => out.push(c),
        }
    }
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn run(what: &str, mut cmd: Command) -> Result<(), String> {
    eprintln!("\n==> {what}");
    let status = cmd.status().map_err(|e| format!("{what}: cannot start: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{what}: failed ({status})")) }
}

fn ensure_targets() -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup is needed to install the cross targets {TARGETS:?}: {e}"))?;
    let installed = String::from_utf8_lossy(&out.stdout);
    let missing: Vec<&str> = TARGETS.iter().copied().filter(|t| !installed.lines().any(|l| l.trim() == *t)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let mut cmd = Command::new("rustup");
    cmd.args(["target", "add"]).args(&missing);
    run(&format!("rustup target add {}", missing.join(" ")), cmd)
}

fn have(cmd: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {cmd} >/dev/null 2>&1")]).status().is_ok_and(|s| s.success())
}

/// host-sim's SDP certificate links the system OpenBLAS (BLAS and LAPACK for Clarabel's PSD
/// cones, see `host-sim/certificate/system-blas`): Debian's `libopenblas-dev`.
fn ensure_host_libraries() -> Result<(), String> {
    let found = [
        "/usr/lib/x86_64-linux-gnu/libopenblas.so",
        "/usr/lib/aarch64-linux-gnu/libopenblas.so",
        "/usr/lib/libopenblas.so",
    ]
    .iter()
    .any(|p| Path::new(p).exists());
    if !found {
        let mut c = Command::new("sh");
        c.args(["-c", "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libopenblas-dev"]);
        run("install libopenblas-dev (Debian)", c)?;
    }
    Ok(())
}

fn ensure_firmware_tools() -> Result<(), String> {
    let newlib =
        Path::new("/usr/lib/arm-none-eabi/newlib").exists() || Path::new("/usr/lib/arm-none-eabi/lib").exists();
    if !have("qemu-system-arm") || !have("arm-none-eabi-gcc") || !newlib {
        let mut c = Command::new("sh");
        c.args([
            "-c",
            "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi",
        ]);
        run("install qemu-system-arm, gcc-arm-none-eabi, newlib (Debian)", c)?;
    }
    let mut c = Command::new("rustup");
    c.args(["component", "add", "llvm-tools"]);
    run("rustup component add llvm-tools", c)?;
    if !have("flip-link") {
        let mut c = cargo();
        c.args(["install", "flip-link", "--locked"]);
        run("cargo install flip-link", c)?;
    }
    Ok(())
}

fn firmware_dir() -> PathBuf {
    root().join("boards/qemu-m4f")
}

fn build_firmware() -> Result<(), String> {
    let mut c = cargo();
    c.current_dir(firmware_dir()).args(["build", "--release", "--target-dir"]).arg(target_dir());
    run("QEMU Cortex-M4F firmware (boards/qemu-m4f)", c)
}

fn nofpu_dir() -> PathBuf {
    root().join("boards/qemu-nofpu")
}

fn build_nofpu_firmware() -> Result<(), String> {
    for target in NOFPU_TARGETS {
        let mut c = cargo();
        c.current_dir(nofpu_dir()).args(["build", "--release", "--target", target, "--target-dir"]);
        c.arg(target_dir());
        run(&format!("FPU-less fixed-point firmware (boards/qemu-nofpu), {target}"), c)?;
    }
    Ok(())
}

fn elf(bin: &str) -> PathBuf {
    elf_for("thumbv7em-none-eabihf", bin)
}

fn elf_for(target: &str, bin: &str) -> PathBuf {
    target_dir().join(target).join("release").join(bin)
}

fn qemu(kernel: &Path, cwd: &Path) -> Result<String, String> {
    qemu_on(&["-cpu", "cortex-m4", "-machine", "mps2-an386"], kernel, cwd)
}

fn qemu_on(machine: &[&str], kernel: &Path, cwd: &Path) -> Result<String, String> {
    let out = Command::new("timeout")
        .args(["300", "qemu-system-arm"])
        .args(machine)
        .arg("-nographic")
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(kernel)
        .current_dir(cwd)
        .output()
        .map_err(|e| format!("qemu-system-arm: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => Ok(text),
        Some(124) => Err(format!("{}: QEMU timed out (treated as failure)\n{text}", kernel.display())),
        code => Err(format!("{}: exit {code:?}\n{text}", kernel.display())),
    }
}

fn build_c_library() -> Result<(), String> {
    let mut c = cargo();
    c.args(["build", "--release", "-p", "fw-core-c", "--target", "thumbv7em-none-eabihf"]);
    run("C ABI static library (boards/fw-core-c), thumbv7em-none-eabihf", c)
}

/// The C ABI on the target: `arm-none-eabi-gcc` links `libfw_core_c.a` (thumbv7em-none-eabihf)
/// into a C firmware for mps2-an386 that runs the C closed loop; its figures must hold.
fn c_firmware() -> Result<(), String> {
    let dir = root().join("boards/fw-core-c");
    let out = target_dir().join("c-firmware");
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    let exe = out.join("closed_loop.elf");
    let mut c = Command::new("arm-none-eabi-gcc");
    c.args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard"]);
    c.args(["-mfpu=fpv4-sp-d16", "--specs=rdimon.specs", "-Wl,--no-warn-execstack", "-T"]);
    c.arg(dir.join("c/mps2/mps2.ld")).arg("-I").arg(dir.join("include")).arg("-I").arg(dir.join("c"));
    c.arg(dir.join("c/mps2/vectors.c")).arg(dir.join("c/closed_loop.c"));
    c.arg(target_dir().join("thumbv7em-none-eabihf/release/libfw_core_c.a")).args(["-lm", "-o"]).arg(&exe);
    run("C firmware (arm-none-eabi-gcc + libfw_core_c.a) for mps2-an386", c)?;
    let log = qemu(&exe, &out)?;
    let value = |key: &str| -> Option<f64> {
        log.lines().find_map(|l| l.strip_prefix(key)?.trim().strip_prefix('=')?.trim().parse().ok())
    };
    let (final_error, max_error) = (value("final_error_rad"), value("max_error_rad"));
    match (final_error, max_error, value("bad_gear_ratio_code")) {
        (Some(f), Some(m), Some(code)) if f.abs() < 1e-4 && m < 0.01 && code == -11.0 => {
            eprintln!("    C closed loop on the M4F: max |e| = {m:e} rad, final |e| = {:e} rad", f.abs());
            Ok(())
        }
        _ => Err(format!("C firmware closed loop out of bounds:\n{log}")),
    }
}

/// Processor-in-the-loop agreement: replay host-sim's streams on the emulated MCU.
fn pil() -> Result<(), String> {
    let dir = target_dir().join("pil");
    let _ = std::fs::remove_dir_all(&dir);
    let mut c = cargo();
    // The `test` profile (opt-level 3) reuses the dependencies the host tests just built.
    c.args(["run", "--profile", "test", "-q", "-p", "host-sim", "--", "pil-streams", "--out"]).arg(&dir);
    run("PIL streams from host-sim closed loops (1/2/6 joints, FF7/FF8)", c)?;
    eprintln!("\n==> PIL replay on the emulated Cortex-M4F");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    if cases.len() < 6 {
        return Err(format!("expected 6 PIL cases in {}, found {}", dir.display(), cases.len()));
    }
    for case in cases {
        let log = qemu(&elf("pil"), &case)?;
        let got = std::fs::read(case.join("pil_out.bin")).map_err(|e| format!("{}: {e}", case.display()))?;
        let want = std::fs::read(case.join("expected.bin")).map_err(|e| format!("{}: {e}", case.display()))?;
        let name = case.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if got != want {
            let first = got.iter().zip(&want).position(|(a, b)| a != b);
            return Err(format!(
                "PIL {name}: firmware outputs differ from the host f32 step (lengths {} vs {}, first differing byte {first:?})",
                got.len(),
                want.len()
            ));
        }
        eprintln!("    {name}: {} output bytes identical ({})", got.len(), log.trim());
        for target in NOFPU_TARGETS {
            let _ = std::fs::remove_file(case.join("pil_q32_out.bin"));
            let log = qemu_on(NOFPU_MACHINE, &elf_for(target, "pil"), &case)?;
            let got = std::fs::read(case.join("pil_q32_out.bin")).map_err(|e| format!("{}: {e}", case.display()))?;
            let want = std::fs::read(case.join("expected_q32.bin")).map_err(|e| format!("{}: {e}", case.display()))?;
            if got != want {
                let first = got.iter().zip(&want).position(|(a, b)| a != b);
                return Err(format!(
                    "PIL {name}: {target} fixed-point outputs differ from the host Q32 step (lengths {} vs {}, first differing byte {first:?})",
                    got.len(),
                    want.len()
                ));
            }
            eprintln!("    {name}: {target} Q32, {} output bytes identical ({})", got.len(), log.trim());
        }
    }
    Ok(())
}

/// The plant in lock-step with the `closed_loop` firmware in QEMU: bit-identical traces,
/// target-side validation errors, corrupt frames, hung and exiting firmware. The tests need the
/// ELF just built, so they are `#[ignore]`d in the host test run and run here, none skipped.
fn qemu_closed_loop() -> Result<(), String> {
    let mut c = cargo();
    c.args(["test", "-p", "workspace-tests", "--test", "qemu_closed_loop", "--", "--ignored", "--nocapture"]);
    c.env("FW_CLOSED_LOOP_ELF", elf("closed_loop"));
    run("closed loop through the firmware in QEMU (lock-step with host-sim's plant)", c)
}

/// The drive side of the link (`drive_link`) in QEMU: a stalled, killed or corrupting host and
/// frame storms end in the watchdog fault; the deployment split equals its host replay.
fn qemu_link() -> Result<(), String> {
    let mut c = cargo();
    c.args([
        "test",
        "-p",
        "workspace-tests",
        "--test",
        "qemu_link",
        "--",
        "--ignored",
        "--nocapture",
        "--test-threads=1",
    ]);
    c.env("FW_DRIVE_LINK_ELF", elf("drive_link"));
    run("drive link through the firmware in QEMU (watchdog, storms, deployment split)", c)
}

fn insn_count_tool() -> Option<PathBuf> {
    let candidates = [
        std::env::var("QEMU_INSN_COUNT").ok().map(PathBuf::from),
        Some(root().join("../shared/tools/qemu-insn-count/count.sh")),
        Some(PathBuf::from("/work/shared/tools/qemu-insn-count/count.sh")),
    ];
    candidates.into_iter().flatten().find(|p| p.exists())
}

fn llvm_tool(name: &str) -> Result<PathBuf, String> {
    let out = Command::new("rustc").args(["--print", "sysroot"]).output().map_err(|e| e.to_string())?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let lib = sysroot.join("lib/rustlib");
    for entry in std::fs::read_dir(&lib).map_err(|e| e.to_string())?.flatten() {
        let p = entry.path().join("bin").join(name);
        if p.exists() {
            return Ok(p);
        }
    }
    Err(format!("{name} not found under {}: rustup component add llvm-tools", lib.display()))
}

/// A measured shape: its label without the tick, and the counts of its ticks.
type CountRow = (String, Vec<u64>);

/// Run the counting plugin on `elf` under `machine` (`None`: the tool's default, the M4F); returns
/// the marker overhead and the rows, overhead subtracted.
fn instruction_counts(tool: &Path, elf: &Path, machine: Option<&str>) -> Result<(u64, Vec<CountRow>), String> {
    let mut c = Command::new(tool);
    c.arg(elf);
    if let Some(m) = machine {
        c.env("QEMU_MACHINE", m);
    }
    let out = c.output().map_err(|e| format!("{}: {e}", tool.display()))?;
    if !out.status.success() {
        return Err(format!("{}: failed: {}", tool.display(), String::from_utf8_lossy(&out.stderr)));
    }
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    parse_counts(&text, elf)
}

/// The counting plugin's output: the marker overhead and the labelled rows, overhead subtracted.
fn parse_counts(text: &str, elf: &Path) -> Result<(u64, Vec<CountRow>), String> {
    if let Some(e) = text.lines().find(|l| l.starts_with("error ")) {
        return Err(format!("{}: {e}", elf.display()));
    }
    let labels: Vec<String> = text.lines().filter_map(|l| l.strip_prefix("label ").map(str::to_string)).collect();
    let counts: Vec<u64> = text
        .lines()
        .filter(|l| l.starts_with("region "))
        .filter_map(|l| l.split(':').nth(1)?.trim().strip_suffix(" insns")?.parse().ok())
        .collect();
    if labels.len() != counts.len() || counts.len() < 2 {
        return Err(format!("{}: {} labels but {} counted regions\n{text}", elf.display(), labels.len(), counts.len()));
    }
    let overhead = counts[0];
    let mut rows: Vec<CountRow> = Vec::new();
    for (label, count) in labels.iter().zip(&counts).skip(1) {
        let key = label.rsplit_once(" tick=").map_or(label.as_str(), |(k, _)| k).to_string();
        match rows.last_mut() {
            Some((k, v)) if *k == key => v.push(count.saturating_sub(overhead)),
            _ => rows.push((key, vec![count.saturating_sub(overhead)])),
        }
    }
    Ok((overhead, rows))
}

fn counts_list(v: &[u64]) -> String {
    v.iter().map(u64::to_string).collect::<Vec<_>>().join(" / ")
}

/// Instructions per step of the fixed-point controller (and, for comparison, `Q16` and soft-float
/// `f32`) without an FPU: the thumbv7m (Cortex-M3) and thumbv6m (Cortex-M0/M0+) builds of
/// `boards/qemu-nofpu`, both run on QEMU's Cortex-M3 model.
fn nofpu_report(tool: &Path) -> Result<String, String> {
    let machine = NOFPU_MACHINE.join(" ");
    let mut per_target = Vec::new();
    for target in NOFPU_TARGETS {
        per_target.push(instruction_counts(tool, &elf_for(target, "insn"), Some(&machine))?);
    }
    let mut md = format!(
        "## Without an FPU: fixed point (QEMU `{machine}`)\n\n\
         Instructions per `Controller::step`, same configurations as above (static K_v), three ticks each, \
         marker overhead subtracted. `q32` is fw-core's `I32F32` scalar, `q16` `I16F16`, `f32-soft` the f32 \
         controller in software floating point. The thumbv6m build is the Cortex-M0/M0+ code: ARMv6-M is a \
         subset of ARMv7-M, so the M3 model executes it instruction for instruction (QEMU's Cortex-M0 machine, \
         `microbit`, gives identical counts for the 1- and 2-joint shapes but has too little RAM for 6).\n\n\
         | arm | M | feedforward | scalar | thumbv7m (M3) | thumbv6m (M0+) |\n|---|---|---|---|---|---|\n"
    );
    let (m3, m0) = (&per_target[0].1, &per_target[1].1);
    for (key, v3) in m3 {
        let v0 = m0.iter().find(|(k, _)| k == key).map(|(_, v)| counts_list(v)).unwrap_or_default();
        let parts: Vec<&str> = key.split(' ').collect();
        md += &format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            parts.first().unwrap_or(&""),
            parts.get(1).map_or("", |m| m.trim_start_matches("M=")),
            parts.get(2).unwrap_or(&""),
            parts.get(3).unwrap_or(&""),
            counts_list(v3),
            v0
        );
    }
    Ok(md + "\n")
}

/// `drive_link`'s receive path per frame and the spsc hand-off (`-append mode=insn`), and its
/// flash beside `closed_loop`'s.
fn drive_link_report(tool: &Path) -> Result<String, String> {
    let mut c = Command::new(tool);
    c.arg(elf("drive_link")).args(["-append", "mode=insn"]);
    let out = c.output().map_err(|e| format!("{}: {e}", tool.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let (overhead, rows) = parse_counts(&text, &elf("drive_link"))?;
    let mut md = format!(
        "`drive_link` (marker overhead of {overhead} subtracted): receive path = frame read from memory (sync, \
         header, CRC) + decode + queue hand-off; hand-off = enqueue + dequeue of one message.\n\n\
         | arm | M | region | instructions |\n|---|---|---|---|\n"
    );
    for (key, v) in rows {
        let (arm, rest) = key.split_once(' ').unwrap_or((&key, ""));
        let (m, region) = rest.split_once(' ').unwrap_or((rest, ""));
        md += &format!("| {arm} | {} | {region} | {} |\n", m.trim_start_matches("M="), counts_list(&v));
    }
    let size = llvm_tool("llvm-size")?;
    md += "\n| binary | flash (text+rodata+data) B |\n|---|---|\n";
    for bin in ["closed_loop", "drive_link"] {
        let out = Command::new(&size).args(["-A"]).arg(elf(bin)).output().map_err(|e| e.to_string())?;
        let text = String::from_utf8_lossy(&out.stdout);
        let flash: u64 = [".vector_table", ".text", ".rodata", ".data"]
            .iter()
            .filter_map(|name| {
                text.lines()
                    .find(|l| l.split_whitespace().next() == Some(*name))
                    .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
            })
            .sum();
        md += &format!("| {bin} | {flash} |\n");
    }
    Ok(md + "\n")
}

/// Instruction counts, footprint and stack figures as a Markdown report.
fn firmware_report() -> Result<String, String> {
    let mut md = String::from("# fw-core firmware figures (Cortex-M4F, QEMU mps2-an386, release, LTO)\n\n");
    match insn_count_tool() {
        Some(tool) => {
            let (overhead, rows) = instruction_counts(&tool, &elf("insn"), None)?;
            md += &format!(
                "Instructions per `Controller::step` (f32, static K_v; marker overhead of {overhead} subtracted; \
                 counts are deterministic, three different ticks each):\n\n| arm | M | feedforward | instructions |\n|---|---|---|---|\n"
            );
            for (key, v) in rows {
                let parts: Vec<&str> = key.split(' ').collect();
                md += &format!(
                    "| {} | {} | {} | {} |\n",
                    parts.first().unwrap_or(&""),
                    parts.get(1).map_or("", |m| m.trim_start_matches("M=")),
                    parts.get(2).unwrap_or(&""),
                    counts_list(&v)
                );
            }
            md += "\n";
            md += &drive_link_report(&tool)?;
            md += &nofpu_report(&tool)?;
        }
        None => md += "Instruction counts skipped: qemu-insn-count tool not found (set QEMU_INSN_COUNT).\n\n",
    }
    let size = llvm_tool("llvm-size")?;
    md += "Footprint of the drive-shaped binaries (`drive1`: spong1, `drive6`: puma6; model compiled in, validated at \
           start-up, FF8 + PD; linked into 128 KiB flash / 32 KiB RAM):\n\n| binary | flash (text+rodata+data) B | RAM (data+bss) B | stack: validate B | stack: step B | caller frame B | Controller B |\n|---|---|---|---|---|---|---|\n";
    for bin in ["drive1", "drive6"] {
        let out = Command::new(&size).args(["-A"]).arg(elf(bin)).output().map_err(|e| e.to_string())?;
        let text = String::from_utf8_lossy(&out.stdout);
        let section = |name: &str| -> u64 {
            text.lines()
                .find(|l| l.split_whitespace().next() == Some(name))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
                .unwrap_or(0)
        };
        let flash = section(".vector_table") + section(".text") + section(".rodata") + section(".data");
        let ram = section(".data") + section(".bss") + section(".uninit");
        let log = qemu(&elf(bin), &root())?;
        let field = |k: &str| -> String {
            log.split_whitespace().find_map(|w| w.strip_prefix(&format!("{k}="))).unwrap_or("?").to_string()
        };
        md += &format!(
            "| {bin} | {flash} | {ram} | {} | {} | {} | {} |\n",
            field("validate"),
            field("step"),
            field("main_frame"),
            field("controller")
        );
    }
    Ok(md)
}

fn test() -> Result<(), String> {
    ensure_targets()?;
    ensure_host_libraries()?;
    let mut c = cargo();
    c.args(["fmt", "--all", "--", "--check"]);
    run("format check", c)?;
    for krate in ["boards/no-panic-check", "boards/qemu-m4f", "boards/qemu-nofpu", "boards/b-g431b-esc1"] {
        let mut c = cargo();
        c.args(["fmt", "--manifest-path"]).arg(root().join(krate).join("Cargo.toml")).args(["--", "--check"]);
        run(&format!("format check, {krate}"), c)?;
    }
    let mut c = cargo();
    c.args(["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"]);
    run("clippy", c)?;
    // All targets (unit, integration, examples, and the criterion benches run once in test mode)
    // in one build, then the doctests.
    let mut c = cargo();
    c.args(["test", "--workspace", "--all-targets"]);
    run("host tests (benches in test mode)", c)?;
    let mut c = cargo();
    c.args(["test", "--workspace", "--doc"]);
    run("doctests", c)?;
    for target in TARGETS {
        let mut c = cargo();
        c.args(["build", "--release", "-p", "board-common", "--target", target]);
        run(&format!("fw-core step, release, {target}"), c)?;
    }
    for target in TARGETS {
        let mut c = cargo();
        c.args(["build", "--release", "--manifest-path", "boards/no-panic-check/Cargo.toml", "--target-dir"]);
        c.arg(target_dir());
        c.args(["--target", target]);
        run(&format!("no panic path in validate/step (link check), {target}"), c)?;
    }
    build_c_library()?;
    let mut c = cargo();
    c.args(["build", "--release", "-p", "fw-core", "--features", "defmt", "--target", "thumbv7em-none-eabihf"]);
    run("fw-core with defmt, thumbv7em-none-eabihf", c)?;
    ensure_firmware_tools()?;
    build_firmware()?;
    let mut c = cargo();
    c.current_dir(firmware_dir()).args(["clippy", "--release", "--target-dir"]).arg(target_dir());
    c.args(["--", "-D", "warnings"]);
    run("clippy, boards/qemu-m4f", c)?;
    build_nofpu_firmware()?;
    let mut c = cargo();
    c.current_dir(nofpu_dir()).args(["clippy", "--release", "--target", "thumbv7m-none-eabi", "--target-dir"]);
    c.arg(target_dir()).args(["--", "-D", "warnings"]);
    run("clippy, boards/qemu-nofpu", c)?;
    // The boards' clippy runs do not lint path dependencies: lint board-common's semihosting
    // module (the QEMU PIL firmware's `main`, built only for the target) here.
    let mut c = cargo();
    c.args(["clippy", "--release", "-p", "board-common", "--features", "semihosting"]);
    c.args(["--target", "thumbv7em-none-eabihf", "--", "-D", "warnings"]);
    run("clippy, board-common with semihosting, thumbv7em-none-eabihf", c)?;
    let board = root().join("boards/b-g431b-esc1");
    let mut c = cargo();
    c.current_dir(&board).args(["clippy", "--release", "--target-dir"]).arg(target_dir());
    c.args(["--", "-D", "warnings"]);
    run("B-G431B-ESC1 board firmware (build + clippy; needs hardware to run)", c)?;
    pil()?;
    qemu_closed_loop()?;
    qemu_link()?;
    c_firmware()?;
    let report = firmware_report()?;
    write_report(&report)?;
    eprintln!("\nall checks passed");
    Ok(())
}

fn write_report(md: &str) -> Result<(), String> {
    let path = target_dir().join("firmware-report.md");
    std::fs::write(&path, md).map_err(|e| format!("{}: {e}", path.display()))?;
    eprintln!("\n{md}\n(written to {})", path.display());
    Ok(())
}

fn bench(extra: &[String]) -> Result<(), String> {
    let mut c = cargo();
    c.args(["bench", "-p", "fw-core", "--bench", "step", "--"]).args(extra);
    run("criterion: fw-core step", c)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("bench") => bench(&args[1..]),
        Some("c-firmware") => build_c_library().and_then(|()| c_firmware()),
        Some("firmware-report") => ensure_firmware_tools()
            .and_then(|()| build_firmware())
            .and_then(|()| build_nofpu_firmware())
            .and_then(|()| firmware_report())
            .and_then(|md| write_report(&md)),
        _ => Err("usage: cargo xtask <test|bench [criterion args]|firmware-report|c-firmware>".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_directory_is_read_from_cargo_metadata_json() {
        let json = r#"{"packages":[],"target_directory":"/work/t\\x \"q\"\u00e9","version":1,"workspace_root":"/w"}"#;
        assert_eq!(target_directory_of(json), Some(PathBuf::from("/work/t\\x \"q\"\u{e9}")));
        assert_eq!(target_directory_of(r#"{"target_directory" : "/a/b"}"#), Some(PathBuf::from("/a/b")));
        assert_eq!(target_directory_of(r#"{"workspace_root":"/w"}"#), None);
        assert_eq!(target_directory_of(r#"{"target_directory":"/unterminated"#), None);
    }

    #[test]
    fn cargo_metadata_honours_cargo_target_dir() {
        // The resolution xtask uses, with the variable set for the child only.
        let dir = std::env::temp_dir().join(format!("xtask-target-dir-{}", std::process::id()));
        let out = cargo()
            .env("CARGO_TARGET_DIR", &dir)
            .args(["metadata", "--format-version", "1", "--no-deps"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(target_directory_of(&String::from_utf8_lossy(&out.stdout)), Some(dir));
    }
}
