#![cfg(feature = "train")]
//! Invariants on random inputs: |reflection| <= 1, MD >= 0, CV in [0, 1].

use hsa_assess::{Matrix, ar, cv, mts::MahalanobisSpace};
use proptest::prelude::*;

proptest! {
    #[test]
    fn reflection_coefficients_are_at_most_one(
        x in prop::collection::vec(-1e3f64..1e3, 8..200), order in 1usize..6
    ) {
        prop_assume!(x.len() > order && x.iter().any(|v| *v != 0.0));
        if let Ok(model) = ar::burg(&x, order) {
            for k in &model.reflection {
                prop_assert!(k.abs() <= 1.0 + 1e-12, "k = {k}");
            }
            prop_assert!(model.noise_variance >= 0.0);
        }
    }

    #[test]
    fn distances_are_not_negative(
        data in prop::collection::vec(-10f64..10.0, 30..90), spot in prop::collection::vec(-50f64..50.0, 3)
    ) {
        let n = data.len() / 3;
        let f = Matrix::new(n, 3, data[..n * 3].to_vec()).unwrap();
        if let Ok(ms) = MahalanobisSpace::fit(&f) {
            prop_assert!(ms.distance(&spot).unwrap() >= -1e-12);
            for i in 0..n {
                prop_assert!(ms.distance(f.row(i)).unwrap() >= -1e-12);
            }
        }
    }

    #[test]
    fn confidence_is_in_the_unit_interval_and_decreasing(
        d in 0f64..1e6, step in 0f64..1e3, a in 0f64..1e3
    ) {
        let c = cv::confidence_value(d, a);
        prop_assert!((0.0..=1.0).contains(&c), "{c}");
        prop_assert!(cv::confidence_value(d + step, a) <= c + 1e-15);
    }
}
