#version 450
// Forward pass, vertex stage: world position and the normal through the cofactor matrix
// (computed per object on the CPU: llvmpipe shades vertices on one thread).
#include "layout.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

layout(location = 0) out vec3 v_world_position;
layout(location = 1) out vec3 v_world_normal;

void main() {
    vec4 world = draw.model * vec4(a_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_world_position = world.xyz;
    v_world_normal = normalize(draw.normal_matrix * a_normal);
}
