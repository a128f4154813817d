//! The irradiance-cubemap filter pass: a compute shader convolving an environment with the
//! clamped cosine (`shaders/irradiance_filter.comp`), the GPU twin of
//! [`crate::lighting::irradiance::irradiance_cubemap`].
//!
//! The default ([`FilterMode::Walk`]) walks the environment's pyramid per output texel
//! (`shaders/irradiance_walk.comp`): the tree of the pyramid cut the CPU uses
//! ([`crate::lighting::pyramid::WalkTree`], same start level, threshold and error bound,
//! ≤ [`crate::lighting::pyramid::CUT_TOLERANCE`] of the mean radiance), flattened in pre-order;
//! a texel visits the cells along its horizon, not every sample. The tree is read from an
//! RGBA32F storage image, four texels per node ([`GpuWalkNode`]): on llvmpipe a storage-buffer
//! load inside a loop fetches every component of every lane on its own, an image load a whole
//! texel, and the walk ran 1.6–4× faster from the image (README). Each dispatch walks at most
//! [`WALK_STEPS`] nodes per texel and the host dispatches again while a texel is pending; trees
//! larger than [`WALK_NODES_PER_IMAGE`] are split into whole subtrees, one image each.
//!
//! The brute force (`shaders/irradiance_filter.comp`, the walk's test oracle) sums nodes (per
//! channel the first moment `Σ L ΔΩ ω` and a sign) at every texel: either every sample
//! ([`FilterMode::Exact`]) or every node of the cut ([`FilterMode::Pyramid`]). The sum is
//! split into dispatches of at most [`CHUNK`] nodes that accumulate in the output image, and
//! the nodes into images of at most [`NODES_PER_IMAGE`], so any environment size is summed
//! completely on any driver. Both read their nodes from RGBA32F storage images,
//! [`NODES_PER_ROW`] nodes a row.
#![forbid(unsafe_code)]

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::pass_timer::PassTimer;
use super::readback::Readback;
use super::shaders;
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::pyramid::{Node, Pyramid, WalkTree};
use crate::lighting::{Environment, Sample};
use crate::vk::sync::{BufferState, ImageState};
use crate::vk::{
    Buffer, BufferDesc, DescriptorSet, DescriptorWrite, ExternalImage, ExternalState, Gpu, Image,
    ImageDesc, MemoryLocation, Program, Recorder, RowPitch, VkError,
};

/// Push constants of the filter (mirrors `FilterPush` in irradiance_filter.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FilterPush {
    /// Cube face size in texels.
    pub resolution: u32,
    /// First node of this dispatch's chunk (within the bound node image).
    pub first: u32,
    /// Nodes in this chunk, at most [`CHUNK`].
    pub count: u32,
    /// Bit 0: add to the running sum in the image; bit 1: last chunk, scale by 1/π.
    pub flags: u32,
}

/// One environment node of the brute force: the three RGBA32F texels `irradiance_filter.comp`
/// loads (node `i` at texels `3·(i mod NODES_PER_ROW) + 0..3` of row `i / NODES_PER_ROW`), per
/// channel the first moment `Σ L ΔΩ ω` in xyz and the sign of the radiance in w.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct EnvNode {
    /// Red: first moment in xyz, sign in w.
    pub r: [f32; 4],
    /// Green, likewise.
    pub g: [f32; 4],
    /// Blue, likewise.
    pub b: [f32; 4],
}

impl EnvNode {
    /// A single sample: the exact term `L·max(0, n·ω)·ΔΩ`.
    pub fn sample(s: &Sample) -> EnvNode {
        let ch = |l: f64| {
            let m = s.dir * (l * s.solid_angle);
            let sign = if l < 0.0 { -1.0 } else { 1.0 };
            [m.x as f32, m.y as f32, m.z as f32, sign]
        };
        EnvNode {
            r: ch(s.radiance.x),
            g: ch(s.radiance.y),
            b: ch(s.radiance.z),
        }
    }

    /// A node of a pyramid cut (its radiance has one sign per channel).
    pub fn of(node: &Node) -> EnvNode {
        let signs = node.moments.signs();
        let ch = |c: usize| {
            let m = node.moments.first[c];
            [m.x as f32, m.y as f32, m.z as f32, signs[c] as f32]
        };
        EnvNode {
            r: ch(0),
            g: ch(1),
            b: ch(2),
        }
    }
}

/// Nodes summed by one dispatch. llvmpipe ends a shader loop after 65535 iterations without
/// an error (gallivm's `LP_MAX_TGSI_LOOP_ITERATIONS`; measured in README, "Real-size
/// environments"); other drivers have watchdogs instead. Chunks of 16 k keep every dispatch far
/// below both, whatever the driver counts.
pub const CHUNK: u32 = 16384;

/// Nodes per node image of the brute force: 2²¹ nodes are 2048 rows of 3072 texels (96 MiB),
/// within every device's image size.
pub const NODES_PER_IMAGE: usize = 1 << 21;

/// Push constants of the walk (mirrors `WalkPush` in irradiance_walk.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct WalkPush {
    /// Cube face size in texels.
    pub resolution: u32,
    /// Nodes in the bound tree image.
    pub count: u32,
    /// Most nodes one texel walks in this dispatch.
    pub steps: u32,
    /// [`WALK_FIRST`] | [`WALK_ADD`].
    pub flags: u32,
}

/// [`WalkPush::flags`]: the tree's first dispatch (every texel starts at node 0).
pub const WALK_FIRST: u32 = 1;
/// [`WalkPush::flags`]: add to the sum in the image (an earlier dispatch's).
pub const WALK_ADD: u32 = 2;

/// One node of the flattened walk tree ([`crate::lighting::pyramid::WalkNode`] in f32): the
/// four RGBA32F texels `irradiance_walk.comp` loads, node `i` of a tree image at texels
/// `4·(i mod NODES_PER_ROW) + 0..4` of row `i / NODES_PER_ROW` ([`tree_texel`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuWalkNode {
    /// Cone axis in xyz, the sine of its half-angle (rounded up by [`CONE_MARGIN`]) in w.
    pub cone: [f32; 4],
    /// Red: first moment `Σ L ΔΩ ω / π` in xyz; in w `±skip`: its magnitude is the index
    /// (within its image) of the first node after this node's subtree, its sign the sign of
    /// the node's red radiance (`+` where it has both signs: only a leaf's sign is read).
    pub r: [f32; 4],
    /// Green, likewise (the same `skip`, green's sign).
    pub g: [f32; 4],
    /// Blue, likewise.
    pub b: [f32; 4],
}

/// Texel `(x, y)` of a tree image holding texel `k` (0..4) of node `i` (mirrors the shader).
pub fn tree_texel(i: u32, k: u32) -> (u32, u32) {
    (4 * (i % NODES_PER_ROW) + k, i / NODES_PER_ROW)
}

const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(size_of::<WalkPush>() == 16);
    assert!(offset_of!(WalkPush, count) == 4);
    assert!(offset_of!(WalkPush, steps) == 8);
    assert!(offset_of!(WalkPush, flags) == 12);
    // Four texels in a row, in the order the shader loads them.
    assert!(size_of::<GpuWalkNode>() == 64);
    assert!(offset_of!(GpuWalkNode, r) == 16);
    assert!(offset_of!(GpuWalkNode, g) == 32);
    assert!(offset_of!(GpuWalkNode, b) == 48);
    // A row of nodes is one row of the image, and every skip is exact in f32.
    // (4096: the `maxImageDimension2D` every Vulkan device has.)
    assert!(NODES_PER_ROW * 4 <= 4096);
    assert!(NODES_PER_IMAGE / NODES_PER_ROW as usize <= 4096);
    assert!(WALK_NODES_PER_IMAGE <= 1 << 24);
    assert!(WALK_NODES_PER_IMAGE / NODES_PER_ROW as usize <= 4096);
    assert!(size_of::<FilterPush>() == 16);
    assert!(size_of::<EnvNode>() == 48);
};

/// Added to every cone's sine for the GPU: the f32 axis and dot product err by ~1e-7, so a
/// cell the horizon barely cuts is still taken as cut (the value is the same either way: a
/// cut leaf on one side of the horizon adds what a whole one adds).
pub const CONE_MARGIN: f64 = 1e-6;

/// Nodes one texel walks per dispatch: far below llvmpipe's 65535 loop iterations.
pub const WALK_STEPS: u32 = 16384;

/// Walk-tree nodes per tree image: 2²⁰ nodes are 1024 rows of 4096 texels (64 MiB), within
/// every device's image size, and every `skip` up to 2²⁰ is exact in f32.
pub const WALK_NODES_PER_IMAGE: usize = 1 << 20;

impl GpuWalkNode {
    /// Node `node` of a walk tree, its subtree ending at `skip` (within its image).
    pub fn of(node: &crate::lighting::pyramid::WalkNode, skip: u32) -> GpuWalkNode {
        let signs = node.moments.signs();
        let ch = |c: usize| {
            let m = node.moments.first[c] / std::f64::consts::PI;
            let w = if signs[c] < 0.0 {
                -(skip as f32)
            } else {
                skip as f32
            };
            [m.x as f32, m.y as f32, m.z as f32, w]
        };
        GpuWalkNode {
            cone: [
                node.axis.x as f32,
                node.axis.y as f32,
                node.axis.z as f32,
                (node.sin_r + CONE_MARGIN).min(1.0) as f32,
            ],
            r: ch(0),
            g: ch(1),
            b: ch(2),
        }
    }

    /// Index (within its image) of the first node after this node's subtree.
    pub fn skip(&self) -> usize {
        self.r[3].abs() as usize
    }

    /// Per channel the sign of the radiance, `±1` (`+1` where it has both signs).
    pub fn signs(&self) -> [f32; 3] {
        [self.r[3], self.g[3], self.b[3]].map(|w| if w < 0.0 { -1.0 } else { 1.0 })
    }
}

/// The walk tree for the GPU, in parts of at most `max` nodes (one tree image each): each
/// part holds whole subtrees, its links relative to its start. A subtree larger than `max` is
/// left out and its children's subtrees placed instead (walking the children sums what
/// walking it sums), down to single leaves.
pub fn walk_parts(tree: &WalkTree, max: usize) -> Vec<Vec<GpuWalkNode>> {
    fn place(tree: &WalkTree, root: usize, max: usize, out: &mut Vec<Vec<GpuWalkNode>>) {
        let end = tree.nodes[root].skip as usize;
        if end - root > max {
            let mut child = root + 1;
            while child < end {
                place(tree, child, max, out);
                child = tree.nodes[child].skip as usize;
            }
            return;
        }
        if out.last().is_none_or(|b| b.len() + (end - root) > max) {
            out.push(Vec::new());
        }
        let part = out.last_mut().expect("pushed above");
        let base = part.len();
        for (k, node) in tree.nodes[root..end].iter().enumerate() {
            let skip = node.skip as usize - (root + k) + base + k;
            part.push(GpuWalkNode::of(node, skip as u32));
        }
    }
    let max = max.max(1);
    let mut out = Vec::new();
    let mut root = 0;
    while root < tree.nodes.len() {
        place(tree, root, max, &mut out);
        root = tree.nodes[root].skip as usize;
    }
    out
}

/// Up to this many `samples × output texels`, [`FilterMode::Auto`] takes the brute force (as
/// the CPU filter does for small environments): exact, and on lavapipe about as fast as the
/// walk at this size (~0.1 s).
pub const EXACT_WORK_LIMIT: u64 = 1 << 22;

/// How many texels one invocation of the walk walks together (`irradiance_walk.comp`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WalkBlock {
    /// One texel per invocation.
    Texel,
    /// A 4 × 2 block per invocation (the `wide` variant): each node is loaded once for eight
    /// texels.
    Wide,
    /// A 4 × 4 block per invocation (the `wider` variant): each node loaded once for
    /// sixteen texels.
    Wider,
}

/// Face sizes from which the walk takes [`WalkBlock::Wide`]: below, a block spans so wide an
/// angle that its texels' walks share few nodes (measured: `ambit ambient filter`, README).
pub const WIDE_FROM: u32 = 32;

/// Face sizes from which the walk takes [`WalkBlock::Wider`]. Measured with `ambit ambient
/// filter` on the 32,768-sample Grace probe, release, quiet 2-core machine, alternating:
/// at 128² 795 and 834 ms against 1097 and 911 ms for 4 × 2 blocks; at 64² 250 and 277 ms
/// against 335 and 220 ms (not told apart), so 64² keeps the 4 × 2 block.
pub const WIDER_FROM: u32 = 128;

/// How [`IrradianceFilter::run_walk`] runs: what the renderer uses
/// ([`WalkOptions::for_resolution`]), or smaller pieces for tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WalkOptions {
    /// Most nodes one invocation walks per dispatch ([`WALK_STEPS`]).
    pub steps: u32,
    /// Texels per invocation.
    pub block: WalkBlock,
    /// Most nodes per tree image ([`WALK_NODES_PER_IMAGE`]).
    pub nodes_per_image: usize,
}

impl WalkOptions {
    /// The renderer's options for a `resolution`² cube.
    pub fn for_resolution(resolution: u32) -> WalkOptions {
        WalkOptions {
            steps: WALK_STEPS,
            block: WalkBlock::for_resolution(resolution),
            nodes_per_image: WALK_NODES_PER_IMAGE,
        }
    }
}

impl WalkBlock {
    /// The block the walk uses for a `resolution`² cube.
    pub fn for_resolution(resolution: u32) -> WalkBlock {
        if resolution >= WIDER_FROM {
            WalkBlock::Wider
        } else if resolution >= WIDE_FROM {
            WalkBlock::Wide
        } else {
            WalkBlock::Texel
        }
    }

    /// Texels per invocation along x and y.
    pub fn size(self) -> (u32, u32) {
        match self {
            WalkBlock::Texel => (1, 1),
            WalkBlock::Wide => (4, 2),
            WalkBlock::Wider => (4, 4),
        }
    }
}

/// How the filter sums the environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterMode {
    /// The brute force: every sample at every texel, exactly (the test oracle).
    Exact,
    /// Every node of the pyramid cut of [`crate::lighting::pyramid::Pyramid::cut`] at every
    /// texel (error bound in its docs).
    Pyramid,
    /// The walk through the pyramid: the cut's value and bound, visiting only the cells along
    /// each texel's horizon (module docs).
    Walk,
    /// The default: [`FilterMode::Exact`] up to [`EXACT_WORK_LIMIT`] `samples × texels`, else
    /// [`FilterMode::Walk`].
    Auto,
}

/// The compiled filter, reusable for any environment and resolution.
pub struct IrradianceFilter {
    program: Program,
    /// The walk's variants by [`WalkVariant::index`], each built on its first use.
    walks: [std::sync::OnceLock<Program>; 6],
}

/// Which compiled walk runs: the block, and whether every leaf's radiance is non-negative
/// ([`all_positive`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WalkVariant {
    /// Texels per invocation.
    pub block: WalkBlock,
    /// The `positive` variants: a leaf adds `max(0, n·M)`, without the sign products (an
    /// environment of any sign takes the others, whose leaf adds `s·max(0, s·n·M)`).
    pub positive: bool,
}

impl WalkVariant {
    /// The variant's name in `irradiance_walk.comp`.
    pub fn name(self) -> &'static str {
        match (self.block, self.positive) {
            (WalkBlock::Texel, false) => "default",
            (WalkBlock::Wide, false) => "wide",
            (WalkBlock::Wider, false) => "wider",
            (WalkBlock::Texel, true) => "positive",
            (WalkBlock::Wide, true) => "wide_positive",
            (WalkBlock::Wider, true) => "wider_positive",
        }
    }

    fn index(self) -> usize {
        let block = match self.block {
            WalkBlock::Texel => 0,
            WalkBlock::Wide => 1,
            WalkBlock::Wider => 2,
        };
        block + 3 * usize::from(self.positive)
    }
}

/// Whether no leaf of the tree's parts has negative radiance in any channel (an inner node
/// of both signs is stored as `+` and never read for its sign).
pub fn all_positive(parts: &[Vec<GpuWalkNode>]) -> bool {
    parts.iter().flatten().all(|n| n.signs() == [1.0; 3])
}

/// Where the walk writes: a cube of ambit's, or a caller's with its states.
enum WalkTarget<'t> {
    Own(&'t Image),
    External {
        image: &'t ExternalImage,
        from: ExternalState,
        to: ExternalState,
    },
}

impl IrradianceFilter {
    /// Builds the compute pipeline.
    pub fn new(gpu: &Gpu) -> Result<IrradianceFilter, VkError> {
        Self::with_variant(gpu, "default")
    }

    /// Builds a variant of the shader (`"flat"`: the sum as one plain loop, for measuring
    /// the driver's loop limit).
    pub fn with_variant(gpu: &Gpu, variant: &str) -> Result<IrradianceFilter, VkError> {
        Ok(IrradianceFilter {
            program: Program::compute(
                gpu,
                "irradiance filter",
                shaders::module("irradiance_filter.comp", variant),
            )?,
            walks: Default::default(),
        })
    }

    /// The walk's program for `variant`, built on first use.
    fn walk_program(&self, gpu: &Gpu, variant: WalkVariant) -> Result<&Program, VkError> {
        let cell = &self.walks[variant.index()];
        if let Some(program) = cell.get() {
            return Ok(program);
        }
        let name = variant.name();
        let program = Program::compute(
            gpu,
            &format!("irradiance walk ({name})"),
            shaders::module("irradiance_walk.comp", name),
        )?;
        // A program another thread set meanwhile wins; this one is dropped (destroyed).
        Ok(cell.get_or_init(|| program))
    }

    /// Filters `env` into a `resolution`² irradiance cube (`E/π`), left in `ShaderRead`:
    /// [`FilterMode::Auto`].
    pub fn run(&self, gpu: &Gpu, env: &Environment, resolution: u32) -> Result<Image, VkError> {
        self.run_mode(gpu, env, resolution, FilterMode::Auto)
    }

    /// [`IrradianceFilter::run`] with an explicit [`FilterMode`].
    pub fn run_mode(
        &self,
        gpu: &Gpu,
        env: &Environment,
        resolution: u32,
        mode: FilterMode,
    ) -> Result<Image, VkError> {
        let mode = Self::resolve(env, resolution, mode);
        if mode == FilterMode::Walk {
            let tree = Self::tree(env, resolution)?;
            let _t = crate::timings::phase("filter on GPU");
            return self.run_walk(
                gpu,
                &tree,
                resolution,
                WalkOptions::for_resolution(resolution),
            );
        }
        let nodes = Self::nodes(env, resolution, mode)?;
        let _t = crate::timings::phase("filter on GPU");
        self.run_nodes(gpu, &nodes, resolution, CHUNK)
    }

    /// What [`FilterMode::Auto`] means for `env` and a `resolution`² cube.
    fn resolve(env: &Environment, resolution: u32, mode: FilterMode) -> FilterMode {
        let texels = 6 * resolution as u64 * resolution as u64;
        match mode {
            FilterMode::Auto if env.len() as u64 * texels <= EXACT_WORK_LIMIT => FilterMode::Exact,
            FilterMode::Auto => FilterMode::Walk,
            other => other,
        }
    }

    /// The walk tree of `env` for a `resolution`² cube ([`Pyramid::walk_tree`]).
    fn tree(env: &Environment, resolution: u32) -> Result<WalkTree, VkError> {
        if env.is_empty() {
            return Err(VkError::Zero {
                what: "environment sample count",
            });
        }
        let tree = Pyramid::new(env).walk_tree(resolution);
        log::info!(
            "irradiance walk: {} samples -> {} tree nodes, {} of the cut (from face size {})",
            env.len(),
            tree.nodes.len(),
            tree.leaves,
            tree.level
        );
        Ok(tree)
    }

    /// Walks `tree` into a new `resolution`² cube (`options`: the renderer's are
    /// [`WalkOptions::for_resolution`]; a small `steps` or `nodes_per_image` exercises the
    /// resumed dispatches and the split tree). Left in `ShaderRead`.
    pub fn run_walk(
        &self,
        gpu: &Gpu,
        tree: &WalkTree,
        resolution: u32,
        options: WalkOptions,
    ) -> Result<Image, VkError> {
        let cube = output_cube(gpu, resolution)?;
        self.walk_into(gpu, tree, resolution, options, WalkTarget::Own(&cube))?;
        Ok(cube)
    }

    /// The walk's dispatches: per tree image, dispatches of at most `steps` nodes per texel
    /// until no texel is pending (one submission each, the `pending` word read back).
    fn walk_into(
        &self,
        gpu: &Gpu,
        tree: &WalkTree,
        resolution: u32,
        options: WalkOptions,
        target: WalkTarget<'_>,
    ) -> Result<(), VkError> {
        let WalkOptions {
            steps,
            block,
            nodes_per_image,
        } = options;
        if resolution == 0 {
            return Err(VkError::Zero {
                what: "cube resolution",
            });
        }
        let parts = walk_parts(tree, nodes_per_image.min(WALK_NODES_PER_IMAGE));
        if parts.is_empty() {
            return Err(VkError::Zero {
                what: "environment node count",
            });
        }
        let positive = all_positive(&parts);
        let program = self.walk_program(gpu, WalkVariant { block, positive })?;
        let trees = node_images(gpu, "walk tree", &parts)?;
        let texels = 6 * resolution as u64 * resolution as u64;
        let progress = Buffer::new(
            gpu,
            &BufferDesc::new(
                "walk progress",
                4 * texels,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
            ),
        )?;
        let mut pending = Buffer::new(
            gpu,
            &BufferDesc::new(
                "walk pending",
                4,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuToCpu,
            ),
        )?;
        let image = match &target {
            WalkTarget::Own(cube) => DescriptorWrite::StorageImage(cube),
            WalkTarget::External { image, .. } => DescriptorWrite::ExternalStorageImage(image),
        };
        let sets = trees
            .iter()
            .map(|tree| {
                let image = match &image {
                    DescriptorWrite::StorageImage(i) => DescriptorWrite::StorageImage(i),
                    DescriptorWrite::ExternalStorageImage(e) => {
                        DescriptorWrite::ExternalStorageImage(e)
                    }
                    _ => unreachable!("the walk writes a storage image"),
                };
                DescriptorSet::new(
                    gpu,
                    program,
                    &[
                        (0, DescriptorWrite::StorageImage(tree)),
                        (1, DescriptorWrite::StorageBuffer(&progress)),
                        (2, DescriptorWrite::StorageBuffer(&pending)),
                        (3, image),
                    ],
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        // 8 × 8 invocations of a block each.
        let (bx, by) = block.size();
        let (gx, gy) = (resolution.div_ceil(8 * bx), resolution.div_ceil(8 * by));
        let write = ExternalState::from(ImageState::ComputeWrite);
        let timer = PassTimer::for_trace(gpu)?;
        let mut started = false;
        for (k, part) in parts.iter().enumerate() {
            let mut first = true;
            loop {
                pending.write(0, &0u32.to_ne_bytes());
                let flags = if first { WALK_FIRST } else { 0 } | if started { WALK_ADD } else { 0 };
                let point = gpu.submit("irradiance walk", |rec| {
                    timer.start(rec);
                    match (&target, started) {
                        (WalkTarget::Own(cube), false) => rec.barrier(
                            &[(cube, ImageState::Undefined, ImageState::ComputeWrite)],
                            &[],
                        ),
                        (WalkTarget::Own(cube), true) => rec.transition(
                            &[(cube, ImageState::ComputeWrite)],
                            &[(
                                &progress,
                                BufferState::ComputeWrite,
                                BufferState::ComputeWrite,
                            )],
                        ),
                        (WalkTarget::External { image, from, .. }, false) => {
                            rec.external_barrier(image, *from, write)
                        }
                        (WalkTarget::External { image, .. }, true) => {
                            rec.external_barrier(image, write, write);
                            rec.barrier(
                                &[],
                                &[(
                                    &progress,
                                    BufferState::ComputeWrite,
                                    BufferState::ComputeWrite,
                                )],
                            );
                        }
                    }
                    rec.bind_program(program);
                    rec.bind_set(&sets[k]);
                    rec.push_constants(&WalkPush {
                        resolution,
                        count: part.len() as u32,
                        steps,
                        flags,
                    });
                    rec.dispatch(gx, gy, 6);
                    timer.stop(rec);
                    rec.barrier(
                        &[],
                        &[(&pending, BufferState::ComputeWrite, BufferState::HostRead)],
                    );
                    Ok(rec.use_point())
                })?;
                timer.emit(gpu, "irradiance filter", point.submission())?;
                started = true;
                first = false;
                let word: [u8; 4] = pending.read()[..4].try_into().expect("4 bytes");
                if u32::from_ne_bytes(word) == 0 {
                    break;
                }
            }
        }
        gpu.submit("irradiance walk done", |rec| {
            match &target {
                WalkTarget::Own(cube) => rec.transition(&[(cube, ImageState::ShaderRead)], &[]),
                WalkTarget::External { image, to, .. } => rec.external_barrier(image, write, *to),
            }
            Ok(())
        })
    }

    /// The nodes of `env` for a `resolution`² cube in `mode` (every sample, or a pyramid cut).
    fn nodes(
        env: &Environment,
        resolution: u32,
        mode: FilterMode,
    ) -> Result<Vec<EnvNode>, VkError> {
        if env.is_empty() {
            return Err(VkError::Zero {
                what: "environment sample count",
            });
        }
        let exact = mode == FilterMode::Exact;
        let _t = crate::timings::phase("filter nodes");
        Ok(if exact {
            env.iter().map(|s| EnvNode::sample(&s)).collect()
        } else {
            let cut = Pyramid::new(env).cut(resolution);
            log::info!(
                "irradiance filter: {} samples -> {} pyramid nodes (from face size {})",
                env.len(),
                cut.nodes.len(),
                cut.level
            );
            cut.nodes.iter().map(EnvNode::of).collect()
        })
    }

    /// Filters `env` ([`FilterMode::Auto`]) into the caller's cube image: six
    /// `size × size` layers of `R32G32B32A32_SFLOAT` with `STORAGE` usage, given with a
    /// `TYPE_2D_ARRAY` view ([`ExternalImage::new_cube`]), taken from state `from` and left
    /// in `to` (e.g. `SHADER_READ_ONLY_OPTIMAL` to sample it with linear, seamless filtering
    /// at `n`: the cubemap model's `l_A(n)`). Texel `(face, i, j)` holds `E/π` at the
    /// direction of its centre (Vulkan's face table). Submits on ambit's queue and waits:
    /// a load-time step, not a per-frame one.
    pub fn filter_into(
        &self,
        gpu: &Gpu,
        env: &Environment,
        target: &ExternalImage,
        from: ExternalState,
        to: ExternalState,
    ) -> Result<(), VkError> {
        let format = target.format();
        if target.layers() != 6 || format != vk::Format::R32G32B32A32_SFLOAT {
            return Err(VkError::Requirement {
                what: "a cube target of six R32G32B32A32_SFLOAT layers".into(),
                reason: format!("got {} layers of {format:?}", target.layers()),
            });
        }
        let extent = target.extent();
        if extent.width != extent.height || extent.width == 0 {
            return Err(VkError::Requirement {
                what: "square, non-empty cube faces".into(),
                reason: format!("got {} × {}", extent.width, extent.height),
            });
        }
        let resolution = extent.width;
        if Self::resolve(env, resolution, FilterMode::Auto) == FilterMode::Exact {
            let nodes = Self::nodes(env, resolution, FilterMode::Exact)?;
            let (images, dispatches) = Self::node_parts(gpu, &nodes, CHUNK)?;
            let sets = self.sets(gpu, &images, DescriptorWrite::ExternalStorageImage(target))?;
            let write = ExternalState::from(ImageState::ComputeWrite);
            return gpu.submit("irradiance filter into caller's cube", |rec| {
                rec.external_barrier(target, from, write);
                self.record_dispatches(rec, &sets, &dispatches, resolution, |rec| {
                    rec.external_barrier(target, write, write)
                });
                rec.external_barrier(target, write, to);
                Ok(())
            });
        }
        let tree = Self::tree(env, resolution)?;
        self.walk_into(
            gpu,
            &tree,
            resolution,
            WalkOptions::for_resolution(resolution),
            WalkTarget::External {
                image: target,
                from,
                to,
            },
        )
    }

    /// Node images ([`node_images`]) of at most [`NODES_PER_IMAGE`] nodes, and every
    /// `(image, first, count)` chunk of at most `chunk` nodes in order.
    #[allow(clippy::type_complexity)]
    fn node_parts(
        gpu: &Gpu,
        nodes: &[EnvNode],
        chunk: u32,
    ) -> Result<(Vec<Image>, Vec<(usize, u32, u32)>), VkError> {
        if nodes.is_empty() {
            return Err(VkError::Zero {
                what: "environment node count",
            });
        }
        let chunk = chunk.max(1);
        let parts: Vec<&[EnvNode]> = nodes.chunks(NODES_PER_IMAGE).collect();
        let images = node_images(gpu, "environment nodes", &parts)?;
        let mut dispatches = Vec::new();
        for (k, part) in parts.iter().enumerate() {
            let len = part.len() as u32;
            let mut first = 0u32;
            while first < len {
                let count = chunk.min(len - first);
                dispatches.push((k, first, count));
                first += count;
            }
        }
        Ok((images, dispatches))
    }

    fn sets(
        &self,
        gpu: &Gpu,
        nodes: &[Image],
        image: DescriptorWrite<'_>,
    ) -> Result<Vec<DescriptorSet>, VkError> {
        nodes
            .iter()
            .map(|node_image| {
                let image = match &image {
                    DescriptorWrite::StorageImage(i) => DescriptorWrite::StorageImage(i),
                    DescriptorWrite::ExternalStorageImage(e) => {
                        DescriptorWrite::ExternalStorageImage(e)
                    }
                    _ => unreachable!("the filter writes a storage image"),
                };
                DescriptorSet::new(
                    gpu,
                    &self.program,
                    &[(0, DescriptorWrite::StorageImage(node_image)), (1, image)],
                )
            })
            .collect()
    }

    /// Binds the program and records every chunk's dispatch; `between` records the barrier
    /// that makes each chunk see the previous one's sum.
    fn record_dispatches<'a>(
        &'a self,
        rec: &mut Recorder<'a>,
        sets: &'a [DescriptorSet],
        dispatches: &[(usize, u32, u32)],
        resolution: u32,
        mut between: impl FnMut(&mut Recorder<'a>),
    ) {
        let groups = resolution.div_ceil(8);
        let last = dispatches.len() - 1;
        rec.bind_program(&self.program);
        for (k, &(b, first, count)) in dispatches.iter().enumerate() {
            let (barrier, flags) = chunk_order(k, last);
            if barrier {
                between(rec);
            }
            rec.bind_set(&sets[b]);
            rec.push_constants(&FilterPush {
                resolution,
                first,
                count,
                flags,
            });
            rec.dispatch(groups, groups, 6);
        }
    }

    /// Sums `nodes` into a `resolution`² cube, `chunk` nodes per dispatch (at most
    /// [`NODES_PER_IMAGE`] nodes per node image). A `chunk` above the driver's loop limit
    /// shows what the limit does; everything else uses [`CHUNK`].
    pub fn run_nodes(
        &self,
        gpu: &Gpu,
        nodes: &[EnvNode],
        resolution: u32,
        chunk: u32,
    ) -> Result<Image, VkError> {
        let (images, dispatches) = Self::node_parts(gpu, nodes, chunk)?;
        let cube = output_cube(gpu, resolution)?;
        let sets = self.sets(gpu, &images, DescriptorWrite::StorageImage(&cube))?;
        let timer = PassTimer::for_trace(gpu)?;
        let point = gpu.submit("irradiance filter", |rec| {
            timer.start(rec);
            rec.barrier(
                &[(&cube, ImageState::Undefined, ImageState::ComputeWrite)],
                &[],
            );
            self.record_dispatches(rec, &sets, &dispatches, resolution, |rec| {
                // Each chunk reads what the previous one wrote.
                rec.transition(&[(&cube, ImageState::ComputeWrite)], &[]);
            });
            timer.stop(rec);
            rec.transition(&[(&cube, ImageState::ShaderRead)], &[]);
            Ok(rec.use_point())
        })?;
        timer.emit(gpu, "irradiance filter", point.submission())?;
        Ok(cube)
    }
}

/// Nodes per row of a node image (the walk tree's and the brute force's): `4096 / texels`
/// would fit, 1024 keeps the shaders' index arithmetic to a mask and a shift.
pub const NODES_PER_ROW: u32 = 1024;

/// `parts` of nodes of `T` (each a whole number of RGBA32F texels) as RGBA32F storage images,
/// node `i` of a part at texels `(texels·(i mod NODES_PER_ROW) + 0..texels, i /
/// NODES_PER_ROW)`, the last row padded with zeros; uploaded in one submission and left in
/// `ComputeWrite` for the shaders to load.
fn node_images<T: Pod>(
    gpu: &Gpu,
    what: &str,
    parts: &[impl AsRef<[T]>],
) -> Result<Vec<Image>, VkError> {
    let texels = (std::mem::size_of::<T>() / 16) as u32;
    assert_eq!(
        std::mem::size_of::<T>(),
        16 * texels as usize,
        "whole texels"
    );
    let row = NODES_PER_ROW as usize;
    let mut images = Vec::with_capacity(parts.len());
    let mut staging = Vec::with_capacity(parts.len());
    for (k, part) in parts.iter().enumerate() {
        let part = bytemuck::cast_slice::<T, u8>(part.as_ref());
        let rows = (part.len() / std::mem::size_of::<T>()).div_ceil(row);
        let padded = rows * row * std::mem::size_of::<T>();
        images.push(Image::new(
            gpu,
            &ImageDesc::new_2d(
                format!("{what} {k}"),
                vk::Format::R32G32B32A32_SFLOAT,
                texels * NODES_PER_ROW,
                rows as u32,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST,
            ),
        )?);
        // The nodes go straight into the staging memory, the last row's padding zeroed.
        let mut up = Buffer::new(
            gpu,
            &BufferDesc::new(
                format!("{what} {k} staging"),
                padded as u64,
                vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::CpuToGpu,
            ),
        )?;
        up.write(0, part);
        up.write(part.len() as u64, &vec![0; padded - part.len()]);
        staging.push(up);
    }
    gpu.submit(&format!("upload {what}"), |rec| {
        for (image, staging) in images.iter().zip(&staging) {
            rec.barrier(
                &[(image, ImageState::Undefined, ImageState::TransferDst)],
                &[],
            );
            rec.copy_buffer_to_image(
                staging,
                image,
                RowPitch {
                    bytes: 16 * texels * NODES_PER_ROW,
                },
            );
            rec.barrier(
                &[(image, ImageState::TransferDst, ImageState::ComputeWrite)],
                &[],
            );
        }
        Ok(())
    })?;
    Ok(images)
}

/// Reads a cube image (in `ShaderRead`, RGBA32F) back into a CPU cubemap; it is left in
/// `ShaderRead`.
pub fn read_cube(gpu: &Gpu, cube: &Image) -> Result<Cubemap, VkError> {
    let readback = Readback::new(gpu, "cube readback", cube)?;
    gpu.submit("cube readback", |rec| {
        readback.record(rec, cube, ImageState::ShaderRead);
        rec.barrier(
            &[(cube, ImageState::TransferSrc, ImageState::ShaderRead)],
            &[],
        );
        Ok(())
    })?;
    let texels = readback.texels();
    let face_len = (cube.width() * cube.width()) as usize;
    let faces = std::array::from_fn(|f| {
        texels[f * face_len..(f + 1) * face_len]
            .iter()
            .map(|t| t.truncate())
            .collect()
    });
    Ok(Cubemap {
        size: cube.width(),
        faces,
    })
}

/// The filter's output: an RGBA32F cube of `resolution²` faces the shaders write (storage),
/// frames sample and tests read back.
fn output_cube(gpu: &Gpu, resolution: u32) -> Result<Image, VkError> {
    Image::new(
        gpu,
        &ImageDesc::new_cube(
            "irradiance cube",
            vk::Format::R32G32B32A32_SFLOAT,
            resolution,
            vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_SRC,
        ),
    )
}

/// For chunk `k` of chunks `0..=last`: whether the barrier precedes it (every chunk after the
/// first reads the sum the previous one wrote) and its push-constant flags (bit 0: add to the
/// running sum, bit 1: the last chunk, which writes the result).
fn chunk_order(k: usize, last: usize) -> (bool, u32) {
    (k > 0, u32::from(k > 0) | (u32::from(k == last) << 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_sums_every_sample_up_to_the_work_limit_and_walks_above_it() {
        use glam::DVec3;
        let env = |n: usize| {
            Environment::from_samples(
                (0..n)
                    .map(|_| Sample {
                        dir: DVec3::Z,
                        solid_angle: 4.0 * std::f64::consts::PI / n as f64,
                        radiance: DVec3::ONE,
                    })
                    .collect(),
            )
        };
        // 2^22 = samples × 6 r²: at r = 16 (1536 texels), 2730 samples are under, 2731 over.
        assert_eq!(
            2730 * 1536 <= EXACT_WORK_LIMIT,
            2731 * 1536 > EXACT_WORK_LIMIT
        );
        let resolve = |n, r, mode| IrradianceFilter::resolve(&env(n), r, mode);
        assert_eq!(resolve(2730, 16, FilterMode::Auto), FilterMode::Exact);
        assert_eq!(resolve(2731, 16, FilterMode::Auto), FilterMode::Walk);
        // 6 r² holds a factor 3, so no count meets 2^22 exactly: the last cube under it for
        // one sample is 836², the first over 837².
        assert_eq!(resolve(1024, 32, FilterMode::Auto), FilterMode::Walk);
        assert_eq!(resolve(1, 836, FilterMode::Auto), FilterMode::Exact);
        assert_eq!(resolve(1, 837, FilterMode::Auto), FilterMode::Walk);
        // The other modes are what they say.
        for mode in [FilterMode::Exact, FilterMode::Pyramid, FilterMode::Walk] {
            assert_eq!(resolve(1, 4, mode), mode);
            assert_eq!(resolve(100_000, 64, mode), mode);
        }
    }

    #[test]
    fn the_walk_widens_its_blocks_at_32_and_128_texels() {
        let block = |r| WalkOptions::for_resolution(r).block;
        assert_eq!(block(1), WalkBlock::Texel);
        assert_eq!(block(31), WalkBlock::Texel);
        assert_eq!(block(32), WalkBlock::Wide);
        assert_eq!(block(127), WalkBlock::Wide);
        assert_eq!(block(128), WalkBlock::Wider);
        assert_eq!(block(4096), WalkBlock::Wider);
        let sizes: Vec<_> = [WalkBlock::Texel, WalkBlock::Wide, WalkBlock::Wider]
            .map(WalkBlock::size)
            .to_vec();
        assert_eq!(sizes, [(1, 1), (4, 2), (4, 4)]);
    }
    use crate::lighting::util::fibonacci_sphere;
    use crate::lighting::Procedural;
    use glam::DVec3;

    #[test]
    fn a_node_carries_its_skip_and_signs_in_w_and_sits_in_its_own_four_texels() {
        use crate::lighting::pyramid::{Moments, WalkNode};
        // Red positive, green negative, blue of both signs (read as +: inner nodes only).
        let moments = Moments {
            first: [DVec3::X, -DVec3::Y, DVec3::Z],
            positive: DVec3::new(1.0, 0.0, 2.0),
            negative: DVec3::new(0.0, 1.0, 1.0),
        };
        let node = WalkNode {
            moments,
            axis: DVec3::Z,
            sin_r: 0.25,
            skip: 0,
            error: DVec3::ZERO,
        };
        for skip in [1u32, 2, 1023, 1024, 1 << 20] {
            let gpu = GpuWalkNode::of(&node, skip);
            assert_eq!(gpu.skip(), skip as usize);
            assert_eq!(gpu.signs(), [1.0, -1.0, 1.0]);
            assert_eq!(gpu.r[..3], [(1.0 / std::f64::consts::PI) as f32, 0.0, 0.0]);
            assert_eq!(gpu.cone, [0.0, 0.0, 1.0, (0.25 + CONE_MARGIN) as f32]);
        }
        // Four texels a node, 1024 nodes a row of 4096 texels.
        assert_eq!(tree_texel(0, 0), (0, 0));
        assert_eq!(tree_texel(1, 3), (7, 0));
        assert_eq!(tree_texel(1023, 3), (4095, 0));
        assert_eq!(tree_texel(1024, 0), (0, 1));
        assert_eq!(tree_texel(5000, 2), (4 * (5000 - 4096) + 2, 4));
        // The texels of node i are bytes 64·i.. of the rows laid end to end.
        for i in [0u32, 1, 1023, 1024, 70_000] {
            let (x, y) = tree_texel(i, 0);
            assert_eq!((y * 4 * NODES_PER_ROW + x) * 16, 64 * i);
        }
    }

    #[test]
    fn only_trees_without_a_negative_leaf_take_the_positive_walk() {
        let sky = |sky: glam::Vec3| {
            Procedural::SkyGround {
                sky,
                ground: glam::Vec3::new(0.5, 0.25, 0.0),
                up: glam::Vec3::Y,
            }
            .environment(8)
        };
        let parts = |env: &Environment| walk_parts(&Pyramid::new(env).walk_tree(8), 64);
        assert!(all_positive(&parts(&sky(glam::Vec3::new(1.0, 2.0, 3.0)))));
        // One channel of the sky negative: its leaves carry a − sign, wherever they lie.
        assert!(!all_positive(&parts(&sky(glam::Vec3::new(1.0, -2.0, 3.0)))));
        // Each (block, sign) pair has its own compiled variant.
        let mut seen = std::collections::BTreeSet::new();
        for block in [WalkBlock::Texel, WalkBlock::Wide, WalkBlock::Wider] {
            for positive in [false, true] {
                let v = WalkVariant { block, positive };
                assert!(seen.insert(v.index()));
                let module = shaders::module("irradiance_walk.comp", v.name());
                assert_eq!(module.define("POSITIVE").is_some(), positive, "{v:?}");
                assert_eq!(module.define("WIDE").is_some(), block != WalkBlock::Texel);
                assert_eq!(module.define("WIDER").is_some(), block == WalkBlock::Wider);
            }
        }
        assert_eq!(seen.len(), 6);
    }

    #[test]
    fn every_chunk_after_the_first_waits_for_the_previous_one() {
        let order = |n: usize| (0..n).map(|k| chunk_order(k, n - 1)).collect::<Vec<_>>();
        assert_eq!(order(1), [(false, 2)]);
        assert_eq!(order(2), [(false, 0), (true, 3)]);
        assert_eq!(order(4), [(false, 0), (true, 1), (true, 1), (true, 3)]);
    }

    /// The walk of `irradiance_walk.comp` over one part, on the CPU in f64 from the f32
    /// nodes: `E/π` per channel.
    fn walk(part: &[GpuWalkNode], n: DVec3) -> DVec3 {
        let v = |a: [f32; 4]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let mut sum = DVec3::ZERO;
        let mut i = 0usize;
        while i < part.len() {
            let node = &part[i];
            let skip = node.skip();
            assert!(skip > i && skip <= part.len(), "link {skip} of node {i}");
            let d = n.dot(v(node.cone));
            let w = node.cone[3] as f64;
            let x = DVec3::new(n.dot(v(node.r)), n.dot(v(node.g)), n.dot(v(node.b)));
            let s = DVec3::from_array(node.signs().map(f64::from));
            let leaf = skip == i + 1;
            if d >= w {
                sum += x;
            } else if d > -w && leaf {
                sum += s * (s * x).max(DVec3::ZERO);
            }
            i = if d < w && d > -w && !leaf {
                i + 1
            } else {
                skip
            };
        }
        sum
    }

    #[test]
    fn a_tree_split_into_parts_sums_what_the_whole_tree_sums() {
        let env = Procedural::Sun {
            sky: glam::Vec3::new(0.2, 0.3, 0.5),
            sun: glam::Vec3::splat(800.0),
            direction: glam::Vec3::new(-0.4, 0.8, 0.3),
            angular_radius: 0.08,
        }
        .environment(16);
        let pyramid = Pyramid::new(&env);
        let tree = pyramid.walk_tree(8);
        let whole = walk_parts(&tree, usize::MAX);
        assert_eq!(whole.len(), 1);
        assert_eq!(whole[0].len(), tree.nodes.len());
        let scale = pyramid.mean_abs_radiance().max_element();
        for max in [1usize, 2, 7, 50, tree.nodes.len() / 3] {
            let parts = walk_parts(&tree, max);
            assert!(parts.len() > 1, "max {max}");
            // Every leaf is in exactly one part; only inner nodes are left out.
            let leaves = |p: &[GpuWalkNode]| (0..p.len()).filter(|&i| p[i].skip() == i + 1).count();
            assert_eq!(parts.iter().map(|p| leaves(p)).sum::<usize>(), tree.leaves);
            for p in &parts {
                assert!(!p.is_empty() && p.len() <= max, "max {max}: {}", p.len());
            }
            for n in fibonacci_sphere(20) {
                let want = walk(&whole[0], n);
                let got: DVec3 = parts.iter().map(|p| walk(p, n)).sum();
                assert!(
                    (got - want).abs().max_element() <= 1e-6 * scale,
                    "max {max}, {n}: {got} vs {want}"
                );
                // And the f32 tree is the f64 one.
                let (exact, _) = tree.irradiance(n);
                assert!((want - exact).abs().max_element() <= 1e-5 * scale);
            }
        }
    }
}
