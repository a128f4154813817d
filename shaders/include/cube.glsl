// Cubemap face geometry per the Vulkan spec's "Cube Map Face Selection" table; faces
// +X, −X, +Y, −Y, +Z, −Z; (s, t) in [0, 1], t = 0 on the top row. Mirrors
// engine/lighting/cubemap.rs (face_dir).

vec3 cube_face_dir(uint face, float s, float t) {
    float sc = 2.0 * s - 1.0;
    float tc = 2.0 * t - 1.0;
    vec3 d;
    switch (face) {
    case 0u: d = vec3(1.0, -tc, -sc); break;
    case 1u: d = vec3(-1.0, -tc, sc); break;
    case 2u: d = vec3(sc, 1.0, tc); break;
    case 3u: d = vec3(sc, -1.0, -tc); break;
    case 4u: d = vec3(sc, -tc, 1.0); break;
    default: d = vec3(-sc, -tc, -1.0); break;
    }
    return normalize(d);
}
