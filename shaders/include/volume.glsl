// A probe volume (conventions.md, "Ambient from the scene"), mirrored from
// engine/render/gpu_layout.rs (`GpuVolumeHeader`, `pack_volume`; checked against the
// reflected SPIR-V in tests/cpu/gpu_layout.rs): a std140 block at set 0, binding 4, and the
// probes' slots (lighting::volume::linear_slots: constant 1, hemispheric 4 in its SH4 form,
// sh4 4, sh9 9, six-direction 6) packed RGB after RGB into ceil(3 slots / 4) texels of one
// RGBA32F 3D texture at binding 5, each texel's block of Nx × Ny × Nz texels stacked along
// one axis, sampled through binding 6 (linear, clamp-to-edge).
//
// volume_blend(x) fills volume_params with the trilinear blend of the eight probes around x:
// one hardware-filtered fetch per packed texel (SH9 7, six-direction 5, SH4 3, constant 1). In texel units of a block the probe centres are at
// i + 1/2 (the texel-centre rule), so clamping the coordinate to [1/2, N - 1/2] is the clamp
// to the box of the outermost probe centres, and the filter never reaches the next block.
// The model is then evaluated on the blended parameters (AMBIENT_PARAMS = volume_params),
// which equals blending l_A since every model is linear in its slots.
//
// (The slots used to be read from a storage buffer, eight corners per slot at per-pixel
// indices: llvmpipe gathers each lane, and an SH9 frame took 10x the global model's.)
layout(std140, set = 0, binding = 4) uniform ProbeVolume {
    vec4 box_min;    // xyz: the box's low corner (world); w: slots per probe
    vec4 scale;      // xyz: counts / (max - min), metres to texels of one block
    vec4 upper;      // xyz: counts - 1/2, the upper clamp (the lower is 1/2)
    vec4 inv_extent; // xyz: 1 / texture size in texels
    vec4 slot_step;  // xyz: normalized step from one texel's block to the next
} volume;

layout(set = 0, binding = 5) uniform texture3D volume_slots;
layout(set = 0, binding = 6) uniform sampler volume_sampler;

vec4 volume_params[9];

// Slots per probe: fixed by the model in a specialized variant (the blend below then reads
// exactly those), read from the block in uber_volume.
#ifdef AMBIENT_MODEL
#if AMBIENT_MODEL == 1
#define VOLUME_SLOTS_N 1
#elif AMBIENT_MODEL == 6
#define VOLUME_SLOTS_N 6
#elif AMBIENT_MODEL == 4
#define VOLUME_SLOTS_N 9
#else
#define VOLUME_SLOTS_N 4
#endif
#endif

// Texel k of the probe's packed slots, filtered between the eight probes around the point
// (tc: texel 0's coordinate). The slots are packed RGB after RGB: slot s's channel c is
// float 3s + c (gpu_layout.rs, pack_volume), so four slots take three texels.
#define VOLUME_TEXEL(k) textureLod(sampler3D(volume_slots, volume_sampler), \
    tc + float(k) * step, 0.0)

// Slots 4g .. 4g + 3 from texels 3g .. 3g + 2.
#define VOLUME_UNPACK4(g, a, b, c) \
    volume_params[4 * g] = vec4(a.xyz, 0.0); \
    volume_params[4 * g + 1] = vec4(a.w, b.xy, 0.0); \
    volume_params[4 * g + 2] = vec4(b.zw, c.x, 0.0); \
    volume_params[4 * g + 3] = vec4(c.yzw, 0.0)

void volume_blend(vec3 x) {
    vec3 u = clamp((x - volume.box_min.xyz) * volume.scale.xyz, vec3(0.5), volume.upper.xyz);
    vec3 tc = u * volume.inv_extent.xyz;
    vec3 step = volume.slot_step.xyz;
    vec4 t0 = VOLUME_TEXEL(0);
#ifdef VOLUME_SLOTS_N
#if VOLUME_SLOTS_N == 1
    volume_params[0] = vec4(t0.xyz, 0.0);
#else
    vec4 t1 = VOLUME_TEXEL(1);
    vec4 t2 = VOLUME_TEXEL(2);
    VOLUME_UNPACK4(0, t0, t1, t2);
#endif
#if VOLUME_SLOTS_N > 4
    vec4 t3 = VOLUME_TEXEL(3);
    vec4 t4 = VOLUME_TEXEL(4);
#if VOLUME_SLOTS_N == 6
    volume_params[4] = vec4(t3.xyz, 0.0);
    volume_params[5] = vec4(t3.w, t4.xy, 0.0);
#else
    vec4 t5 = VOLUME_TEXEL(5);
    VOLUME_UNPACK4(1, t3, t4, t5);
    volume_params[8] = vec4(VOLUME_TEXEL(6).xyz, 0.0);
#endif
#endif
#else
    // uber_volume: the slots the model has (1, 4, 6 or 9; unread slots stay 0).
    uint slots = uint(volume.box_min.w);
    volume_params[0] = vec4(t0.xyz, 0.0);
    volume_params[1] = vec4(0.0);
    volume_params[2] = vec4(0.0);
    volume_params[3] = vec4(0.0);
    volume_params[4] = vec4(0.0);
    volume_params[5] = vec4(0.0);
    volume_params[6] = vec4(0.0);
    volume_params[7] = vec4(0.0);
    volume_params[8] = vec4(0.0);
    if (slots > 1u) {
        vec4 t1 = VOLUME_TEXEL(1);
        vec4 t2 = VOLUME_TEXEL(2);
        VOLUME_UNPACK4(0, t0, t1, t2);
    }
    if (slots > 4u) {
        vec4 t3 = VOLUME_TEXEL(3);
        vec4 t4 = VOLUME_TEXEL(4);
        volume_params[4] = vec4(t3.xyz, 0.0);
        volume_params[5] = vec4(t3.w, t4.xy, 0.0);
        if (slots > 6u) {
            vec4 t5 = VOLUME_TEXEL(5);
            volume_params[6] = vec4(t4.zw, t5.x, 0.0);
            volume_params[7] = vec4(t5.yzw, 0.0);
            volume_params[8] = vec4(VOLUME_TEXEL(6).xyz, 0.0);
        }
    }
#endif
}

#define AMBIENT_PARAMS volume_params
