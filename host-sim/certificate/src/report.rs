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
    // One source for the label: the run's Knowledge (FF8's bounds come from the run's ticks).
    let basis = certificate.knowledge.label();
    if let Some(sdp) = &certificate.sdp {
        match (&sdp.certificate, &sdp.check) {
            (Some(c), Some(k)) => {
                let verdict = format!("yes ({} vertex LMIs, {:.1} s)", c.vertices, c.solve_time_s);
                out += &format!(
                    "{:<9} {:<6} {:<12} {:<14} {:>10.3e} {:>10} {:>12.4e} {:>12.4e} {:>10.3e} {:>12} {:>7}  {}\n",
                    arm,
                    certificate.feedforward.label(),
                    // The certificate's own basis (a posteriori while its E, Γ, A are not derived).
                    c.basis_label(),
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
                    "{:<9} {:<6} {:<12} {:<14} {:>10} {:>10} {:>12} {:>12} {:>10} {:>12} {:>7}  no: {}\n",
                    arm,
                    certificate.feedforward.label(),
                    basis,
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
            // Every condition holds with configuration suprema sampled on a grid plus a Lipschitz
            // margin from grid difference quotients: an estimate, not a proof (module docs).
            PAPER_CERTIFIED.to_string()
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
            "{:<9} {:<6} {:<12} {:<14} {:>10.3e} {:>10.3e} {:>12.4e} {:>12.4e} {:>10.3e} {:>12.4e} {:>7}  {}\n",
            arm,
            certificate.feedforward.label(),
            basis,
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
        "{:<9} {:<6} {:<12} {:<14} {:>10} {:>10} {:>12} {:>12} {:>10} {:>12} {:>7}  {}\n",
        "arm",
        "ff",
        "basis",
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

/// The paper certificate's verdict when every condition holds: its configuration suprema are
/// sampled (grid plus a Lipschitz margin from difference quotients between grid neighbours, an
/// under-estimate), so the verdict is an estimate, not a proven "yes".
pub const PAPER_CERTIFIED: &str = "estimate: yes (sampled suprema, not proven)";

/// A sample period as a rate label, e.g. `10 kHz`.
pub fn rate_label(sample_period_s: f64) -> String {
    let khz = (1e-3 / sample_period_s * 1e6).round() / 1e6;
    format!("{khz} kHz")
}

/// What every certificate in the table assumes (printed under it), with the sampling rates of
/// the certified runs `certificates` (each its own, from its controller and trace).
pub fn assumptions<'a>(certificates: impl IntoIterator<Item = &'a RunCertificate>) -> String {
    let mut rates: Vec<String> = Vec::new();
    for c in certificates {
        let r = rate_label(c.sample_period_s);
        if !rates.contains(&r) {
            rates.push(r);
        }
    }
    let rates = if rates.is_empty() { "no certified run".to_string() } else { rates.join(", ") };
    format!(
        "\
`basis`: a priori (FF7, rigid: every trajectory bound from the reference alone) or a posteriori (FF8: its
θ_md depends on the measured θ_l, so its θ̇_d bounds and w̄ are taken from the run's own ticks: a check of
that run, not a guarantee for others). Paper certificate (Prop. 8.1 + 8.1/8.3.1 bounds, FF4 canonical,
Christoffel C): assumes the continuous-time loop (hypotheses checked at the ticks of the run's {rates}
sampling), exact parameters (the controller's model is the plant's, checked field by field), static K_v, no
saturation, spring deflections inside the stated range (checked along the run), configuration suprema
sampled on a grid with a Lipschitz margin from grid difference quotients — not proven, so its verdict reads
\"estimate\". `bound` and `measured`: ultimate ‖Δθ_l‖ (second half of the run); ratio = bound/measured.
`limit`: the certified speed limit of that method (paper: any coordinates) from the sweep — the largest
swept speed scale up to which every run is certified with its hypotheses holding. `a-post.`: the paper's
\"less conservative\" route, V̇_2 evaluated along this run — an a-posteriori check of this run, not a
guarantee. `SDP matrix V` (demo default, --sdp elsewhere): V = ½ΔθᵀQΔθ + ΔθᵀΠᵀMΔθ̇ + ½μΔθ̇ᵀMΔθ̇ from an SDP
over the vertices of the planar arms' trigonometric parameter box, verified exactly afterwards (under the
same loop assumptions, planar arms, springs linear by their law; a guarantee where its basis is a priori).
Envelope crossings up to {tol:.0e} of the certificate's level are counted as round-off; larger ones fail the run.
",
        tol = crate::envelope::ENVELOPE_RELATIVE_TOLERANCE
    )
}
