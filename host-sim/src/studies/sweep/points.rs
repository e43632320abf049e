//! The sweep's points (scenario × controller × gravity × speed) and their shards.

use crate::controllers::ControllerKind;

/// The scenarios swept by default (and by the demo).
pub const DEFAULT_SCENARIOS: [&str; 3] = ["spong1", "planar2", "planar2-spong"];
/// The speed scales swept by default (and by the demo).
pub const DEFAULT_SPEEDS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];
/// The controllers swept by default (and by the demo): every one.
pub const DEFAULT_CONTROLLERS: [ControllerKind; 5] = ControllerKind::COMPARED;

/// One point of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// Shipped scenario name or path.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Trajectory speed scale.
    pub speed_scale: f64,
    /// Gravity scale (plant and model): `γ_R` of FF7 is proportional to it.
    pub gravity_scale: f64,
}

/// Every point, in a fixed order (scenario, controller, gravity, speed).
pub fn points(
    scenarios: &[String],
    controllers: &[ControllerKind],
    speeds: &[f64],
    gravity_scales: &[f64],
) -> Vec<SweepPoint> {
    let mut out = Vec::new();
    for s in scenarios {
        for &c in controllers {
            for &g in gravity_scales {
                for &v in speeds {
                    out.push(SweepPoint { scenario: s.clone(), controller: c, speed_scale: v, gravity_scale: g });
                }
            }
        }
    }
    out
}

/// `K/N` (1-based) as given on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `1..=count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

/// A `--shard` argument that is not `K/N` with `1 ≤ K ≤ N`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// No `/`.
    #[error("--shard {0}: expected K/N, e.g. 3/8")]
    Form(String),
    /// `K` or `N` not a number.
    #[error("--shard {given}: {reason}")]
    Number {
        /// The argument.
        given: String,
        /// The parse error.
        reason: std::num::ParseIntError,
    },
    /// `K` outside `1..=N`.
    #[error("--shard {0}: need 1 ≤ K ≤ N")]
    Range(String),
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Self, ShardError> {
        let (k, n) = s.split_once('/').ok_or_else(|| ShardError::Form(s.into()))?;
        let parse =
            |v: &str| v.trim().parse::<usize>().map_err(|reason| ShardError::Number { given: s.into(), reason });
        let (index, count) = (parse(k)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::Range(s.into()));
        }
        Ok(Self { index, count })
    }
}

impl Shard {
    /// The whole sweep in one shard.
    pub const ALL: Self = Self { index: 1, count: 1 };

    /// This shard's items (round robin, so shards get a similar mix of cheap and costly runs):
    /// item `i` (0-based) belongs to shard `i mod N + 1`. The sweep's points and the Monte
    /// Carlo's cases are both split this way.
    pub fn select<T>(&self, items: Vec<T>) -> Vec<T> {
        items.into_iter().enumerate().filter(|(i, _)| self.owns(*i)).map(|(_, p)| p).collect()
    }

    /// Whether item `i` (0-based) belongs to this shard ([`Self::select`]).
    pub fn owns(&self, i: usize) -> bool {
        i % self.count + 1 == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_points() {
        let p = points(
            &["a".into(), "b".into()],
            &[ControllerKind::Ff7, ControllerKind::Ff8],
            &[0.5, 1.0, 2.0],
            &[1.0, 2.0],
        );
        assert_eq!(p.len(), 24);
        let mut seen = Vec::new();
        for k in 1..=5 {
            let shard: Shard = format!("{k}/5").parse().unwrap();
            seen.extend(shard.select(p.clone()));
        }
        assert_eq!(seen.len(), p.len());
        for q in &p {
            assert_eq!(seen.iter().filter(|s| *s == q).count(), 1, "{q:?}");
        }
        assert!("0/3".parse::<Shard>().is_err() && "4/3".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
    }
}
