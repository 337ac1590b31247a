//! The deviation metric's query, the distance from the tool to the nearest point of the undisturbed
//! path, without scanning the whole path every cycle: the points are sorted by x once, and a query
//! walks outward from the tool's x until the x gap alone exceeds the best distance so far. A cycle whose
//! tool lies within the largest deviation so far of the point found last time cannot raise the maximum,
//! and is not searched at all. Both are exact: the maximum over a run is the brute-force scan's, bit for
//! bit (the same squared norms compared, and √ is monotone).
use nalgebra::Vector3;

/// The undisturbed path's points sorted by x, and the running maximum of the nearest distance.
#[derive(Debug, Clone)]
pub struct NearestPath {
    /// The points, sorted by x.
    points: Vec<Vector3<f64>>,
    /// The largest squared nearest distance so far.
    max_squared: f64,
    /// The index (in `points`) of the last query's nearest point.
    last: usize,
}

impl NearestPath {
    /// The path `points` (any order), with no deviation recorded yet.
    pub fn new(points: &[Vector3<f64>]) -> Self {
        let mut points = points.to_vec();
        points.sort_by(|a, b| a.x.total_cmp(&b.x));
        Self {
            points,
            max_squared: 0.0,
            last: 0,
        }
    }

    /// The squared distance from `p` to the nearest point of the path (+∞ for an empty path), and its
    /// index in the sorted points.
    pub fn nearest_squared(&self, p: &Vector3<f64>) -> (f64, usize) {
        let n = self.points.len();
        if n == 0 {
            return (f64::INFINITY, 0);
        }
        let start = self.points.partition_point(|q| q.x < p.x).min(n - 1);
        let (mut best, mut at) = ((self.points[start] - p).norm_squared(), start);
        let consider = |k: usize, best: &mut f64, at: &mut usize| -> bool {
            let q = &self.points[k];
            let dx = q.x - p.x;
            if dx * dx > *best {
                return false;
            }
            let d = (q - p).norm_squared();
            if d < *best {
                *best = d;
                *at = k;
            }
            true
        };
        for k in (0..start).rev() {
            if !consider(k, &mut best, &mut at) {
                break;
            }
        }
        for k in start + 1..n {
            if !consider(k, &mut best, &mut at) {
                break;
            }
        }
        (best, at)
    }

    /// Records the tool at `p`: the maximum grows if `p`'s nearest distance exceeds it.
    pub fn record(&mut self, p: &Vector3<f64>) {
        if self.points.is_empty() {
            return;
        }
        // Any point of the path bounds the nearest distance from above.
        if (self.points[self.last] - p).norm_squared() <= self.max_squared {
            return;
        }
        let (d, at) = self.nearest_squared(p);
        self.last = at;
        if d > self.max_squared {
            self.max_squared = d;
        }
    }

    /// The largest nearest distance recorded \[m\] (0 before any record).
    pub fn max_distance(&self) -> f64 {
        self.max_squared.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the brute-force scan on a wiggly 3-D path and a tool wandering off and back: the same
    /// maximum, bit for bit, and the same nearest distance at every query.
    #[test]
    fn equals_the_brute_force_scan() {
        let path: Vec<Vector3<f64>> = (0..3000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                Vector3::new(
                    0.6 * t.cos(),
                    0.4 * (2.0 * t).sin(),
                    0.5 + 0.1 * (7.0 * t).sin(),
                )
            })
            .collect();
        let mut nearest = NearestPath::new(&path);
        let mut brute_max = 0.0f64;
        for k in 0..4000 {
            let t = k as f64 * 0.8e-3;
            let off = 0.2 * (3.0 * t).sin().max(0.0);
            let p = Vector3::new(0.6 * t.cos() + off, 0.4 * (2.0 * t).sin() - 0.5 * off, 0.55);
            let brute = path
                .iter()
                .map(|q| (q - p).norm_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(nearest.nearest_squared(&p).0, brute, "query {k}");
            brute_max = brute_max.max(brute.sqrt());
            nearest.record(&p);
        }
        assert_eq!(nearest.max_distance(), brute_max);
        assert!(brute_max > 0.1);
        assert_eq!(
            NearestPath::new(&[]).nearest_squared(&path[0]).0,
            f64::INFINITY
        );
    }
}
