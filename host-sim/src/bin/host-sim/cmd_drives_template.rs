//! `host-sim drives-template`.

use plant::urdf::ChainSelection;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The URDF (a published description with frames, meshes and a gripper is fine).
    urdf: PathBuf,
    /// First link of the chain (default: the URDF's root).
    #[arg(long)]
    base: Option<String>,
    /// Last link of the chain (default: the end of the one branch with revolute joints).
    #[arg(long)]
    tip: Option<String>,
    /// Write here instead of standard output (an existing file is never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(&args.urdf).map_err(|e| format!("{}: {e}", args.urdf.display()))?;
    let sel = ChainSelection { base: args.base, tip: args.tip, ..Default::default() };
    let template = plant::template::drives_template(&text, &args.urdf, &sel)?;
    match args.out {
        Some(path) if path.exists() => Err(format!("{}: exists; not overwritten", path.display()).into()),
        Some(path) => {
            host_sim::output::write_atomic(&path, template.as_bytes())?;
            eprintln!("wrote {}: fill in the fields marked FILL IN, then `host-sim check DIR`", path.display());
            Ok(())
        }
        None => {
            print!("{template}");
            Ok(())
        }
    }
}
