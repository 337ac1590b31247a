//! Velocities and accelerations from positions, as numpy's `gradient` computes them with a scalar spacing
//! (edge order 1): the central difference (x_{n+1} − x_{n−1})/(2 dt) inside, the one-sided differences
//! (x_1 − x_0)/dt and (x_{T−1} − x_{T−2})/dt at the two ends. docs/method.md §1: velocity from position, then
//! acceleration from velocity.

/// The gradient of a T×D row-major series along its rows, at spacing `dt`. Needs T ≥ 2 (T < 2 gives zeros).
pub fn gradient(values: &[f64], dim: usize, dt: f64) -> Vec<f64> {
    let mut out = vec![0.0; values.len()];
    gradient_into(values, dim, dt, &mut out);
    out
}

/// [`gradient`] into a caller buffer of the same length as `values`.
pub fn gradient_into(values: &[f64], dim: usize, dt: f64, out: &mut [f64]) {
    assert_eq!(values.len(), out.len());
    assert!(dim > 0 && values.len().is_multiple_of(dim));
    let t = values.len() / dim;
    if t < 2 {
        out.iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    for d in 0..dim {
        let at = |n: usize| values[n * dim + d];
        out[d] = (at(1) - at(0)) / dt;
        for n in 1..t - 1 {
            out[n * dim + d] = (at(n + 1) - at(n - 1)) / (2.0 * dt);
        }
        out[(t - 1) * dim + d] = (at(t - 1) - at(t - 2)) / dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_numpy_gradient() {
        // numpy.gradient([1, 2, 4, 7, 11], 0.5) = [2, 3, 5, 7, 8]
        let g = gradient(&[1.0, 2.0, 4.0, 7.0, 11.0], 1, 0.5);
        assert_eq!(g, vec![2.0, 3.0, 5.0, 7.0, 8.0]);
        // two columns, two rows
        let g = gradient(&[0.0, 1.0, 1.0, 3.0], 2, 1.0);
        assert_eq!(g, vec![1.0, 2.0, 1.0, 2.0]);
    }

    #[test]
    fn exact_on_a_quadratic_inside() {
        let dt = 0.01;
        let x: Vec<f64> = (0..50).map(|n| (n as f64 * dt).powi(2)).collect();
        let v = gradient(&x, 1, dt);
        for (n, vn) in v.iter().enumerate().take(49).skip(1) {
            assert!((vn - 2.0 * n as f64 * dt).abs() < 1e-12);
        }
    }
}
