#version 450
// Forward pass, vertex stage: world position and the inverse-transpose normal.
#include "layout.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

layout(location = 0) out vec3 v_world_position;
layout(location = 1) out vec3 v_world_normal;

void main() {
    vec4 world = draw.model * vec4(a_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_world_position = world.xyz;
    // cofactor(M) = det(M) M^-T; the sign of det keeps normals outward under mirroring.
    mat3 m = mat3(draw.model[0].xyz, draw.model[1].xyz, draw.model[2].xyz);
    mat3 cof = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    float det_sign = sign(dot(m[0], cross(m[1], m[2])));
    v_world_normal = normalize(cof * a_normal) * det_sign;
}
