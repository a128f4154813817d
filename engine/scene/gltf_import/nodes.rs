//! The node walk: the [`Importer`] visits the scene's root nodes and their descendants
//! (iteratively, with world transforms `parent · local`) and collects the [`GltfScene`]:
//! one [`Object`] per triangle primitive of a mesh node (its mesh converted once per
//! primitive and shared), the `KHR_lights_punctual` lights and the first camera.
//!
//! Invariants: the hierarchy is checked ([`check_hierarchy`]) before the walk; at most
//! [`MAX_NODE_VISITS`] node instances are visited; a node whose world transform mirrors
//! (negative determinant) draws its triangles with reversed winding, so front faces stay
//! counter-clockwise.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};

use super::accessors::Asset;
use super::hierarchy::check_hierarchy;
use super::primitives::{primitive_mesh, reversed_winding};
use super::{cameras, lights, materials};
use crate::scene::{Camera, Light, Mesh, Object, SceneError};

/// What a glTF file contributes to a scene. Transforms and positions are in the glTF's
/// world space (its scene root), metres.
#[derive(Clone, Debug)]
pub struct GltfScene {
    /// One object per triangle primitive of every mesh node.
    pub objects: Vec<Object>,
    /// `KHR_lights_punctual` lights, placed by their nodes.
    pub lights: Vec<Light>,
    /// The first camera in traversal order, if any.
    pub camera: Option<Camera>,
}

/// Largest number of node instances visited (guards DAGs that explode combinatorially).
const MAX_NODE_VISITS: usize = 1 << 20;

/// Walks the nodes of one [`Asset`] and collects what they contribute.
pub(super) struct Importer<'a> {
    asset: &'a Asset<'a>,
    meshes: HashMap<(usize, usize), Option<Arc<Mesh>>>,
    out: GltfScene,
}

impl<'a> Importer<'a> {
    pub(super) fn new(asset: &'a Asset<'a>) -> Self {
        Importer {
            asset,
            meshes: HashMap::new(),
            out: GltfScene {
                objects: Vec::new(),
                lights: Vec::new(),
                camera: None,
            },
        }
    }

    /// Checks the hierarchy, then walks it from the root nodes.
    pub(super) fn run(mut self) -> Result<GltfScene, SceneError> {
        check_hierarchy(self.asset)?;
        enum Step {
            Enter(usize, Mat4),
            Exit(usize),
        }
        let root = &self.asset.root;
        let mut stack: Vec<Step> = self
            .root_nodes()?
            .into_iter()
            .rev()
            .map(|n| Step::Enter(n, Mat4::IDENTITY))
            .collect();
        let mut on_path = vec![false; root.nodes.len()];
        let mut visits = 0usize;
        while let Some(step) = stack.pop() {
            let (n, parent) = match step {
                Step::Exit(n) => {
                    on_path[n] = false;
                    continue;
                }
                Step::Enter(n, parent) => (n, parent),
            };
            let field = format!("nodes[{n}]");
            let node = root
                .nodes
                .get(n)
                .ok_or_else(|| self.asset.err(&field, "node does not exist"))?;
            if on_path[n] {
                return Err(self.asset.err(
                    format!("{field}.children"),
                    format!("the node hierarchy has a cycle: nodes[{n}] is its own ancestor"),
                ));
            }
            visits += 1;
            if visits > MAX_NODE_VISITS {
                return Err(self
                    .asset
                    .err("nodes", "too many node instances (over 2^20)"));
            }
            let world = parent * self.local_transform(node, &field)?;
            self.visit(n, node, world)?;
            on_path[n] = true;
            stack.push(Step::Exit(n));
            for child in node.children.iter().flatten().rev() {
                stack.push(Step::Enter(child.value(), world));
            }
        }
        Ok(self.out)
    }

    /// The scene's root nodes: the default scene, else scene 0, else every node that is
    /// nobody's child.
    fn root_nodes(&self) -> Result<Vec<usize>, SceneError> {
        let root = &self.asset.root;
        let scene = match root.scene {
            Some(s) => Some(root.scenes.get(s.value()).ok_or_else(|| {
                self.asset
                    .err("scene", format!("scenes[{}] does not exist", s.value()))
            })?),
            None => root.scenes.first(),
        };
        if let Some(scene) = scene {
            return Ok(scene.nodes.iter().map(|n| n.value()).collect());
        }
        let mut is_child = vec![false; root.nodes.len()];
        for c in root.nodes.iter().flat_map(|n| n.children.iter().flatten()) {
            if let Some(flag) = is_child.get_mut(c.value()) {
                *flag = true;
            }
        }
        Ok((0..root.nodes.len()).filter(|&i| !is_child[i]).collect())
    }

    /// `node`'s local transform (`matrix`, else `T·R·S`), checked to be finite.
    fn local_transform(
        &self,
        node: &gltf::json::scene::Node,
        field: &str,
    ) -> Result<Mat4, SceneError> {
        let m = if let Some(m) = node.matrix {
            Mat4::from_cols_array(&m)
        } else {
            let t = Vec3::from_array(node.translation.unwrap_or([0.0; 3]));
            let s = Vec3::from_array(node.scale.unwrap_or([1.0; 3]));
            let q = node
                .rotation
                .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0));
            if !q.is_finite() || q.length_squared() == 0.0 {
                return Err(self.asset.err(
                    format!("{field}.rotation"),
                    format!("invalid quaternion {q}"),
                ));
            }
            Mat4::from_scale_rotation_translation(s, q.normalize(), t)
        };
        if !m.is_finite() {
            return Err(self.asset.err(field, "transform is not finite"));
        }
        Ok(m)
    }

    /// Adds node `n`'s mesh primitives, camera and light, placed by its `world` transform.
    fn visit(
        &mut self,
        n: usize,
        node: &gltf::json::scene::Node,
        world: Mat4,
    ) -> Result<(), SceneError> {
        let root = &self.asset.root;
        if let Some(mi) = node.mesh {
            let mi = mi.value();
            let mesh = root.meshes.get(mi).ok_or_else(|| {
                self.asset.err(
                    format!("nodes[{n}].mesh"),
                    format!("meshes[{mi}] does not exist"),
                )
            })?;
            let node_name = node.name.clone().unwrap_or_else(|| format!("nodes[{n}]"));
            let mesh_name = mesh.name.clone().unwrap_or_else(|| format!("meshes[{mi}]"));
            for (pj, prim) in mesh.primitives.iter().enumerate() {
                let Some(m) = self.mesh(mi, pj, prim)? else {
                    continue;
                };
                // glTF: a negative determinant makes the front faces clockwise; the engine's
                // are counter-clockwise, so a mirrored node draws its triangles reversed.
                let m = if world.determinant() < 0.0 {
                    Arc::new(reversed_winding(&m))
                } else {
                    m
                };
                let material_index = prim.material.map(|i| i.value());
                let material = materials::material(self.asset, material_index)?;
                // glTF: a primitive without a material uses the default one, single-sided.
                let two_sided = material_index
                    .and_then(|i| root.materials.get(i))
                    .is_some_and(|m| m.double_sided);
                self.out.objects.push(Object {
                    name: format!("{node_name}/{mesh_name}/{pj}"),
                    mesh: m,
                    transform: world,
                    material,
                    two_sided,
                });
            }
        }
        if let Some(ci) = node.camera {
            if self.out.camera.is_none() {
                self.out.camera = Some(cameras::camera(self.asset, ci.value(), n, world)?);
            }
        }
        let light = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map(|l| l.light.value());
        if let Some(li) = light {
            let l = lights::light(self.asset, li, world)?;
            self.out.lights.push(l);
        }
        Ok(())
    }

    /// Primitive `pj` of mesh `mi`, converted once and shared between the nodes using it.
    fn mesh(
        &mut self,
        mi: usize,
        pj: usize,
        prim: &gltf::json::mesh::Primitive,
    ) -> Result<Option<Arc<Mesh>>, SceneError> {
        if let Some(m) = self.meshes.get(&(mi, pj)) {
            return Ok(m.clone());
        }
        let field = format!("meshes[{mi}].primitives[{pj}]");
        let m = primitive_mesh(self.asset, prim, &field)?.map(Arc::new);
        self.meshes.insert((mi, pj), m.clone());
        Ok(m)
    }
}
