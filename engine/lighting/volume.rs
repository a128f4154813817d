//! Probe volumes: `l_A(x, n)` that varies in space (conventions.md, "Ambient from the scene").
//!
//! A [`ProbeGrid`] is a box `[min, max]` cut into `counts = (Nx, Ny, Nz)` cells with one probe
//! at each cell centre, `min + (i + ½)·(max − min)/N` per axis, listed x fastest, then y,
//! then z. A [`ProbeVolume`] holds one ambient model per probe (all of one kind);
//! [`ProbeVolume::eval`] interpolates the eight nearest probes trilinearly with the point
//! clamped to the box spanned by the outermost probe centres (Bevy's texel-centre rule: outside
//! the volume the nearest face of probes holds).
//!
//! Interpolating parameters equals interpolating `l_A` because every grid model is linear in
//! its parameters once written as [`linear_slots`]: constant `[c]`, SH4 / SH9 their
//! coefficients, six-direction its six colours, and hemispheric in its SH4 form
//! `a + n.x·b_x + n.y·b_y + n.z·b_z` with `a = (l_U + l_D)/2`, `b = d·(l_U − l_D)/2` per channel
//! (its `(l_U, l_D, d)` are not linear in `l_A` when the probes' directions differ). The GPU
//! volume stores exactly these slots. The clamp at 0 comes after the interpolation.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::Vec3;

use crate::lighting::{AmbientKind, AmbientModel};

/// A box of probes at cell centres (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeGrid {
    /// The box's low corner (world).
    pub min: Vec3,
    /// The box's high corner (world), `> min` on every axis.
    pub max: Vec3,
    /// Probes per axis, each ≥ 1.
    pub counts: [u32; 3],
}

impl ProbeGrid {
    /// Number of probes, `Nx·Ny·Nz`.
    pub fn len(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).product()
    }

    /// Whether the grid has no probe (never for a checked grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of probe `(i, j, k)` in the x-fastest order.
    pub fn index(&self, i: u32, j: u32, k: u32) -> usize {
        let [nx, ny, _] = self.counts.map(|c| c as usize);
        i as usize + nx * (j as usize + ny * k as usize)
    }

    /// `(i, j, k)` of the probe at `index`.
    pub fn cell(&self, index: usize) -> [u32; 3] {
        let [nx, ny, _] = self.counts.map(|c| c as usize);
        [
            (index % nx) as u32,
            ((index / nx) % ny) as u32,
            (index / (nx * ny)) as u32,
        ]
    }

    /// The centre of probe `(i, j, k)`: `min + (i + ½)·(max − min)/N` per axis.
    pub fn position(&self, [i, j, k]: [u32; 3]) -> Vec3 {
        let n = Vec3::new(
            self.counts[0] as f32,
            self.counts[1] as f32,
            self.counts[2] as f32,
        );
        let c = Vec3::new(i as f32, j as f32, k as f32) + 0.5;
        self.min + (self.max - self.min) * c / n
    }

    /// Every probe position, x fastest.
    pub fn positions(&self) -> Vec<Vec3> {
        (0..self.len())
            .map(|p| self.position(self.cell(p)))
            .collect()
    }

    /// The first probe's centre (the low corner of the interpolation box).
    pub fn first_centre(&self) -> Vec3 {
        self.position([0, 0, 0])
    }

    /// The last probe's centre (the high corner of the interpolation box).
    pub fn last_centre(&self) -> Vec3 {
        self.position(self.counts.map(|c| c - 1))
    }

    /// The eight probes that interpolate at `x` and their trilinear weights (summing to 1),
    /// `x` clamped to the box of the outermost probe centres. On an axis with one probe both
    /// corners are that probe.
    pub fn corners(&self, x: Vec3) -> [(usize, f32); 8] {
        let axis = |a: usize| {
            let n = self.counts[a];
            let cell = (self.max[a] - self.min[a]) / n as f32;
            let u = ((x[a] - self.min[a]) / cell - 0.5).clamp(0.0, (n - 1) as f32);
            let lo = (u.floor() as u32).min(n.saturating_sub(2));
            let hi = (lo + 1).min(n - 1);
            (lo, hi, u - lo as f32)
        };
        let (ax, ay, az) = (axis(0), axis(1), axis(2));
        let mut out = [(0, 0.0); 8];
        for (c, slot) in out.iter_mut().enumerate() {
            let pick = |(lo, hi, t): (u32, u32, f32), bit: bool| {
                if bit {
                    (hi, t)
                } else {
                    (lo, 1.0 - t)
                }
            };
            let (i, wx) = pick(ax, c & 1 != 0);
            let (j, wy) = pick(ay, c & 2 != 0);
            let (k, wz) = pick(az, c & 4 != 0);
            *slot = (self.index(i, j, k), wx * wy * wz);
        }
        out
    }
}

/// Whether a volume of more than one probe can hold model `kind` (the grid models: constant,
/// hemispheric, SH4, SH9, six-direction). A cubemap volume has exactly one probe.
pub fn grid_capable(kind: AmbientKind) -> bool {
    matches!(
        kind,
        AmbientKind::Constant
            | AmbientKind::Hemispheric
            | AmbientKind::Sh4
            | AmbientKind::Sh9
            | AmbientKind::SixDirection
    )
}

/// How many [`linear_slots`] a probe of model `kind` has (0 for none and cubemap).
pub fn slot_count(kind: AmbientKind) -> usize {
    match kind {
        AmbientKind::None | AmbientKind::Cubemap => 0,
        AmbientKind::Constant => 1,
        AmbientKind::Hemispheric | AmbientKind::Sh4 => 4,
        AmbientKind::Sh9 => 9,
        AmbientKind::SixDirection => 6,
    }
}

/// The model's parameters as colours in which `l_A` is linear (module docs): constant `[c]`,
/// hemispheric its SH4 form `[a, b_x, b_y, b_z]`, SH4 / SH9 their coefficients, six-direction
/// its colours; [`slot_count`] of them, the rest zero. None and cubemap have none.
pub fn linear_slots(model: &AmbientModel) -> [Vec3; 9] {
    let mut s = [Vec3::ZERO; 9];
    match model {
        AmbientModel::None | AmbientModel::Cubemap(_) => {}
        AmbientModel::Constant { color } => s[0] = *color,
        AmbientModel::Hemispheric {
            sky,
            ground,
            direction,
        } => {
            let half = (*sky - *ground) * 0.5;
            s[0] = (*sky + *ground) * 0.5;
            s[1] = half * direction.x;
            s[2] = half * direction.y;
            s[3] = half * direction.z;
        }
        AmbientModel::Sh4(c) => s[..4].copy_from_slice(c),
        AmbientModel::Sh9(c) => s.copy_from_slice(c),
        AmbientModel::SixDirection(c) => s[..6].copy_from_slice(c),
    }
    s
}

/// One model per probe of a grid, all of one kind (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeVolume {
    /// Where the probes are.
    pub grid: ProbeGrid,
    /// One model per probe, x fastest ([`ProbeGrid::index`]).
    pub probes: Vec<AmbientModel>,
}

impl ProbeVolume {
    /// The probes' model (that of the first probe; all are of one kind).
    pub fn kind(&self) -> AmbientKind {
        self.probes
            .first()
            .map_or(AmbientKind::None, AmbientModel::kind)
    }

    /// The interpolated model at `x`: for a grid model, the eight nearest probes' parameters
    /// blended trilinearly (a hemispheric volume whose probes' directions differ gives the SH4
    /// form, which is what interpolating `l_A` means); a one-probe volume gives its probe.
    pub fn at(&self, x: Vec3) -> AmbientModel {
        if self.probes.len() == 1 {
            return self.probes[0].clone();
        }
        let corners = self.grid.corners(x);
        if let AmbientModel::Hemispheric { direction, .. } = self.probes[0] {
            if corners.iter().all(|(p, _)| {
                matches!(self.probes[*p], AmbientModel::Hemispheric { direction: d, .. } if d == direction)
            }) {
                let (mut sky, mut ground) = (Vec3::ZERO, Vec3::ZERO);
                for (p, w) in corners {
                    if let AmbientModel::Hemispheric { sky: s, ground: g, .. } = self.probes[p] {
                        sky += s * w;
                        ground += g * w;
                    }
                }
                return AmbientModel::Hemispheric {
                    sky,
                    ground,
                    direction,
                };
            }
        }
        let mut s = [Vec3::ZERO; 9];
        for (p, w) in corners {
            for (dst, src) in s.iter_mut().zip(linear_slots(&self.probes[p])) {
                *dst += src * w;
            }
        }
        match self.kind() {
            AmbientKind::Constant => AmbientModel::Constant { color: s[0] },
            AmbientKind::Hemispheric | AmbientKind::Sh4 => {
                AmbientModel::Sh4([s[0], s[1], s[2], s[3]])
            }
            AmbientKind::Sh9 => AmbientModel::Sh9(s),
            AmbientKind::SixDirection => {
                AmbientModel::SixDirection([s[0], s[1], s[2], s[3], s[4], s[5]])
            }
            AmbientKind::None | AmbientKind::Cubemap => AmbientModel::None,
        }
    }

    /// `l_A(x, n)`, the trilinear blend of the eight nearest probes' `l_A(n)` (unclamped).
    pub fn eval_unclamped(&self, x: Vec3, n: Vec3) -> Vec3 {
        if self.probes.len() == 1 {
            return self.probes[0].eval_unclamped(n);
        }
        self.grid
            .corners(x)
            .iter()
            .map(|&(p, w)| self.probes[p].eval_unclamped(n) * w)
            .sum()
    }

    /// `l_A(x, n)` as the engine shades with it: [`ProbeVolume::eval_unclamped`] clamped at 0.
    pub fn eval(&self, x: Vec3, n: Vec3) -> Vec3 {
        self.eval_unclamped(x, n).max(Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> ProbeGrid {
        ProbeGrid {
            min: Vec3::new(-1.0, 0.0, -2.0),
            max: Vec3::new(1.0, 2.0, 2.0),
            counts: [4, 2, 3],
        }
    }

    #[test]
    fn probes_sit_at_cell_centres_x_fastest() {
        let g = grid();
        let p = g.positions();
        assert_eq!(p.len(), 24);
        assert_eq!(p[0], Vec3::new(-0.75, 0.5, -2.0 + 4.0 / 6.0));
        assert_eq!(p[1], Vec3::new(-0.25, 0.5, -2.0 + 4.0 / 6.0));
        assert_eq!(p[4], Vec3::new(-0.75, 1.5, -2.0 + 4.0 / 6.0));
        assert_eq!(p[8].z, 0.0);
        for (index, pos) in p.iter().enumerate() {
            let [i, j, k] = g.cell(index);
            assert_eq!(g.index(i, j, k), index);
            assert_eq!(g.position([i, j, k]), *pos);
        }
        let one = ProbeGrid {
            counts: [1, 1, 1],
            ..g
        };
        assert_eq!(one.positions(), vec![Vec3::new(0.0, 1.0, 0.0)]);
    }

    /// At a probe centre the weight is all that probe's; halfway between two neighbours half
    /// each; outside the box the nearest face holds; weights sum to 1.
    #[test]
    fn trilinear_weights() {
        let g = grid();
        let p = g.positions();
        let weight_of = |x: Vec3, probe: usize| -> f32 {
            g.corners(x)
                .iter()
                .filter(|(q, _)| *q == probe)
                .map(|(_, w)| w)
                .sum()
        };
        for (index, pos) in p.iter().enumerate() {
            assert!((weight_of(*pos, index) - 1.0).abs() < 1e-6, "probe {index}");
        }
        let mid = (p[5] + p[6]) * 0.5;
        assert!((weight_of(mid, 5) - 0.5).abs() < 1e-6);
        assert!((weight_of(mid, 6) - 0.5).abs() < 1e-6);
        let outside = p[0] - Vec3::splat(10.0);
        assert!((weight_of(outside, 0) - 1.0).abs() < 1e-6);
        for x in [mid, outside, Vec3::new(0.3, 1.1, -0.7)] {
            let sum: f32 = g.corners(x).iter().map(|(_, w)| w).sum();
            assert!((sum - 1.0).abs() < 1e-6);
        }
    }

    /// Interpolated parameters give interpolated `l_A`, for every grid model, hemispheric
    /// probes with different directions included.
    #[test]
    fn interpolated_parameters_are_interpolated_l_a() {
        let g = ProbeGrid {
            min: Vec3::ZERO,
            max: Vec3::ONE,
            counts: [2, 2, 2],
        };
        let models: [fn(usize) -> AmbientModel; 5] = [
            |p| AmbientModel::Constant {
                color: Vec3::splat(p as f32),
            },
            |p| AmbientModel::Hemispheric {
                sky: Vec3::splat(1.0 + p as f32),
                ground: Vec3::splat(0.5),
                direction: Vec3::new(p as f32 * 0.1, 1.0, 0.0).normalize(),
            },
            |p| AmbientModel::Sh4(std::array::from_fn(|k| Vec3::splat((p + k) as f32 * 0.1))),
            |p| AmbientModel::Sh9(std::array::from_fn(|k| Vec3::splat((p * k) as f32 * 0.01))),
            |p| {
                AmbientModel::SixDirection(std::array::from_fn(|k| Vec3::splat((p + 2 * k) as f32)))
            },
        ];
        for make in models {
            let v = ProbeVolume {
                grid: g,
                probes: (0..8).map(make).collect(),
            };
            let x = Vec3::new(0.4, 0.55, 0.61);
            for n in [Vec3::X, Vec3::new(0.3, -0.4, 0.866).normalize(), -Vec3::Y] {
                let blended = v.eval_unclamped(x, n);
                let at = v.at(x).eval_unclamped(n);
                assert!(
                    (blended - at).abs().max_element() < 1e-5,
                    "{:?}: {blended} vs {at}",
                    v.kind()
                );
            }
        }
    }
}
