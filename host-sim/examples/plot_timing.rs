//! Times writing the per-run outputs of one default demo (`host-sim demo --no-sweep`: every
//! scenario × controller, SDP where it applies): each run's `write_run` (trace CSV, JSON and every
//! figure) into a scratch directory, best of 3, after the runs themselves (not timed).
//! `cargo run --profile test -p host-sim --example plot_timing`. Timings are printed, never
//! asserted; on a loaded machine the CPU seconds are the comparable number.
use host_sim::output::write_run;
use host_sim::studies::demo::{DemoOptions, run, run_dir};

fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let rows = run(&DemoOptions::default(), |_| {}).expect("the demo runs");
    let dir = std::env::temp_dir().join(format!("host-sim-plot-timing-{}", std::process::id()));
    println!("| run | files | bytes | wall s (best of 3) | CPU s (best of 3) |");
    println!("|---|---|---|---|---|");
    let (mut wall_total, mut cpu_total) = (0.0, 0.0);
    for row in &rows {
        let out = dir.join(run_dir(&row.scenario, row.controller));
        let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..3 {
            let (start, cpu0) = (std::time::Instant::now(), cpu_s());
            write_run(&row.run, &out).expect("outputs written");
            wall = f64::min(wall, start.elapsed().as_secs_f64());
            cpu = f64::min(cpu, cpu_s() - cpu0);
        }
        let files: Vec<std::fs::DirEntry> = std::fs::read_dir(&out).expect("written").flatten().collect();
        let bytes: u64 = files.iter().filter_map(|f| f.metadata().ok()).map(|m| m.len()).sum();
        println!(
            "| {} | {} | {bytes} | {wall:.3} | {cpu:.2} |",
            out.file_name().unwrap().to_string_lossy(),
            files.len()
        );
        (wall_total, cpu_total) = (wall_total + wall, cpu_total + cpu);
    }
    println!("| total ({} runs) | | | {wall_total:.3} | {cpu_total:.2} |", rows.len());
    std::fs::remove_dir_all(&dir).ok();
}
