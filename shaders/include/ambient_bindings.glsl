// ambit's own passes: ambient.glsl reading the frame's uniform block (layout.glsl) and the
// irradiance cube at set 0, bindings 1 (texture) and 2 (sampler). A probe volume's variant
// defines AMBIENT_PARAMS first (volume.glsl: the blended probe parameters); a specialized
// variant without one (AMBIENT_MODEL fixed) takes them as specialization constants
// (ambient_spec.glsl); the uber variant reads the frame's uniform block.

layout(set = 0, binding = 1) uniform textureCube irradiance_map;
layout(set = 0, binding = 2) uniform sampler irradiance_sampler;

#if defined(AMBIENT_MODEL) && !defined(AMBIENT_PARAMS)
#if AMBIENT_MODEL != 0 && AMBIENT_MODEL != 5
#include "ambient_spec.glsl"
#endif
#endif
#ifndef AMBIENT_PARAMS
#define AMBIENT_PARAMS frame.ambient
#endif
#define AMBIENT_CUBE samplerCube(irradiance_map, irradiance_sampler)
#include "ambient.glsl"
