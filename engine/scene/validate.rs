//! Checks a scene as written ([`SceneSpec`], from TOML or the builder) and turns it into a
//! [`SceneDesc`]: defaults applied, every value checked with the field it came from, no file
//! read. The `[ambient]` table checks itself (`ambient_table.rs`).
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::check::{
    color, finite, light_count, missing_camera, non_negative, only_fields, positive, required,
    unit, vec3, Ctx,
};
use super::placement::object_transform;
use super::schema::{
    CameraSpec, LightSpec, MaterialSpec, ObjectSpec, OutputSpec, ScaleSpec, SceneSpec,
};
use super::{
    AmbientDesc, Camera, Light, Material, MeshSource, PlacedObject, Projection, SceneDesc,
    SceneError, Shape, MAX_IMAGE_SIZE,
};

/// Checks `spec`, named `file` in errors; relative paths are kept, to resolve against
/// `base_dir`.
pub(super) fn scene_desc(
    spec: &SceneSpec,
    file: &Path,
    base_dir: &Path,
) -> Result<SceneDesc, SceneError> {
    let ctx = Ctx { file };
    let (width, height, background) = output(&ctx, spec.output.as_ref())?;
    let lights = spec
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(&ctx, &format!("lights[{i}]"), l))
        .collect::<Result<Vec<_>, _>>()?;
    let objects = spec
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| object(&ctx, &format!("objects[{i}]"), o))
        .collect::<Result<Vec<_>, _>>()?;
    light_count(&ctx, lights.len())?;
    let camera = match &spec.camera {
        Some(c) => Some(camera(&ctx, c)?),
        // Only a glTF object can still supply one.
        None if !objects
            .iter()
            .any(|o| matches!(o.mesh, MeshSource::Gltf(_))) =>
        {
            return Err(missing_camera(&ctx))
        }
        None => None,
    };
    let ambient = match &spec.ambient {
        Some(a) => a.desc(&ctx)?,
        None => AmbientDesc::None,
    };
    Ok(SceneDesc {
        file: file.to_path_buf(),
        base_dir: base_dir.to_path_buf(),
        width,
        height,
        background,
        camera,
        objects,
        lights,
        ambient,
    })
}

fn output(ctx: &Ctx, spec: Option<&OutputSpec>) -> Result<(u32, u32, Vec3), SceneError> {
    let size = |name: &str, v: Option<i64>, default: u32| -> Result<u32, SceneError> {
        match v {
            None => Ok(default),
            Some(v) if (1..=MAX_IMAGE_SIZE).contains(&v) => Ok(v as u32),
            Some(v) => Err(ctx.err(
                format!("output.{name}"),
                format!("must be between 1 and {MAX_IMAGE_SIZE} pixels (got {v})"),
            )),
        }
    };
    let Some(spec) = spec else {
        return Ok((1280, 720, Vec3::ZERO));
    };
    let width = size("width", spec.width, 1280)?;
    let height = size("height", spec.height, 720)?;
    let background = match spec.background {
        Some(b) => color(ctx, "output.background", b)?,
        None => Vec3::ZERO,
    };
    Ok((width, height, background))
}

fn camera(ctx: &Ctx, c: &CameraSpec) -> Result<Camera, SceneError> {
    let present = [
        ("fov_y_degrees", c.fov_y_degrees.is_some()),
        ("half_height", c.half_height.is_some()),
    ];
    let projection = match c.projection.as_str() {
        "perspective" => {
            only_fields(
                ctx,
                "camera",
                &present,
                &["fov_y_degrees"],
                "a perspective camera",
            )?;
            let fov = required(ctx, "camera.fov_y_degrees", c.fov_y_degrees)?;
            let fov = finite(ctx, "camera.fov_y_degrees", fov)?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(ctx.err(
                    "camera.fov_y_degrees",
                    format!("must be between 0 and 180 degrees, exclusive (got {fov})"),
                ));
            }
            Projection::Perspective {
                fov_y: fov.to_radians(),
            }
        }
        "orthographic" => {
            only_fields(
                ctx,
                "camera",
                &present,
                &["half_height"],
                "an orthographic camera",
            )?;
            let h = required(ctx, "camera.half_height", c.half_height)?;
            Projection::Orthographic {
                half_height: positive(ctx, "camera.half_height", h)?,
            }
        }
        other => {
            return Err(ctx.err(
                "camera.projection",
                format!("unknown projection \"{other}\" (expected perspective or orthographic)"),
            ))
        }
    };
    let near = positive(ctx, "camera.near", c.near.unwrap_or(0.1))?;
    let far = finite(ctx, "camera.far", c.far.unwrap_or(100.0))?;
    if far <= near {
        return Err(ctx.err(
            "camera.far",
            format!("must be > near (got far = {far}, near = {near})"),
        ));
    }
    let position = vec3(ctx, "camera.position", c.position)?;
    let target = vec3(ctx, "camera.target", c.target)?;
    let up = vec3(ctx, "camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
    // In f64: tiny (1e-30) or huge (1e30) vectors are valid directions.
    let forward = target.as_dvec3() - position.as_dvec3();
    if forward == glam::DVec3::ZERO {
        return Err(ctx.err("camera.target", "must differ from camera.position"));
    }
    let up64 = up.as_dvec3().normalize_or_zero();
    if forward.normalize().cross(up64).length() < 1e-6 {
        return Err(ctx.err(
            "camera.up",
            "must be nonzero and not parallel to the view direction (target − position)",
        ));
    }
    Ok(Camera {
        position,
        target,
        up: up64.as_vec3(),
        projection,
        near,
        far,
    })
}

fn object(ctx: &Ctx, field: &str, o: &ObjectSpec) -> Result<PlacedObject, SceneError> {
    let mesh = mesh_source(ctx, field, o)?;
    let transform = transform(ctx, field, o)?;
    let material = match &o.material {
        Some(m) => Some(material(ctx, &format!("{field}.material"), m)?),
        None => None,
    };
    Ok(PlacedObject {
        name: o.name.clone(),
        mesh,
        transform,
        material,
        two_sided: o.two_sided,
    })
}

/// The mesh an object names; checks `segments`/`rings`.
fn mesh_source(ctx: &Ctx, field: &str, o: &ObjectSpec) -> Result<MeshSource, SceneError> {
    let present = [
        ("segments", o.segments.is_some()),
        ("rings", o.rings.is_some()),
    ];
    let not_a_sphere = |what: &str| {
        only_fields(
            ctx,
            field,
            &present,
            &[],
            &format!("{what} (segments and rings are for spheres)"),
        )
    };
    match o.mesh.as_str() {
        "sphere" => Ok(MeshSource::Builtin(Shape::Sphere {
            segments: count(ctx, &format!("{field}.segments"), o.segments, 64, 3)?,
            rings: count(ctx, &format!("{field}.rings"), o.rings, 32, 2)?,
        })),
        "cube" => not_a_sphere("a cube or plane mesh").map(|()| MeshSource::Builtin(Shape::Cube)),
        "plane" => not_a_sphere("a cube or plane mesh").map(|()| MeshSource::Builtin(Shape::Plane)),
        path if is_gltf_path(path) => {
            not_a_sphere("a glTF mesh").map(|()| MeshSource::Gltf(PathBuf::from(path)))
        }
        other => Err(ctx.err(
            format!("{field}.mesh"),
            format!("unknown mesh \"{other}\" (expected sphere, cube, plane or a .gltf/.glb path)"),
        )),
    }
}

fn is_gltf_path(path: &str) -> bool {
    let lower = path.to_ascii_lowercase();
    lower.ends_with(".gltf") || lower.ends_with(".glb")
}

/// An optional integer count with a default and a minimum (sphere tessellation).
fn count(
    ctx: &Ctx,
    field: &str,
    v: Option<i64>,
    default: u32,
    min: i64,
) -> Result<u32, SceneError> {
    const MAX: i64 = 4096;
    match v {
        None => Ok(default),
        Some(v) if (min..=MAX).contains(&v) => Ok(v as u32),
        Some(v) => Err(ctx.err(field, format!("must be between {min} and {MAX} (got {v})"))),
    }
}

fn transform(ctx: &Ctx, field: &str, o: &ObjectSpec) -> Result<glam::Mat4, SceneError> {
    let translation = vec3(
        ctx,
        &format!("{field}.translation"),
        o.translation.unwrap_or([0.0; 3]),
    )?;
    let rotation = vec3(
        ctx,
        &format!("{field}.rotation_degrees"),
        o.rotation_degrees.unwrap_or([0.0; 3]),
    )?;
    let scale_field = format!("{field}.scale");
    let scale = match o.scale {
        None => Vec3::ONE,
        Some(ScaleSpec::Uniform(s)) => Vec3::splat(finite(ctx, &scale_field, s)?),
        Some(ScaleSpec::Vector(v)) => vec3(ctx, &scale_field, v)?,
    };
    if scale.cmpeq(Vec3::ZERO).any() {
        return Err(ctx.err(
            scale_field,
            format!("must be nonzero in every axis (got {scale})"),
        ));
    }
    Ok(object_transform(translation, rotation, scale))
}

fn material(ctx: &Ctx, field: &str, m: &MaterialSpec) -> Result<Material, SceneError> {
    let d = Material::default();
    let col = |name: &str, v: Option<[f32; 3]>, default: Vec3| match v {
        Some(v) => color(ctx, &format!("{field}.{name}"), v),
        None => Ok(default),
    };
    Ok(Material {
        diffuse: col("diffuse", m.diffuse, d.diffuse)?,
        specular: col("specular", m.specular, d.specular)?,
        // γ = 0 is allowed (conventions.md): the lobe is the indicator of ω_r·r > 0.
        shininess: non_negative(
            ctx,
            &format!("{field}.shininess"),
            m.shininess.unwrap_or(d.shininess),
        )?,
        emission: col("emission", m.emission, d.emission)?,
        ambient: match m.ambient {
            Some(a) => Some(color(ctx, &format!("{field}.ambient"), a)?),
            None => None,
        },
    })
}

fn light(ctx: &Ctx, field: &str, l: &LightSpec) -> Result<Light, SceneError> {
    let present = [
        ("direction", l.direction.is_some()),
        ("position", l.position.is_some()),
        ("distance", l.distance.is_some()),
        ("decay", l.decay.is_some()),
        ("cone_inner", l.cone_inner.is_some()),
        ("cone_outer", l.cone_outer.is_some()),
    ];
    let f = |name: &str| format!("{field}.{name}");
    let color = color(ctx, &f("color"), required(ctx, &f("color"), l.color)?)?;
    let unit_dir = || {
        unit(
            ctx,
            &f("direction"),
            required(ctx, &f("direction"), l.direction)?,
        )
    };
    let position = || {
        vec3(
            ctx,
            &f("position"),
            required(ctx, &f("position"), l.position)?,
        )
    };
    let distance = || positive(ctx, &f("distance"), l.distance.unwrap_or(1.0));
    let decay = || non_negative(ctx, &f("decay"), l.decay.unwrap_or(2.0));
    match l.kind.as_str() {
        "directional" => {
            only_fields(ctx, field, &present, &["direction"], "a directional light")?;
            Ok(Light::Directional {
                color,
                direction: unit_dir()?,
            })
        }
        "point" => {
            only_fields(
                ctx,
                field,
                &present,
                &["position", "distance", "decay"],
                "a point light",
            )?;
            Ok(Light::Point {
                color,
                position: position()?,
                distance: distance()?,
                decay: decay()?,
            })
        }
        "spot" => {
            let (cos_inner, cos_outer) = cone(ctx, field, l)?;
            Ok(Light::Spot {
                color,
                position: position()?,
                direction: unit_dir()?,
                distance: distance()?,
                decay: decay()?,
                cos_inner,
                cos_outer,
            })
        }
        other => Err(ctx.err(
            f("type"),
            format!("unknown light type \"{other}\" (expected directional, point or spot)"),
        )),
    }
}

/// Spot cone half-angles (degrees) → `(c_in, c_out)` = their cosines, requiring
/// `0 ≤ inner < outer < 90` so that `c_in > c_out`.
fn cone(ctx: &Ctx, field: &str, l: &LightSpec) -> Result<(f32, f32), SceneError> {
    let f = |name: &str| format!("{field}.{name}");
    let inner = finite(
        ctx,
        &f("cone_inner"),
        required(ctx, &f("cone_inner"), l.cone_inner)?,
    )?;
    let outer = finite(
        ctx,
        &f("cone_outer"),
        required(ctx, &f("cone_outer"), l.cone_outer)?,
    )?;
    if !(0.0..90.0).contains(&inner) {
        return Err(ctx.err(
            f("cone_inner"),
            format!("must be in [0, 90) degrees (got {inner})"),
        ));
    }
    if !(outer > 0.0 && outer < 90.0) {
        return Err(ctx.err(
            f("cone_outer"),
            format!("must be in (0, 90) degrees (got {outer})"),
        ));
    }
    // Cosines in f64; when the angles are so close (e.g. 1e-6° apart) that their f32 cosines
    // coincide, c_out is one f32 step below c_in: the cone's edge becomes a step, the limit
    // of inner → outer.
    let (c_in64, c_out64) = (
        (inner as f64).to_radians().cos(),
        (outer as f64).to_radians().cos(),
    );
    let c_in = c_in64 as f32;
    let mut c_out = c_out64 as f32;
    if c_in64 > c_out64 && c_out >= c_in {
        c_out = f32::from_bits(c_in.to_bits() - 1);
    }
    if c_in <= c_out {
        return Err(ctx.err(
            f("cone_inner"),
            format!(
                "cone_inner must be < cone_outer, i.e. c_in > c_out (got cone_inner = {inner}°, \
                 cone_outer = {outer}°: c_in = {c_in}, c_out = {c_out})"
            ),
        ));
    }
    Ok((c_in, c_out))
}
