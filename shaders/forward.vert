#version 450
// Forward pass, vertex stage: world position and the normal through the cofactor matrix
// (computed per object on the CPU: llvmpipe shades vertices on one thread), and the frame's
// nine ambient slots passed on as flat varyings. llvmpipe loads a uniform in a fragment
// shader with a branch per component, for every 8 pixels; a flat input is the provoking
// vertex's value, copied once per triangle. The SH9 sphere grid's specialized frame took
// 0.71-0.79x the time (README, "Frame changes"); the values, and so the image, are the same.
#include "layout.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

layout(location = 0) out vec3 v_world_position;
layout(location = 1) out vec3 v_world_normal;
layout(location = 2) flat out vec3 v_ambient0;
layout(location = 3) flat out vec3 v_ambient1;
layout(location = 4) flat out vec3 v_ambient2;
layout(location = 5) flat out vec3 v_ambient3;
layout(location = 6) flat out vec3 v_ambient4;
layout(location = 7) flat out vec3 v_ambient5;
layout(location = 8) flat out vec3 v_ambient6;
layout(location = 9) flat out vec3 v_ambient7;
layout(location = 10) flat out vec3 v_ambient8;

void main() {
    vec4 world = draw.model * vec4(a_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_world_position = world.xyz;
    v_world_normal = normalize(draw.normal_matrix * a_normal);
    v_ambient0 = frame.ambient[0].xyz;
    v_ambient1 = frame.ambient[1].xyz;
    v_ambient2 = frame.ambient[2].xyz;
    v_ambient3 = frame.ambient[3].xyz;
    v_ambient4 = frame.ambient[4].xyz;
    v_ambient5 = frame.ambient[5].xyz;
    v_ambient6 = frame.ambient[6].xyz;
    v_ambient7 = frame.ambient[7].xyz;
    v_ambient8 = frame.ambient[8].xyz;
}
