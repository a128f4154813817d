#version 450
// Forward pass, fragment stage: the lecture's equation, unclamped (a display target clamps on
// write; float targets keep HDR values). Alpha = 1 marks covered pixels. Two-sided meshes are
// shaded with the normal turned toward the viewer on back faces (one-sided ones are culled).
//
// `default` is the uber variant (everything decided at run time). The specialized variants
// fix the ambient model, the light set, the specular and emission terms and the projection
// (see include/features.glsl); engine/render/features.rs picks one from the scene and falls
// back to the uber variant for a light set not listed here. They take the ambient's
// parameters, and (switched per pipeline) the material and the lights, as specialization
// constants (include/ambient_spec.glsl, include/draw_spec.glsl). `floor` writes a constant: the
// cost of rasterization alone, for benchmarks.
// @variants AMBIENT_MODEL=0|1|2|3|4|5|6 LIGHT_SET=-|0|100|200|10|20|1|2|110|101|11 SPECULAR=0|1 EMISSION=0|1 ORTHOGRAPHIC=0|1
// Probe volumes (AMBIENT_VOLUME, include/volume.glsl): l_A(x, n) blended from the eight
// probes around the shaded point; the grid models only (a hemispheric volume is stored and
// evaluated in its SH4 form). `uber_volume` decides the model at run time. They unroll the
// light loop for no light and one directional or point light (llvmpipe pays for the generic
// loop about as much as for the volume's fetches, measured) and leave the projection to run
// time: 80 variants.
// @variants AMBIENT_VOLUME=1 AMBIENT_MODEL=1|2|3|4|6 LIGHT_SET=-|0|100|10 SPECULAR=0|1 EMISSION=0|1
// @variant floor FLOOR=1
// @variant uber_volume AMBIENT_VOLUME=1
#include "features.glsl"
#include "layout.glsl"
#include "draw.glsl"
#ifdef AMBIENT_VOLUME
#include "volume.glsl"
#endif
#include "ambient_bindings.glsl"
#ifdef LIGHT_SET
// Lights in the set (its digits' sum; the preprocessor has no division).
#if LIGHT_SET == 0
#define LIGHT_COUNT 0
#elif LIGHT_SET == 100 || LIGHT_SET == 10 || LIGHT_SET == 1
#define LIGHT_COUNT 1
#else
#define LIGHT_COUNT 2
#endif
#endif
#ifdef AMBIENT_MODEL
#include "draw_spec.glsl"
#endif
#include "direct.glsl"

layout(location = 0) in vec3 v_to_camera; // camera − x (forward.vert)
layout(location = 1) in vec3 v_world_normal;

layout(location = 0) out vec4 out_color;

#ifdef LIGHT_SET
const uint DIR_LIGHTS = uint(LIGHT_SET) / 100u;
const uint POINT_LIGHTS = (uint(LIGHT_SET) / 10u) % 10u;
const uint SPOT_LIGHTS = uint(LIGHT_SET) % 10u;
#endif

#ifdef FLOOR
void main() {
    out_color = vec4(object.material.diffuse_shininess.xyz, 1.0);
}
#else
void main() {
    vec3 n = unit_vector(v_world_normal);
    n = gl_FrontFacing ? n : -n;
    vec3 x = frame.camera_position - v_to_camera; // folded away where unused
#if !SPECULAR
    vec3 w_r = vec3(0.0); // unused: no specular term
#else
#ifdef ORTHOGRAPHIC
#if ORTHOGRAPHIC
    vec3 w_r = -frame.camera_forward;
#else
    vec3 w_r = unit_vector(v_to_camera);
#endif
#else
    vec3 w_r = frame.projection_kind == PROJECTION_ORTHOGRAPHIC
        ? -frame.camera_forward
        : unit_vector(v_to_camera);
#endif
#endif
#ifdef AMBIENT_MODEL
    Material material = draw_material();
#else
    Material material = object.material;
#endif
    vec3 m_d = material.diffuse_shininess.xyz;
    vec3 m_s = material.specular.xyz;
    float gamma = material.diffuse_shininess.w;
    vec3 c = vec3(0.0);
#ifdef LIGHT_SET
    for (uint i = 0u; i < DIR_LIGHTS; i++) {
        c += directional_light(draw_light(i), n, w_r, m_d, m_s, gamma);
    }
    for (uint i = 0u; i < POINT_LIGHTS; i++) {
        c += point_light(draw_light(DIR_LIGHTS + i), x, n, w_r, m_d, m_s, gamma);
    }
    for (uint i = 0u; i < SPOT_LIGHTS; i++) {
        c += spot_light(draw_light(DIR_LIGHTS + POINT_LIGHTS + i), x, n, w_r, m_d, m_s, gamma);
    }
#else
    for (uint i = 0u; i < frame.light_count; i++) {
        c += direct_light(frame.lights[i], x, n, w_r, m_d, m_s, gamma);
    }
#endif
#ifdef AMBIENT_VOLUME
    volume_blend(x);
#ifdef AMBIENT_MODEL
#if AMBIENT_MODEL == 2
    c += max(ambient_sh4(n), vec3(0.0)) * material.ambient.xyz;
#else
    c += ambient_fixed(n) * material.ambient.xyz;
#endif
#else
    uint model = frame.ambient_model == AMBIENT_HEMISPHERIC ? AMBIENT_SH4 : frame.ambient_model;
    c += ambient_radiance(model, n) * material.ambient.xyz;
#endif
#else
#ifdef AMBIENT_MODEL
#if AMBIENT_MODEL != 0
    c += ambient_fixed(n) * material.ambient.xyz;
#endif
#else
    c += ambient_radiance(frame.ambient_model, n) * material.ambient.xyz;
#endif
#endif
#if EMISSION
    c += material.emission.xyz;
#endif
    out_color = vec4(min(c, vec3(RADIANCE_MAX)), 1.0);
}
#endif
