// The frame's nine ambient slots as specialization constants: the specialized forward variants
// (a fixed ambient model, no probe volume) read l_A's parameters from here, not from the
// uniform block. A scene's ambient does not change from frame to frame, and llvmpipe gathers a
// uniform in a fragment shader lane by lane, 8 scalar loads per component for every 8 pixels:
// SH9's 27 floats cost about as much as its arithmetic (README, "The frame").
//
// naga cannot write OpSpecConstant, so each float below is a placeholder, 16777000 + SpecId
// (exact in f32), that build.rs turns into an OpSpecConstant with that SpecId
// (engine/vk/spirv_spec.rs). SpecId 3·slot + channel: the .xyz of `PackedAmbient`'s slots
// (engine/render/gpu_layout.rs), set per pipeline by engine/render/forward.rs.

// Only the slots the model reads hold placeholders (naga writes every constant of a module,
// used or not); the others are 0: constant 1, hemispheric 3, SH4 4, six-direction 6, SH9 9.
#if AMBIENT_MODEL == 1
#define AMBIENT_SPEC_SLOTS 1
#elif AMBIENT_MODEL == 2
#define AMBIENT_SPEC_SLOTS 3
#elif AMBIENT_MODEL == 3
#define AMBIENT_SPEC_SLOTS 4
#elif AMBIENT_MODEL == 6
#define AMBIENT_SPEC_SLOTS 6
#else
#define AMBIENT_SPEC_SLOTS 9
#endif

const vec4 AMBIENT_SPEC[9] = vec4[9](
    vec4(16777000.0, 16777001.0, 16777002.0, 0.0),
#if AMBIENT_SPEC_SLOTS > 1
    vec4(16777003.0, 16777004.0, 16777005.0, 0.0),
    vec4(16777006.0, 16777007.0, 16777008.0, 0.0),
#else
    vec4(0.0),
    vec4(0.0),
#endif
#if AMBIENT_SPEC_SLOTS > 3
    vec4(16777009.0, 16777010.0, 16777011.0, 0.0),
#else
    vec4(0.0),
#endif
#if AMBIENT_SPEC_SLOTS > 4
    vec4(16777012.0, 16777013.0, 16777014.0, 0.0),
    vec4(16777015.0, 16777016.0, 16777017.0, 0.0),
#else
    vec4(0.0),
    vec4(0.0),
#endif
#if AMBIENT_SPEC_SLOTS > 6
    vec4(16777018.0, 16777019.0, 16777020.0, 0.0),
    vec4(16777021.0, 16777022.0, 16777023.0, 0.0),
    vec4(16777024.0, 16777025.0, 16777026.0, 0.0)
#else
    vec4(0.0),
    vec4(0.0),
    vec4(0.0)
#endif
);
#define AMBIENT_PARAMS AMBIENT_SPEC
