// Direct light of the course's models (conventions.md "Lights"): Lambert diffuse plus Phong
// specular with r = 2n(d·n) − d, following the lecture literally (specular is not gated by d·n).
// Needs layout.glsl.

float saturate1(float v) {
    return clamp(v, 0.0, 1.0);
}

// Phong lobe clamp(w_r·r)^γ with 0^γ = 0 (pow(0, γ) is undefined in GLSL).
float phong(vec3 w_r, vec3 r, float gamma) {
    float s = saturate1(dot(w_r, r));
    return s > 0.0 ? pow(s, gamma) : 0.0;
}

vec3 direct_light(Light light, vec3 x, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    vec3 d;
    vec3 l = light.color;
    if (light.kind == LIGHT_DIRECTIONAL) {
        d = light.direction;
    } else {
        vec3 to_light = light.position - x;
        float dist = length(to_light);
        d = to_light / dist;
        l *= pow(light.distance / dist, light.decay);
        if (light.kind == LIGHT_SPOT) {
            float cone = (dot(-d, light.direction) - light.cos_outer)
                / (light.cos_inner - light.cos_outer);
            l *= saturate1(cone);
        }
    }
    float dn = dot(d, n);
    vec3 r = 2.0 * n * dn - d;
    return l * (m_d * saturate1(dn) + m_s * phong(w_r, r, gamma));
}
