//! [`SceneDesc`] → [`Scene`]: the step that reads files and computes. It builds the built-in
//! meshes (identical ones shared), loads each glTF file once and places its content, loads
//! environments, fits ambient models and runs the `auto` search. Errors name the scene file
//! and the field that named the file (`objects[2].mesh`, `ambient.environment`).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::ambient_table::Key;
use super::check::{light_count, missing_camera, Ctx};
use super::gltf_import::{self, GltfScene};
use super::placement::place_gltf;
use super::{
    read_scene, Ambient, AmbientDesc, Mesh, MeshSource, Object, ProbeBake, ProbeSearch, ProbesDesc,
    Scene, SceneDesc, SceneError, Shape,
};
use crate::lighting::Environment;
use crate::lighting::{auto, fit, volume_file, AmbientKind, AmbientModel};

/// Reads the scene file at `path` and resolves it: [`read_scene`], then
/// [`SceneDesc::resolve`].
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    read_scene(path)?.resolve()
}

impl SceneDesc {
    /// Loads what the description names (glTF files, environments, cost tables, relative to
    /// [`SceneDesc::base_dir`]), fits the ambient model or runs the `auto` search, and returns
    /// the scene ready to render.
    pub fn resolve(&self) -> Result<Scene, SceneError> {
        let ctx = Ctx { file: &self.file };
        let mut lights = self.lights.clone();
        let mut objects = Vec::new();
        let mut gltf_camera = None;
        let mut gltf_cache: HashMap<PathBuf, Arc<GltfScene>> = HashMap::new();
        let mut builtin_cache: HashMap<Shape, Arc<Mesh>> = HashMap::new();
        for (i, o) in self.objects.iter().enumerate() {
            let field = format!("objects[{i}]");
            let file = match &o.mesh {
                MeshSource::Gltf(file) => file,
                MeshSource::Builtin(shape) => {
                    // Identical shapes share one mesh, so a scene of many spheres uploads one.
                    let mesh = builtin_cache
                        .entry(*shape)
                        .or_insert_with(|| Arc::new(shape.mesh()))
                        .clone();
                    objects.push(Object {
                        name: o.name.clone().unwrap_or_else(|| shape.name().to_string()),
                        mesh,
                        transform: o.transform,
                        material: o.material.unwrap_or_default(),
                        // The plane is an open surface: two-sided unless the file says
                        // otherwise.
                        two_sided: o.two_sided.unwrap_or(*shape == Shape::Plane),
                    });
                    continue;
                }
            };
            let path = self.base_dir.join(file);
            let gltf = match gltf_cache.get(&path) {
                Some(g) => g.clone(),
                None => {
                    let g = Arc::new(
                        gltf_import::load_gltf(&path)
                            .map_err(|e| e.within(&self.file, format!("{field}.mesh")))?,
                    );
                    gltf_cache.insert(path, g.clone());
                    g
                }
            };
            if gltf.objects.is_empty() {
                log::warn!(
                    "{}: {field}.mesh: \"{}\" has no triangle geometry to draw",
                    self.file.display(),
                    file.display()
                );
            }
            let placed = place_gltf(
                &gltf,
                o.name.as_deref(),
                o.transform,
                o.material,
                o.two_sided,
            );
            objects.extend(placed.objects);
            lights.extend(placed.lights);
            gltf_camera = gltf_camera.or(placed.camera);
        }
        light_count(&ctx, lights.len())?;
        let camera = self
            .camera
            .or(gltf_camera)
            .ok_or_else(|| missing_camera(&ctx))?;
        let (ambient, ambient_auto) = self.resolve_ambient(&ctx)?;
        Ok(Scene {
            width: self.width,
            height: self.height,
            camera,
            objects,
            lights,
            ambient,
            background: self.background,
            ambient_auto,
        })
    }

    /// The ambient term: explicit models as given; environments loaded, filtered (cubemap),
    /// fitted (with [`fit::fit_model`]'s default options) or searched (`auto`).
    fn resolve_ambient(
        &self,
        ctx: &Ctx,
    ) -> Result<(Ambient, Option<Arc<auto::AutoChoice>>), SceneError> {
        let model = |m: AmbientModel| Ok((Ambient::Model(m), None));
        match &self.ambient {
            AmbientDesc::None => model(AmbientModel::None),
            AmbientDesc::Constant { color } => model(AmbientModel::Constant { color: *color }),
            AmbientDesc::Hemispheric {
                sky,
                ground,
                direction,
            } => model(AmbientModel::Hemispheric {
                sky: *sky,
                ground: *ground,
                direction: *direction,
            }),
            AmbientDesc::Sh4(c) => model(AmbientModel::Sh4(*c)),
            AmbientDesc::Sh9(c) => model(AmbientModel::Sh9(*c)),
            AmbientDesc::SixDirection(c) => model(AmbientModel::SixDirection(*c)),
            AmbientDesc::Cubemap {
                environment,
                resolution,
            } => {
                let (env, _) = self.environment(ctx, environment)?;
                Ok((
                    Ambient::FilteredCubemap {
                        environment: Arc::new(env),
                        resolution: *resolution,
                    },
                    None,
                ))
            }
            AmbientDesc::Fitted { kind, environment } => {
                let (env, path) = self.environment(ctx, environment)?;
                let fitted =
                    fit::fit_model(&env, *kind, &fit::FitOptions::default()).map_err(|e| {
                        ctx.err(Key::Environment.field(), format!("{}: {e}", path.display()))
                    })?;
                model(fitted)
            }
            AmbientDesc::AutoProbes { probes, max_error } => Ok((
                Ambient::Bake(Arc::new(ProbeBake {
                    kind: AmbientKind::Sh9,
                    search: Some(ProbeSearch {
                        max_error: *max_error,
                        file: self.file.clone(),
                    }),
                    ..self.probe_bake(ctx, AmbientKind::Sh9, probes)?
                })),
                None,
            )),
            AmbientDesc::Probes { kind, probes } => match &probes.file {
                None => Ok((
                    Ambient::Bake(Arc::new(self.probe_bake(ctx, *kind, probes)?)),
                    None,
                )),
                Some(file) => {
                    let path = self.base_dir.join(file);
                    let field = "ambient.probes.file";
                    let baked = volume_file::read(&path)
                        .map_err(|e| ctx.err(field, format!("{}: {e}", path.display())))?;
                    let volume = baked.volume;
                    if volume.kind() != *kind {
                        return Err(ctx.err(
                            field,
                            format!(
                                "{} holds a \"{}\" volume, the scene asks for \"{}\"",
                                path.display(),
                                volume.kind().name(),
                                kind.name()
                            ),
                        ));
                    }
                    if volume.grid != probes.grid {
                        let g = volume.grid;
                        return Err(ctx.err(
                            field,
                            format!(
                                "{} was baked for min {:?}, max {:?}, counts {:?}; the scene \
                                 says min {:?}, max {:?}, counts {:?}",
                                path.display(),
                                g.min.to_array(),
                                g.max.to_array(),
                                g.counts,
                                probes.grid.min.to_array(),
                                probes.grid.max.to_array(),
                                probes.grid.counts
                            ),
                        ));
                    }
                    Ok((Ambient::Volume(Arc::new(volume)), None))
                }
            },
            AmbientDesc::Auto {
                environment,
                max_error,
                costs,
            } => {
                let costs = match costs {
                    Some(c) => auto::CostTable::load(&self.base_dir.join(c))
                        .map_err(|e| ctx.err(Key::Costs.field(), e.to_string()))?,
                    None => auto::CostTable::Static,
                };
                let (env, path) = self.environment(ctx, environment)?;
                let choice = auto::choose(&env, *max_error, &costs).map_err(|e| {
                    ctx.err(Key::MaxError.field(), format!("{}: {e}", path.display()))
                })?;
                // An exact cubemap setting stays an environment for the renderer to filter (as
                // `model = "cubemap"`); every other setting is its fitted model.
                let ambient = match choice.setting {
                    auto::Setting::Cubemap(resolution) => Ambient::FilteredCubemap {
                        environment: Arc::new(env),
                        resolution,
                    },
                    _ => Ambient::Model(choice.winner().fitted.clone()),
                };
                Ok((ambient, Some(Arc::new(choice))))
            }
        }
    }

    /// The bake of `probes` for model `kind`, its environment (if any) loaded at the capture's
    /// face size.
    fn probe_bake(
        &self,
        ctx: &Ctx,
        kind: AmbientKind,
        probes: &ProbesDesc,
    ) -> Result<ProbeBake, SceneError> {
        let environment = match &probes.environment {
            Some(file) => {
                let path = self.base_dir.join(file);
                let image = crate::lighting::io::load(&path)
                    .map_err(|e| ctx.err(Key::Environment.field(), e.to_string()))?;
                Some(Arc::new(image.to_cubemap(probes.resolution)))
            }
            None => None,
        };
        Ok(ProbeBake {
            kind,
            grid: probes.grid,
            resolution: probes.resolution,
            bounces: probes.bounces,
            environment,
            search: None,
        })
    }

    /// Loads the environment image `file` (relative to [`SceneDesc::base_dir`]), with its path.
    fn environment(&self, ctx: &Ctx, file: &Path) -> Result<(Environment, PathBuf), SceneError> {
        let path = self.base_dir.join(file);
        let env = crate::lighting::io::load(&path)
            .map_err(|e| ctx.err(Key::Environment.field(), e.to_string()))?
            .into_environment();
        Ok((env, path))
    }
}
