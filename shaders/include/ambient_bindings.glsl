// ambit's own passes: ambient.glsl reading the frame's uniform block (layout.glsl) and the
// irradiance cube at set 0, bindings 1 (texture) and 2 (sampler).

layout(set = 0, binding = 1) uniform textureCube irradiance_map;
layout(set = 0, binding = 2) uniform sampler irradiance_sampler;

#define AMBIENT_PARAMS frame.ambient
#define AMBIENT_CUBE samplerCube(irradiance_map, irradiance_sampler)
#include "ambient.glsl"
