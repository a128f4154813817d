// l_A(n) for every ambient model (conventions.md "Ambient models"), clamped at 0.
// Needs layout.glsl and the irradiance cubemap bindings.

layout(set = 0, binding = 1) uniform textureCube irradiance_map;
layout(set = 0, binding = 2) uniform sampler irradiance_sampler;

vec3 ambient_sh4(vec3 n) {
    return frame.ambient[0].xyz
        + n.x * frame.ambient[1].xyz
        + n.y * frame.ambient[2].xyz
        + n.z * frame.ambient[3].xyz;
}

vec3 ambient_sh9(vec3 n) {
    vec3 c = ambient_sh4(n);
    c += (n.x * n.y) * frame.ambient[4].xyz
        + (n.y * n.z) * frame.ambient[5].xyz
        + (n.z * n.x) * frame.ambient[6].xyz
        + (n.x * n.x - n.y * n.y) * frame.ambient[7].xyz
        + (3.0 * n.z * n.z - 1.0) * frame.ambient[8].xyz;
    return c;
}

vec3 ambient_six(vec3 n) {
    vec3 cx = n.x > 0.0 ? frame.ambient[0].xyz : frame.ambient[1].xyz;
    vec3 cy = n.y > 0.0 ? frame.ambient[2].xyz : frame.ambient[3].xyz;
    vec3 cz = n.z > 0.0 ? frame.ambient[4].xyz : frame.ambient[5].xyz;
    return cx * (n.x * n.x) + cy * (n.y * n.y) + cz * (n.z * n.z);
}

vec3 ambient_hemispheric(vec3 n) {
    float c = dot(n, frame.ambient[2].xyz);
    return ((c + 1.0) * 0.5) * frame.ambient[0].xyz + ((1.0 - c) * 0.5) * frame.ambient[1].xyz;
}

vec3 ambient_cube(vec3 n) {
    return textureLod(samplerCube(irradiance_map, irradiance_sampler), n, 0.0).rgb;
}

// The model chosen at run time (the uber shader, the probe): FrameUniforms::ambient_model.
vec3 ambient_radiance(uint model, vec3 n) {
    vec3 l = vec3(0.0);
    switch (model) {
    case AMBIENT_CONSTANT:
        l = frame.ambient[0].xyz;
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
    case AMBIENT_CUBEMAP:
        l = ambient_cube(n);
        break;
    case AMBIENT_SIX_DIRECTION:
        l = ambient_six(n);
        break;
    default:
        break;
    }
    return max(l, vec3(0.0));
}

#ifdef AMBIENT_MODEL
// The model fixed at build time (a specialised variant, AMBIENT_MODEL = its AmbientKind id):
// only that model's code is in the SPIR-V, so its instruction count is the model's own.
vec3 ambient_fixed(vec3 n) {
#if AMBIENT_MODEL == 1
    vec3 l = frame.ambient[0].xyz;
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
