#version 450
// Irradiance cubemap filter: for the centre direction n of each output texel,
//   l_A(n) = (1/π) Σ_k L_k · max(0, n·ω_k) · ΔΩ_k
// over the environment's samples (direction ω_k, exact solid angle ΔΩ_k, radiance L_k), the
// exact convolution with the clamped cosine. Mirrors engine/lighting/irradiance.rs.
// The output cube is written through a 2D-array view (naga cannot store to imageCube).
#include "cube.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

struct EnvSample {
    vec4 dir_solid_angle;
    vec4 radiance;
};

layout(std430, set = 0, binding = 0) readonly buffer Environment {
    EnvSample samples[];
} env;

layout(rgba32f, set = 0, binding = 1) uniform image2DArray irradiance;

layout(push_constant) uniform FilterPush {
    uint resolution;
    uint sample_count;
} params;

void main() {
    uvec3 id = gl_GlobalInvocationID;
    if (id.x >= params.resolution || id.y >= params.resolution) {
        return;
    }
    float size = float(params.resolution);
    vec3 n = cube_face_dir(id.z, (float(id.x) + 0.5) / size, (float(id.y) + 0.5) / size);
    vec3 sum = vec3(0.0);
    for (uint k = 0u; k < params.sample_count; k++) {
        vec4 ds = env.samples[k].dir_solid_angle;
        float c = max(dot(n, ds.xyz), 0.0);
        sum += env.samples[k].radiance.rgb * (c * ds.w);
    }
    imageStore(irradiance, ivec3(id), vec4(sum * 0.31830988618379067, 1.0));
}
