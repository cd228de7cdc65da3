// Direct lighting from the frame's lights (lights.light[], frame.glsl), per SPEC §3.
#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL
#include "frame.glsl"

uint light_type(uint li) {
    return lights.light[li].type;
}

// The light's intensity towards a point whose unit direction to light
// `li` is l, over its colour: a spot's KHR_lights_punctual cone falloff, a
// patch's cosine lobe, 1 for every other light. The direct light and the
// RSM's flux both use it, so the two see the same light.
float light_falloff(uint li, vec3 l) {
    if (light_type(li) == LIGHT_PATCH) {
        float c = dot(lights.light[li].direction, -l);
        return lights.light[li].cos_outer < -0.5 ? abs(c) : max(c, 0.0);
    }
    if (light_type(li) != LIGHT_SPOT) return 1.0;
    float cos_outer = lights.light[li].cos_outer, cos_inner = lights.light[li].cos_inner;
    float cd = dot(lights.light[li].direction, -l);
    float t = clamp((cd - cos_outer) / max(0.001, cos_inner - cos_outer), 0.0, 1.0);
    return t * t;
}

// From p towards light `li`, unnormalised: the way back along a sun's
// direction, else to the light's position (its length the distance).
vec3 light_vector(uint li, vec3 p) {
    return light_type(li) == LIGHT_DIRECTIONAL ? -lights.light[li].direction : lights.light[li].position - p;
}

// Irradiance at p (unit normal n) from light `li`, without visibility; `l`
// is the unit direction from p towards the light.
vec3 light_irradiance(uint li, vec3 p, vec3 n, out vec3 l) {
    vec3 color = lights.light[li].color;
    if (light_type(li) == LIGHT_DIRECTIONAL) {
        l = -lights.light[li].direction;
        return color * max(0.0, dot(n, l));
    }
    vec3 to_light = lights.light[li].position - p;
    float dist2 = dot(to_light, to_light);
    l = to_light * inversesqrt(max(dist2, 1e-30));
    float attenuation = light_falloff(li, l);
    float min_dist = frame.direct_min_distance;
    return color * attenuation * max(0.0, dot(n, l)) / max(dist2, min_dist * min_dist);
}

// G-buffer normal.w: 0 on background; on geometry 1 + a mask whose bit i
// says that light i lies behind the side of the surface the camera sees
// (its geometric normal faces away from the light), so that no direct
// light of that light reaches that side whatever its shading normal says
// (a bent vertex normal on a leaf lit from behind, a smooth mesh past its
// terminator): the ground truth's shadow rays meet the surface itself
// there. Half floats hold the integers to 2048 exactly: the first
// GBUFFER_BEHIND_LIGHTS lights are marked; later ones rely on their
// shadows alone.
#define GBUFFER_BEHIND_LIGHTS 10u

// normal.w of a surface with the lights of `mask` behind it.
float gbuffer_side(uint mask) {
    return 1.0 + float(mask);
}

// Whether the G-buffer's normal.w (on geometry) marks light `li` behind.
bool light_behind(float side, uint li) {
    return li < GBUFFER_BEHIND_LIGHTS && ((uint(side - 1.0) >> li) & 1u) != 0u;
}

// The cube face (0–5: +x, -x, +y, -y, +z, -z) of a point `to_p` from the light.
uint cube_face(vec3 to_p) {
    vec3 a = abs(to_p);
    if (a.x >= a.y && a.x >= a.z) return to_p.x > 0.0 ? 0u : 1u;
    if (a.y >= a.z) return to_p.y > 0.0 ? 2u : 3u;
    return to_p.z > 0.0 ? 4u : 5u;
}

// Shadow-map layer of light `li` for a point `to_p` from it: its one layer,
// or the cube face of the major axis when it has six (point lights, wide spots).
uint shadow_layer(uint li, vec3 to_p) {
    uint first = lights.light[li].first_layer;
    return lights.light[li].layers < 2u ? first : first + cube_face(to_p);
}

// Fraction of a 3x3 PCF footprint (bilinear comparisons) that sees light `li`.
float shadow_visibility(uint li, sampler2DArrayShadow shadow_map, vec3 p, vec3 n) {
    vec3 position = lights.light[li].position;
    vec3 to_p = p - position;
    float texel_size = lights.light[li].texel_size;
    float texel = light_type(li) == LIGHT_DIRECTIONAL ? texel_size : texel_size * length(to_p);
    // Normal offset: move the lookup off the surface by a few texels, so a
    // surface never shadows itself (no acne), scaled with the texel size.
    vec3 q = p + n * (frame.shadow_normal_offset * texel);
    // The face of the point actually looked up (the offset may cross a seam).
    uint layer = shadow_layer(li, q - position);
    vec4 clip = map_layers.layer[layer].view_proj * vec4(q, 1.0);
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
