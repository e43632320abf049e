//! Why no SDP certificate was produced.

/// Why no SDP certificate was produced.
#[derive(Clone, Debug, PartialEq)]
pub enum SdpError {
    /// The configuration is outside what the method covers.
    Unsupported(String),
    /// The stated parametrization does not reproduce a matrix of the arm.
    NotAffine {
        /// Which matrix.
        quantity: String,
        /// Largest residual, relative to the matrix's size.
        relative_residual: f64,
    },
    /// The parameter box has too many vertices.
    TooManyVertices {
        /// Parameters.
        parameters: usize,
        /// The limit on parameters.
        limit: usize,
    },
    /// No `σ` gave a feasible, verified SDP.
    Infeasible {
        /// The last solver status or verification failure.
        last: String,
    },
    /// The solver's candidate did not pass the exact check.
    Verification(String),
}

impl std::fmt::Display for SdpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Unsupported(s) => write!(f, "SDP certificate not applicable: {s}"),
            Self::NotAffine { quantity, relative_residual } => write!(
                f,
                "{quantity} is not affine in the stated features (relative residual {relative_residual:.2e}): not a planar arm?"
            ),
            Self::TooManyVertices { parameters, limit } => {
                write!(f, "{parameters} box parameters (2^{parameters} vertices) exceed the limit of {limit}")
            }
            Self::Infeasible { last } => write!(f, "no verified SDP solution for any σ tried (last: {last})"),
            Self::Verification(s) => write!(f, "SDP candidate failed the exact check: {s}"),
        }
    }
}
impl std::error::Error for SdpError {}
