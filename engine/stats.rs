//! Summary statistics for benchmarks: percentiles with linear interpolation and a percentile
//! bootstrap interval of the median (deterministic: a fixed-seed generator).
#![forbid(unsafe_code)]

use serde::Serialize;

/// The `p`-th percentile (0–100) of `values` with linear interpolation between closest ranks
/// (NumPy's default); `NaN` for no values.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    let mut sorted: Vec<f64> = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    percentile_sorted(&sorted, p)
}

fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let rank = (p / 100.0).clamp(0.0, 1.0) * (n - 1) as f64;
            let (lo, frac) = (rank.floor() as usize, rank.fract());
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (sorted[hi] - sorted[lo]) * frac
        }
    }
}

/// The median.
pub fn median(values: &[f64]) -> f64 {
    percentile(values, 50.0)
}

/// SplitMix64: a small, fast, well-distributed generator for resampling.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0; the modulo bias is below 2^-40 for the sizes used here).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A 95% percentile-bootstrap interval of the median: the 2.5th and 97.5th percentiles of the
/// medians of `resamples` resamples with replacement. Deterministic for given inputs.
pub fn bootstrap_median_ci(values: &[f64], resamples: usize) -> (f64, f64) {
    if values.len() < 2 {
        let m = median(values);
        return (m, m);
    }
    let mut rng = SplitMix64(0x5eed_ab17 ^ values.len() as u64);
    let mut sample = vec![0.0; values.len()];
    let mut medians: Vec<f64> = (0..resamples)
        .map(|_| {
            for s in sample.iter_mut() {
                *s = values[rng.below(values.len())];
            }
            sample.sort_by(f64::total_cmp);
            percentile_sorted(&sample, 50.0)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    (
        percentile_sorted(&medians, 2.5),
        percentile_sorted(&medians, 97.5),
    )
}

/// Median, p10, p90 and the bootstrap interval of the median of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub median: f64,
    pub p10: f64,
    pub p90: f64,
    /// 95% bootstrap interval of the median.
    pub ci95: (f64, f64),
    pub n: usize,
}

impl Summary {
    /// Summarises `values` (1000 bootstrap resamples).
    pub fn of(values: &[f64]) -> Summary {
        Summary {
            median: median(values),
            p10: percentile(values, 10.0),
            p90: percentile(values, 90.0),
            ci95: bootstrap_median_ci(values, 1000),
            n: values.len(),
        }
    }

    /// Whether the two medians' intervals overlap (the difference is within the noise).
    pub fn overlaps(&self, other: &Summary) -> bool {
        self.ci95.0 <= other.ci95.1 && other.ci95.0 <= self.ci95.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_gives_the_reference_sequence() {
        // Vigna's splitmix64.c from seed 1234567, as published (e.g. Rosetta Code's
        // "Pseudo-random numbers/Splitmix64").
        let mut rng = SplitMix64(1_234_567);
        let first: Vec<u64> = (0..5).map(|_| rng.next()).collect();
        assert_eq!(
            first,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423,
                4_593_380_528_125_082_431,
                16_408_922_859_458_223_821,
            ]
        );
    }

    #[test]
    fn percentiles_interpolate_like_numpy() {
        // numpy.percentile([1, 2, 3, 4], [10, 50, 90]) = [1.3, 2.5, 3.7]
        let v = [4.0, 1.0, 3.0, 2.0];
        assert!((percentile(&v, 10.0) - 1.3).abs() < 1e-12);
        assert!((percentile(&v, 50.0) - 2.5).abs() < 1e-12);
        assert!((percentile(&v, 90.0) - 3.7).abs() < 1e-12);
        assert_eq!(percentile(&[7.0], 90.0), 7.0);
        assert!(percentile(&[], 50.0).is_nan());
    }

    #[test]
    fn the_bootstrap_interval_brackets_the_median_and_shrinks_with_more_data() {
        // A deterministic sample: 0, 1, ..., n-1 shuffled by a stride.
        let sample = |n: usize| -> Vec<f64> { (0..n).map(|i| ((i * 37) % n) as f64).collect() };
        let small = sample(21);
        let (lo, hi) = bootstrap_median_ci(&small, 2000);
        let m = median(&small);
        assert!(lo <= m && m <= hi, "{lo} {m} {hi}");
        // The median of 21 values has a 95% interval of about the 6th to 15th order statistic.
        assert!(lo >= 4.0 && hi <= 16.0, "{lo} {hi}");
        let big = sample(401);
        let (blo, bhi) = bootstrap_median_ci(&big, 2000);
        // Relative width falls like 1/sqrt(n): 20x the data, about 4.5x narrower.
        assert!((bhi - blo) / 400.0 < (hi - lo) / 20.0 / 3.0);
        assert_eq!(bootstrap_median_ci(&small, 2000), (lo, hi), "deterministic");
    }

    #[test]
    fn the_bootstrap_interval_of_two_or_three_values_spans_them() {
        // A resample of two values a < b has median a, (a+b)/2 or b with probabilities 1/4,
        // 1/2, 1/4; of three, the smallest is the median when it is drawn at least twice:
        // 7/27. Either way the 2.5th and 97.5th percentiles of 2000 resampled medians are the
        // extremes themselves (each ~500 times among them, far over the 50 that 2.5 % is).
        assert_eq!(bootstrap_median_ci(&[1.0, 3.0], 2000), (1.0, 3.0));
        assert_eq!(bootstrap_median_ci(&[3.0, 1.0], 2000), (1.0, 3.0));
        assert_eq!(bootstrap_median_ci(&[2.0, 1.0, 3.0], 2000), (1.0, 3.0));
        // One value (or none) has nothing to resample.
        assert_eq!(bootstrap_median_ci(&[5.0], 2000), (5.0, 5.0));
    }

    #[test]
    fn overlapping_intervals_are_not_told_apart() {
        let a = Summary::of(&[10.0, 10.5, 11.0, 10.2, 10.8]);
        let b = Summary::of(&[10.4, 10.9, 11.2, 10.6, 10.7]);
        let c = Summary::of(&[20.0, 20.5, 21.0, 20.2, 20.8]);
        assert!(a.overlaps(&b));
        assert!(!a.overlaps(&c));
    }
}
