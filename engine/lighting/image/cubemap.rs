//! Float RGB cubemaps on the CPU: Vulkan face selection, exact texel solid angles and
//! seamless bilinear sampling.
//!
//! Conventions (Vulkan spec, "Cube Map Face Selection and Transformations"):
//!
//! | face | index | major axis | `sc`  | `tc`  | `ma` |
//! |------|-------|------------|-------|-------|------|
//! | +X   | 0     | `+rx`      | `−rz` | `−ry` | `rx` |
//! | −X   | 1     | `−rx`      | `+rz` | `−ry` | `rx` |
//! | +Y   | 2     | `+ry`      | `+rx` | `+rz` | `ry` |
//! | −Y   | 3     | `−ry`      | `+rx` | `−rz` | `ry` |
//! | +Z   | 4     | `+rz`      | `+rx` | `−ry` | `rz` |
//! | −Z   | 5     | `−rz`      | `−rx` | `−ry` | `rz` |
//!
//! `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`; texel `(i, j)` of a `size × size` face covers
//! `s ∈ [i/size, (i+1)/size)`, `t ∈ [j/size, (j+1)/size)`, row `j = 0` is `t = 0`. Ties in the
//! major axis (`|rx| = |ry|` etc., which the spec leaves to the implementation) go to X before Y
//! before Z; sampling is continuous across edges so the choice does not change values.
//!
//! Seamless bilinear filtering follows Vulkan's cube edge rule: a footprint texel that falls
//! off the face is fetched from the adjacent face (the texel that the off-face texel centre,
//! reprojected onto the cube, lands in: this is exactly the spec's edge mapping). At a cube
//! corner the fourth texel does not exist; Vulkan allows any combination, and we use the
//! average of the three texels that meet at the corner, which makes sampling continuous there.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use glam::{DVec3, Vec3};

/// Face names in Vulkan order.
pub const FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// A square float RGB cubemap, faces in Vulkan order `+X, −X, +Y, −Y, +Z, −Z`,
/// each face `size × size` texels, row-major, row 0 = `t = 0` (the top row).
#[derive(Clone, Debug, PartialEq)]
pub struct Cubemap {
    /// Face size in texels.
    pub size: u32,
    /// The six faces' texels.
    pub faces: [Vec<Vec3>; 6],
}

/// One texel of a cubemap with its geometry (see [`Cubemap::texels`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texel {
    /// Face index, Vulkan order.
    pub face: usize,
    /// Column (`s` direction).
    pub i: u32,
    /// Row (`t` direction, row 0 = `t = 0`).
    pub j: u32,
    /// Unit direction through the texel centre.
    pub dir: DVec3,
    /// Exact solid angle of the texel, steradians.
    pub solid_angle: f64,
    /// Stored value.
    pub value: Vec3,
}

/// Selects the face for `dir` and returns `(face, sc/|ma|, tc/|ma|)`, the face coordinates in
/// `[−1, 1]`. `dir` need not be unit; the zero vector maps to +X at the face centre.
pub fn face_coords(dir: DVec3) -> (usize, f64, f64) {
    let (ax, ay, az) = (dir.x.abs(), dir.y.abs(), dir.z.abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if dir.x >= 0.0 {
            (0, -dir.z, -dir.y, ax)
        } else {
            (1, dir.z, -dir.y, ax)
        }
    } else if ay >= az {
        if dir.y >= 0.0 {
            (2, dir.x, dir.z, ay)
        } else {
            (3, dir.x, -dir.z, ay)
        }
    } else if dir.z >= 0.0 {
        (4, dir.x, -dir.y, az)
    } else {
        (5, -dir.x, -dir.y, az)
    };
    if ma == 0.0 {
        return (0, 0.0, 0.0);
    }
    (face, sc / ma, tc / ma)
}

/// The (non-normalized) direction of face coordinates `(sc, tc)` (in `[−1, 1]` on the face,
/// any value off it) on `face`: the inverse of [`face_coords`].
pub fn face_dir(face: usize, sc: f64, tc: f64) -> DVec3 {
    match face {
        0 => DVec3::new(1.0, -tc, -sc),
        1 => DVec3::new(-1.0, -tc, sc),
        2 => DVec3::new(sc, 1.0, tc),
        3 => DVec3::new(sc, -1.0, -tc),
        4 => DVec3::new(sc, -tc, 1.0),
        _ => DVec3::new(-sc, -tc, -1.0),
    }
}

/// Unit direction through the centre of texel `(i, j)` of a `size²` face.
pub fn texel_dir(size: u32, face: usize, i: u32, j: u32) -> DVec3 {
    let n = size as f64;
    let sc = 2.0 * (i as f64 + 0.5) / n - 1.0;
    let tc = 2.0 * (j as f64 + 0.5) / n - 1.0;
    face_dir(face, sc, tc).normalize()
}

/// Solid angle subtended by the rectangle `[x0, x1] × [y0, y1]` of the plane at unit distance
/// (face coordinates), steradians: corner sums of `atan2(xy, sqrt(x² + y² + 1))`.
pub fn rect_solid_angle(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let f = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)
}

/// Exact solid angle of texel `(i, j)` of a `size²` face (the same on every face), steradians.
pub fn texel_solid_angle(size: u32, i: u32, j: u32) -> f64 {
    let n = size as f64;
    let x0 = 2.0 * i as f64 / n - 1.0;
    let y0 = 2.0 * j as f64 / n - 1.0;
    rect_solid_angle(x0, y0, x0 + 2.0 / n, y0 + 2.0 / n)
}

impl Cubemap {
    /// A cubemap of `size²` faces filled with `value`.
    pub fn filled(size: u32, value: Vec3) -> Cubemap {
        let n = size as usize * size as usize;
        Cubemap {
            size,
            faces: std::array::from_fn(|_| vec![value; n]),
        }
    }

    /// A cubemap whose texel `(face, i, j)` is `f(texel centre direction)` (unit, f64).
    pub fn from_fn(size: u32, mut f: impl FnMut(DVec3) -> Vec3) -> Cubemap {
        let faces = std::array::from_fn(|face| {
            let mut v = Vec::with_capacity(size as usize * size as usize);
            for j in 0..size {
                for i in 0..size {
                    v.push(f(texel_dir(size, face, i, j)));
                }
            }
            v
        });
        Cubemap { size, faces }
    }

    /// The stored value of texel `(i, j)` on `face`.
    pub fn texel(&self, face: usize, i: u32, j: u32) -> Vec3 {
        self.faces[face][(j * self.size + i) as usize]
    }

    /// Every texel with its centre direction and exact solid angle, faces in order, row-major.
    pub fn texels(&self) -> impl Iterator<Item = Texel> + '_ {
        let n = self.size;
        (0..6).flat_map(move |face| {
            (0..n).flat_map(move |j| {
                (0..n).map(move |i| Texel {
                    face,
                    i,
                    j,
                    dir: texel_dir(n, face, i, j),
                    solid_angle: texel_solid_angle(n, i, j),
                    value: self.texel(face, i, j),
                })
            })
        })
    }

    /// Samples at direction `dir` (need not be unit) with seamless bilinear filtering
    /// (module docs: off-face taps come from the adjacent face, a missing corner tap is the
    /// average of the three texels at the corner).
    pub fn sample(&self, dir: Vec3) -> Vec3 {
        self.sample_f64(dir.as_dvec3()).as_vec3()
    }

    /// [`Cubemap::sample`] with f64 arithmetic.
    pub fn sample_f64(&self, dir: DVec3) -> DVec3 {
        if self.size == 0 {
            return DVec3::ZERO;
        }
        let n = self.size as i64;
        let (face, sc, tc) = face_coords(dir);
        let u = (sc + 1.0) * 0.5 * n as f64 - 0.5;
        let v = (tc + 1.0) * 0.5 * n as f64 - 0.5;
        let (i0, j0) = (u.floor(), v.floor());
        let (fu, fv) = (u - i0, v - j0);
        let (i0, j0) = (i0 as i64, j0 as i64);
        let mut acc = DVec3::ZERO;
        for (dj, wv) in [(0, 1.0 - fv), (1, fv)] {
            for (di, wu) in [(0, 1.0 - fu), (1, fu)] {
                let w = wu * wv;
                if w != 0.0 {
                    acc += w * self.tap(face, i0 + di, j0 + dj, i0, j0);
                }
            }
        }
        acc
    }

    /// The value of footprint tap `(i, j)` (indices may be one past the face on either side);
    /// `(i0, j0)` is the footprint's first tap, used to find the in-face corner texel.
    fn tap(&self, face: usize, i: i64, j: i64, i0: i64, j0: i64) -> DVec3 {
        let n = self.size as i64;
        let inside = |k: i64| (0..n).contains(&k);
        match (inside(i), inside(j)) {
            (true, true) => self.texel(face, i as u32, j as u32).as_dvec3(),
            (false, false) => {
                // Cube corner: average the three texels that meet there.
                let ii = if i == i0 { i0 + 1 } else { i0 };
                let jj = if j == j0 { j0 + 1 } else { j0 };
                (self.off_face(face, ii, jj)
                    + self.off_face(face, i, jj)
                    + self.off_face(face, ii, j))
                    / 3.0
            }
            _ => self.off_face(face, i, j),
        }
    }

    /// Texel `(i, j)` of `face`, where at most one index may be one past the face: the texel
    /// of the adjacent face that the reprojected texel centre falls in.
    fn off_face(&self, face: usize, i: i64, j: i64) -> DVec3 {
        let n = self.size as i64;
        if (0..n).contains(&i) && (0..n).contains(&j) {
            return self.texel(face, i as u32, j as u32).as_dvec3();
        }
        let nf = n as f64;
        let sc = 2.0 * (i as f64 + 0.5) / nf - 1.0;
        let tc = 2.0 * (j as f64 + 0.5) / nf - 1.0;
        let (f2, sc2, tc2) = face_coords(face_dir(face, sc, tc));
        let to_index = |c: f64| (((c + 1.0) * 0.5 * nf).floor() as i64).clamp(0, n - 1) as u32;
        self.texel(f2, to_index(sc2), to_index(tc2)).as_dvec3()
    }

    /// Whether every stored value is finite; the first offending `(face, i, j)` otherwise.
    pub fn first_non_finite(&self) -> Option<(usize, u32, u32)> {
        for (face, texels) in self.faces.iter().enumerate() {
            if let Some(k) = texels.iter().position(|v| !v.is_finite()) {
                let k = k as u32;
                return Some((face, k % self.size, k / self.size));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_coords_round_trip_through_face_dir() {
        for face in 0..6 {
            for &(sc, tc) in &[(0.3, -0.7), (-0.9, 0.1), (0.0, 0.0)] {
                let (f, s, t) = face_coords(face_dir(face, sc, tc));
                assert_eq!(f, face);
                assert!((s - sc).abs() < 1e-15 && (t - tc).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn off_face_taps_use_the_adjacent_face() {
        // A cube whose texels encode their own (face, i, j).
        let n = 4;
        let mut c = Cubemap::filled(n, Vec3::ZERO);
        for f in 0..6 {
            for k in 0..(n * n) as usize {
                c.faces[f][k] = Vec3::new(f as f32, (k % 4) as f32, (k / 4) as f32);
            }
        }
        // Past the +s edge of +X (sc > 1) is −Z; past the −t edge of +Z is +Y.
        assert_eq!(c.off_face(0, 4, 1).x, 5.0);
        assert_eq!(c.off_face(4, 2, -1).x, 2.0);
    }
}
