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

// Adds the workgroup's partial sums of row r in a tree and stores the total (called in
// uniform control flow: every invocation reaches each barrier).
void store_row(vec3 v, uint r, uint tid, uint probe) {
    partial[tid] = vec4(v, 0.0);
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

// The 16 accumulators are named, not an array: llvmpipe turns a per-invocation array indexed
// in a loop into per-lane memory gathers (the first version's dispatch took ~0.6 s).
void main() {
    uint probe = gl_WorkGroupID.x;
    uint tid = gl_LocalInvocationID.x;
    uint res = params.resolution;
    uint per_face = res * res;
    uint base = probe * params.texels;
    vec3 a0 = vec3(0.0), a1 = vec3(0.0), a2 = vec3(0.0), a3 = vec3(0.0);
    vec3 a4 = vec3(0.0), a5 = vec3(0.0), a6 = vec3(0.0), a7 = vec3(0.0);
    vec3 a8 = vec3(0.0), a9 = vec3(0.0), a10 = vec3(0.0), a11 = vec3(0.0);
    vec3 a12 = vec3(0.0), a13 = vec3(0.0), a14 = vec3(0.0), a15 = vec3(0.0);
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
        vec4 w0 = weights.w[4u * t];
        vec4 w1 = weights.w[4u * t + 1u];
        vec4 w2 = weights.w[4u * t + 2u];
        vec4 w3 = weights.w[4u * t + 3u];
        a0 += w0.x * l;
        a1 += w0.y * l;
        a2 += w0.z * l;
        a3 += w0.w * l;
        a4 += w1.x * l;
        a5 += w1.y * l;
        a6 += w1.z * l;
        a7 += w1.w * l;
        a8 += w2.x * l;
        a9 += w2.y * l;
        a10 += w2.z * l;
        a11 += w2.w * l;
        a12 += w3.x * l;
        a13 += w3.y * l;
        a14 += w3.z * l;
        a15 += w3.w * l;
    }
    store_row(a0, 0u, tid, probe);
    store_row(a1, 1u, tid, probe);
    store_row(a2, 2u, tid, probe);
    store_row(a3, 3u, tid, probe);
    store_row(a4, 4u, tid, probe);
    store_row(a5, 5u, tid, probe);
    store_row(a6, 6u, tid, probe);
    store_row(a7, 7u, tid, probe);
    store_row(a8, 8u, tid, probe);
    store_row(a9, 9u, tid, probe);
    store_row(a10, 10u, tid, probe);
    store_row(a11, 11u, tid, probe);
    store_row(a12, 12u, tid, probe);
    store_row(a13, 13u, tid, probe);
    store_row(a14, 14u, tid, probe);
    store_row(a15, 15u, tid, probe);
}
