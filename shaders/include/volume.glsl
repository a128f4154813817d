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

#ifdef AMBIENT_MODEL
#if AMBIENT_MODEL == 1
#define VOLUME_SLOTS 1u
#elif AMBIENT_MODEL == 6
#define VOLUME_SLOTS 6u
#elif AMBIENT_MODEL == 4
#define VOLUME_SLOTS 9u
#else
#define VOLUME_SLOTS 4u
#endif
#else
#define VOLUME_SLOTS counts.w
#endif

void volume_blend(vec3 x) {
    vec4 first = volume.data[0];
    vec4 spacing = volume.data[1];
    uvec4 counts = uvec4(volume.data[2]);
    uvec3 n = counts.xyz;
    vec3 u = clamp((x - first.xyz) / spacing.xyz, vec3(0.0), vec3(n - uvec3(1u)));
    uvec3 lo = min(uvec3(floor(u)), max(n, uvec3(2u)) - uvec3(2u));
    uvec3 hi = min(lo + uvec3(1u), n - uvec3(1u));
    vec3 t = u - vec3(lo);
    for (uint s = 0u; s < 9u; s++) {
        volume_params[s] = vec4(0.0);
    }
    for (uint c = 0u; c < 8u; c++) {
        bool bx = (c & 1u) != 0u;
        bool by = (c & 2u) != 0u;
        bool bz = (c & 4u) != 0u;
        uvec3 cell = uvec3(bx ? hi.x : lo.x, by ? hi.y : lo.y, bz ? hi.z : lo.z);
        float w = (bx ? t.x : 1.0 - t.x) * (by ? t.y : 1.0 - t.y) * (bz ? t.z : 1.0 - t.z);
        uint base = VOLUME_HEADER + (cell.x + n.x * (cell.y + n.y * cell.z)) * VOLUME_SLOTS;
        for (uint s = 0u; s < VOLUME_SLOTS; s++) {
            volume_params[s] += w * volume.data[base + s];
        }
    }
}

#define AMBIENT_PARAMS volume_params
