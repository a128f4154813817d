// The per-frame uniform block and shared constants, mirrored from engine/render/gpu_layout.rs (the source of truth; offsets are
// checked against the reflected SPIR-V in tests/gpu_layout.rs). std140.

#define MAX_LIGHTS 32

#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u

#define PROJECTION_PERSPECTIVE 0u
#define PROJECTION_ORTHOGRAPHIC 1u

// AmbientKind ids: AMBIENT_* in ambient.glsl (included by ambient_bindings.glsl).

struct Light {
    vec3 position;
    uint kind;
    vec3 color;
    float distance;
    vec3 direction;
    float decay;
    float cos_inner;
    float cos_outer;
    vec2 _pad;
};

layout(std140, set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;
    vec3 camera_position;
    uint projection_kind;
    vec3 camera_forward;
    uint light_count;
    uint ambient_model;
    uint _pad0_x;
    uint _pad0_y;
    uint _pad0_z;
    vec4 ambient[9];
    Light lights[MAX_LIGHTS];
} frame;

