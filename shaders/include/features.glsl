// Compile-time features of the forward pass (engine/render/features.rs chooses them from the
// scene). Each define left out of a variant means "decide at run time" (the uber variant):
// - AMBIENT_MODEL: the AmbientKind id, else FrameUniforms::ambient_model.
// - LIGHT_SET: DPS, the number of directional (D), point (P) and spot (S) lights as decimal
//   digits (e.g. 110 = one directional and one point light), lights packed in that order;
//   else the loop over FrameUniforms::light_count that switches on each light's kind.
// - SPECULAR, EMISSION: 0 when no material of the scene has m_S > 0 (m_E > 0), compiling
//   the term out; default 1.
// - ORTHOGRAPHIC: 0 or 1, else FrameUniforms::projection_kind.
#ifndef SPECULAR
#define SPECULAR 1
#endif
#ifndef EMISSION
#define EMISSION 1
#endif
