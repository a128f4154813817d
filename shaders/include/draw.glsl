// Per-draw push constants, mirrored from engine/render/gpu_layout.rs (DrawPush).

layout(push_constant) uniform DrawPush {
    mat4 model;
    vec4 diffuse_shininess;
    vec4 specular;
    vec4 emission;
    vec4 ambient;
} draw;
