//! Property test: compensating the output of a model recovers its input within 1e-12 g, for random
//! well-conditioned matrices, second-order terms and inputs up to 100 g.

use accelcal::SensorModel;
use proptest::prelude::*;

/// A model whose matrix is a scaled near-identity (off-diagonal ≤ 5% of the smallest diagonal) and
/// whose second-order terms keep `K + 2·K2·a` far from singular for |a| ≤ 100 g.
fn model_strategy(quadratic: bool) -> impl Strategy<Value = SensorModel> {
    (
        -3.0f64..3.0,
        prop::array::uniform3(0.5f64..2.0),
        prop::array::uniform3(any::<bool>()),
        prop::array::uniform3(prop::array::uniform3(-0.05f64..0.05)),
        prop::array::uniform3(-10.0f64..10.0),
        prop::array::uniform3(-1e-3f64..1e-3),
    )
        .prop_map(move |(log_scale, diagonal, signs, off, bias, k2)| {
            let scale = 10f64.powf(log_scale);
            let mut matrix = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    matrix[i][j] = if i == j {
                        let sign = if signs[i] { 1.0 } else { -1.0 };
                        sign * diagonal[i] * scale
                    } else {
                        off[i][j] * 0.5 * scale
                    };
                }
            }
            let bias = bias.map(|b| b * scale);
            let second_order = quadratic.then(|| k2.map(|k| k * scale));
            SensorModel { bias, matrix, second_order }
        })
}

fn check(model: &SensorModel, a: [f64; 3]) -> Result<(), TestCaseError> {
    let u = model.output(a);
    let back = model.compensate(u).map_err(|e| TestCaseError::fail(e.to_string()))?;
    for axis in 0..3 {
        prop_assert!(
            (back[axis] - a[axis]).abs() <= 1e-12,
            "axis {}: {} g back for {} g (model {:?})",
            axis,
            back[axis],
            a[axis],
            model
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn linear_round_trip(model in model_strategy(false), a in prop::array::uniform3(-100.0f64..100.0)) {
        check(&model, a)?;
    }

    #[test]
    fn quadratic_round_trip(model in model_strategy(true), a in prop::array::uniform3(-100.0f64..100.0)) {
        check(&model, a)?;
    }
}
