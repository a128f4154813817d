//! The GPU-resident scene: meshes and irradiance cubes on the GPU, uploaded (or filtered) on
//! first need and evicted when no longer needed, so that a host rendering thousands of
//! different scenes in one process holds a bounded amount of memory.
//!
//! Identity: an entry is keyed by the address of its source (`Arc<Mesh>`, the `Arc<Cubemap>`
//! of a cubemap model, the `Arc<Environment>` and resolution of a filtered cube) and holds a
//! `Weak` of it: while the entry lives, the allocation behind the address stays reserved, so
//! no other source can come to share its key; the source's contents are freed when the
//! scene that owns them is dropped. Evicting an entry drops its `Weak` together with its GPU
//! objects, which go to the [`DeletionQueue`] with the point of their last use.
//!
//! Eviction ([`ResidentScene::evict`], after every frame), by the renderer's frame clock:
//! - an entry whose source is gone (no scene holds it) is evicted: it cannot be drawn again;
//! - beyond [`CacheLimits`], the least recently used entries are evicted, never one that the
//!   latest frame used or that was prepared for the next one.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Weak};

use ash::vk;

use super::convexity::is_convex;
use super::deletion::DeletionQueue;
use super::error::RenderError;
use super::gpu_layout::{pack_ambient, PackedAmbient};
use super::irradiance::IrradianceFilter;
use crate::lighting::image::cubemap::Cubemap;
use crate::lighting::Environment;
use crate::lighting::{AmbientKind, AmbientModel};
use crate::scene::{Ambient, Mesh, Scene};
use crate::vk::sync::ImageState;
use crate::vk::{Buffer, Gpu, Image, ImageDesc, RowPitch, UsePoint, VkError};

/// How much the renderer keeps on the GPU for scenes it may draw again: at most this many
/// meshes and irradiance cubes, and this many bytes of them together, whose scenes are still
/// alive (those of dropped scenes go at once); beyond, the least recently drawn go. The
/// latest frame's own are always kept, so one frame may exceed the limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CacheLimits {
    /// Meshes (each a vertex and an index buffer).
    pub meshes: usize,
    /// Irradiance cubes, uploaded or filtered (each an image).
    pub cubes: usize,
    /// Bytes of the meshes' buffers and the cubes' images together.
    pub bytes: u64,
}

impl Default for CacheLimits {
    /// 256 meshes, 16 cubes, 64 MiB: room for a benchmark's cases drawn in turn.
    fn default() -> Self {
        CacheLimits {
            meshes: 256,
            cubes: 16,
            bytes: 64 << 20,
        }
    }
}

/// Uploads a CPU cubemap into a sampled RGBA32F cube image (left in `ShaderRead`).
pub fn upload_cubemap(gpu: &Gpu, name: &str, map: &Cubemap) -> Result<Image, VkError> {
    let _t = crate::timings::phase("upload cubemap");
    let image = Image::new(
        gpu,
        &ImageDesc::new_cube(
            name,
            vk::Format::R32G32B32A32_SFLOAT,
            map.size,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        ),
    )?;
    let texels: Vec<[f32; 4]> = map
        .faces
        .iter()
        .flat_map(|f| f.iter().map(|c| [c.x, c.y, c.z, 1.0]))
        .collect();
    let staging = Buffer::with_data(
        gpu,
        "cubemap staging",
        vk::BufferUsageFlags::TRANSFER_SRC,
        bytemuck::cast_slice(&texels),
    )?;
    let pitch = RowPitch {
        bytes: map.size * 16,
    };
    gpu.submit("upload cubemap", |rec| {
        rec.barrier(
            &[(&image, ImageState::Undefined, ImageState::TransferDst)],
            &[],
        );
        rec.copy_buffer_to_image(&staging, &image, pitch);
        rec.barrier(
            &[(&image, ImageState::TransferDst, ImageState::ShaderRead)],
            &[],
        );
        Ok(())
    })?;
    Ok(image)
}

/// A mesh on the GPU: interleaved position + normal vertices and `u32` indices.
pub(crate) struct GpuMesh {
    pub vertices: Buffer,
    pub indices: Buffer,
    /// Index count.
    pub count: u32,
    /// [`is_convex`], computed once at upload.
    pub convex: bool,
}

/// The identity of a resident irradiance cube, unique over the renderer's lifetime (cube
/// addresses may be reused once evicted; these numbers are not).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct CubeId(u64);

/// What a resident cube is made from, and its key (compared by the source's address).
#[derive(Clone, Debug)]
enum CubeSource {
    /// The CPU map of an [`AmbientModel::Cubemap`], uploaded.
    Map(Weak<Cubemap>),
    /// An environment filtered into a cube of `resolution` texels a face.
    Filtered {
        environment: Weak<Environment>,
        resolution: u32,
    },
}

impl CubeSource {
    /// The cube `ambient` samples, if any.
    fn of(ambient: &Ambient) -> Option<CubeSource> {
        match ambient {
            Ambient::Model(AmbientModel::Cubemap(map)) => {
                Some(CubeSource::Map(Arc::downgrade(map)))
            }
            Ambient::Model(_) | Ambient::Volume(_) | Ambient::Bake(_) => None,
            Ambient::FilteredCubemap {
                environment,
                resolution,
            } => Some(CubeSource::Filtered {
                environment: Arc::downgrade(environment),
                resolution: *resolution,
            }),
        }
    }

    fn identity(&self) -> (u8, *const (), u32) {
        match self {
            CubeSource::Map(m) => (0, m.as_ptr().cast(), 0),
            CubeSource::Filtered {
                environment,
                resolution,
            } => (1, environment.as_ptr().cast(), *resolution),
        }
    }

    /// Whether a scene still holds the source.
    fn alive(&self) -> bool {
        match self {
            CubeSource::Map(m) => m.strong_count() > 0,
            CubeSource::Filtered { environment, .. } => environment.strong_count() > 0,
        }
    }
}

impl PartialEq for CubeSource {
    fn eq(&self, other: &CubeSource) -> bool {
        self.identity() == other.identity()
    }
}

impl Eq for CubeSource {}

impl Hash for CubeSource {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.identity().hash(state);
    }
}

/// The bookkeeping of one entry: when the frame clock last needed it, and the last
/// submission or recording that used its GPU objects.
#[derive(Clone, Copy, Debug, Default)]
struct Usage {
    frame: u64,
    point: UsePoint,
    /// Bytes of its GPU objects.
    bytes: u64,
}

struct ResidentMesh {
    source: Weak<Mesh>,
    mesh: GpuMesh,
    usage: Usage,
}

struct ResidentCube {
    source: CubeSource,
    id: CubeId,
    image: Image,
    usage: Usage,
}

/// The meshes and cubes on the GPU (see the module docs).
pub(crate) struct ResidentScene {
    gpu: Gpu,
    meshes: HashMap<*const Mesh, ResidentMesh>,
    cubes: HashMap<CubeSource, ResidentCube>,
    /// 1×1 black cube bound when the ambient model samples no cubemap.
    empty_cube: Image,
    filter: Option<IrradianceFilter>,
    next_cube: u64,
    limits: CacheLimits,
}

#[cold]
fn not_resident(what: &str) -> ! {
    panic!("{what} is not on the GPU: prepare the scene first (a renderer bug)")
}

impl ResidentScene {
    /// An empty resident scene (only the empty cube).
    pub fn new(gpu: &Gpu) -> Result<ResidentScene, VkError> {
        Ok(ResidentScene {
            gpu: gpu.clone(),
            meshes: HashMap::new(),
            cubes: HashMap::new(),
            empty_cube: upload_cubemap(gpu, "empty cube", &Cubemap::filled(1, glam::Vec3::ZERO))?,
            filter: None,
            next_cube: 0,
            limits: CacheLimits::default(),
        })
    }

    /// Sets the limits the next eviction applies.
    pub fn set_limits(&mut self, limits: CacheLimits) {
        self.limits = limits;
    }

    /// Meshes on the GPU.
    pub fn meshes(&self) -> usize {
        self.meshes.len()
    }

    /// Irradiance cubes on the GPU (the empty cube not counted).
    pub fn cubes(&self) -> usize {
        self.cubes.len()
    }

    /// Puts what `scene` draws on the GPU: every mesh (indices checked), the irradiance
    /// cube (uploaded, or filtered from the environment); marks them needed by `frame`.
    pub fn prepare(&mut self, scene: &Scene, frame: u64) -> Result<(), RenderError> {
        for o in &scene.objects {
            self.upload_mesh(&o.name, &o.mesh, frame)?;
        }
        self.prepare_cube(&scene.ambient, frame)
    }

    fn upload_mesh(&mut self, name: &str, mesh: &Arc<Mesh>, frame: u64) -> Result<(), RenderError> {
        if let Some(entry) = self.meshes.get_mut(&Arc::as_ptr(mesh)) {
            entry.usage.frame = frame;
            return Ok(());
        }
        let _t = crate::timings::phase("upload mesh");
        if let Some(&bad) = mesh
            .indices
            .iter()
            .find(|&&i| i as usize >= mesh.positions.len())
        {
            return Err(RenderError::BadIndex {
                object: name.to_string(),
                index: bad,
                vertices: mesh.positions.len(),
            });
        }
        let interleaved: Vec<[f32; 6]> = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(p, n)| [p.x, p.y, p.z, n.x, n.y, n.z])
            .collect();
        let gpu_mesh = GpuMesh {
            vertices: Buffer::with_data(
                &self.gpu,
                &format!("{name} vertices"),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                bytemuck::cast_slice(&interleaved),
            )?,
            indices: Buffer::with_data(
                &self.gpu,
                &format!("{name} indices"),
                vk::BufferUsageFlags::INDEX_BUFFER,
                bytemuck::cast_slice(&mesh.indices),
            )?,
            count: mesh.indices.len() as u32,
            convex: is_convex(mesh),
        };
        let bytes = gpu_mesh.vertices.size() + gpu_mesh.indices.size();
        self.meshes.insert(
            Arc::as_ptr(mesh),
            ResidentMesh {
                source: Arc::downgrade(mesh),
                mesh: gpu_mesh,
                usage: Usage {
                    frame,
                    point: UsePoint::NONE,
                    bytes,
                },
            },
        );
        Ok(())
    }

    /// Makes sure the cubemap `ambient` samples (if any) is on the GPU: uploaded from the
    /// CPU, or filtered from an environment by the compute pass (the pyramid walk,
    /// [`IrradianceFilter`]). Re-rendering a scene filters nothing again.
    fn prepare_cube(&mut self, ambient: &Ambient, frame: u64) -> Result<(), RenderError> {
        let Some(source) = CubeSource::of(ambient) else {
            return Ok(());
        };
        if let Some(cube) = self.cubes.get_mut(&source) {
            cube.usage.frame = frame;
            return Ok(());
        }
        let image = match ambient {
            Ambient::Model(AmbientModel::Cubemap(map)) => {
                upload_cubemap(&self.gpu, "irradiance", map)?
            }
            Ambient::Model(_) | Ambient::Volume(_) | Ambient::Bake(_) => return Ok(()),
            Ambient::FilteredCubemap {
                environment,
                resolution,
            } => {
                if self.filter.is_none() {
                    self.filter = Some(IrradianceFilter::new(&self.gpu)?);
                }
                let filter = self.filter.as_ref().expect("created above");
                filter.run(&self.gpu, environment, *resolution)?
            }
        };
        self.next_cube += 1;
        let side = image.width() as u64;
        let bytes = 6 * side * side * 16;
        self.cubes.insert(
            source.clone(),
            ResidentCube {
                source,
                id: CubeId(self.next_cube),
                image,
                usage: Usage {
                    frame,
                    point: UsePoint::NONE,
                    bytes,
                },
            },
        );
        Ok(())
    }

    /// The GPU copy of `mesh` (prepared).
    pub fn mesh(&self, mesh: &Arc<Mesh>) -> &GpuMesh {
        match self.meshes.get(&Arc::as_ptr(mesh)) {
            Some(entry) => &entry.mesh,
            None => not_resident("a mesh"),
        }
    }

    /// `ambient` packed for the uniform block, and the cube it samples (prepared): its
    /// identity and image, or `None` and the empty cube.
    pub fn ambient(&self, ambient: &Ambient) -> (PackedAmbient, Option<CubeId>, &Image) {
        let packed = match ambient {
            Ambient::Model(m) => pack_ambient(m),
            // The map lives only on the GPU; the model carries no other parameter.
            Ambient::FilteredCubemap { .. } => (AmbientKind::Cubemap, [[0.0; 4]; 9]),
            // The probes' parameters are in the volume's storage buffer.
            Ambient::Volume(v) => (v.kind(), [[0.0; 4]; 9]),
            Ambient::Bake(b) => (b.kind, [[0.0; 4]; 9]),
        };
        match CubeSource::of(ambient) {
            None => (packed, None, &self.empty_cube),
            Some(source) => match self.cubes.get(&source) {
                Some(cube) => (packed, Some(cube.id), &cube.image),
                None => not_resident("an irradiance cube"),
            },
        }
    }

    /// Notes that the submission or recording at `point` drew `scene`.
    pub fn mark_used(&mut self, scene: &Scene, point: UsePoint) {
        for o in &scene.objects {
            if let Some(entry) = self.meshes.get_mut(&Arc::as_ptr(&o.mesh)) {
                entry.usage.point = entry.usage.point.merge(point);
            }
        }
        if let Some(cube) = CubeSource::of(&scene.ambient).and_then(|s| self.cubes.get_mut(&s)) {
            cube.usage.point = cube.usage.point.merge(point);
        }
    }

    /// Bytes of the meshes and cubes on the GPU.
    pub fn bytes(&self) -> u64 {
        let meshes: u64 = self.meshes.values().map(|m| m.usage.bytes).sum();
        meshes + self.cubes.values().map(|c| c.usage.bytes).sum::<u64>()
    }

    /// Evicts what no scene holds any more and, beyond the limits, the least recently
    /// needed entries not needed by frame `frame` (the latest); their GPU objects go to
    /// `deletions`. Returns the evicted cubes, whose descriptor sets must go too.
    pub fn evict(&mut self, frame: u64, deletions: &mut DeletionQueue) -> Vec<CubeId> {
        let mesh_keys: Vec<*const Mesh> = self.meshes.keys().copied().collect();
        let cube_keys: Vec<CubeSource> = self.cubes.keys().cloned().collect();
        let entries: Vec<Entry> = mesh_keys
            .iter()
            .map(|k| {
                let m = &self.meshes[k];
                Entry::new(false, m.source.strong_count() > 0, m.usage)
            })
            .chain(cube_keys.iter().map(|k| {
                let c = &self.cubes[k];
                Entry::new(true, c.source.alive(), c.usage)
            }))
            .collect();
        let mut evicted = Vec::new();
        for i in victims(&entries, &self.limits, frame) {
            if let Some(key) = mesh_keys.get(i) {
                if let Some(entry) = self.meshes.remove(key) {
                    deletions.retire(entry.usage.point, entry.mesh.vertices);
                    deletions.retire(entry.usage.point, entry.mesh.indices);
                }
            } else if let Some(cube) = self.cubes.remove(&cube_keys[i - mesh_keys.len()]) {
                evicted.push(cube.id);
                deletions.retire(cube.usage.point, cube.image);
            }
        }
        evicted
    }
}

/// What eviction looks at in an entry.
#[derive(Clone, Copy, Debug)]
struct Entry {
    cube: bool,
    alive: bool,
    /// The latest frame that needed it.
    needed: u64,
    bytes: u64,
}

impl Entry {
    fn new(cube: bool, alive: bool, usage: Usage) -> Entry {
        Entry {
            cube,
            alive,
            needed: usage.frame,
            bytes: usage.bytes,
        }
    }
}

/// The entries to evict (indices into `entries`, ascending): every one not `alive`, then,
/// least recently needed first, each not needed by frame `frame` while its kind holds more
/// than its count limit or all together more than the byte limit.
fn victims(entries: &[Entry], limits: &CacheLimits, frame: u64) -> Vec<usize> {
    let mut evict: Vec<bool> = entries.iter().map(|e| !e.alive).collect();
    let kept = entries.iter().zip(&evict).filter(|(_, &gone)| !gone);
    let (mut meshes, mut cubes, mut bytes) = (0usize, 0usize, 0u64);
    for (e, _) in kept {
        if e.cube {
            cubes += 1;
        } else {
            meshes += 1;
        }
        bytes += e.bytes;
    }
    let mut lru: Vec<usize> = (0..entries.len())
        .filter(|&i| !evict[i] && entries[i].needed < frame)
        .collect();
    lru.sort_by_key(|&i| entries[i].needed);
    for i in lru {
        let e = &entries[i];
        let count = if e.cube { &mut cubes } else { &mut meshes };
        let limit = if e.cube { limits.cubes } else { limits.meshes };
        if *count > limit || bytes > limits.bytes {
            evict[i] = true;
            *count -= 1;
            bytes -= e.bytes;
        }
    }
    (0..entries.len()).filter(|&i| evict[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn victims_are_the_dead_then_the_least_recently_needed_beyond_the_limits() {
        // (cube, alive, last needed, bytes) at indices 0..7.
        let table = [
            (false, true, 5, 10),
            (false, false, 9, 10),
            (false, true, 2, 10),
            (false, true, 9, 10),
            (false, true, 7, 10),
            (true, true, 3, 100),
            (true, true, 4, 100),
        ];
        let entries: Vec<Entry> = table
            .iter()
            .map(|&(cube, alive, needed, bytes)| Entry {
                cube,
                alive,
                needed,
                bytes,
            })
            .collect();
        let limits = |meshes, cubes, bytes| CacheLimits {
            meshes,
            cubes,
            bytes,
        };
        let evict = |l: CacheLimits, frame| victims(&entries, &l, frame);
        // Only the dead one while the living fit.
        assert_eq!(evict(limits(4, 2, 1000), 9), vec![1]);
        // Two meshes over their limit: the two needed longest ago (frames 2 and 5); the
        // cubes are counted on their own.
        assert_eq!(evict(limits(2, 2, 1000), 9), vec![0, 1, 2]);
        assert_eq!(evict(limits(4, 1, 1000), 9), vec![1, 5]);
        // Over the byte limit (240 kept): oldest first, whatever the kind, until it fits:
        // frame 2 (10 bytes), frame 3 (a 100-byte cube) leaves 130.
        assert_eq!(evict(limits(10, 10, 130), 9), vec![1, 2, 5]);
        assert_eq!(evict(limits(10, 10, 129), 9), vec![1, 2, 5, 6]);
        // Never what the latest frame needed, even when that leaves more than the limits.
        assert_eq!(evict(limits(0, 0, 0), 9), vec![0, 1, 2, 4, 5, 6]);
        // Needed by frame 5 or later counts as the latest frame's at frame 5.
        assert_eq!(evict(limits(0, 0, 0), 5), vec![1, 2, 5, 6]);
    }
}
