#version 450
// Irradiance cubemap filter: for the centre direction n of each output texel,
//   l_A(n) = (1/π) Σ_k max(0, n·M_k)            (per channel)
// over the environment's nodes k. A node carries, per channel c, the first moment
// M_kc = Σ L_c ΔΩ ω of the samples it stands for (direction ω, exact solid angle ΔΩ,
// radiance L), and the sign s_kc of their radiance. For a single sample this is the exact
// convolution term L·max(0, n·ω)·ΔΩ (s·max(0, s·n·M) keeps negative radiance exact too); for
// a node of the downsampling pyramid it is exact whenever the node lies wholly on one side of
// n's horizon (engine/lighting/pyramid.rs). Mirrors engine/lighting/irradiance.rs.
//
// One dispatch handles the nodes [first, first + count), count ≤ the CPU's chunk size, and
// adds to the running sum kept in the output image (flags bit 0: add to what is there;
// bit 1: last chunk, scale by 1/π). Long sums are split over dispatches because llvmpipe stops
// every loop after 65535 iterations without a word (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS).
// The output cube is written through a 2D-array view (naga cannot store to imageCube).
#include "cube.glsl"
// @variant flat FLAT=1u

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// The nodes: an RGBA32F storage image, node i in texels 3·(i mod 1024) + 0..2 of row i / 1024
// (r, g, b; EnvNode and node_images in engine/render/irradiance.rs). On llvmpipe an image
// load fetches a whole texel, a storage-buffer load in a loop every component of every lane
// apart.
layout(rgba32f, set = 0, binding = 0) uniform image2D env;

struct EnvNode {
    vec4 r;
    vec4 g;
    vec4 b;
};

EnvNode load_node(uint i) {
    ivec2 at = ivec2(int(3u * (i & 1023u)), int(i >> 10u));
    EnvNode node;
    node.r = imageLoad(env, at);
    node.g = imageLoad(env, at + ivec2(1, 0));
    node.b = imageLoad(env, at + ivec2(2, 0));
    return node;
}

layout(rgba32f, set = 0, binding = 1) uniform image2DArray irradiance;

layout(push_constant) uniform FilterPush {
    uint resolution;
    uint first;
    uint count;
    uint flags;
} params;

float term(vec4 m, vec3 n) {
    return m.w * max(m.w * dot(n, m.xyz), 0.0);
}

void main() {
    uvec3 id = gl_GlobalInvocationID;
    if (id.x >= params.resolution || id.y >= params.resolution) {
        return;
    }
    float size = float(params.resolution);
    vec3 n = cube_face_dir(id.z, (float(id.x) + 0.5) / size, (float(id.y) + 0.5) / size);
    vec3 sum = vec3(0.0);
    if ((params.flags & 1u) != 0u) {
        sum = imageLoad(irradiance, ivec3(id)).rgb;
    }
#ifdef FLAT
    // Measurement variant: one plain loop (the default variant blocks it in nested loops).
    for (uint k = 0u; k < params.count; k++) {
        EnvNode node = load_node(params.first + k);
        sum += vec3(term(node.r, n), term(node.g, n), term(node.b, n));
    }
#else
    // Blocked summation: a partial sum per block of 128 nodes, added to the chunk's total, so
    // f32 rounding grows with 128 + count/128 terms instead of count.
    vec3 chunk_sum = vec3(0.0);
    for (uint block = 0u; block < params.count; block += 128u) {
        uint end = min(block + 128u, params.count);
        vec3 block_sum = vec3(0.0);
        for (uint k = block; k < end; k++) {
            EnvNode node = load_node(params.first + k);
            block_sum += vec3(term(node.r, n), term(node.g, n), term(node.b, n));
        }
        chunk_sum += block_sum;
    }
    sum += chunk_sum;
#endif
    if ((params.flags & 2u) != 0u) {
        sum *= 0.31830988618379067;
    }
    imageStore(irradiance, ivec3(id), vec4(sum, 1.0));
}
