// ambit's own passes: the ambient model of the frame's uniform block (layout.glsl) and the
// irradiance cube at set 0, bindings 1 (texture) and 2 (sampler).

#include "ambient.glsl"

layout(set = 0, binding = 1) uniform textureCube irradiance_map;
layout(set = 0, binding = 2) uniform sampler irradiance_sampler;

vec3 ambient_radiance(uint model, vec3 n) {
    if (model == AMBIENT_CUBEMAP) {
        return max(textureLod(samplerCube(irradiance_map, irradiance_sampler), n, 0.0).rgb,
            vec3(0.0));
    }
    return ambit_ambient(model, frame.ambient, n);
}
