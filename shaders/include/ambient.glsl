// ambit's ambient models l_A(n) (conventions.md "Ambient models"), standalone: no bindings,
// no other include, no uniform block. A caller's shader can paste this file (or
// `ambit::render::AMBIENT_GLSL`) and shade with ambit's models in its own pipeline.
//
// Parameters: a model id and nine vec4 slots `p`, exactly what `ambit::render::gpu_layout::
// pack_ambient` produces (`PackedAmbient`: id, [[f32; 4]; 9]; only .xyz is read, .w is 0):
//   AMBIENT_NONE          (0): no slot; l_A = 0.
//   AMBIENT_CONSTANT      (1): p[0] = l_A.
//   AMBIENT_HEMISPHERIC   (2): p[0] = sky l_U, p[1] = ground l_D, p[2] = unit up direction d.
//   AMBIENT_SH4           (3): p[0..4] = c00, c11, c1-1, c10 (the lecture's form: the
//                              Ramamoorthi–Hanrahan constants divided by π folded in).
//   AMBIENT_SH9           (4): p[0..9] = c00, c11, c1-1, c10, c2-2, c2-1, c21, c22, c20.
//   AMBIENT_CUBEMAP       (5): no slot: sample the irradiance cube (already E/π) at n and
//                              pass the value to ambit_ambient_cube (or use it directly).
//   AMBIENT_SIX_DIRECTION (6): p[0..6] = colours +x, −x, +y, −y, +z, −z.
// In a std140 uniform block, `uint model; vec4 p[9];` puts p at offset 16 (stride 16);
// in std430 the same. `n` is the unit world-space normal. Every model is clamped at 0 per
// channel (SH can ring negative); the result has radiance units (E/π).

#ifndef AMBIT_AMBIENT_GLSL
#define AMBIT_AMBIENT_GLSL

// AmbientKind ids (engine/lighting/ambient.rs).
#define AMBIENT_NONE 0u
#define AMBIENT_CONSTANT 1u
#define AMBIENT_HEMISPHERIC 2u
#define AMBIENT_SH4 3u
#define AMBIENT_SH9 4u
#define AMBIENT_CUBEMAP 5u
#define AMBIENT_SIX_DIRECTION 6u

// SH with 4 (count = 4) or 9 coefficients, unclamped.
vec3 ambit_ambient_sh(vec4 p[9], vec3 n, uint count) {
    vec3 c = p[0].xyz + n.x * p[1].xyz + n.y * p[2].xyz + n.z * p[3].xyz;
    if (count == 9u) {
        c += (n.x * n.y) * p[4].xyz
            + (n.y * n.z) * p[5].xyz
            + (n.z * n.x) * p[6].xyz
            + (n.x * n.x - n.y * n.y) * p[7].xyz
            + (3.0 * n.z * n.z - 1.0) * p[8].xyz;
    }
    return c;
}

// The six-direction ambient, unclamped.
vec3 ambit_ambient_six(vec4 p[9], vec3 n) {
    vec3 cx = n.x > 0.0 ? p[0].xyz : p[1].xyz;
    vec3 cy = n.y > 0.0 ? p[2].xyz : p[3].xyz;
    vec3 cz = n.z > 0.0 ? p[4].xyz : p[5].xyz;
    return cx * (n.x * n.x) + cy * (n.y * n.y) + cz * (n.z * n.z);
}

// l_A(n) of every model but the cubemap (which gives 0 here), clamped at 0.
vec3 ambit_ambient(uint model, vec4 p[9], vec3 n) {
    vec3 l = vec3(0.0);
    switch (model) {
    case AMBIENT_CONSTANT:
        l = p[0].xyz;
        break;
    case AMBIENT_HEMISPHERIC: {
        float c = dot(n, p[2].xyz);
        l = ((c + 1.0) * 0.5) * p[0].xyz + ((1.0 - c) * 0.5) * p[1].xyz;
        break;
    }
    case AMBIENT_SH4:
        l = ambit_ambient_sh(p, n, 4u);
        break;
    case AMBIENT_SH9:
        l = ambit_ambient_sh(p, n, 9u);
        break;
    case AMBIENT_SIX_DIRECTION:
        l = ambit_ambient_six(p, n);
        break;
    default:
        break;
    }
    return max(l, vec3(0.0));
}

// l_A(n) of every model: `cube` is the irradiance cube sampled at n (used by the cubemap
// model only; pass vec3(0) when there is none).
vec3 ambit_ambient_cube(uint model, vec4 p[9], vec3 n, vec3 cube) {
    return model == AMBIENT_CUBEMAP ? max(cube, vec3(0.0)) : ambit_ambient(model, p, n);
}

#endif
