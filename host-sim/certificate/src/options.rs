//! How hard [`crate::certify_run`] works: grid densities, the scaling search, the SDP.

/// Grid density and search effort.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Options {
    /// Grid points per joint axis for the reported constants.
    pub points_per_joint: usize,
    /// Grid points per joint axis while searching the diagonal scaling.
    pub search_points_per_joint: usize,
    /// Rounds of the coordinate search over the scaling (0: skip the scaled variant).
    pub scaling_search_rounds: usize,
    /// Also search the matrix-weighted SDP certificate ([`crate::sdp`]; seconds to minutes per run).
    pub sdp: bool,
}

impl Options {
    /// Defaults by joint count (the grid has `points^(m−1)` and `points^m` points).
    pub fn for_joints(m: usize) -> Self {
        let points_per_joint = match m {
            0..=2 => 64,
            3 => 24,
            4 => 12,
            _ => 4,
        };
        let search_points_per_joint = match m {
            0..=2 => 16,
            3 => 8,
            4 => 5,
            _ => 3,
        };
        Self { points_per_joint, search_points_per_joint, scaling_search_rounds: 2, sdp: false }
    }
}
