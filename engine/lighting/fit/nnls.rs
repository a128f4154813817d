//! Non-negative least squares (Lawson & Hanson 1974, "Solving Least Squares Problems",
//! ch. 23) for small problems: `min ‖A x − b‖²` subject to `x ≥ 0`, solved through the normal
//! equations `G = AᵀA`, `h = Aᵀb` (fine for the handful of well-conditioned unknowns the
//! ambient fits have). f64 throughout.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// The NNLS problem was degenerate.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NnlsError {
    /// The columns of `A` on the passive set are linearly dependent.
    #[error("NNLS: singular normal matrix on the passive set (columns are linearly dependent)")]
    Singular,
    /// The active-set iteration hit its cap (cycling from rounding).
    #[error("NNLS: no convergence after {0} iterations")]
    NoConvergence(usize),
    /// `A`, `b` (or `G`, `h`) have inconsistent sizes.
    #[error("NNLS: dimensions disagree ({0})")]
    Shape(String),
}

/// Solves `min ‖A x − b‖², x ≥ 0` with `A` given as rows (`a[i]` is row `i`).
pub fn nnls(a: &[Vec<f64>], b: &[f64]) -> Result<Vec<f64>, NnlsError> {
    if a.len() != b.len() {
        return Err(NnlsError::Shape(format!(
            "{} rows, {} targets",
            a.len(),
            b.len()
        )));
    }
    let n = a.first().map_or(0, |r| r.len());
    if a.iter().any(|r| r.len() != n) {
        return Err(NnlsError::Shape("ragged rows".into()));
    }
    let mut g = vec![vec![0.0; n]; n];
    let mut h = vec![0.0; n];
    for (row, &bi) in a.iter().zip(b) {
        for p in 0..n {
            h[p] += row[p] * bi;
            for q in 0..n {
                g[p][q] += row[p] * row[q];
            }
        }
    }
    nnls_normal(&g, &h)
}

/// Solves `min xᵀG x − 2hᵀx, x ≥ 0` for symmetric positive (semi)definite `G`: NNLS in
/// normal-equation form (Lawson–Hanson active set).
pub fn nnls_normal(g: &[Vec<f64>], h: &[f64]) -> Result<Vec<f64>, NnlsError> {
    let n = h.len();
    if g.len() != n || g.iter().any(|r| r.len() != n) {
        return Err(NnlsError::Shape(format!("G is not {n}x{n}")));
    }
    let scale = (0..n).map(|i| g[i][i]).fold(0.0, f64::max).max(1e-300);
    let tol = 1e-12 * scale * h.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let mut x = vec![0.0; n];
    let mut passive = vec![false; n];
    let gradient = |x: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| h[i] - (0..n).map(|j| g[i][j] * x[j]).sum::<f64>())
            .collect()
    };
    let max_iter = 30 * n.max(1);
    let mut iter = 0;
    loop {
        let w = gradient(&x);
        let candidate = (0..n)
            .filter(|&j| !passive[j] && w[j] > tol)
            .max_by(|&p, &q| w[p].total_cmp(&w[q]));
        let Some(j) = candidate else {
            return Ok(x);
        };
        passive[j] = true;
        loop {
            iter += 1;
            if iter > max_iter {
                return Err(NnlsError::NoConvergence(max_iter));
            }
            let z = solve_passive(g, h, &passive)?;
            if (0..n).all(|i| !passive[i] || z[i] > 0.0) {
                x = z;
                break;
            }
            let alpha = (0..n)
                .filter(|&i| passive[i] && z[i] <= 0.0)
                .map(|i| x[i] / (x[i] - z[i]))
                .fold(f64::INFINITY, f64::min);
            for i in 0..n {
                x[i] += alpha * (z[i] - x[i]);
                if passive[i] && x[i] <= 1e-15 * scale {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
}

/// Solves `G_PP z_P = h_P` (Gaussian elimination with partial pivoting), `z = 0` off `P`.
fn solve_passive(g: &[Vec<f64>], h: &[f64], passive: &[bool]) -> Result<Vec<f64>, NnlsError> {
    let idx: Vec<usize> = (0..h.len()).filter(|&i| passive[i]).collect();
    let m = idx.len();
    let mut a: Vec<Vec<f64>> = idx
        .iter()
        .map(|&r| {
            let mut row: Vec<f64> = idx.iter().map(|&c| g[r][c]).collect();
            row.push(h[r]);
            row
        })
        .collect();
    let scale = idx.iter().map(|&i| g[i][i].abs()).fold(0.0, f64::max);
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))
            .unwrap_or(col);
        if a[piv][col].abs() <= 1e-13 * scale {
            return Err(NnlsError::Singular);
        }
        a.swap(col, piv);
        let pivot_row = a[col].clone();
        for row in a.iter_mut().skip(col + 1) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
        }
    }
    let mut zp = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|c| a[r][c] * zp[c]).sum();
        zp[r] = (a[r][m] - s) / a[r][r];
    }
    let mut z = vec![0.0; h.len()];
    for (k, &i) in idx.iter().enumerate() {
        z[i] = zp[k];
    }
    Ok(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `xᵀG x − 2hᵀx`.
    fn objective(g: &[Vec<f64>], h: &[f64], x: &[f64]) -> f64 {
        let n = h.len();
        (0..n)
            .map(|i| x[i] * ((0..n).map(|j| g[i][j] * x[j]).sum::<f64>() - 2.0 * h[i]))
            .sum()
    }

    /// Brute force, independent of the active-set method: the optimum's support S has
    /// `G_SS x_S = h_S`, so try every support, keep the feasible ones, take the best.
    fn brute_force(g: &[Vec<f64>], h: &[f64]) -> Vec<f64> {
        let n = h.len();
        let mut best = (0.0, vec![0.0; n]);
        for mask in 1u32..(1 << n) {
            let s: Vec<usize> = (0..n).filter(|&i| mask >> i & 1 == 1).collect();
            // Gauss–Jordan on the augmented [G_SS | h_S].
            let mut m: Vec<Vec<f64>> = s
                .iter()
                .map(|&r| s.iter().map(|&c| g[r][c]).chain([h[r]]).collect())
                .collect();
            let k = s.len();
            for c in 0..k {
                let p = (c..k)
                    .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
                    .unwrap();
                m.swap(c, p);
                let pivot = m[c][c];
                for v in m[c].iter_mut() {
                    *v /= pivot;
                }
                for r in 0..k {
                    if r != c {
                        let f = m[r][c];
                        let row = m[c].clone();
                        for (v, w) in m[r].iter_mut().zip(row) {
                            *v -= f * w;
                        }
                    }
                }
            }
            let mut x = vec![0.0; n];
            for (r, &i) in s.iter().enumerate() {
                x[i] = m[r][k];
            }
            if x.iter().all(|&v| v >= 0.0) {
                let f = objective(g, h, &x);
                if f < best.0 {
                    best = (f, x);
                }
            }
        }
        best.1
    }

    #[test]
    fn solving_is_scale_invariant_and_so_is_the_singularity_test() {
        // At every scale s: s·I solves to h/s exactly, and a matrix whose second pivot is
        // 1e-15 of its size (two columns equal to 15 digits) is refused as singular.
        for s in [1e-8, 1.0, 1e6] {
            let diag = vec![vec![s, 0.0], vec![0.0, s]];
            let z = solve_passive(&diag, &[2.0, 3.0], &[true, true]).unwrap();
            assert_eq!(z, vec![2.0 / s, 3.0 / s], "scale {s}");
            let near = vec![vec![s, s], vec![s, s * (1.0 + 1e-15)]];
            assert!(
                matches!(
                    solve_passive(&near, &[1.0, 1.0], &[true, true]),
                    Err(NnlsError::Singular)
                ),
                "scale {s}"
            );
        }
    }

    #[test]
    fn random_problems_match_brute_force_over_all_supports() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut backtracked = 0;
        // 2 to 9 unknowns (the fits have up to 9), n to n + 9 rows; b leans positive so that
        // many optima keep several variables.
        for t in 0..2000 {
            let n = 2 + t % 8;
            let m = n + (t / 8) % 10;
            let a: Vec<Vec<f64>> = (0..m).map(|_| (0..n).map(|_| next()).collect()).collect();
            let b: Vec<f64> = (0..m).map(|_| next() + 0.5).collect();
            let x = nnls(&a, &b).unwrap_or_else(|e| panic!("problem {t} ({m}×{n}): {e:?}"));
            let (mut g, mut h) = (vec![vec![0.0; n]; n], vec![0.0; n]);
            for (row, bi) in a.iter().zip(&b) {
                for p in 0..n {
                    h[p] += row[p] * bi;
                    for q in 0..n {
                        g[p][q] += row[p] * row[q];
                    }
                }
            }
            let want = brute_force(&g, &h);
            for (xi, wi) in x.iter().zip(&want) {
                assert!(
                    (xi - wi).abs() < 1e-9 * wi.abs().max(1.0),
                    "problem {t}: {x:?} vs {want:?}"
                );
            }
            // Problems whose unconstrained solution has a negative component but whose
            // optimum keeps a variable that the unconstrained one drops: the backtracking
            // step (alpha) is what finds those.
            let free = brute_force_free(&g, &h);
            if free.iter().any(|&v| v < 0.0) && want.iter().filter(|&&v| v > 0.0).count() > 1 {
                backtracked += 1;
            }
        }
        assert!(
            backtracked > 1000,
            "only {backtracked} constrained problems"
        );
    }

    /// The unconstrained minimiser `G⁻¹h` (by the active-set solver with every index passive).
    fn brute_force_free(g: &[Vec<f64>], h: &[f64]) -> Vec<f64> {
        solve_passive(g, h, &vec![true; h.len()]).unwrap()
    }
}
