//! The certificate table printed by `host-sim demo` and written by `host-sim run`.

use crate::RunCertificate;

/// Certified speed limits to show beside a run's certificate lines (from a sweep).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpeedLimits {
    /// The paper's certificate (any coordinates), e.g. `×2`, `none`.
    pub paper: String,
    /// The SDP certificate.
    pub sdp: String,
}

impl SpeedLimits {
    /// No sweep was run.
    pub fn unknown() -> Self {
        Self { paper: "-".into(), sdp: "-".into() }
    }
}

/// One table line per coordinate system of `certificate` for run `label`.
pub fn lines(arm: &str, certificate: &RunCertificate) -> String {
    lines_with_limits(arm, certificate, &SpeedLimits::unknown())
}

/// [`lines`] with the certified speed limit per method in the last column.
pub fn lines_with_limits(arm: &str, certificate: &RunCertificate, limits: &SpeedLimits) -> String {
    let mut out = String::new();
    if let Some(sdp) = &certificate.sdp {
        match (&sdp.certificate, &sdp.check) {
            (Some(c), Some(k)) => {
                let verdict = format!("yes ({} vertex LMIs, {:.1} s)", c.vertices, c.solve_time_s);
                out += &format!(
                    "{:<9} {:<6} {:<14} {:>10.3e} {:>10} {:>12.4e} {:>12.4e} {:>10.3e} {:>12} {:>7}  {}\n",
                    arm,
                    certificate.feedforward.label(),
                    "SDP matrix V",
                    c.sigma_per_s,
                    "-",
                    c.ultimate_link_error_bound_rad,
                    k.measured_ultimate_link_error_rad,
                    k.conservatism_ratio,
                    "-",
                    limits.sdp,
                    verdict,
                );
            }
            _ => {
                out += &format!(
                    "{:<9} {:<6} {:<14} {:>10} {:>10} {:>12} {:>12} {:>10} {:>12} {:>7}  no: {}\n",
                    arm,
                    certificate.feedforward.label(),
                    "SDP matrix V",
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    limits.sdp,
                    sdp.note.as_deref().unwrap_or("-")
                );
            }
        }
    }
    for v in &certificate.variants {
        let c = &v.variant.certificate;
        let k = &v.check;
        let verdict = if c.certified {
            "yes".to_string()
        } else {
            c.worst_condition().map_or("no".into(), |w| {
                let d = w.decades();
                if d.is_finite() {
                    format!("no: {} (×{:.1e})", w.name, 10f64.powf(d))
                } else {
                    format!("no: {}", w.name)
                }
            })
        };
        out += &format!(
            "{:<9} {:<6} {:<14} {:>10.3e} {:>10.3e} {:>12.4e} {:>12.4e} {:>10.3e} {:>12.4e} {:>7}  {}\n",
            arm,
            certificate.feedforward.label(),
            c.coordinates,
            c.sigma_2,
            c.rho_2,
            c.ultimate_link_error_bound_rad,
            k.measured_ultimate_link_error_rad,
            k.conservatism_ratio,
            k.a_posteriori_link_error_bound_rad,
            limits.paper,
            verdict,
        );
    }
    out
}

/// Header of [`lines`].
pub fn header() -> String {
    format!(
        "{:<9} {:<6} {:<14} {:>10} {:>10} {:>12} {:>12} {:>10} {:>12} {:>7}  {}\n",
        "arm",
        "ff",
        "coordinates",
        "σ_2 1/s",
        "ρ_2",
        "bound rad",
        "measured rad",
        "ratio",
        "a-post. rad",
        "limit",
        "certified?"
    )
}

/// What every certificate in the table assumes (printed under it).
pub const ASSUMPTIONS: &str = "\
Paper certificate (Prop. 8.1 + 8.1/8.3.1 bounds, FF4 canonical, Christoffel C): a priori for FF7 and rigid,
a posteriori for FF8 (its θ_md depends on the measured θ_l). Assumes the continuous-time loop (hypotheses
checked at the 10 kHz ticks), exact parameters, static K_v, no saturation, configuration suprema sampled on
a grid with a Lipschitz margin. `bound` and `measured`: ultimate ‖Δθ_l‖ (second half of the run); ratio =
bound/measured. `limit`: the certified speed limit of that method (paper: any coordinates) from the
sweep — the largest swept speed scale up to which every run is certified with its hypotheses holding.
`a-post.`: the paper's \"less conservative\" route, V̇_2 evaluated along this run — an
a-posteriori check of this run, not a guarantee. `SDP matrix V` (with --sdp): V = ½ΔθᵀQΔθ + ΔθᵀΠᵀMΔθ̇ +
½μΔθ̇ᵀMΔθ̇ from a semidefinite program over the vertices of the planar arms' trigonometric parameter box,
verified exactly afterwards (a guarantee under the same loop assumptions; planar arms, linear springs).
";
