#[path = "../tests/common/mod.rs"]
mod common;
use common::*;
use fw_core::*;

fn run<const M: usize>(name: &str, spec: ArmModelSpec<M>, ff: FeedforwardSpec<M>) {
    let cfg = config(spec, ff);
    let mut c32: Controller<f32, M> = cfg.validate().unwrap();
    let mut c64: Controller<f64, M> = cfg.validate().unwrap();
    let mut cq: Controller<Q32, M> = match cfg.validate() { Ok(c) => c, Err(e) => { println!("{name}: Q32 rejected {e}"); return; } };
    let cq16: Result<Controller<Q16, M>, _> = cfg.validate();
    let mut cq16 = cq16.map_err(|e| println!("{name}: Q16 rejected: {e}")).ok();
    let n = spec.gear_ratio;
    let mut rng = Rng(7);
    let (mut w32, mut wq, mut wq16, mut wqf) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..20000 {
        let ql: [f64; M] = core::array::from_fn(|_| 3.0 * rng.next());
        let vl: [f64; M] = core::array::from_fn(|_| 10.0 * rng.next());
        let m = |i: usize| n[i] * ql[i] + 0.05 * rng.next();
        let qm: [f64; M] = core::array::from_fn(m);
        let vm: [f64; M] = core::array::from_fn(|i| n[i] * vl[i] + 5.0 * rng.next());
        let rl: [f64; M] = core::array::from_fn(|i| ql[i] + 0.01 * rng.next());
        let rv: [f64; M] = core::array::from_fn(|i| vl[i] + 0.1 * rng.next());
        macro_rules! io { ($t:ty) => {(
            Measurement::<$t, M> { link_angle_rad: ql.map(<$t>::from_f64), link_velocity_rad_per_s: vl.map(<$t>::from_f64), motor_angle_rad: qm.map(<$t>::from_f64), motor_velocity_rad_per_s: vm.map(<$t>::from_f64) },
            Reference::<$t, M> { link_angle_rad: rl.map(<$t>::from_f64), link_velocity_rad_per_s: rv.map(<$t>::from_f64) })}}
        let (m64, r64) = io!(f64); let (m32, r32) = io!(f32); let (mq, rq) = io!(Q32);
        let o64 = c64.step(&m64, &r64); let o32 = c32.step(&m32, &r32); let oq = cq.step(&mq, &rq);
        for i in 0..M {
            w32 = w32.max((o32.torque_nm[i] as f64 - o64.torque_nm[i]).abs());
            wq = wq.max((oq.torque_nm[i].to_f64() - o64.torque_nm[i]).abs());
            wqf = wqf.max((oq.torque_nm[i].to_f64() - o32.torque_nm[i] as f64).abs());
        }
        if let Some(c16) = cq16.as_mut() { let (m16, r16) = io!(Q16); let o = c16.step(&m16, &r16);
            for i in 0..M { wq16 = wq16.max((o.torque_nm[i].to_f64() - o64.torque_nm[i]).abs()); } }
        assert!(oq.fault.is_none() && o32.fault.is_none(), "{:?} {:?}", oq.fault, o32.fault);
    }
    println!("{name}: max|u32-u64| {w32:.3e}  max|uQ32-u64| {wq:.3e}  max|uQ32-u32| {wqf:.3e} max|uQ16-u64| {wq16:.3e}");
}

fn main() {
    for ff8 in [false, true] {
        let l = if ff8 { "ff8" } else { "ff7" };
        macro_rules! f { () => { if ff8 { FeedforwardSpec::Ff8 { r: None } } else { FeedforwardSpec::Ff7 } } }
        run(&format!("single linear {l}"), single_link(linear(1.5e4), 100.0), f!());
        run(&format!("single cubic {l}"), single_link(cubic(1.5e4), 100.0), f!());
        run(&format!("planar {l}"), planar2([linear(2.0e4), harmonic()], [100.0, 80.0]), f!());
        run(&format!("puma harmonic {l}"), puma_like(harmonic()), f!());
    }
}
