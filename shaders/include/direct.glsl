// Direct light of the course's models (conventions.md "Lights"): Lambert diffuse plus Phong
// specular with r = 2n(d·n) − d, following the lecture literally (specular is not gated by d·n).
// Needs layout.glsl and features.glsl (SPECULAR).

float saturate1(float v) {
    return clamp(v, 0.0, 1.0);
}

// v / |v| as v · inversesqrt(v·v): llvmpipe compiles normalize() to a square root and a
// division per component, and inversesqrt to one square root and one division. One more
// rounding per component (≤ 1 ulp). With forward.vert's vector to the camera it halves the
// shading cost over the floor of one large square with every lane covered (README, "Fast
// frames", tenth stop).
vec3 unit_vector(vec3 v) {
    return v * inversesqrt(dot(v, v));
}

// s^e for a whole e < 256 by repeated squaring: eight steps, each multiplying in one bit of e.
// With e a specialization constant the driver unrolls the loop and keeps only the products e
// needs (five squarings for e = 32), where llvmpipe's pow is exp2(e·log2 s), two polynomial
// approximations with their range reduction. At most e − 1 roundings compound: relative error
// ≤ (e − 1)·2^-24 (tests/gpu/fast_frames.rs, whole_shininess_is_raised_by_squaring_...).
float pow_whole(float s, uint e) {
    float r = 1.0;
    float b = s;
    for (uint k = 0u; k < 8u; k++) {
        if ((e & 1u) != 0u) {
            r *= b;
        }
        b *= b;
        e >>= 1u;
    }
    return r;
}

// Phong lobe clamp(w_r·r)^γ with 0^γ = 0 (pow(0, γ) is undefined in GLSL), so γ = 0 gives the
// indicator of w_r·r > 0. PHONG_WHOLE_GAMMA(γ), when the includer defines it, says that γ is
// a whole number in [1, 255] fixed at build time (draw_spec.glsl): then it is raised to by
// pow_whole (0^γ = 0 by the products themselves).
float phong(vec3 w_r, vec3 r, float gamma) {
    float s = saturate1(dot(w_r, r));
#ifdef PHONG_WHOLE_GAMMA
    if (PHONG_WHOLE_GAMMA(gamma)) {
        return pow_whole(s, uint(gamma));
    }
#endif
    return s > 0.0 ? pow(s, gamma) : 0.0;
}

// The largest f32: radiance saturates here instead of overflowing to Inf.
#define RADIANCE_MAX 3.4028235e38

// l · (m_D clamp(d·n) + m_S clamp(w_r·r)^γ) for a light of radiance l from direction d; a zero
// material term gives 0 even for an infinite l (never Inf · 0 = NaN).

vec3 lambert_phong(vec3 l, vec3 d, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    float dn = dot(d, n);
    vec3 c = m_d * saturate1(dn);
#if SPECULAR
    vec3 r = n * (2.0 * dn) - d; // one scalar product, not (2n)·dn per component
    c += m_s * phong(w_r, r, gamma);
#endif
    // l saturated first: finite, so a zero term stays 0; an overflowing product becomes Inf,
    // which the forward pass saturates at the end.
    return min(l, vec3(RADIANCE_MAX)) * c;
}

// l · att with the attenuation saturated (a light on the surface, or g/|p−x| huge).
vec3 attenuated(vec3 color, float att) {
    return color * min(att, RADIANCE_MAX);
}

vec3 directional_light(Light light, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    return lambert_phong(light.color, light.direction, n, w_r, m_d, m_s, gamma);
}

vec3 point_light(Light light, vec3 x, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    vec3 to_light = light.position - x;
    float dist = length(to_light);
    if (dist == 0.0) {
        return vec3(0.0);
    }
    vec3 d = to_light / dist;
    vec3 l = attenuated(light.color, pow(light.distance / dist, light.decay));
    return lambert_phong(l, d, n, w_r, m_d, m_s, gamma);
}

vec3 spot_light(Light light, vec3 x, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    vec3 to_light = light.position - x;
    float dist = length(to_light);
    if (dist == 0.0) {
        return vec3(0.0);
    }
    vec3 d = to_light / dist;
    float cone = saturate1((dot(-d, light.direction) - light.cos_outer)
        / (light.cos_inner - light.cos_outer));
    float att = pow(light.distance / dist, light.decay);
    vec3 l = cone > 0.0 ? attenuated(light.color, att) * cone : vec3(0.0);
    return lambert_phong(l, d, n, w_r, m_d, m_s, gamma);
}

// Any light, by its kind (the generic light loop).
vec3 direct_light(Light light, vec3 x, vec3 n, vec3 w_r, vec3 m_d, vec3 m_s, float gamma) {
    if (light.kind == LIGHT_DIRECTIONAL) {
        return directional_light(light, n, w_r, m_d, m_s, gamma);
    } else if (light.kind == LIGHT_POINT) {
        return point_light(light, x, n, w_r, m_d, m_s, gamma);
    }
    return spot_light(light, x, n, w_r, m_d, m_s, gamma);
}
