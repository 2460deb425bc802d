//! Runs the default scenario many times (for profilers): `cargo run --release --example profile_run`.
use armhand::scenario::Scenario;
use armhand::simulation::{simulate, Metrics};

fn main() {
    let sc = Scenario::paper();
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let mut m = Metrics::for_scenario(&sc);
        simulate(&sc, &mut m);
        worst = worst.max(m.endpoint_error_max);
    }
    println!("{worst:e}");
}
