//! The arm selection every arm-level subcommand takes: a shipped name or a directory, and the
//! chain's base and tip links (like KDL's and Pinocchio's chain selection).

use plant::load::{ArmSource, ChainOverride, LoadError, Loaded, load_source, resolve};

#[derive(clap::Args)]
pub(crate) struct ArmArgs {
    /// Shipped arm name or directory with arm.urdf and drives.toml.
    pub(crate) arm: String,
    /// First link of the chain (overrides the drives file's [chain]).
    #[arg(long)]
    pub(crate) base: Option<String>,
    /// Last link of the chain (overrides the drives file's [chain]).
    #[arg(long)]
    pub(crate) tip: Option<String>,
}

impl ArmArgs {
    /// Resolve the arm (a directory first, else a shipped name) and load its selected chain.
    pub(crate) fn load(&self) -> Result<(ArmSource, Loaded), LoadError> {
        let source = resolve(&self.arm, None);
        let loaded = load_source(&source, &ChainOverride { base: self.base.clone(), tip: self.tip.clone() })?;
        Ok((source, loaded))
    }
}
