// ambit's ambient models l_A(n) (conventions.md "Ambient models"), clamped at 0 per channel
// (SH can ring negative); the result has radiance units (E/π). `n` is the unit world-space
// normal. This file declares no binding and includes nothing: a caller's shader can paste it
// (`ambit::render::AMBIENT_GLSL`) and shade with ambit's models in its own pipeline.
//
// Before the file, define where the parameters live:
//   AMBIENT_PARAMS  (required) an expression of type vec4[9]: the nine slots that
//                   `ambit::render::gpu_layout::pack_ambient` produces (`PackedAmbient`);
//                   only .xyz is read (left undefined, the compiler reports it as an
//                   unknown identifier). In a std140 or std430 block `uint model; vec4 p[9];`
//                   puts p at offset 16 with stride 16 (the layout of `PackedAmbient`).
//   AMBIENT_CUBE    (optional) a samplerCube expression, e.g. `samplerCube(tex, smp)`: the
//                   irradiance cube (already E/π) of the cubemap model, sampled at LOD 0.
//                   Without it the cubemap model gives 0.
//   AMBIENT_MODEL   (optional) an AMBIENT_* id fixed at build time: adds ambient_fixed(n),
//                   whose SPIR-V holds only that model's code (5 needs AMBIENT_CUBE).
// Slots per model (AmbientKind ids, engine/lighting/ambient.rs):
//   AMBIENT_NONE          (0): none; l_A = 0.
//   AMBIENT_CONSTANT      (1): p[0] = l_A.
//   AMBIENT_HEMISPHERIC   (2): p[0] = sky l_U, p[1] = ground l_D, p[2] = unit up direction d.
//   AMBIENT_SH4           (3): p[0..4] = c00, c11, c1-1, c10 (the lecture's form: the
//                              Ramamoorthi–Hanrahan constants divided by π folded in).
//   AMBIENT_SH9           (4): p[0..9] = c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20.
//   AMBIENT_CUBEMAP       (5): none; AMBIENT_CUBE sampled at n.
//   AMBIENT_SIX_DIRECTION (6): p[0..6] = colours +x, −x, +y, −y, +z, −z.
// Functions: ambient_radiance(model, n) (model chosen at run time, clamped), ambient_fixed(n)
// (with AMBIENT_MODEL, clamped), and the unclamped terms ambient_sh4, ambient_sh9,
// ambient_hemispheric, ambient_six and (with AMBIENT_CUBE) ambient_cube.

#ifndef AMBIT_AMBIENT_GLSL
#define AMBIT_AMBIENT_GLSL

#define AMBIENT_NONE 0u
#define AMBIENT_CONSTANT 1u
#define AMBIENT_HEMISPHERIC 2u
#define AMBIENT_SH4 3u
#define AMBIENT_SH9 4u
#define AMBIENT_CUBEMAP 5u
#define AMBIENT_SIX_DIRECTION 6u

vec3 ambient_sh4(vec3 n) {
    return AMBIENT_PARAMS[0].xyz
        + n.x * AMBIENT_PARAMS[1].xyz
        + n.y * AMBIENT_PARAMS[2].xyz
        + n.z * AMBIENT_PARAMS[3].xyz;
}

vec3 ambient_sh9(vec3 n) {
    vec3 c = ambient_sh4(n);
    c += (n.x * n.y) * AMBIENT_PARAMS[4].xyz
        + (n.y * n.z) * AMBIENT_PARAMS[5].xyz
        + (n.z * n.x) * AMBIENT_PARAMS[6].xyz
        + (n.x * n.x - n.y * n.y) * AMBIENT_PARAMS[7].xyz
        + (3.0 * n.z * n.z - 1.0) * AMBIENT_PARAMS[8].xyz;
    return c;
}

vec3 ambient_six(vec3 n) {
    vec3 cx = n.x > 0.0 ? AMBIENT_PARAMS[0].xyz : AMBIENT_PARAMS[1].xyz;
    vec3 cy = n.y > 0.0 ? AMBIENT_PARAMS[2].xyz : AMBIENT_PARAMS[3].xyz;
    vec3 cz = n.z > 0.0 ? AMBIENT_PARAMS[4].xyz : AMBIENT_PARAMS[5].xyz;
    return cx * (n.x * n.x) + cy * (n.y * n.y) + cz * (n.z * n.z);
}

// ((n·d + 1)/2)·l_U + ((1 − n·d)/2)·l_D, as mix(l_D, l_U, t) = l_D·(1 − t) + l_U·t with
// t = (n·d + 1)/2.
vec3 ambient_hemispheric(vec3 n) {
    float t = 0.5 + 0.5 * dot(n, AMBIENT_PARAMS[2].xyz);
    return mix(AMBIENT_PARAMS[1].xyz, AMBIENT_PARAMS[0].xyz, t);
}

#ifdef AMBIENT_CUBE
vec3 ambient_cube(vec3 n) {
    return textureLod(AMBIENT_CUBE, n, 0.0).rgb;
}
#endif

// The model chosen at run time (ambit's uber shader and probe: FrameUniforms::ambient_model).
vec3 ambient_radiance(uint model, vec3 n) {
    vec3 l = vec3(0.0);
    switch (model) {
    case AMBIENT_CONSTANT:
        l = AMBIENT_PARAMS[0].xyz;
        break;
    case AMBIENT_HEMISPHERIC:
        l = ambient_hemispheric(n);
        break;
    case AMBIENT_SH4:
        l = ambient_sh4(n);
        break;
    case AMBIENT_SH9:
        l = ambient_sh9(n);
        break;
#ifdef AMBIENT_CUBE
    case AMBIENT_CUBEMAP:
        l = ambient_cube(n);
        break;
#endif
    case AMBIENT_SIX_DIRECTION:
        l = ambient_six(n);
        break;
    default:
        break;
    }
    return max(l, vec3(0.0));
}

#ifdef AMBIENT_MODEL
// The model fixed at build time (a specialized variant, AMBIENT_MODEL = its AmbientKind id):
// only that model's code is in the SPIR-V, so its instruction count is the model's own.
vec3 ambient_fixed(vec3 n) {
#if AMBIENT_MODEL == 1
    vec3 l = AMBIENT_PARAMS[0].xyz;
#elif AMBIENT_MODEL == 2
    vec3 l = ambient_hemispheric(n);
#elif AMBIENT_MODEL == 3
    vec3 l = ambient_sh4(n);
#elif AMBIENT_MODEL == 4
    vec3 l = ambient_sh9(n);
#elif AMBIENT_MODEL == 5
    vec3 l = ambient_cube(n);
#elif AMBIENT_MODEL == 6
    vec3 l = ambient_six(n);
#else
    vec3 l = vec3(0.0);
#endif
    return max(l, vec3(0.0));
}
#endif

#endif
