//! One run's trace with its joint count erased: per tick the time, six per-joint groups (desired
//! and actual link angle, motor angle, desired motor angle, torque, feedforward torque), the
//! saturated-joint mask and the fault code.
//!
//! [`GROUPS`] is the one column table: the CSV header, the plots, the sweep's settling-rate fit
//! and [`Trace::compare`] all address the trace through it and [`Column`], and
//! [`Trace::index`] is the one place that knows where a column sits in a row.

use plant::closed_loop::TraceRow;

/// A per-joint column group of the trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Group {
    /// `θ_ld`, rad.
    LinkAngleDesired,
    /// `θ_l`, rad.
    LinkAngle,
    /// `θ_m`, rad (motor side).
    MotorAngle,
    /// `θ_md`, rad (motor side).
    MotorAngleDesired,
    /// `u`, N·m.
    Torque,
    /// `u_ff`, N·m.
    FeedforwardTorque,
}

/// One row of the column table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GroupColumns {
    /// The group.
    pub group: Group,
    /// CSV name prefix: a column is `{name}.{joint name}`.
    pub name: &'static str,
    /// Unit of its values.
    pub unit: &'static str,
}

/// The column table: every per-joint group, in the order of the trace's columns (after the
/// time), with its CSV name and unit.
pub const GROUPS: [GroupColumns; 6] = [
    GroupColumns { group: Group::LinkAngleDesired, name: "link_angle_desired_rad", unit: "rad" },
    GroupColumns { group: Group::LinkAngle, name: "link_angle_rad", unit: "rad" },
    GroupColumns { group: Group::MotorAngle, name: "motor_angle_rad", unit: "rad" },
    GroupColumns { group: Group::MotorAngleDesired, name: "motor_angle_desired_rad", unit: "rad" },
    GroupColumns { group: Group::Torque, name: "torque_nm", unit: "N·m" },
    GroupColumns { group: Group::FeedforwardTorque, name: "feedforward_torque_nm", unit: "N·m" },
];

/// Name of the time column.
pub const TIME: &str = "time_s";
/// Name of the saturated-joint mask column (bit `i` = joint `i`).
pub const SATURATED_MASK: &str = "saturated_mask";
/// Name of the fault code column (0: none).
pub const FAULT_CODE: &str = "fault_code";

impl Group {
    fn position(self) -> usize {
        GROUPS.iter().position(|g| g.group == self).unwrap_or(0)
    }

    /// This group's row of [`GROUPS`].
    pub fn columns(self) -> &'static GroupColumns {
        &GROUPS[self.position()]
    }

    /// CSV name prefix.
    pub fn name(self) -> &'static str {
        self.columns().name
    }

    /// Unit.
    pub fn unit(self) -> &'static str {
        self.columns().unit
    }

    fn of<const M: usize>(self, r: &TraceRow<M>) -> &[f64; M] {
        match self {
            Group::LinkAngleDesired => &r.link_angle_desired_rad,
            Group::LinkAngle => &r.link_angle_rad,
            Group::MotorAngle => &r.motor_angle_rad,
            Group::MotorAngleDesired => &r.motor_angle_desired_rad,
            Group::Torque => &r.torque_nm,
            Group::FeedforwardTorque => &r.feedforward_torque_nm,
        }
    }
}

/// A column of the trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Column {
    /// Time, s.
    Time,
    /// A per-joint group's value for joint `.1` (zero-based).
    Joint(Group, usize),
    /// Saturated joints, bit mask.
    SaturatedMask,
    /// Fault code.
    FaultCode,
}

/// A run's trace, every value as `f64` (the mask and fault code are small integers).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    joint_names: Vec<String>,
    width: usize,
    values: Vec<f64>,
}

impl Trace {
    /// The trace of the closed loop's `rows`, for joints named `joint_names`.
    pub fn from_rows<const M: usize>(joint_names: Vec<String>, rows: &[TraceRow<M>]) -> Self {
        assert_eq!(joint_names.len(), M, "one name per joint");
        let width = Self::width_for(M);
        let mut values = Vec::with_capacity(width * rows.len());
        for r in rows {
            values.push(r.time_s);
            for g in &GROUPS {
                values.extend_from_slice(g.group.of(r));
            }
            values.push(f64::from(r.saturated));
            values.push(f64::from(r.fault_code));
        }
        Self { joint_names, width, values }
    }

    fn width_for(m: usize) -> usize {
        1 + GROUPS.len() * m + 2
    }

    /// Where `column` sits in a row.
    pub fn index(&self, column: Column) -> usize {
        let m = self.joint_count();
        match column {
            Column::Time => 0,
            Column::Joint(group, j) => {
                assert!(j < m, "joint {j} of {m}");
                1 + group.position() * m + j
            }
            Column::SaturatedMask => 1 + GROUPS.len() * m,
            Column::FaultCode => 2 + GROUPS.len() * m,
        }
    }

    /// Joint names.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Joints.
    pub fn joint_count(&self) -> usize {
        self.joint_names.len()
    }

    /// Rows (ticks).
    pub fn len(&self) -> usize {
        self.values.len() / self.width
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Column names, in row order: `time_s`, `{group}.{joint}` per group of [`GROUPS`] and
    /// joint, `saturated_mask`, `fault_code`.
    pub fn header(&self) -> Vec<String> {
        let mut columns = vec![TIME.to_string()];
        for g in &GROUPS {
            columns.extend(self.joint_names.iter().map(|n| format!("{}.{n}", g.name)));
        }
        columns.push(SATURATED_MASK.into());
        columns.push(FAULT_CODE.into());
        columns
    }

    /// Every column of row `k`, in [`header`](Self::header) order.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }

    /// Every row.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.values.chunks_exact(self.width)
    }

    /// The value of `column` at row `k`.
    pub fn get(&self, k: usize, column: Column) -> f64 {
        self.row(k)[self.index(column)]
    }

    /// Overwrite the value of `column` at row `k`.
    pub fn set(&mut self, k: usize, column: Column, value: f64) {
        let i = k * self.width + self.index(column);
        self.values[i] = value;
    }

    /// `column` over every row.
    pub fn column(&self, column: Column) -> impl ExactSizeIterator<Item = f64> + '_ {
        let i = self.index(column);
        self.rows().map(move |r| r[i])
    }

    /// Time at row `k`, s.
    pub fn time_s(&self, k: usize) -> f64 {
        self.get(k, Column::Time)
    }

    /// `θ_ld` of joint `j` at row `k`, rad.
    pub fn link_angle_desired_rad(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::LinkAngleDesired, j))
    }

    /// `θ_l` of joint `j` at row `k`, rad.
    pub fn link_angle_rad(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::LinkAngle, j))
    }

    /// `θ_m` of joint `j` at row `k`, rad.
    pub fn motor_angle_rad(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::MotorAngle, j))
    }

    /// `θ_md` of joint `j` at row `k`, rad.
    pub fn motor_angle_desired_rad(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::MotorAngleDesired, j))
    }

    /// `u` of joint `j` at row `k`, N·m.
    pub fn torque_nm(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::Torque, j))
    }

    /// `u_ff` of joint `j` at row `k`, N·m.
    pub fn feedforward_torque_nm(&self, k: usize, j: usize) -> f64 {
        self.get(k, Column::Joint(Group::FeedforwardTorque, j))
    }

    /// Saturated joints at row `k` (bit `i` = joint `i`).
    pub fn saturated_mask(&self, k: usize) -> u8 {
        self.get(k, Column::SaturatedMask) as u8
    }

    /// Fault code at row `k` (0: none).
    pub fn fault_code(&self, k: usize) -> u8 {
        self.get(k, Column::FaultCode) as u8
    }

    /// Compare with another trace (e.g. the firmware in QEMU against the in-process
    /// controller), column for column and bit for bit.
    pub fn compare(&self, other: &Trace) -> TraceComparison {
        let same_columns = self.joint_names == other.joint_names;
        let mut c = TraceComparison {
            rows: self.len().min(other.len()),
            same_length: self.len() == other.len() && same_columns,
            first_difference_row: None,
            max_torque_difference_nm: 0.0,
            max_link_angle_difference_rad: 0.0,
        };
        let m = self.joint_count();
        let same_width = self.width == other.width;
        let group = |g: Group| -> Vec<usize> {
            if same_width { (0..m).map(|j| self.index(Column::Joint(g, j))).collect() } else { Vec::new() }
        };
        let (torque, link) = (group(Group::Torque), group(Group::LinkAngle));
        let max_diff =
            |a: &[f64], b: &[f64], idx: &[usize]| idx.iter().map(|&i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
        for (k, (a, b)) in self.rows().zip(other.rows()).enumerate() {
            let same = same_width && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
            if !same && c.first_difference_row.is_none() {
                c.first_difference_row = Some(k);
            }
            if same_width {
                c.max_torque_difference_nm = c.max_torque_difference_nm.max(max_diff(a, b, &torque));
                c.max_link_angle_difference_rad = c.max_link_angle_difference_rad.max(max_diff(a, b, &link));
            }
        }
        c
    }
}

/// How two traces of the same scenario compare.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceComparison {
    /// Rows compared (the shorter trace's length).
    pub rows: usize,
    /// Whether both traces have the same number of rows (and the same columns).
    pub same_length: bool,
    /// First row where any column differs in its bits.
    pub first_difference_row: Option<usize>,
    /// `max |u_a − u_b|` over every row and joint, N·m.
    pub max_torque_difference_nm: f64,
    /// `max |θ_l,a − θ_l,b|` over every row and joint, rad.
    pub max_link_angle_difference_rad: f64,
}

impl TraceComparison {
    /// Same length and every value bit-identical.
    pub fn identical(&self) -> bool {
        self.same_length && self.first_difference_row.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row<const M: usize>(k: usize) -> TraceRow<M> {
        let v = |g: f64| core::array::from_fn(|j| 100.0 * g + 10.0 * j as f64 + k as f64);
        TraceRow {
            time_s: k as f64,
            link_angle_desired_rad: v(1.0),
            link_velocity_desired_rad_per_s: v(-1.0),
            link_acceleration_desired_rad_per_s2: v(-2.0),
            link_angle_rad: v(2.0),
            link_velocity_rad_per_s: v(-3.0),
            motor_velocity_rad_per_s: v(-4.0),
            motor_angle_rad: v(3.0),
            motor_angle_desired_rad: v(4.0),
            torque_nm: v(5.0),
            feedforward_torque_nm: v(6.0),
            saturated: 2,
            fault_code: 7,
        }
    }

    #[test]
    fn columns_follow_the_table_and_the_header() {
        let trace = Trace::from_rows(vec!["a".into(), "b".into()], &[row::<2>(0), row::<2>(1)]);
        let header = trace.header();
        assert_eq!(header.len(), trace.row(0).len());
        assert_eq!(header[0], "time_s");
        assert_eq!(header[3], "link_angle_rad.a");
        assert_eq!(&header[13..], ["saturated_mask", "fault_code"]);
        for g in &GROUPS {
            for (j, name) in ["a", "b"].iter().enumerate() {
                let i = trace.index(Column::Joint(g.group, j));
                assert_eq!(header[i], format!("{}.{name}", g.name));
                assert_eq!(trace.get(1, Column::Joint(g.group, j)), g.group.of(&row::<2>(1))[j]);
            }
        }
        assert_eq!(trace.link_angle_rad(1, 1), 211.0);
        assert_eq!(trace.torque_nm(0, 0), 500.0);
        assert_eq!((trace.saturated_mask(1), trace.fault_code(1), trace.time_s(1)), (2, 7, 1.0));
        assert_eq!(trace.column(Column::Time).collect::<Vec<_>>(), [0.0, 1.0]);
    }

    #[test]
    fn compare_finds_the_first_differing_bit() {
        let rows: Vec<TraceRow<1>> = (0..5).map(row::<1>).collect();
        let a = Trace::from_rows(vec!["j".into()], &rows);
        assert!(a.compare(&a).identical());
        let mut b = a.clone();
        b.set(3, Column::Joint(Group::Torque, 0), f64::from_bits(503f64.to_bits() + 1));
        let c = a.compare(&b);
        assert_eq!((c.first_difference_row, c.rows, c.same_length), (Some(3), 5, true));
        assert!(c.max_torque_difference_nm > 0.0 && c.max_link_angle_difference_rad == 0.0);
        let short = Trace::from_rows(vec!["j".into()], &rows[..4]);
        assert!(!a.compare(&short).identical() && a.compare(&short).first_difference_row.is_none());
    }
}
