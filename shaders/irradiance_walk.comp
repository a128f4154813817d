#version 450
// Irradiance cubemap filter through the environment's pyramid: for the centre direction n of
// each output texel, l_A(n) = E(n)/π walked over the pyramid flattened in pre-order
// (engine/lighting/pyramid/flat.rs, which has the same walk in f64: WalkTree::irradiance).
// At node i (cone axis a, sine sin r, first moments M/π and sign s per channel):
//   n·a >=  sin r: wholly above the horizon, adds n·M, goes past its subtree (skip);
//   n·a <= -sin r: wholly below, goes past its subtree;
//   otherwise a leaf (skip == i + 1) adds s·max(0, s·n·M), an inner node goes to its first
//   child i + 1.
// The value is that of the pyramid cut the CPU uses (same start level, threshold and error
// bound). irradiance_filter.comp, the brute force over every sample, is its test oracle.
//
// The `wide` variant walks the eight texels of a 4 × 2 block in one invocation: each texel
// keeps the index of the next node it needs (`until`), the block steps to the smallest, and a
// node is loaded once for the eight (neighbouring texels visit nearly the same nodes when a
// block is no wider than the pyramid's finest cells, and the gathers are what costs on
// llvmpipe). Each texel's sum is exactly its own walk's. The `wider` variant walks a 4 × 4 block
// the same way (from 128², where sixteen texels still share most nodes). The default variant
// walks one texel. The `positive` variants serve environments without negative radiance:
// every leaf's sign is +, so a leaf adds max(0, n·M) without the sign products (measured 12 %
// faster at 256² on llvmpipe).
//
// One dispatch walks at most params.steps nodes per block, then leaves where it stopped in
// `progress` and the running sum in the image, and raises `pending` when it has not reached
// the end: the host dispatches again until no texel is pending (llvmpipe ends every loop
// after 65535 iterations without a word). Mirrors WalkPush, GpuWalkNode and tree_texel in
// engine/render/irradiance.rs. The cube is written through a 2D-array view.
//
// The tree is an RGBA32F storage image, node i in texels 4·(i mod 1024) + 0..3 of row
// i / 1024: (a, sin r), then per channel (M/π, ±skip), the magnitude of w the index past the
// node's subtree and its sign the radiance's. On llvmpipe a storage-buffer load inside a loop
// fetches each component of each lane apart; an image load fetches a whole texel.
#include "cube.glsl"
// @variant wide WIDE=1u
// @variant wider WIDE=1u WIDER=1u
// @variant positive POSITIVE=1u
// @variant wide_positive WIDE=1u POSITIVE=1u
// @variant wider_positive WIDE=1u WIDER=1u POSITIVE=1u

#ifdef WIDER
#define BLOCK_X 4u
#define BLOCK_Y 4u
#elif defined(WIDE)
#define BLOCK_X 4u
#define BLOCK_Y 2u
#else
#define BLOCK_X 1u
#define BLOCK_Y 1u
#endif

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(rgba32f, set = 0, binding = 0) uniform image2D tree;

layout(std430, set = 0, binding = 1) buffer Progress {
    uint next[];
} progress;

layout(std430, set = 0, binding = 2) buffer Pending {
    uint pending;
} status;

layout(rgba32f, set = 0, binding = 3) uniform image2DArray irradiance;

layout(push_constant) uniform WalkPush {
    uint resolution;
    uint count;
    uint steps;
    uint flags;
} params;

// One texel's step at node i (loaded into cone, r, g, b, s, skip): when the texel needs node
// i (until == i), adds what the walk adds there and moves `until` on.
void visit(vec3 n, inout vec3 sum, inout uint until, uint i, vec4 cone, vec4 r, vec4 g,
           vec4 b, vec3 s, uint skip) {
    if (until != i) {
        return;
    }
    float d = dot(n, cone.xyz);
    bool above = d >= cone.w;
    bool cut = !above && d > -cone.w;
    bool leaf = skip == i + 1u;
    vec3 x = vec3(dot(n, r.xyz), dot(n, g.xyz), dot(n, b.xyz));
    if (above) {
        sum += x;
    } else if (cut && leaf) {
#ifdef POSITIVE
        sum += max(x, vec3(0.0));
#else
        sum += s * max(s * x, vec3(0.0));
#endif
    }
    if (cut && !leaf) {
        until = i + 1u;
    } else {
        until = skip;
    }
}

vec3 texel_dir(uvec3 t) {
    float size = float(params.resolution);
    return cube_face_dir(t.z, (float(t.x) + 0.5) / size, (float(t.y) + 0.5) / size);
}

uint texel_index(uvec3 t) {
    return (t.z * params.resolution + t.y) * params.resolution + t.x;
}

void main() {
    uvec3 id = gl_GlobalInvocationID;
    uint res = params.resolution;
    if (BLOCK_X * id.x >= res || BLOCK_Y * id.y >= res) {
        return;
    }
    uvec3 t0 = uvec3(BLOCK_X * id.x, BLOCK_Y * id.y, id.z);
    // flags bit 0: this tree's first dispatch (start at node 0); bit 1: add to the sums in
    // the image (an earlier tree's, or this tree's earlier dispatch).
    bool first = (params.flags & 1u) != 0u;
    bool add = (params.flags & 2u) != 0u;
    uint count = params.count;
    // A texel past the edge (a resolution not a multiple of the block) is done from the start
    // and never stored.
    bool in0 = t0.x < res && t0.y < res;
    uint u0 = in0 ? 0u : count;
    vec3 s0 = vec3(0.0);
    vec3 n0 = texel_dir(t0);
    if (in0 && !first) {
        u0 = progress.next[texel_index(t0)];
    }
    if (in0 && add) {
        s0 = imageLoad(irradiance, ivec3(t0)).rgb;
    }
#ifdef WIDE
    uvec3 t1 = t0 + uvec3(1u, 0u, 0u);
    bool in1 = t1.x < res && t1.y < res;
    uint u1 = in1 ? 0u : count;
    vec3 s1 = vec3(0.0);
    vec3 n1 = texel_dir(t1);
    if (in1 && !first) {
        u1 = progress.next[texel_index(t1)];
    }
    if (in1 && add) {
        s1 = imageLoad(irradiance, ivec3(t1)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t2 = t0 + uvec3(2u, 0u, 0u);
    bool in2 = t2.x < res && t2.y < res;
    uint u2 = in2 ? 0u : count;
    vec3 s2 = vec3(0.0);
    vec3 n2 = texel_dir(t2);
    if (in2 && !first) {
        u2 = progress.next[texel_index(t2)];
    }
    if (in2 && add) {
        s2 = imageLoad(irradiance, ivec3(t2)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t3 = t0 + uvec3(3u, 0u, 0u);
    bool in3 = t3.x < res && t3.y < res;
    uint u3 = in3 ? 0u : count;
    vec3 s3 = vec3(0.0);
    vec3 n3 = texel_dir(t3);
    if (in3 && !first) {
        u3 = progress.next[texel_index(t3)];
    }
    if (in3 && add) {
        s3 = imageLoad(irradiance, ivec3(t3)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t4 = t0 + uvec3(0u, 1u, 0u);
    bool in4 = t4.x < res && t4.y < res;
    uint u4 = in4 ? 0u : count;
    vec3 s4 = vec3(0.0);
    vec3 n4 = texel_dir(t4);
    if (in4 && !first) {
        u4 = progress.next[texel_index(t4)];
    }
    if (in4 && add) {
        s4 = imageLoad(irradiance, ivec3(t4)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t5 = t0 + uvec3(1u, 1u, 0u);
    bool in5 = t5.x < res && t5.y < res;
    uint u5 = in5 ? 0u : count;
    vec3 s5 = vec3(0.0);
    vec3 n5 = texel_dir(t5);
    if (in5 && !first) {
        u5 = progress.next[texel_index(t5)];
    }
    if (in5 && add) {
        s5 = imageLoad(irradiance, ivec3(t5)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t6 = t0 + uvec3(2u, 1u, 0u);
    bool in6 = t6.x < res && t6.y < res;
    uint u6 = in6 ? 0u : count;
    vec3 s6 = vec3(0.0);
    vec3 n6 = texel_dir(t6);
    if (in6 && !first) {
        u6 = progress.next[texel_index(t6)];
    }
    if (in6 && add) {
        s6 = imageLoad(irradiance, ivec3(t6)).rgb;
    }
#endif
#ifdef WIDE
    uvec3 t7 = t0 + uvec3(3u, 1u, 0u);
    bool in7 = t7.x < res && t7.y < res;
    uint u7 = in7 ? 0u : count;
    vec3 s7 = vec3(0.0);
    vec3 n7 = texel_dir(t7);
    if (in7 && !first) {
        u7 = progress.next[texel_index(t7)];
    }
    if (in7 && add) {
        s7 = imageLoad(irradiance, ivec3(t7)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t8 = t0 + uvec3(0u, 2u, 0u);
    bool in8 = t8.x < res && t8.y < res;
    uint u8 = in8 ? 0u : count;
    vec3 s8 = vec3(0.0);
    vec3 n8 = texel_dir(t8);
    if (in8 && !first) {
        u8 = progress.next[texel_index(t8)];
    }
    if (in8 && add) {
        s8 = imageLoad(irradiance, ivec3(t8)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t9 = t0 + uvec3(1u, 2u, 0u);
    bool in9 = t9.x < res && t9.y < res;
    uint u9 = in9 ? 0u : count;
    vec3 s9 = vec3(0.0);
    vec3 n9 = texel_dir(t9);
    if (in9 && !first) {
        u9 = progress.next[texel_index(t9)];
    }
    if (in9 && add) {
        s9 = imageLoad(irradiance, ivec3(t9)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t10 = t0 + uvec3(2u, 2u, 0u);
    bool in10 = t10.x < res && t10.y < res;
    uint u10 = in10 ? 0u : count;
    vec3 s10 = vec3(0.0);
    vec3 n10 = texel_dir(t10);
    if (in10 && !first) {
        u10 = progress.next[texel_index(t10)];
    }
    if (in10 && add) {
        s10 = imageLoad(irradiance, ivec3(t10)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t11 = t0 + uvec3(3u, 2u, 0u);
    bool in11 = t11.x < res && t11.y < res;
    uint u11 = in11 ? 0u : count;
    vec3 s11 = vec3(0.0);
    vec3 n11 = texel_dir(t11);
    if (in11 && !first) {
        u11 = progress.next[texel_index(t11)];
    }
    if (in11 && add) {
        s11 = imageLoad(irradiance, ivec3(t11)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t12 = t0 + uvec3(0u, 3u, 0u);
    bool in12 = t12.x < res && t12.y < res;
    uint u12 = in12 ? 0u : count;
    vec3 s12 = vec3(0.0);
    vec3 n12 = texel_dir(t12);
    if (in12 && !first) {
        u12 = progress.next[texel_index(t12)];
    }
    if (in12 && add) {
        s12 = imageLoad(irradiance, ivec3(t12)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t13 = t0 + uvec3(1u, 3u, 0u);
    bool in13 = t13.x < res && t13.y < res;
    uint u13 = in13 ? 0u : count;
    vec3 s13 = vec3(0.0);
    vec3 n13 = texel_dir(t13);
    if (in13 && !first) {
        u13 = progress.next[texel_index(t13)];
    }
    if (in13 && add) {
        s13 = imageLoad(irradiance, ivec3(t13)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t14 = t0 + uvec3(2u, 3u, 0u);
    bool in14 = t14.x < res && t14.y < res;
    uint u14 = in14 ? 0u : count;
    vec3 s14 = vec3(0.0);
    vec3 n14 = texel_dir(t14);
    if (in14 && !first) {
        u14 = progress.next[texel_index(t14)];
    }
    if (in14 && add) {
        s14 = imageLoad(irradiance, ivec3(t14)).rgb;
    }
#endif
#ifdef WIDER
    uvec3 t15 = t0 + uvec3(3u, 3u, 0u);
    bool in15 = t15.x < res && t15.y < res;
    uint u15 = in15 ? 0u : count;
    vec3 s15 = vec3(0.0);
    vec3 n15 = texel_dir(t15);
    if (in15 && !first) {
        u15 = progress.next[texel_index(t15)];
    }
    if (in15 && add) {
        s15 = imageLoad(irradiance, ivec3(t15)).rgb;
    }
#endif
#ifdef WIDER
    uint i = min(min(min(min(u0, u1), min(u2, u3)), min(min(u4, u5), min(u6, u7))),
                 min(min(min(u8, u9), min(u10, u11)), min(min(u12, u13), min(u14, u15))));
#elif defined(WIDE)
    uint i = min(min(min(u0, u1), min(u2, u3)), min(min(u4, u5), min(u6, u7)));
#else
    uint i = u0;
#endif
    if (i >= count) {
        return;
    }
    for (uint step = 0u; step < params.steps; step++) {
        if (i >= count) {
            break;
        }
        ivec2 at = ivec2(int(4u * (i & 1023u)), int(i >> 10u));
        vec4 cone = imageLoad(tree, at);
        vec4 r = imageLoad(tree, at + ivec2(1, 0));
        vec4 g = imageLoad(tree, at + ivec2(2, 0));
        vec4 b = imageLoad(tree, at + ivec2(3, 0));
        uint skip = uint(abs(r.w));
        vec3 s = vec3(r.w < 0.0 ? -1.0 : 1.0, g.w < 0.0 ? -1.0 : 1.0, b.w < 0.0 ? -1.0 : 1.0);
        visit(n0, s0, u0, i, cone, r, g, b, s, skip);
#ifdef WIDE
        visit(n1, s1, u1, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n2, s2, u2, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n3, s3, u3, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n4, s4, u4, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n5, s5, u5, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n6, s6, u6, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDE
        visit(n7, s7, u7, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n8, s8, u8, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n9, s9, u9, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n10, s10, u10, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n11, s11, u11, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n12, s12, u12, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n13, s13, u13, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n14, s14, u14, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        visit(n15, s15, u15, i, cone, r, g, b, s, skip);
#endif
#ifdef WIDER
        i = min(min(min(min(u0, u1), min(u2, u3)), min(min(u4, u5), min(u6, u7))),
                min(min(min(u8, u9), min(u10, u11)), min(min(u12, u13), min(u14, u15))));
#elif defined(WIDE)
        i = min(min(min(u0, u1), min(u2, u3)), min(min(u4, u5), min(u6, u7)));
#else
        i = u0;
#endif
    }
    if (i < count) {
        status.pending = 1u;
    }
    if (in0) {
        progress.next[texel_index(t0)] = u0;
        imageStore(irradiance, ivec3(t0), vec4(s0, 1.0));
    }
#ifdef WIDE
    if (in1) {
        progress.next[texel_index(t1)] = u1;
        imageStore(irradiance, ivec3(t1), vec4(s1, 1.0));
    }
#endif
#ifdef WIDE
    if (in2) {
        progress.next[texel_index(t2)] = u2;
        imageStore(irradiance, ivec3(t2), vec4(s2, 1.0));
    }
#endif
#ifdef WIDE
    if (in3) {
        progress.next[texel_index(t3)] = u3;
        imageStore(irradiance, ivec3(t3), vec4(s3, 1.0));
    }
#endif
#ifdef WIDE
    if (in4) {
        progress.next[texel_index(t4)] = u4;
        imageStore(irradiance, ivec3(t4), vec4(s4, 1.0));
    }
#endif
#ifdef WIDE
    if (in5) {
        progress.next[texel_index(t5)] = u5;
        imageStore(irradiance, ivec3(t5), vec4(s5, 1.0));
    }
#endif
#ifdef WIDE
    if (in6) {
        progress.next[texel_index(t6)] = u6;
        imageStore(irradiance, ivec3(t6), vec4(s6, 1.0));
    }
#endif
#ifdef WIDE
    if (in7) {
        progress.next[texel_index(t7)] = u7;
        imageStore(irradiance, ivec3(t7), vec4(s7, 1.0));
    }
#endif
#ifdef WIDER
    if (in8) {
        progress.next[texel_index(t8)] = u8;
        imageStore(irradiance, ivec3(t8), vec4(s8, 1.0));
    }
#endif
#ifdef WIDER
    if (in9) {
        progress.next[texel_index(t9)] = u9;
        imageStore(irradiance, ivec3(t9), vec4(s9, 1.0));
    }
#endif
#ifdef WIDER
    if (in10) {
        progress.next[texel_index(t10)] = u10;
        imageStore(irradiance, ivec3(t10), vec4(s10, 1.0));
    }
#endif
#ifdef WIDER
    if (in11) {
        progress.next[texel_index(t11)] = u11;
        imageStore(irradiance, ivec3(t11), vec4(s11, 1.0));
    }
#endif
#ifdef WIDER
    if (in12) {
        progress.next[texel_index(t12)] = u12;
        imageStore(irradiance, ivec3(t12), vec4(s12, 1.0));
    }
#endif
#ifdef WIDER
    if (in13) {
        progress.next[texel_index(t13)] = u13;
        imageStore(irradiance, ivec3(t13), vec4(s13, 1.0));
    }
#endif
#ifdef WIDER
    if (in14) {
        progress.next[texel_index(t14)] = u14;
        imageStore(irradiance, ivec3(t14), vec4(s14, 1.0));
    }
#endif
#ifdef WIDER
    if (in15) {
        progress.next[texel_index(t15)] = u15;
        imageStore(irradiance, ivec3(t15), vec4(s15, 1.0));
    }
#endif
}
