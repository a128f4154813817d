//! Sharing identical meshes and environments between the scenes of a suite.
//!
//! Each scene file loads its own meshes and environments, and the GPU renderer caches its
//! uploads (vertex buffers, filtered irradiance cubes) by the address of the shared data. An
//! [`Interner`] replaces every mesh and environment of a loaded scene by the first equal one
//! it has seen, so a suite of scenes that all use the same sphere uploads it once and
//! filters each environment once. The interner holds its canonical copies weakly: a mesh or
//! environment lives only as long as some loaded scene holds it, so a run over thousands of
//! scenes keeps in memory only the scenes in flight (and the renderer's caches, which evict
//! what no live scene uses, stay bounded too).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, Weak};

use crate::lighting::Environment;
use crate::scene::{Ambient, Mesh, Scene};

/// Canonical copies of meshes and environments, by content. Safe to share between threads.
#[derive(Default)]
pub struct Interner {
    meshes: Mutex<HashMap<u64, Vec<Weak<Mesh>>>>,
    environments: Mutex<HashMap<u64, Vec<Weak<Environment>>>>,
}

fn mesh_hash(m: &Mesh) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in m.positions.iter().chain(&m.normals) {
        v.to_array().map(f32::to_bits).hash(&mut h);
    }
    m.indices.hash(&mut h);
    h.finish()
}

fn environment_hash(e: &Environment) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for s in e.iter() {
        s.dir.to_array().map(f64::to_bits).hash(&mut h);
        s.solid_angle.to_bits().hash(&mut h);
        s.radiance.to_array().map(f64::to_bits).hash(&mut h);
    }
    h.finish()
}

/// The canonical `Arc` equal to `value` (inserting it when new); copies no scene holds any
/// more are dropped from the bucket on the way.
fn canonical<T: PartialEq>(
    table: &Mutex<HashMap<u64, Vec<Weak<T>>>>,
    hash: u64,
    value: &Arc<T>,
) -> Arc<T> {
    let mut table = table.lock().unwrap_or_else(|p| p.into_inner());
    let bucket = table.entry(hash).or_default();
    bucket.retain(|c| c.strong_count() > 0);
    if let Some(found) = bucket
        .iter()
        .filter_map(Weak::upgrade)
        .find(|c| Arc::ptr_eq(c, value) || **c == **value)
    {
        return found;
    }
    bucket.push(Arc::downgrade(value));
    value.clone()
}

impl Interner {
    /// Replaces the scene's meshes and environment by their canonical copies.
    pub fn intern(&self, scene: &mut Scene) {
        for o in &mut scene.objects {
            o.mesh = canonical(&self.meshes, mesh_hash(&o.mesh), &o.mesh);
        }
        if let Ambient::FilteredCubemap { environment, .. } = &mut scene.ambient {
            *environment = canonical(
                &self.environments,
                environment_hash(environment),
                environment,
            );
        }
    }

    /// Distinct meshes that some scene still holds.
    pub fn mesh_count(&self) -> usize {
        let t = self.meshes.lock().unwrap_or_else(|p| p.into_inner());
        t.values()
            .flatten()
            .filter(|m| m.strong_count() > 0)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_meshes_share_one_arc() {
        let mut a = crate::scene::default_scene();
        let mut b = crate::scene::default_scene();
        // Different allocations of the same sphere and plane.
        b.objects[1].mesh = Arc::new(Mesh::sphere(64, 32));
        let i = Interner::default();
        i.intern(&mut a);
        i.intern(&mut b);
        for (x, y) in a.objects.iter().zip(&b.objects) {
            assert!(Arc::ptr_eq(&x.mesh, &y.mesh));
        }
        assert_eq!(i.mesh_count(), 2);
        let mut c = crate::scene::default_scene();
        c.objects[1].mesh = Arc::new(Mesh::sphere(8, 4));
        i.intern(&mut c);
        assert_eq!(i.mesh_count(), 3);
        // Held weakly: once no scene holds a mesh, the interner lets it go.
        drop(c);
        assert_eq!(i.mesh_count(), 2);
        drop((a, b));
        assert_eq!(i.mesh_count(), 0);
    }

    #[test]
    fn a_dropped_mesh_is_not_handed_out_again_and_its_bucket_is_pruned() {
        let i = Interner::default();
        let mut a = crate::scene::default_scene();
        i.intern(&mut a);
        drop(a);
        let mut b = crate::scene::default_scene();
        let fresh = Arc::as_ptr(&b.objects[1].mesh);
        i.intern(&mut b);
        // The new scene keeps its own copy (nothing equal is alive), and the dead entry is gone.
        assert_eq!(Arc::as_ptr(&b.objects[1].mesh), fresh);
        let t = i.meshes.lock().unwrap();
        assert_eq!(t.values().map(Vec::len).sum::<usize>(), 2);
    }
}
