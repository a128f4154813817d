#version 450
// Forward pass, fragment stage: the lecture's equation, unclamped (the display clamp happens at
// PNG encoding; float outputs keep HDR values). Alpha = 1 marks covered pixels.
// @variant ambient_none AMBIENT_MODEL=0u
// @variant ambient_constant AMBIENT_MODEL=1u
// @variant ambient_hemispheric AMBIENT_MODEL=2u
// @variant ambient_sh4 AMBIENT_MODEL=3u
// @variant ambient_sh9 AMBIENT_MODEL=4u
// @variant ambient_cubemap AMBIENT_MODEL=5u
// @variant ambient_six_direction AMBIENT_MODEL=6u
#include "layout.glsl"
#include "draw.glsl"
#include "ambient.glsl"
#include "direct.glsl"

layout(location = 0) in vec3 v_world_position;
layout(location = 1) in vec3 v_world_normal;

layout(location = 0) out vec4 out_color;

void main() {
    vec3 n = normalize(v_world_normal);
    vec3 x = v_world_position;
    vec3 w_r = frame.projection_kind == PROJECTION_ORTHOGRAPHIC
        ? -frame.camera_forward
        : normalize(frame.camera_position - x);
    vec3 m_d = draw.diffuse_shininess.xyz;
    float gamma = draw.diffuse_shininess.w;
    vec3 c = vec3(0.0);
    for (uint i = 0u; i < frame.light_count; i++) {
        c += direct_light(frame.lights[i], x, n, w_r, m_d, draw.specular.xyz, gamma);
    }
#ifdef AMBIENT_MODEL
    uint model = AMBIENT_MODEL;
#else
    uint model = frame.ambient_model;
#endif
    c += ambient_radiance(model, n) * draw.ambient.xyz;
    c += draw.emission.xyz;
    out_color = vec4(c, 1.0);
}
