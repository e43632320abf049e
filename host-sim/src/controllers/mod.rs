//! The controllers a scenario can run, named by one [`ControllerKind`] everywhere: scenario files
//! (`[controller] kind = "ff7"`), the command line (`--controllers ff7,ff8`), sweep rows and the
//! certificate policy (`scenario::certificate_policy`).
//!
//! fw-core's own controller needs no module here: `fw_core::Controller` is a
//! [`plant::closed_loop::Stepper`] as it is. The others:
//! - [`cascaded`]: the cascaded P → PI motor loop with gravity feedforward of today's drive
//!   firmware (host side), tuned from the same `K_p`, `K_v`.
//! - [`ff1`]: FF1, the exact inverse for arms without gyroscopic coupling, around fw-core's
//!   feedback (host side).
//! - [`qemu`]: fw-core's `f32` controller as the Cortex-M4F firmware in QEMU, in lock-step: a
//!   controller *site*, not a kind (any fw-core kind runs there).

pub mod cascaded;
pub mod ff1;
pub mod qemu;

use fw_core::FeedforwardSpec;

/// Which controller closes the loop. Scenario files and the command line spell it by
/// [`ControllerKind::name`] (serde and clap derive the same names); reports and the sweep's CSV
/// by [`ControllerKind::label`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
#[value(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// fw-core, rigid-joint reference: `θ_md = N θ_ld`, no feedforward torque.
    Rigid,
    /// fw-core with FF7 (5.29)–(5.31).
    Ff7,
    /// fw-core with FF8 (5.36)–(5.39), `R` the springs' linear part; reads link-side sensors.
    Ff8,
    /// Host side, not fw-core: the cascaded drive loop (`controllers::cascaded`).
    Cascaded,
    /// Host side, not fw-core: FF1, the exact inverse, around fw-core's feedback (`controllers::ff1`).
    Ff1,
}

impl ControllerKind {
    /// Every controller, in the order the demo table and the sweep list them: the rigid
    /// reference, the cascaded drive loop, the exact inverse FF1, then FF7 and FF8.
    pub const COMPARED: [Self; 5] = [Self::Rigid, Self::Cascaded, Self::Ff1, Self::Ff7, Self::Ff8];

    /// The name in scenario files and on the command line: `rigid`, `ff7`, `ff8`, `cascaded`,
    /// `ff1`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rigid => "rigid",
            Self::Ff7 => "ff7",
            Self::Ff8 => "ff8",
            Self::Cascaded => "cascaded",
            Self::Ff1 => "ff1",
        }
    }

    /// Report label (tables, plots, the sweep's CSV): `rigid`, `FF7`, `FF8`, `cascaded`, `FF1`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rigid => "rigid",
            Self::Ff7 => "FF7",
            Self::Ff8 => "FF8",
            Self::Cascaded => "cascaded",
            Self::Ff1 => "FF1",
        }
    }

    /// The kind with this [`label`](Self::label).
    pub fn from_label(label: &str) -> Option<Self> {
        Self::COMPARED.into_iter().find(|k| k.label() == label)
    }

    /// fw-core's controller (and so the firmware's); `false` for the host-side baselines, which
    /// have no firmware.
    pub fn is_fw_core(self) -> bool {
        matches!(self, Self::Rigid | Self::Ff7 | Self::Ff8)
    }

    /// The feedforward of the fw-core configuration a scenario builds. The host-side
    /// controllers take gains, limits and sample period from that configuration and bring
    /// their own feedforward, so theirs is the rigid one.
    pub fn feedforward<const M: usize>(self) -> FeedforwardSpec<M> {
        match self {
            Self::Rigid | Self::Cascaded | Self::Ff1 => FeedforwardSpec::RigidNone,
            Self::Ff7 => FeedforwardSpec::Ff7,
            Self::Ff8 => FeedforwardSpec::Ff8 { r: None },
        }
    }

    /// Whether the controller reads the link-side sensors.
    pub fn reads_link_sensors(self) -> bool {
        self == Self::Ff8
    }
}

impl std::fmt::Display for ControllerKind {
    /// The [`name`](Self::name), as on the command line.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Serde by [`ControllerKind::label`] (`#[serde(with = "crate::controllers::by_label")]`): the
/// sweep's CSV column `controller` holds `rigid`, `FF7`, ….
pub mod by_label {
    use super::ControllerKind;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Write the label.
    pub fn serialize<S: Serializer>(kind: &ControllerKind, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(kind.label())
    }

    /// Read a label.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ControllerKind, D::Error> {
        let label = String::deserialize(d)?;
        ControllerKind::from_label(&label).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown controller '{label}' (one of {})",
                ControllerKind::COMPARED.map(ControllerKind::label).join(", ")
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[derive(serde::Deserialize)]
    struct Named {
        kind: ControllerKind,
    }

    #[test]
    fn serde_clap_and_name_spell_every_kind_alike() {
        for kind in ControllerKind::COMPARED {
            let clap_name = kind.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(clap_name, kind.name());
            let parsed: Named = toml::from_str(&format!("kind = \"{}\"", kind.name())).unwrap();
            assert_eq!(parsed.kind, kind);
            assert_eq!(ControllerKind::from_str(kind.name(), false), Ok(kind));
            assert_eq!(ControllerKind::from_label(kind.label()), Some(kind));
            assert_eq!(kind.to_string(), kind.name());
        }
        let names: Vec<&str> = ControllerKind::value_variants().iter().map(|k| k.name()).collect();
        assert_eq!(names, ["rigid", "ff7", "ff8", "cascaded", "ff1"]);
        assert!(toml::from_str::<Named>("kind = \"FF7\"").is_err());
    }
}
