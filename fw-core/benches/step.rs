//! `Controller::step` cost for M = 1, 2, 6 joints, FF7 and FF8, f32 and f64 (host CPU).
//! Run: `cargo bench -p fw-core --bench step`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fw_core::*;
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;
use common::*;

/// A measurement near the reference, varying a little from tick to tick so nothing is constant.
fn inputs<S: Real, const M: usize>(n: &[f64; M], k: usize) -> (Measurement<S, M>, Reference<S, M>) {
    let t = k as f64 * 1e-4;
    let ql: [f64; M] = core::array::from_fn(|i| 0.3 * f64::sin(t + i as f64));
    let c = |x: [f64; M]| x.map(S::from_f64);
    let m = Measurement {
        link_angle_rad: c(ql),
        link_velocity_rad_per_s: c(core::array::from_fn(|i| 0.3 * f64::cos(t + i as f64))),
        motor_angle_rad: c(core::array::from_fn(|i| n[i] * ql[i] + 0.01)),
        motor_velocity_rad_per_s: c(core::array::from_fn(|i| n[i] * 0.3 * f64::cos(t + i as f64))),
    };
    let r = Reference { link_angle_rad: c(ql.map(|q| q + 0.001)), link_velocity_rad_per_s: c([0.2; M]) };
    (m, r)
}

fn bench_one<S: Real, const M: usize>(c: &mut Criterion, name: &str, spec: ArmModelSpec<M>) {
    let mut group = c.benchmark_group(format!("step/{name}"));
    for (label, ff) in [("ff7", FeedforwardSpec::Ff7), ("ff8", FeedforwardSpec::Ff8 { r: None })] {
        let mut controller: Controller<S, M> = config(spec, ff).validate().expect("valid config");
        let samples: Vec<_> = (0..1024).map(|k| inputs::<S, M>(&spec.gear_ratio, k)).collect();
        let mut k = 0usize;
        group.bench_function(BenchmarkId::new(label, core::any::type_name::<S>()), |b| {
            b.iter(|| {
                let (m, r) = &samples[k & 1023];
                k += 1;
                black_box(controller.step(black_box(m), black_box(r)))
            })
        });
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_one::<f32, 1>(c, "m1_linear", single_link(linear(1.5e4), 100.0));
    bench_one::<f64, 1>(c, "m1_linear", single_link(linear(1.5e4), 100.0));
    bench_one::<f32, 2>(c, "m2_linear", planar2([linear(2.0e4), linear(1.0e4)], [100.0, 80.0]));
    bench_one::<f64, 2>(c, "m2_linear", planar2([linear(2.0e4), linear(1.0e4)], [100.0, 80.0]));
    bench_one::<f32, 6>(c, "m6_puma_harmonic", puma_like(harmonic()));
    bench_one::<f64, 6>(c, "m6_puma_harmonic", puma_like(harmonic()));
    bench_one::<f32, 6>(c, "m6_puma_cubic", puma_like(cubic(2.0e4)));
}

criterion_group!(step, benches);
criterion_main!(step);
