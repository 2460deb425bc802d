//! RK4 converges at fourth order.

use armhand::numerics::rk4::Rk4;
use armhand::simulation::known::ExpSin;
use nalgebra::SVector;

#[test]
fn rk4_is_fourth_order_on_a_known_solution() {
    let t_end = 2.0;
    let err = |n: usize| {
        let h = t_end / n as f64;
        let x = Rk4.integrate(&ExpSin, 0.0, h, n, SVector::<f64, 1>::new(1.0));
        (x[0] - ExpSin::exact(t_end)).abs()
    };
    let errs: Vec<f64> = [20, 40, 80, 160].iter().map(|&n| err(n)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (3.8..4.3).contains(&order),
            "observed order {order} from {errs:?}"
        );
    }
}
