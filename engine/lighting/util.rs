//! The bottom layer of `lighting`: an order-keeping parallel map and the Fibonacci sphere of
//! normals that reports and searches share. Imports nothing from the rest of `lighting`.
#![forbid(unsafe_code)]

use glam::DVec3;

/// Maps `f` over `items` on up to `available_parallelism` scoped threads, keeping order.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len().max(1));
    if threads <= 1 {
        return items.iter().map(&f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| {
                let f = &f;
                scope.spawn(move || part.iter().map(f).collect::<Vec<R>>())
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| match h.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    })
}

/// `count` unit vectors of a Fibonacci (golden-angle) spiral: point `k` at
/// `z = 1 − (2k + 1)/count`, azimuth `k·π(3 − √5)`; each stands for `4π/count` steradians.
pub fn fibonacci_sphere(count: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - (2.0 * k as f64 + 1.0) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (golden * k as f64).sin_cos();
            DVec3::new(r * c, r * s, z)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_points_are_unit_evenly_spaced_in_z_and_uniform_on_the_sphere() {
        let n = 500;
        let p = fibonacci_sphere(n);
        assert_eq!(p.len(), n);
        for (k, d) in p.iter().enumerate() {
            assert!((d.length() - 1.0).abs() < 1e-12);
            // Equal-area bands: z_k = 1 − (2k + 1)/n.
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            assert!((d.z - z).abs() < 1e-12, "point {k}: z {} vs {z}", d.z);
            // Successive azimuths step by the golden angle, 137.50776405003785° (published).
            let step = (137.507_764_050_037_85f64).to_radians() * k as f64;
            let turn = (d.y.atan2(d.x) - step).rem_euclid(std::f64::consts::TAU);
            assert!(
                turn.min(std::f64::consts::TAU - turn) < 1e-9,
                "point {k}: azimuth off by {turn}"
            );
        }
        // Uniform on the sphere: mean direction ≈ 0, mean z² = 1/3 (here 1/3 − 1/(3n²)).
        let mean = p.iter().sum::<DVec3>() / n as f64;
        assert!(mean.length() < 5.0 / n as f64, "{mean}");
        let z2 = p.iter().map(|d| d.z * d.z).sum::<f64>() / n as f64;
        assert!(
            (z2 - (1.0 / 3.0 - 1.0 / (3.0 * (n * n) as f64))).abs() < 1e-12,
            "{z2}"
        );
    }

    #[test]
    fn parallel_map_keeps_the_order_of_its_items() {
        // More items than threads, and a count that does not split evenly.
        let items: Vec<u64> = (0..1001).collect();
        let got = parallel_map(&items, |&k| k * k + 1);
        let want: Vec<u64> = (0..1001).map(|k| k * k + 1).collect();
        assert_eq!(got, want);
        assert!(parallel_map(&[] as &[u64], |&k| k).is_empty());
    }
}
