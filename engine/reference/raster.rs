//! Triangle setup and rasterization with Vulkan's rules, exactly.
//!
//! - Viewport: `x_f = (x/w · ½ + ½) · W`, `y_f = (y/w · ½ + ½) · H` (row 0 at the top),
//!   `z_f = z/w` (depth range [0, 1]).
//! - Vertex framebuffer coordinates are snapped to the sub-pixel grid of `2^bits` steps per
//!   pixel, rounding to nearest (ties to even, as `lrint` does in Mesa's llvmpipe). Internally
//!   one fixed-point unit is `1 / 2^(bits+1)` px so that pixel centres `(i + ½, j + ½)` are
//!   integers too; edge functions are then evaluated exactly in `i64` (the guard band of
//!   [`super::clip`] bounds every coordinate by 2^29 units, so no product overflows).
//! - A sample is covered when it is strictly inside all three edges, or on an edge that is a
//!   *top* edge (horizontal, the triangle below it in the y-down framebuffer) or a *left* edge
//!   (the triangle to its right): the top-left rule.
//! - Facing: Vulkan's signed area `a = −½ Σ (x_i y_{i+1} − x_{i+1} y_i)` in framebuffer
//!   coordinates; `a > 0` is counter-clockwise, the front face (`VK_FRONT_FACE_COUNTER_CLOCKWISE`).
//!   One-sided objects drop back faces (`VK_CULL_MODE_BACK_BIT`); two-sided ones keep both
//!   and record the facing for the shading pass.
//! - Depth is interpolated linearly in screen space from the screen barycentrics; attributes
//!   perspective-correctly (`λ_k / w_k`, renormalized).
//! - Depth test LESS against a buffer cleared to 1.0; the buffer stores `f32` like a
//!   `D32_SFLOAT` attachment, so ties are decided at that precision and the first fragment
//!   drawn keeps the pixel.
#![forbid(unsafe_code)]

use glam::{DVec3, DVec4};

use super::clip::{ClipVertex, Clipper};
use super::vertex::VertexOut;

/// `object` of a pixel that no triangle covers.
pub(crate) const NO_OBJECT: u32 = super::BACKGROUND;

/// The winning fragment of one pixel: what the shading pass needs to rebuild the attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fragment {
    /// Depth `z_f` as stored in the depth buffer.
    pub depth: f32,
    /// Index of the object in the scene, or [`NO_OBJECT`].
    pub object: u32,
    /// Index of the triangle in the object's index buffer (`indices[3t..3t+3]`).
    pub triangle: u32,
    /// Perspective-correct barycentrics of the sample with respect to the original
    /// (unclipped) triangle's vertices 1 and 2; vertex 0 gets `1 − b1 − b2`.
    pub bary: [f64; 2],
    /// Whether the triangle faces the viewer (`gl_FrontFacing`).
    pub front: bool,
}

impl Fragment {
    /// The cleared state: depth 1.0, no object.
    pub(crate) const CLEAR: Fragment = Fragment {
        depth: 1.0,
        object: NO_OBJECT,
        triangle: 0,
        bary: [0.0; 2],
        front: true,
    };
}

/// The framebuffer geometry and the sub-pixel grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Viewport {
    pub width: u32,
    pub height: u32,
    pub subpixel_bits: u32,
}

impl Viewport {
    /// Half a pixel in fixed-point units (`2^bits`); one pixel is `2 · half()`.
    fn half(&self) -> i64 {
        1i64 << self.subpixel_bits
    }

    /// A framebuffer coordinate in pixels snapped to the sub-pixel grid, in fixed-point units.
    fn snap(&self, v: f64) -> i64 {
        (v * self.half() as f64).round_ties_even() as i64 * 2
    }

    /// Fixed-point position of the centre of pixel index `i` along one axis.
    fn centre(&self, i: u32) -> i64 {
        (2 * i as i64 + 1) * self.half()
    }

    /// Pixel indices whose centres lie in `[lo, hi]` (fixed-point), clamped to `0..size`.
    fn centre_range(&self, lo: i64, hi: i64, size: u32) -> Option<(u32, u32)> {
        let step = 2 * self.half();
        let first = -((self.half() - lo).div_euclid(step));
        let last = (hi - self.half()).div_euclid(step);
        let first = first.max(0);
        let last = last.min(size as i64 - 1);
        (first <= last).then_some((first as u32, last as u32))
    }
}

/// A triangle ready to rasterize, counter-clockwise in the y-down framebuffer (positive area).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ScreenTriangle {
    pub object: u32,
    pub triangle: u32,
    /// Snapped framebuffer coordinates, fixed-point.
    x: [i64; 3],
    y: [i64; 3],
    /// `z_f` per vertex.
    z: [f64; 3],
    /// `1 / w_clip` per vertex.
    inv_w: [f64; 3],
    /// Barycentrics of each vertex with respect to the original triangle.
    bary: [DVec3; 3],
    /// Twice the signed area in fixed-point units² (> 0).
    area: i64,
    /// Vulkan front face (counter-clockwise in the framebuffer).
    front: bool,
    /// Inclusive ranges of the pixel columns and rows whose centres the bounding box holds.
    columns: (u32, u32),
    rows: (u32, u32),
}

/// Edge function of the directed edge `a → b` at `p`: positive on the interior side of a
/// positive-area triangle.
fn edge(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// Whether the directed edge `a → b` of a positive-area triangle is a top or a left edge.
fn is_top_left(ax: i64, ay: i64, bx: i64, by: i64) -> bool {
    let (dx, dy) = (bx - ax, by - ay);
    dy < 0 || (dy == 0 && dx > 0)
}

/// Sets up one triangle from three clip-space vertices; `None` when it has zero area in the
/// snapped coordinates, is a culled back face, or covers no pixel centre of the viewport.
fn setup(
    vp: &Viewport,
    v: [ClipVertex; 3],
    object: u32,
    triangle: u32,
    cull_back: bool,
) -> Option<ScreenTriangle> {
    let (w, h) = (vp.width as f64, vp.height as f64);
    let mut t = ScreenTriangle {
        object,
        triangle,
        x: [0; 3],
        y: [0; 3],
        z: [0.0; 3],
        inv_w: [0.0; 3],
        bary: [DVec3::ZERO; 3],
        area: 0,
        front: true,
        columns: (0, 0),
        rows: (0, 0),
    };
    for (k, cv) in v.iter().enumerate() {
        if cv.pos.w <= 0.0 {
            return None;
        }
        let inv_w = 1.0 / cv.pos.w;
        let ndc = cv.pos.truncate() * inv_w;
        t.x[k] = vp.snap((ndc.x * 0.5 + 0.5) * w);
        t.y[k] = vp.snap((ndc.y * 0.5 + 0.5) * h);
        t.z[k] = ndc.z;
        t.inv_w[k] = inv_w;
        t.bary[k] = cv.bary;
    }
    t.area = edge(t.x[0], t.y[0], t.x[1], t.y[1], t.x[2], t.y[2]);
    if t.area == 0 {
        return None;
    }
    // `edge` is the y-down shoelace sum, −2a in Vulkan's terms: negative is counter-clockwise.
    t.front = t.area < 0;
    if cull_back && !t.front {
        return None;
    }
    if t.area < 0 {
        t.x.swap(1, 2);
        t.y.swap(1, 2);
        t.z.swap(1, 2);
        t.inv_w.swap(1, 2);
        t.bary.swap(1, 2);
        t.area = -t.area;
    }
    let lo_hi = |a: [i64; 3]| (a[0].min(a[1]).min(a[2]), a[0].max(a[1]).max(a[2]));
    let (x_lo, x_hi) = lo_hi(t.x);
    let (y_lo, y_hi) = lo_hi(t.y);
    t.columns = vp.centre_range(x_lo, x_hi, vp.width)?;
    t.rows = vp.centre_range(y_lo, y_hi, vp.height)?;
    Some(t)
}

/// Clips and sets up every triangle of one object, in index order (a clipped triangle becomes
/// a fan of triangles, kept in polygon order); back faces are dropped when `cull_back`.
///
/// `indices` must be in range for `vertices` (checked by the caller).
pub(crate) fn setup_object(
    vp: &Viewport,
    guard: f64,
    object: u32,
    indices: &[u32],
    vertices: &[VertexOut],
    cull_back: bool,
) -> Vec<ScreenTriangle> {
    let mut clipper = Clipper::default();
    let mut out = Vec::with_capacity(indices.len() / 3);
    for (triangle, tri) in indices.chunks_exact(3).enumerate() {
        let clip: [DVec4; 3] = [0, 1, 2].map(|k| vertices[tri[k] as usize].clip);
        let polygon = clipper.clip(clip, guard);
        for i in 1..polygon.len().saturating_sub(1) {
            let fan = [polygon[0], polygon[i], polygon[i + 1]];
            out.extend(setup(vp, fan, object, triangle as u32, cull_back));
        }
    }
    out
}

/// A horizontal band of the framebuffer's fragments: rows `first_row..first_row + n`.
pub(crate) struct Band<'a> {
    pub first_row: u32,
    pub fragments: &'a mut [Fragment],
}

/// One edge's incremental evaluator.
#[derive(Clone, Copy)]
struct EdgeStep {
    /// Value at the first column of the current row.
    row_start: i64,
    /// Change per pixel to the right and per row down.
    dx: i64,
    dy: i64,
    /// `0` for a top-left edge, `−1` otherwise: a sample is covered where `e + bias ≥ 0`.
    bias: i64,
}

/// The three edge evaluators of `t` (edge `k` is opposite vertex `k`), at the centre of
/// pixel `(column, row)`.
fn edge_steps(vp: &Viewport, t: &ScreenTriangle, column: u32, row: u32) -> [EdgeStep; 3] {
    let step = 2 * vp.half();
    let (px, py) = (vp.centre(column), vp.centre(row));
    [0, 1, 2].map(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let (ax, ay, bx, by) = (t.x[a], t.y[a], t.x[b], t.y[b]);
        EdgeStep {
            row_start: edge(ax, ay, bx, by, px, py),
            dx: -(by - ay) * step,
            dy: (bx - ax) * step,
            bias: if is_top_left(ax, ay, bx, by) { 0 } else { -1 },
        }
    })
}

/// Depth-tests the sample with edge values `e` against `frag` and, when it passes, stores it.
fn write_fragment(t: &ScreenTriangle, e: [i64; 3], frag: &mut Fragment) {
    let area = t.area as f64;
    let lambda = e.map(|v| v as f64 / area);
    let z = lambda[0] * t.z[0] + lambda[1] * t.z[1] + lambda[2] * t.z[2];
    let depth = z as f32;
    // LESS; a NaN depth never passes.
    if depth.is_nan() || depth >= frag.depth {
        return;
    }
    let q = [0, 1, 2].map(|k| lambda[k] * t.inv_w[k]);
    let sum = q[0] + q[1] + q[2];
    let b = (t.bary[0] * q[0] + t.bary[1] * q[1] + t.bary[2] * q[2]) / sum;
    *frag = Fragment {
        depth,
        object: t.object,
        triangle: t.triangle,
        bary: [b.y, b.z],
        front: t.front,
    };
}

/// Rasterizes `t` into the rows of `band` (the other rows are left alone).
pub(crate) fn rasterize(vp: &Viewport, t: &ScreenTriangle, band: &mut Band<'_>) {
    let width = vp.width as usize;
    let band_rows = (band.fragments.len() / width) as u32;
    let first = t.rows.0.max(band.first_row);
    let last = t.rows.1.min(band.first_row + band_rows - 1);
    if band_rows == 0 || first > last {
        return;
    }
    let (x0, x1) = t.columns;
    let mut edges = edge_steps(vp, t, x0, first);
    for row in first..=last {
        let start = (row - band.first_row) as usize * width;
        let line = &mut band.fragments[start + x0 as usize..=start + x1 as usize];
        let mut e = edges.map(|s| s.row_start);
        for frag in line {
            if e[0] + edges[0].bias >= 0 && e[1] + edges[1].bias >= 0 && e[2] + edges[2].bias >= 0 {
                write_fragment(t, e, frag);
            }
            for (v, s) in e.iter_mut().zip(&edges) {
                *v += s.dx;
            }
        }
        for s in &mut edges {
            s.row_start += s.dy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vp(bits: u32) -> Viewport {
        Viewport {
            width: 8,
            height: 8,
            subpixel_bits: bits,
        }
    }

    #[test]
    fn centre_range_selects_centres_inside_the_box() {
        let v = vp(8);
        // Pixel 2's centre is 2.5 px = 2.5 · 512 units.
        assert_eq!(v.centre_range(v.snap(2.5), v.snap(3.4), 8), Some((2, 2)));
        assert_eq!(v.centre_range(v.snap(2.6), v.snap(3.4), 8), None);
        assert_eq!(v.centre_range(v.snap(-5.0), v.snap(50.0), 8), Some((0, 7)));
    }

    #[test]
    fn snapping_rounds_to_the_subpixel_grid() {
        let v = vp(2);
        // A quarter pixel is 2 units (1 unit = 1/8 px); 0.3 px rounds to 0.25 px.
        assert_eq!(v.snap(0.3), 2);
        assert_eq!(v.snap(0.125), 0); // tie → even
        assert_eq!(v.snap(0.375), 4); // tie → even
    }

    #[test]
    fn top_and_left_edges_of_a_ccw_triangle() {
        // y-down: (0,0) → (10,0) → (0,10) has positive area.
        assert!(edge(0, 0, 10, 0, 0, 10) > 0);
        assert!(is_top_left(0, 0, 10, 0)); // top
        assert!(!is_top_left(10, 0, 0, 10)); // right
        assert!(is_top_left(0, 10, 0, 0)); // left
    }
}
