#version 450
// Ambient probe: l_A(n) of the frame's ambient model for every direction of a W × H
// equirectangular image (conventions.md: u = (i+½)/W, v = (j+½)/H, φ = 2πu − π, θ = πv,
// n = (sin θ sin φ, cos θ, −sin θ cos φ)). Uses the same ambient code as the forward pass.
#include "layout.glsl"
#include "ambient_bindings.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(rgba32f, set = 0, binding = 3) uniform image2D probe;

layout(push_constant) uniform ProbePush {
    uint width;
    uint height;
} params;

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= params.width || id.y >= params.height) {
        return;
    }
    float u = (float(id.x) + 0.5) / float(params.width);
    float v = (float(id.y) + 0.5) / float(params.height);
    float phi = 6.283185307179586 * u - 3.141592653589793;
    float theta = 3.141592653589793 * v;
    vec3 n = vec3(sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi));
    imageStore(probe, ivec2(id), vec4(ambient_radiance(frame.ambient_model, n), 1.0));
}
