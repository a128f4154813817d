#version 450
// Forward pass, vertex stage: world position and the normal through the cofactor matrix
// (computed per object on the CPU: llvmpipe shades vertices on one thread), and the vector to
// the camera. That vector is affine in the world position, so interpolating it perspective-
// correctly gives camera − x at the fragment up to rounding, and the fragment stage does not
// read the camera: llvmpipe gathers a uniform lane by lane, 8 scalar loads per component for
// every 8 fragments (README, "Fast frames", tenth stop).
#include "layout.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

layout(location = 0) out vec3 v_world_position;
layout(location = 1) out vec3 v_world_normal;
layout(location = 2) out vec3 v_to_camera;

void main() {
    vec4 world = draw.model * vec4(a_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_world_position = world.xyz;
    v_to_camera = frame.camera_position - world.xyz;
    v_world_normal = normalize(draw.normal_matrix * a_normal);
}
