// Direct lighting from the frame's one light, per SPEC §3.
#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL
#include "frame.glsl"

uint light_type() {
    return frame.light_type;
}

// A spot's KHR_lights_punctual cone falloff towards a point whose unit
// direction to the light is l (1 for every other light). The direct light
// and the RSM's flux both use it, so the two see the same light.
float spot_falloff(vec3 l) {
    if (light_type() != LIGHT_SPOT) return 1.0;
    float cd = dot(frame.light_direction, -l);
    float t = clamp((cd - frame.light_cos_outer) / max(0.001, frame.light_cos_inner - frame.light_cos_outer), 0.0, 1.0);
    return t * t;
}

// From p towards the light, unnormalised: the way back along a sun's
// direction, else to the light's position (its length the distance).
vec3 light_vector(vec3 p) {
    return light_type() == LIGHT_DIRECTIONAL ? -frame.light_direction : frame.light_position - p;
}

// Irradiance at p (unit normal n) from the light, without visibility; `l` is
// the unit direction from p towards the light.
vec3 light_irradiance(vec3 p, vec3 n, out vec3 l) {
    vec3 color = frame.light_color;
    if (light_type() == LIGHT_DIRECTIONAL) {
        l = -frame.light_direction;
        return color * max(0.0, dot(n, l));
    }
    vec3 to_light = frame.light_position - p;
    float dist2 = dot(to_light, to_light);
    l = to_light * inversesqrt(max(dist2, 1e-30));
    float attenuation = spot_falloff(l);
    float min_dist = frame.direct_min_distance;
    return color * attenuation * max(0.0, dot(n, l)) / max(dist2, min_dist * min_dist);
}

// G-buffer normal.w where the light lies behind the side of the surface the
// camera sees (its geometric normal faces away from the light), so that no
// direct light reaches that side whatever its shading normal says (a bent
// vertex normal on a leaf lit from behind, a smooth mesh past its
// terminator): the ground truth's shadow rays meet the surface itself
// there. 1 elsewhere on geometry, 0 on background.
#define GBUFFER_LIGHT_BEHIND 0.5

// Shadow-map layer for a point `to_p` from the light: the cube face of the
// major axis when the map has six layers (point lights, wide spots).
uint shadow_layer(vec3 to_p) {
    if (frame.light_layers < 2u) return 0u;
    vec3 a = abs(to_p);
    if (a.x >= a.y && a.x >= a.z) return to_p.x > 0.0 ? 0u : 1u;
    if (a.y >= a.z) return to_p.y > 0.0 ? 2u : 3u;
    return to_p.z > 0.0 ? 4u : 5u;
}

// Fraction of a 3x3 PCF footprint (bilinear comparisons) that sees the light.
float shadow_visibility(sampler2DArrayShadow shadow_map, vec3 p, vec3 n) {
    vec3 to_p = p - frame.light_position;
    float texel = light_type() == LIGHT_DIRECTIONAL ? frame.light_texel_size : frame.light_texel_size * length(to_p);
    // Normal offset: move the lookup off the surface by a few texels, so a
    // surface never shadows itself (no acne), scaled with the texel size.
    vec3 q = p + n * (frame.shadow_normal_offset * texel);
    // The face of the point actually looked up (the offset may cross a seam).
    uint layer = shadow_layer(q - frame.light_position);
    vec4 clip = frame.light_view_proj[layer] * vec4(q, 1.0);
    if (clip.w <= 0.0) return 1.0;
    vec3 ndc = clip.xyz / clip.w;
    if (ndc.z >= 1.0) return 1.0;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    vec2 step = 1.0 / vec2(textureSize(shadow_map, 0).xy);
    float sum = 0.0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
            sum += texture(shadow_map, vec4(uv + vec2(dx, dy) * step, float(layer), ndc.z));
    return sum / 9.0;
}

#endif
