//! When a run's `V` counts as crossing its certified envelope: one named tolerance for both run
//! checks, stated in every report ([`crate::report::assumptions`]).
//!
//! `V` and the envelope are each a sum of quadratic terms, evaluated in `f64`: at a zero initial
//! error both are round-off (~1e-31 in the certificate's units), so an exact comparison would
//! report crossings that are arithmetic, not dynamics. A crossing is therefore reported when
//! `(envelope − V) / scale < −ENVELOPE_RELATIVE_TOLERANCE`, `scale` the certificate's own level
//! (the envelope, or `V_∞` when larger); smaller crossings are counted as round-off and the count
//! is part of the check's output, not silently dropped.

/// Relative tolerance of the envelope comparison (of the certificate's level `scale`).
pub const ENVELOPE_RELATIVE_TOLERANCE: f64 = 1e-9;

/// `(envelope − v) / scale`: negative when `v` is above the envelope.
pub fn relative_margin(v: f64, envelope: f64, scale: f64) -> f64 {
    (envelope - v) / scale.abs().max(f64::MIN_POSITIVE)
}

/// How a margin from [`relative_margin`] is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// `v ≤ envelope`.
    None,
    /// Above the envelope by at most the tolerance: round-off, counted.
    RoundOff,
    /// Above by more than the tolerance: reported.
    Crossed,
}

/// Judge a relative margin against [`ENVELOPE_RELATIVE_TOLERANCE`].
pub fn judge(margin: f64) -> Crossing {
    if margin >= 0.0 {
        Crossing::None
    } else if margin >= -ENVELOPE_RELATIVE_TOLERANCE {
        Crossing::RoundOff
    } else {
        Crossing::Crossed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crossing_above_the_tolerance_is_reported_and_one_below_is_counted_as_round_off() {
        let scale = 2.5e-3;
        let above = |f: f64| relative_margin(1.0e-3 + f * ENVELOPE_RELATIVE_TOLERANCE * scale, 1.0e-3, scale);
        assert_eq!(judge(above(-1.0)), Crossing::None);
        assert_eq!(judge(above(0.0)), Crossing::None);
        assert_eq!(judge(above(0.5)), Crossing::RoundOff);
        assert_eq!(judge(above(2.0)), Crossing::Crossed);
        // The t = 0 round-off of a zero initial error.
        assert_eq!(judge(-3.7e-32), Crossing::RoundOff);
        assert_eq!(judge(f64::NAN), Crossing::Crossed, "NaN must not pass as no crossing");
    }
}
