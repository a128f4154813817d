// A probe volume (conventions.md, "Ambient from the scene"), mirrored from
// engine/render/gpu_layout.rs (`GpuVolumeHeader`, checked against the reflected SPIR-V in
// tests/cpu/gpu_layout.rs). std430, set 0, binding 4: the header, then each probe's slots
// (lighting::volume::linear_slots: constant 1, hemispheric 4 in its SH4 form, sh4 4, sh9 9,
// six-direction 6), probes x fastest.
//
// volume_blend(x) fills volume_params with the trilinear blend of the eight probes around x,
// x clamped to the box of the outermost probe centres (Bevy's texel-centre rule); the model
// is then evaluated on the blended parameters (AMBIENT_PARAMS = volume_params), which equals
// blending l_A since every model is linear in its slots.

// The header is the first VOLUME_HEADER vec4s of the array (naga's GLSL front end cannot load
// the members of a storage block that also holds a runtime array):
//   data[0].xyz: the centre of probe (0, 0, 0)
//   data[1].xyz: (max - min) / counts, the distance between neighbouring probes
//   data[2]:     probes per axis (xyz) and slots per probe (w), whole numbers as floats
// then the slots from data[VOLUME_HEADER] on.
layout(std430, set = 0, binding = 4) readonly buffer ProbeVolume {
    vec4 data[];
} volume;

#define VOLUME_HEADER 3u

vec4 volume_params[9];

// Slots per probe: fixed by the model in a specialized variant (the blend below then reads
// exactly those), read from the header in uber_volume.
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

// Slot k blended over the eight corners (bases b0..b7, weights w0..w7 in volume_blend).
#define VOLUME_SLOT(k) (w0 * volume.data[b0 + k] + w1 * volume.data[b1 + k] \
    + w2 * volume.data[b2 + k] + w3 * volume.data[b3 + k] + w4 * volume.data[b4 + k] \
    + w5 * volume.data[b5 + k] + w6 * volume.data[b6 + k] + w7 * volume.data[b7 + k])

// Written without loops or dynamically indexed arrays: llvmpipe keeps volume_params in
// registers only when every index is a constant (a loop over the corners and slots measured
// ~10x the frame time of the global model at 1080p).
void volume_blend(vec3 x) {
    vec4 first = volume.data[0];
    vec4 spacing = volume.data[1];
    uvec4 counts = uvec4(volume.data[2]);
    uvec3 n = counts.xyz;
#ifdef VOLUME_SLOTS_N
    uint slots = uint(VOLUME_SLOTS_N);
#else
    uint slots = counts.w;
#endif
    vec3 u = clamp((x - first.xyz) / spacing.xyz, vec3(0.0), vec3(n - uvec3(1u)));
    uvec3 lo = min(uvec3(floor(u)), max(n, uvec3(2u)) - uvec3(2u));
    uvec3 hi = min(lo + uvec3(1u), n - uvec3(1u));
    vec3 t = u - vec3(lo);
    vec3 s = vec3(1.0) - t;
    uint y0 = n.x * (lo.y + n.y * lo.z);
    uint y1 = n.x * (hi.y + n.y * lo.z);
    uint y2 = n.x * (lo.y + n.y * hi.z);
    uint y3 = n.x * (hi.y + n.y * hi.z);
    uint b0 = VOLUME_HEADER + (lo.x + y0) * slots;
    uint b1 = VOLUME_HEADER + (hi.x + y0) * slots;
    uint b2 = VOLUME_HEADER + (lo.x + y1) * slots;
    uint b3 = VOLUME_HEADER + (hi.x + y1) * slots;
    uint b4 = VOLUME_HEADER + (lo.x + y2) * slots;
    uint b5 = VOLUME_HEADER + (hi.x + y2) * slots;
    uint b6 = VOLUME_HEADER + (lo.x + y3) * slots;
    uint b7 = VOLUME_HEADER + (hi.x + y3) * slots;
    float w0 = s.x * s.y * s.z;
    float w1 = t.x * s.y * s.z;
    float w2 = s.x * t.y * s.z;
    float w3 = t.x * t.y * s.z;
    float w4 = s.x * s.y * t.z;
    float w5 = t.x * s.y * t.z;
    float w6 = s.x * t.y * t.z;
    float w7 = t.x * t.y * t.z;
    volume_params[0] = VOLUME_SLOT(0u);
#ifdef VOLUME_SLOTS_N
#if VOLUME_SLOTS_N > 1
    volume_params[1] = VOLUME_SLOT(1u);
    volume_params[2] = VOLUME_SLOT(2u);
    volume_params[3] = VOLUME_SLOT(3u);
#endif
#if VOLUME_SLOTS_N > 4
    volume_params[4] = VOLUME_SLOT(4u);
    volume_params[5] = VOLUME_SLOT(5u);
#endif
#if VOLUME_SLOTS_N > 6
    volume_params[6] = VOLUME_SLOT(6u);
    volume_params[7] = VOLUME_SLOT(7u);
    volume_params[8] = VOLUME_SLOT(8u);
#endif
#else
    // uber_volume: the slots the model has (unread slots stay 0).
    volume_params[1] = vec4(0.0);
    volume_params[2] = vec4(0.0);
    volume_params[3] = vec4(0.0);
    volume_params[4] = vec4(0.0);
    volume_params[5] = vec4(0.0);
    volume_params[6] = vec4(0.0);
    volume_params[7] = vec4(0.0);
    volume_params[8] = vec4(0.0);
    if (slots > 1u) {
        volume_params[1] = VOLUME_SLOT(1u);
        volume_params[2] = VOLUME_SLOT(2u);
        volume_params[3] = VOLUME_SLOT(3u);
    }
    if (slots > 4u) {
        volume_params[4] = VOLUME_SLOT(4u);
        volume_params[5] = VOLUME_SLOT(5u);
    }
    if (slots > 6u) {
        volume_params[6] = VOLUME_SLOT(6u);
        volume_params[7] = VOLUME_SLOT(7u);
        volume_params[8] = VOLUME_SLOT(8u);
    }
#endif
}

#define AMBIENT_PARAMS volume_params
