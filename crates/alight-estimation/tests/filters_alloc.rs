//! The filters allocate nothing: predict/correct/innovation and every factorisation path run
//! under a counting global allocator.
#![allow(unsafe_code)] // GlobalAlloc is an unsafe trait; this test only counts and forwards.

use alight_estimation::filters::{wrap_angle, Lkf, SpdFactor, Ukf, UkfModel, UkfParams};
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};
#[path = "../../../tests-support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, check_counter_sees_allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

struct Car;

impl UkfModel<6, 2> for Car {
    fn transition(&self, s: &V6, dt: f64) -> V6 {
        let v1 = s[4] + s[5] * dt;
        let phi1 = wrap_angle(s[2] + s[3] * s[4] * dt);
        V6::new(
            s[0] + v1 * phi1.cos() * dt,
            s[1] + v1 * phi1.sin() * dt,
            phi1,
            s[3],
            v1,
            s[5],
        )
    }
    fn measurement(&self, s: &V6) -> Vector2<f64> {
        Vector2::new(s[0], s[1])
    }
    fn angle_components(&self) -> &[usize] {
        &[2]
    }
}

#[test]
fn filters_do_not_allocate() {
    check_counter_sees_allocations();
    let x0 = V6::new(0.0, 0.0, 3.1, 0.05, 5.0, 0.1);
    let p0 = M6::identity();
    let q = M6::identity() * 1e-3;
    let r = Matrix2::identity() * 0.1;
    let mut ukf = Ukf::<6, 2>::new(x0, p0, UkfParams::default()).unwrap();
    let mut lkf = Lkf::<6, 2>::new(x0, p0).unwrap();
    let h = SMatrix::<f64, 2, 6>::from_fn(|i, j| if j == i { 1.0 } else { 0.0 });
    let mut indefinite = M6::identity();
    indefinite[(5, 5)] = -1e-3;
    let singular = M6::from_diagonal(&V6::new(1.0, 1.0, 0.0, 0.0, 1.0, 1.0));

    let before = allocations();
    let mut acc = 0.0;
    for k in 0..200 {
        let z = Vector2::new(0.1 * k as f64, -0.05 * k as f64);
        ukf.predict(&Car, &q, 0.01).unwrap();
        let inn = ukf.innovation(&Car, &z, &r).unwrap();
        acc += inn.mahalanobis_sq;
        ukf.correct(&Car, &z, &r).unwrap();
        lkf.predict(&M6::identity(), &q).unwrap();
        lkf.correct(&h, &z, &r).unwrap();
        for m in [&indefinite, &singular] {
            let f = SpdFactor::new(m, "m").unwrap();
            acc += f.inv_quadratic(&V6::repeat(1.0)) + f.sqrt()[(0, 0)];
        }
        let _ = ukf.correct(&Car, &Vector2::new(f64::NAN, 0.0), &r);
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "allocations in the filter loop");
}
