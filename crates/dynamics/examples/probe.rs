use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::integrate::Rk4;
use cranetwin_dynamics::model::BoomCrane3dParams;
use cranetwin_dynamics::*;
use std::time::Instant;
fn main() {
    let p = Plant::new(BoomCrane3dParams::default()).unwrap();
    let mut s = p.model.exercise_initial();
    let h = 1e-3;
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60_000);
    let t0 = Instant::now();
    let mut u = [0.0; 3];
    let sea = exercise_sea::<BoomCrane3dParams, 5>();
    for k in 0..n {
        let t = k as f64 * h;
        p.model.exercise_input(t, &s.q, &s.qd, &mut u);
        let mut sys = |t: f64, q: &_, qd: &_| {
            let env = Environment::with_vessel(sea.state_at(t));
            p.acceleration(t, q, qd, &u, &env)
        };
        Rk4.step(&mut sys, t, h, &mut s).unwrap();
    }
    let el = t0.elapsed().as_secs_f64();
    println!("{:.3} us/step, final {:?}", el / n as f64 * 1e6, s.q);
}
