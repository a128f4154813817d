// The drawn object's material and the frame's lights as specialization constants, for the
// specialized forward variants (AMBIENT_MODEL fixed): when a scene has few distinct materials,
// each is compiled into its own pipeline with the lights, and its fragments read no uniform
// (llvmpipe gathers a uniform in a fragment shader lane by lane, 8 scalar loads per component
// for every 8 pixels; with the material and the lights constant, products such as m_D·l fold
// too).
// README, "The frame". Needs draw.glsl (Material) and layout.glsl (Light, the frame block);
// LIGHT_COUNT, the lights of a LIGHT_SET variant (at most 2), when it is one. Included before
// direct.glsl, which reads PHONG_WHOLE_GAMMA.
//
// Placeholders as in ambient_spec.glsl (16777000 + SpecId, made OpSpecConstant by build.rs),
// mirrored in engine/render/gpu_layout.rs (`forward_spec_constants`): SpecId 27 is the switch
// (1: the constants below, 0: the material window and the uniform block); SpecId 28 + i is the
// i-th float of `GpuMaterial`; SpecId 44 + 16·l + i the i-th word of light l's `GpuLight`
// (not its kind, 3, fixed by the loop it is drawn in, nor its padding, 14 and 15).

const float DRAW_BAKED = 16777027.0;
const Material MATERIAL_SPEC = Material(
    vec4(16777028.0, 16777029.0, 16777030.0, 16777031.0),
    vec4(16777032.0, 16777033.0, 16777034.0, 16777035.0),
    vec4(16777036.0, 16777037.0, 16777038.0, 16777039.0),
    vec4(16777040.0, 16777041.0, 16777042.0, 16777043.0));
#if defined(LIGHT_COUNT) && LIGHT_COUNT > 0
const Light LIGHT_SPEC_0 = Light(
    vec3(16777044.0, 16777045.0, 16777046.0), 0u,
    vec3(16777048.0, 16777049.0, 16777050.0), 16777051.0,
    vec3(16777052.0, 16777053.0, 16777054.0), 16777055.0,
    16777056.0, 16777057.0, vec2(0.0));
#endif
#if defined(LIGHT_COUNT) && LIGHT_COUNT > 1
const Light LIGHT_SPEC_1 = Light(
    vec3(16777060.0, 16777061.0, 16777062.0), 0u,
    vec3(16777064.0, 16777065.0, 16777066.0), 16777067.0,
    vec3(16777068.0, 16777069.0, 16777070.0), 16777071.0,
    16777072.0, 16777073.0, vec2(0.0));
#endif

// The switch arrives as an argument: naga evaluates an expression of constants at build time,
// where the switch still holds its placeholder; the driver sees the specialized value and
// keeps one branch (inlined, the test is constant).
bool draw_baked(float baked) {
    return baked != 0.0;
}

// Whether Phong's γ is compiled in and a whole number in [1, 255]: then direct.glsl raises to
// it by repeated squaring (folded by the driver, like the switch; on the uniform path the
// switch alone decides and pow stays).
bool draw_whole_gamma(float gamma) {
    return draw_baked(DRAW_BAKED) && gamma >= 1.0 && gamma <= 255.0 && gamma == floor(gamma);
}
#define PHONG_WHOLE_GAMMA draw_whole_gamma

Material draw_material() {
    if (draw_baked(DRAW_BAKED)) {
        return MATERIAL_SPEC;
    }
    return object.material;
}

#ifdef LIGHT_COUNT
// Light `i` of the frame (a constant index once the driver unrolls the light loops).
Light draw_light(uint i) {
#if LIGHT_COUNT > 0
    if (draw_baked(DRAW_BAKED)) {
#if LIGHT_COUNT > 1
        if (i != 0u) {
            return LIGHT_SPEC_1;
        }
#endif
        return LIGHT_SPEC_0;
    }
#endif
    return frame.lights[i];
}
#endif
