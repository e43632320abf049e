//! `host-sim montecarlo` and `host-sim montecarlo-merge`.

use crate::progress::bar;
use host_sim::studies::montecarlo::{self, DEFAULT_ARMS, Options};
use host_sim::studies::sweep::Shard;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Number of cases (over every shard).
    #[arg(long, default_value_t = 1000)]
    runs: usize,
    /// The campaign's seed (case i draws from a seed derived from it and i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Arms, comma-separated (shipped arms with a shipped scenario), taken round robin.
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_ARMS.map(String::from))]
    arms: Vec<String>,
    /// Shortest and longest move, s (each case draws its move time between them).
    #[arg(long, value_delimiter = ',', default_values_t = [0.25, 0.8])]
    move_s: Vec<f64>,
    /// Hold after each move, s.
    #[arg(long, default_value_t = 0.15)]
    hold_s: f64,
    /// Also search the SDP certificate on planar2 (tens of CPU seconds per run).
    #[arg(long)]
    sdp_planar2: bool,
    /// This job's shard, K/N.
    #[arg(long, default_value = "1/1")]
    shard: Shard,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Shard CSV files (montecarlo-K-of-N.csv).
    files: Vec<PathBuf>,
}

/// The command line that reproduces a campaign (printed with its summary).
fn command_line(a: &Args) -> String {
    let mut c = format!(
        "host-sim montecarlo --runs {} --seed {} --arms {} --move-s {} --hold-s {}",
        a.runs,
        a.seed,
        a.arms.join(","),
        a.move_s.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","),
        a.hold_s
    );
    if a.sdp_planar2 {
        c += " --sdp-planar2";
    }
    c + &format!(" --out {}", a.out.display())
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let [min_move_s, max_move_s] = match args.move_s[..] {
        [a] => [a, a],
        [a, b] => [a, b],
        _ => return Err("--move-s: give MIN,MAX (or one value)".into()),
    };
    if !(min_move_s > 0.0 && max_move_s >= min_move_s && args.hold_s >= 0.0) {
        return Err(format!(
            "--move-s {min_move_s},{max_move_s} --hold-s {}: need 0 < MIN ≤ MAX, hold ≥ 0",
            args.hold_s
        )
        .into());
    }
    let options = Options {
        runs: args.runs,
        seed: args.seed,
        arms: args.arms.clone(),
        min_move_s,
        max_move_s,
        hold_s: args.hold_s,
        sdp_planar2: args.sdp_planar2,
    };
    // Before any work: a bad --out fails now, with its path, and this shard's old files go.
    montecarlo::prepare_shard(args.shard, &args.out)?;
    let shard = args.shard;
    let count = shard.select((0..options.runs).collect::<Vec<_>>()).len();
    let pb = bar(count as u64, format!("montecarlo {}/{}", shard.index, shard.count));
    let start = std::time::Instant::now();
    let result = montecarlo::run(&options, shard, || pb.inc(1))?;
    pb.finish_and_clear();
    for r in result.rows.iter().filter(|r| r.failed()) {
        eprintln!(
            "failed case {} ({}): {}",
            r.index,
            r.case_file.as_deref().unwrap_or(""),
            r.error.as_deref().unwrap_or("")
        );
    }
    let file = montecarlo::write_shard(&result, shard, &args.out)?;
    println!("{} cases -> {} in {:.1} s", result.rows.len(), file.display(), start.elapsed().as_secs_f64());
    if shard == Shard::ALL {
        merge_into(&args.out, &[file], &command_line(&args))?;
    }
    Ok(())
}

pub(crate) fn merge(args: MergeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let files: Vec<String> = args.files.iter().map(|f| f.display().to_string()).collect();
    let command = format!("host-sim montecarlo-merge --out {} {}", args.out.display(), files.join(" "));
    merge_into(&args.out, &args.files, &command)
}

/// Merge shard `files` into `out` and print the text summary.
fn merge_into(out: &Path, files: &[PathBuf], command: &str) -> Result<(), Box<dyn std::error::Error>> {
    let summary = montecarlo::write_merged(files, out, command)?;
    print!("{}", montecarlo::summary_text(&summary, command));
    Ok(())
}
