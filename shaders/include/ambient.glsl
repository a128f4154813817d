// l_A(n) for every ambient model (conventions.md "Ambient models"), clamped at 0.
// Needs layout.glsl and the irradiance cubemap bindings.

layout(set = 0, binding = 1) uniform textureCube irradiance_map;
layout(set = 0, binding = 2) uniform sampler irradiance_sampler;

vec3 ambient_sh(vec3 n, uint count) {
    vec3 c = frame.ambient[0].xyz
        + n.x * frame.ambient[1].xyz
        + n.y * frame.ambient[2].xyz
        + n.z * frame.ambient[3].xyz;
    if (count == 9u) {
        c += (n.x * n.y) * frame.ambient[4].xyz
            + (n.y * n.z) * frame.ambient[5].xyz
            + (n.z * n.x) * frame.ambient[6].xyz
            + (n.x * n.x - n.y * n.y) * frame.ambient[7].xyz
            + (3.0 * n.z * n.z - 1.0) * frame.ambient[8].xyz;
    }
    return c;
}

vec3 ambient_six(vec3 n) {
    vec3 cx = n.x > 0.0 ? frame.ambient[0].xyz : frame.ambient[1].xyz;
    vec3 cy = n.y > 0.0 ? frame.ambient[2].xyz : frame.ambient[3].xyz;
    vec3 cz = n.z > 0.0 ? frame.ambient[4].xyz : frame.ambient[5].xyz;
    return cx * (n.x * n.x) + cy * (n.y * n.y) + cz * (n.z * n.z);
}

vec3 ambient_radiance(uint model, vec3 n) {
    vec3 l = vec3(0.0);
    switch (model) {
    case AMBIENT_CONSTANT:
        l = frame.ambient[0].xyz;
        break;
    case AMBIENT_HEMISPHERIC: {
        float c = dot(n, frame.ambient[2].xyz);
        l = ((c + 1.0) * 0.5) * frame.ambient[0].xyz + ((1.0 - c) * 0.5) * frame.ambient[1].xyz;
        break;
    }
    case AMBIENT_SH4:
        l = ambient_sh(n, 4u);
        break;
    case AMBIENT_SH9:
        l = ambient_sh(n, 9u);
        break;
    case AMBIENT_CUBEMAP:
        l = textureLod(samplerCube(irradiance_map, irradiance_sampler), n, 0.0).rgb;
        break;
    case AMBIENT_SIX_DIRECTION:
        l = ambient_six(n);
        break;
    default:
        break;
    }
    return max(l, vec3(0.0));
}
