//! With supervision off the step is bit for bit what it was before supervision existed: a fixed
//! pseudo-random sequence of ticks (in range, near the limits, and with faults and resets in
//! between) is folded into a hash of every output bit, and the hash is the one recorded with
//! the code before the change (commit c4137b9, this same file run against it).

mod common;
use common::*;
use fw_core::*;

/// FNV-1a over the output's bits (the fields that existed before supervision).
struct Fnv(u64);
impl Fnv {
    fn byte(&mut self, b: u8) {
        self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.byte(b);
        }
    }
}

fn fold<S: Real, const M: usize>(h: &mut Fnv, o: &Output<S, M>) {
    for a in [&o.torque_nm, &o.feedforward_torque_nm, &o.motor_angle_desired_rad, &o.motor_velocity_desired_rad_per_s] {
        for v in a {
            h.word(v.to_f64().to_bits());
        }
    }
    h.byte(o.saturated.0);
    h.byte(o.feedforward_inexact.0);
    match o.fault {
        None => h.byte(0),
        Some(f) => {
            h.byte(f.code as u8);
            h.byte(f.joint);
        }
    }
}

fn run<S: Real, const M: usize>(config: &Config<M>, seed: u64, h: &mut Fnv) {
    let mut c: Controller<S, M> = config.validate().unwrap();
    let mut rng = Rng(seed);
    let l = &config.limits;
    let n = config.model.gear_ratio;
    let s = |x: f64| S::from_f64(x);
    for k in 0..400 {
        let mut m = Measurement::<S, M>::default();
        let mut r = Reference::<S, M>::default();
        for i in 0..M {
            let q = 0.9 * l.link_angle_limit_rad[i].min(3.0) * rng.next();
            let v = 0.9 * l.link_velocity_limit_rad_per_s[i] * rng.next();
            r.link_angle_rad[i] = s(q);
            r.link_velocity_rad_per_s[i] = s(v);
            m.link_angle_rad[i] = s(q + 0.01 * rng.next());
            m.link_velocity_rad_per_s[i] = s(v + 0.1 * rng.next());
            m.motor_angle_rad[i] = s(n[i] * q + 0.05 * rng.next());
            m.motor_velocity_rad_per_s[i] = s(n[i] * v + rng.next());
        }
        // Now and then a bad input (fault path), then a reset.
        if k % 97 == 50 {
            m.motor_velocity_rad_per_s[k % M] = s(f64::NAN);
        }
        if k % 97 == 60 {
            r.link_angle_rad[(k + 1) % M] = s(1e3);
        }
        if k % 97 == 70 {
            c.reset();
        }
        fold(h, &c.step(&m, &r));
    }
}

#[test]
fn outputs_with_supervision_off_are_the_recorded_ones() {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let planar = planar2([linear(2.0e4), harmonic()], [100.0, 80.0]);
    let puma = puma_like(harmonic());
    for ff in [FeedforwardSpec::RigidNone, FeedforwardSpec::Ff7, FeedforwardSpec::Ff8 { r: None }] {
        run::<f64, 2>(&config(planar, ff), 1, &mut h);
        run::<f32, 2>(&config(planar, ff), 2, &mut h);
        run::<Q32, 2>(&config(planar, ff), 3, &mut h);
    }
    for ff in [FeedforwardSpec::Ff7, FeedforwardSpec::Ff8 { r: None }] {
        run::<f32, 6>(&config(puma, ff), 4, &mut h);
        run::<Q32, 6>(&config(puma, ff), 5, &mut h);
    }
    println!("hash = {:#018x}", h.0);
    assert_eq!(h.0, RECORDED);
}

/// `hash = …` printed by this test at commit c4137b9 (before supervision).
const RECORDED: u64 = 0x26fe_d160_7883_5644;
