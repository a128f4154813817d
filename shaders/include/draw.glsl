// Per-draw push constants and the drawn object's material, mirrored from
// engine/render/gpu_layout.rs (DrawPush, GpuMaterial).

layout(push_constant) uniform DrawPush {
    mat4 model;
    // cofactor(M) · sign(det M) of the model's 3×3 part: normals stay outward under mirroring.
    mat3 normal_matrix;
    uint object;
    uint _pad0;
    uint _pad1;
    uint _pad2;
} draw;

struct Material {
    vec4 diffuse_shininess;
    vec4 specular;
    vec4 emission;
    vec4 ambient;
};

// The drawn object's material: a window of the material buffer bound per draw with a dynamic
// offset (engine/render/forward.rs), read at constant offsets.
layout(std140, set = 0, binding = 3) uniform ObjectMaterial {
    Material material;
} object;
