//! The certificate table printed by `host-sim demo` and written by `host-sim run`.

use super::RunCertificate;

/// One table line per coordinate system of `certificate` for run `label`.
pub fn lines(arm: &str, certificate: &RunCertificate) -> String {
    let mut out = String::new();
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
            "{:<9} {:<6} {:<14} {:>10.3e} {:>10.3e} {:>12.4e} {:>12.4e} {:>10.3e} {:>12.4e}  {}\n",
            arm,
            certificate.feedforward.label(),
            c.coordinates,
            c.sigma_2,
            c.rho_2,
            c.ultimate_link_error_bound_rad,
            k.measured_ultimate_link_error_rad,
            k.conservatism_ratio,
            k.a_posteriori_link_error_bound_rad,
            verdict,
        );
    }
    out
}

/// Header of [`lines`].
pub fn header() -> String {
    format!(
        "{:<9} {:<6} {:<14} {:>10} {:>10} {:>12} {:>12} {:>10} {:>12}  {}\n",
        "arm", "ff", "coordinates", "σ_2 1/s", "ρ_2", "bound rad", "measured rad", "ratio", "a-post. rad", "certified?"
    )
}
