//! The search effort and margins of an SDP certification.

/// Search effort and margins.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SdpOptions {
    /// `σ` grid (1/s), log spaced, before the golden-section refinement.
    pub sigma_grid_per_s: Vec<f64>,
    /// Walk the `σ` grid from its middle towards smaller bounds and stop at the first point no
    /// better than the previous one (the grid's minimum when the bound is unimodal in `σ`),
    /// instead of solving at every grid point; the region factors likewise, from the middle two.
    /// Every candidate is verified either way.
    pub bracketing: bool,
    /// Clarabel's gap and feasibility tolerances. Looser than Clarabel's default `1e-8`: the SDP
    /// is solved with the margin [`SdpOptions::solve_margin`] and every candidate is verified
    /// exactly afterwards, so the tolerance affects only how close to optimal the bound is.
    pub solver_tolerance: f64,
    /// Golden-section iterations on `log σ` around the best grid point.
    pub golden_iterations: usize,
    /// Region half-widths `γ_j` tried, as multiples of `max(sup|θ̇_dj|, min_region_rad_per_s)`
    /// (the feasible `σ` range narrows as the region shrinks; every factor is searched).
    pub region_factors: Vec<f64>,
    /// Floor of the region scale, rad/s.
    pub min_region_rad_per_s: f64,
    /// Relative widening of each `w̄_i` (time sampling of the suprema, controller sampling).
    pub disturbance_margin: f64,
    /// The sampled-data term's hypotheses on the motor error, as a fraction of the motor's desired
    /// motion (`|Δθ̇_m| ≤ f sup|θ̇_md|`, …; checked at every substep of the run).
    pub motor_error_fraction: f64,
    /// The hypothesis `|Δθ̈_m| ≤ a sup|θ̈_md|` of the sampled-data term (checked likewise).
    pub motor_acceleration_factor: f64,
    /// Explicit motor-error hypotheses `(E, Γ, A)` for the sampled-data term, replacing the two
    /// rules above (the fixed point of `derived.rs` sets them; `None`: the rules).
    pub motor_error_hypotheses: Option<super::sampled_terms::MotorErrorBounds>,
    /// The fixed point of `derived.rs`: at most this many re-solves after the first search.
    pub fixed_point_iterations: usize,
    /// The fixed point's relative margin: the next hypotheses are the derived bounds × (1 + this).
    pub fixed_point_margin: f64,
    /// Relative margin `δ` the SDP is solved with (`σ(1+δ)`, `(1−δ)Λ`).
    pub solve_margin: f64,
    /// Largest fit residual, relative to the matrix's largest entry.
    pub fit_tolerance: f64,
    /// Largest number of box parameters (2^k vertex LMIs).
    pub max_parameters: usize,
    /// Vertex generation: each SDP poses only a working set of vertex LMIs, and after each solve
    /// up to this many of the vertices the candidate violates (at the nominal `σ`, the exact
    /// check's test) join the set; repeated until no vertex is violated, then the candidate is
    /// verified at every vertex as always. The working set is carried from one `σ` to the next.
    /// A relaxation, so the optimum is no worse than the full SDP's. 0: every vertex from the
    /// start (the full SDP).
    pub vertex_batch: usize,
    /// After a verified candidate, only the working-set vertices whose scaled largest eigenvalue
    /// is above `−working_set_slack` are carried to the next `σ` (0: the set only grows).
    pub working_set_slack: f64,
    /// The configuration dependence by the cover of the desired path (`cover.rs`: the chain's
    /// exact trigonometric polynomials, boxes along the path, norm-bounded remainders), for any
    /// serial revolute chain, spatial ones included, instead of the planar fit's vertices. Off by
    /// default: on rrr3 the remainders together leave the SDP infeasible so far
    /// (`docs/results.md`).
    pub configuration_cover: bool,
    /// The cover's link tube `|Δθ_l,i| ≤ this`, rad, when none is stated (the first search of
    /// the fixed point; a hypothesis the run check tests, `cover.rs`).
    pub default_link_tube_rad: f64,
    /// Largest half-spread of the desired link angles within one box of the cover, rad.
    pub cover_half_width_rad: f64,
}

impl Default for SdpOptions {
    fn default() -> Self {
        Self {
            sigma_grid_per_s: (0..=8).map(|k| 10f64.powf(2.0 * k as f64 / 8.0)).collect(),
            bracketing: true,
            solver_tolerance: 1e-6,
            golden_iterations: 2,
            region_factors: vec![40.0, 12.0, 4.0, 1.5],
            min_region_rad_per_s: 0.05,
            disturbance_margin: 0.05,
            motor_error_fraction: 0.05,
            motor_acceleration_factor: 2.0,
            motor_error_hypotheses: None,
            fixed_point_iterations: 4,
            fixed_point_margin: 0.2,
            solve_margin: 1e-4,
            fit_tolerance: 1e-9,
            max_parameters: 10,
            vertex_batch: 8,
            working_set_slack: 0.05,
            configuration_cover: false,
            default_link_tube_rad: 0.01,
            cover_half_width_rad: 0.005,
        }
    }
}
