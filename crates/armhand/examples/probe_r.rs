use armhand::check::{cert, region};
use armhand::scenario::Scenario;
use std::time::Instant;

fn main() {
    let sc = Scenario::paper();
    let f = sc.arm_factorization();
    let reg = sc.spec().arm.region;
    let model = sc.arm_model();
    let s: f64 = std::env::args().nth(1).map_or(0.2, |a| a.parse().unwrap());
    let c: [f64; 3] = [-0.1, -0.1, -0.1];
    let vs = [
        c,
        [c[0] + s, c[1], c[2]],
        [c[0], c[1] + s, c[2]],
        [c[0], c[1], c[2] + s],
    ];
    let ts: Vec<_> = vs.iter().map(|d| model.perturbed(*d)).collect();
    let gi = cert::certify_inner_loop(&ts, &f.inner, &reg);
    let nm = region::Nominal::of(&sc, &model, &f.inner);
    let t0 = Instant::now();
    let p = region::prove(&nm, &ts, &reg, &gi.state_bound, region::MAX_HALVINGS);
    let b = p.between.as_ref().unwrap();
    println!("size {s} gamma {:?} holds {} margin {:.4} | between holds {} cells {} margin {:.4} dev {:.3e} resid {:.3e} why {:?} | {:.1}s",
        gi.gamma, p.holds, p.margin, b.holds, b.cells, b.margin, b.deviation, b.residual, b.why_not, t0.elapsed().as_secs_f64());
}
