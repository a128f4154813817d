#version 450
// The GPU bake's reduction: every probe capture of a batch reduced to the 16 moments the grid
// models' fits need (engine/lighting/fit/moments.rs: the total, the radiance SH9 projection,
// the six-direction NNLS right-hand side), one workgroup per probe, all probes in one
// dispatch. Row r of probe p is sum_t w_r(t) L_t over the capture's texels t (cube order:
// face, row j, column i), L_t the captured colour with the scene's environment put behind
// it where nothing was hit: rgb + (1 - alpha) (environment - background), as
// probes::capture::composite_environment does on the CPU.
//
// The captures are the face frames as the forward pass rendered them (RGBA32F, row-major,
// face after face, probe after probe): cube texel (i, j) is pixel (res - 1 - i, j) of its
// face (probes/capture.rs). The weights are 16 floats per texel (4 vec4), computed in f64 on
// the CPU. Each invocation sums a strided share of the texels, then the workgroup adds its
// 128 partial sums in a tree in shared memory, row by row. Mirrors ReducePush in
// engine/render/probe_reduce.rs.

#define GROUP 128u
#define ROWS 16u

layout(local_size_x = 128, local_size_y = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = 0) readonly buffer Captures {
    vec4 texels[];
} captures;

layout(std430, set = 0, binding = 1) readonly buffer Weights {
    vec4 w[];
} weights;

layout(std430, set = 0, binding = 2) readonly buffer Behind {
    vec4 texels[];
} behind;

layout(std430, set = 0, binding = 3) buffer Moments {
    vec4 rows[];
} moments;

layout(push_constant) uniform ReducePush {
    uint resolution;
    uint texels;
    uint flags;
    uint first_probe;
} params;

shared vec4 partial[GROUP];

void main() {
    uint probe = gl_WorkGroupID.x;
    uint tid = gl_LocalInvocationID.x;
    uint res = params.resolution;
    uint per_face = res * res;
    uint base = probe * params.texels;
    vec3 acc[ROWS];
    for (uint r = 0u; r < ROWS; r++) {
        acc[r] = vec3(0.0);
    }
    for (uint t = tid; t < params.texels; t += GROUP) {
        uint face = t / per_face;
        uint k = t - face * per_face;
        uint j = k / res;
        uint i = k - j * res;
        vec4 c = captures.texels[base + face * per_face + j * res + (res - 1u - i)];
        vec3 l = c.xyz;
        if ((params.flags & 1u) != 0u) {
            l += behind.texels[t].xyz * (1.0 - clamp(c.w, 0.0, 1.0));
        }
        for (uint q = 0u; q < 4u; q++) {
            vec4 w = weights.w[4u * t + q];
            acc[4u * q] += w.x * l;
            acc[4u * q + 1u] += w.y * l;
            acc[4u * q + 2u] += w.z * l;
            acc[4u * q + 3u] += w.w * l;
        }
    }
    for (uint r = 0u; r < ROWS; r++) {
        partial[tid] = vec4(acc[r], 0.0);
        barrier();
        for (uint s = GROUP / 2u; s > 0u; s = s / 2u) {
            if (tid < s) {
                partial[tid] += partial[tid + s];
            }
            barrier();
        }
        if (tid == 0u) {
            moments.rows[(params.first_probe + probe) * ROWS + r] = partial[0];
        }
        barrier();
    }
}
