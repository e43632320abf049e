//! The paper's certificate (Section 8): Proposition 8.1 with the robustness argument of 8.1 and
//! the FF7/FF8 bounds of 8.3.1, evaluated for a concrete arm, gains and trajectory in several
//! coordinate systems, and checked along simulated runs.
//!
//! - [`constants`]: the bound constants of Section 3.3 (sampled suprema, exact gain bounds).
//! - [`lyapunov`]: `V_1` (8.19) and `V̇_2` (8.20), (8.6).
//! - `proposition.rs`: Proposition 8.1 and the 8.1 robustness argument with 8.3.1's bounds, the
//!   corrections a careful reading needs, and the search over `c`, `γ_e`, `ε_1` ([`optimize`]).
//! - `variants.rs`: the certificate in a coordinate system ([`paper_variant`]) and the diagonal
//!   scaling search ([`paper_variants`]).
//! - [`check`]: `V_2(t)` against the envelope along a run, plus the a-posteriori route.

pub mod check;
pub mod constants;
pub mod lyapunov;
mod proposition;
mod variants;

#[cfg(test)]
mod tests;

pub use proposition::{Choice, Condition, PaperCertificate, PerturbationBound, evaluate, optimize, perturbation_bound};
pub use variants::{Variant, link_scale_min, paper_variant, paper_variant_from, paper_variants};
