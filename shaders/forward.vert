#version 450
// Forward pass, vertex stage: the vector to the camera and the normal through the cofactor
// matrix (computed per object on the CPU: llvmpipe shades vertices on one thread). The vector
// camera − x is affine in the world position x, so its perspective-correct interpolation is
// camera − x at the fragment, up to rounding. The fragment stage needs no camera for ω_r:
// llvmpipe gathers a uniform lane by lane, 8 scalar loads per component for every 8
// fragments. Only the variants that need x itself (point and spot lights, probe volumes)
// read the camera, and take x = camera − v (rounding ~|camera|·2^-24). There are two
// outputs, not three: llvmpipe stores every declared input's plane equations per triangle,
// 3 MiB more on the sphere grid for a third (README, "Fast frames", tenth stop).
#include "layout.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

layout(location = 0) out vec3 v_to_camera;
layout(location = 1) out vec3 v_world_normal;

void main() {
    vec4 world = draw.model * vec4(a_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_to_camera = frame.camera_position - world.xyz;
    v_world_normal = normalize(draw.normal_matrix * a_normal);
}
