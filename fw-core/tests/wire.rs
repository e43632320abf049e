//! The stable-code tables: every enum whose codes cross the wire (link, PIL records, C ABI,
//! logs) maps each variant to its code and back, an unknown code to `None`, and keeps the codes
//! it has always had. And the one mapping of a validation error to its code and numbers.

use fw_core::wire::link::{BlobErrorCode, Kind, LinkError, RejectionClass};
use fw_core::{ConfigError, ConfigErrorCode, ConfigErrorParts, FaultCode, Field, PdBlock};

/// Every variant → code → the same variant; every other code → `None`; the codes, in table
/// order, are `expected` (renumbering a stable code fails here).
macro_rules! check_table {
    ($t:ty, $expected:expr) => {{
        let codes: Vec<u8> = <$t>::ALL.iter().map(|v| v.code()).collect();
        let expected: Vec<u8> = $expected.into_iter().collect();
        assert_eq!(codes, expected, "{} codes", stringify!($t));
        for &v in <$t>::ALL {
            assert_eq!(v.code(), v as u8, "{v:?}");
            assert_eq!(<$t>::from_code(v.code()), Some(v), "{v:?}");
        }
        for c in 0..=u8::MAX {
            if !codes.contains(&c) {
                assert_eq!(<$t>::from_code(c), None, "{} code {c}", stringify!($t));
            }
        }
    }};
}

#[test]
fn every_code_table_round_trips_and_keeps_its_codes() {
    check_table!(Field, 0..=26);
    check_table!(FaultCode, (1..=5).chain([11, 12, 41, 42, 51, 52]));
    check_table!(ConfigErrorCode, 10..=23);
    check_table!(Kind, *b"CTSRANOEFW");
    check_table!(LinkError, 1..=7);
    check_table!(RejectionClass, 1..=3);
    check_table!(BlobErrorCode, 1..=11);
}

fn every_config_error() -> Vec<ConfigError> {
    let mut all = Vec::new();
    for &field in Field::ALL {
        all.push(ConfigError::NonFinite { field, joint: 1 });
        all.push(ConfigError::NotPositive { field, joint: 2 });
        all.push(ConfigError::Negative { field, joint: 6 });
        all.push(ConfigError::OutOfScalarRange { field, joint: 3 });
        all.push(ConfigError::BelowScalarResolution { field, joint: 4 });
    }
    all.extend([
        ConfigError::SpringBreakpointsNotIncreasing { joint: 2 },
        ConfigError::ZeroAxis { joint: 3 },
        ConfigError::LinkAngleLimitBeyondTrigRange { joint: 4 },
        ConfigError::RNotSymmetric { row: 1, col: 9 },
        ConfigError::R12Singular { condition_estimate: f64::INFINITY },
        ConfigError::Assumption61Violated { block: PdBlock::MotorBlock },
        ConfigError::Assumption61Violated { block: PdBlock::SchurComplement },
        ConfigError::FilterNotStrictlyPassive { joint: 1, min_real_part: -1.25e-3, pole_magnitude: 0.999 },
        ConfigError::LinkSensorsNotRead { field: Field::MaxLinkSideDeflection },
    ]);
    all
}

#[test]
fn config_error_parts_round_trip_and_cover_every_code() {
    let all = every_config_error();
    for e in &all {
        assert_eq!(ConfigError::from_parts(&e.parts()), Some(*e), "{e}");
    }
    let mut seen: Vec<u8> = all.iter().map(|e| e.parts().code.code()).collect();
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen, ConfigErrorCode::ALL.iter().map(|c| c.code()).collect::<Vec<_>>());
    // The numbers land where the encodings read them.
    let p = ConfigError::RNotSymmetric { row: 1, col: 9 }.parts();
    assert_eq!((p.code, p.field, p.joint, p.col), (ConfigErrorCode::RNotSymmetric, None, 1, 9));
    let p = ConfigError::FilterNotStrictlyPassive { joint: 5, min_real_part: -2.0, pole_magnitude: 0.5 }.parts();
    assert_eq!((p.joint, p.x, p.y), (5, -2.0, 0.5));
    let p = ConfigError::OutOfScalarRange { field: Field::TorqueLimit, joint: 6 }.parts();
    assert_eq!((p.code.code(), p.field, p.joint), (21, Some(Field::TorqueLimit), 6));
    // A field-naming code without a field does not decode.
    let no_field =
        ConfigErrorParts { field: None, ..ConfigError::Negative { field: Field::LinkMass, joint: 0 }.parts() };
    assert_eq!(ConfigError::from_parts(&no_field), None);
}
