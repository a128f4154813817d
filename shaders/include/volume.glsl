// A probe volume (conventions.md, "Ambient from the scene"), mirrored from
// engine/render/gpu_layout.rs (`GpuVolumeHeader`, `pack_volume`; checked against the
// reflected SPIR-V in tests/cpu/gpu_layout.rs): a std140 block at set 0, binding 4, and the
// probes' slots (lighting::volume::linear_slots: constant 1, hemispheric 4 in its SH4 form,
// sh4 4, sh9 9, six-direction 6) in one RGBA32F 3D texture at binding 5, each slot's block
// of Nx × Ny × Nz texels stacked along one axis, sampled through binding 6 (linear,
// clamp-to-edge).
//
// volume_blend(x) fills volume_params with the trilinear blend of the eight probes around x:
// one hardware-filtered fetch per slot. In texel units of a block the probe centres are at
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
    vec4 slot_step;  // xyz: normalized step from one slot's block to the next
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

// Slot k, filtered between the eight probes around the point (tc: slot 0's coordinate).
#define VOLUME_SLOT(k) textureLod(sampler3D(volume_slots, volume_sampler), \
    tc + float(k) * step, 0.0)

void volume_blend(vec3 x) {
    vec3 u = clamp((x - volume.box_min.xyz) * volume.scale.xyz, vec3(0.5), volume.upper.xyz);
    vec3 tc = u * volume.inv_extent.xyz;
    vec3 step = volume.slot_step.xyz;
    volume_params[0] = VOLUME_SLOT(0);
#ifdef VOLUME_SLOTS_N
#if VOLUME_SLOTS_N > 1
    volume_params[1] = VOLUME_SLOT(1);
    volume_params[2] = VOLUME_SLOT(2);
    volume_params[3] = VOLUME_SLOT(3);
#endif
#if VOLUME_SLOTS_N > 4
    volume_params[4] = VOLUME_SLOT(4);
    volume_params[5] = VOLUME_SLOT(5);
#endif
#if VOLUME_SLOTS_N > 6
    volume_params[6] = VOLUME_SLOT(6);
    volume_params[7] = VOLUME_SLOT(7);
    volume_params[8] = VOLUME_SLOT(8);
#endif
#else
    // uber_volume: the slots the model has (unread slots stay 0).
    uint slots = uint(volume.box_min.w);
    volume_params[1] = vec4(0.0);
    volume_params[2] = vec4(0.0);
    volume_params[3] = vec4(0.0);
    volume_params[4] = vec4(0.0);
    volume_params[5] = vec4(0.0);
    volume_params[6] = vec4(0.0);
    volume_params[7] = vec4(0.0);
    volume_params[8] = vec4(0.0);
    if (slots > 1u) {
        volume_params[1] = VOLUME_SLOT(1);
        volume_params[2] = VOLUME_SLOT(2);
        volume_params[3] = VOLUME_SLOT(3);
    }
    if (slots > 4u) {
        volume_params[4] = VOLUME_SLOT(4);
        volume_params[5] = VOLUME_SLOT(5);
    }
    if (slots > 6u) {
        volume_params[6] = VOLUME_SLOT(6);
        volume_params[7] = VOLUME_SLOT(7);
        volume_params[8] = VOLUME_SLOT(8);
    }
#endif
}

#define AMBIENT_PARAMS volume_params
