// Per-draw push constants and the per-object materials, mirrored from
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

layout(std430, set = 0, binding = 3) readonly buffer Materials {
    Material materials[];
} objects;
