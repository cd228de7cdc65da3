#version 460
// Reflective shadow map texel (SPEC §3): world position, unit normal facing
// the light, and the flux Φ_p the texel's patch reflects, stored in units of
// frame.rsm_flux_unit so that half floats hold it at any light strength.
#include "frame.glsl"
#include "lighting.glsl"
#include "material.glsl"

// Relative to the camera (rsm.vert).
layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;
// COLOR_0, multiplying the base colour (glTF).
layout(location = 3) in vec4 v_color;

layout(set = 1, binding = 0) uniform sampler2D base_color_texture;
layout(push_constant) uniform RsmPush {
    vec4 base_color;
    uint layer;
    // Alpha below it is not surface (glTF MASK; -1: opaque).
    float alpha_cutoff;
} push;

// xyz: world position; w: area of the texel's patch on the surface (m²),
// the size of the disc the regularised VPL kernel spreads the VPL over.
layout(location = 0) out vec4 out_position;
// xyz: unit normal, facing the light.
layout(location = 1) out vec4 out_normal;
// rgb: Φ_p / Φ_unit.
layout(location = 2) out vec4 out_flux;

// Smallest cosine between the light and a surface used for the patch area
// A⊥/cos (grazing texels would otherwise get unbounded discs).
const float MIN_PATCH_COS = 0.01;

void main() {
    vec3 p = v_position + frame.camera_position;
    float len = length(v_normal);
    vec3 geometric = normalize(cross(dFdx(v_position), dFdy(v_position)));
    vec3 n = len > 1e-12 ? v_normal / len : geometric;
    uint li = map_layers.layer[push.layer].light;
    vec3 to_light = light_vector(li, p);
    if (any(isnan(n))) n = normalize(to_light);
    if (dot(n, to_light) < 0.0) n = -n;
    vec4 base = push.base_color * v_color * texture(base_color_texture, v_uv);
    if (alpha_cut(push.base_color.a * v_color.a, push.alpha_cutoff, base_color_texture, v_uv)) discard;
    vec3 albedo = clamp(base.rgb, 0.0, 1.0);
    vec3 light = lights.light[li].color;
    float strength = max(light.r, max(light.g, light.b));
    float texel_measure = lights.light[li].texel_measure;
    vec3 flux;
    float perpendicular_area;
    float cos_surface;
    if (light_type(li) == LIGHT_DIRECTIONAL) {
        // Φ = ρ E_L A⊥ with A⊥ the texel's constant footprint.
        flux = albedo * light / max(strength, 1e-30);
        perpendicular_area = texel_measure;
        cos_surface = dot(n, -lights.light[li].direction);
    } else {
        // Φ = ρ I(ω) Ω with Ω = area·cos³θ at this texel's ray.
        float dist = length(to_light);
        vec3 l = to_light / max(dist, 1e-30);
        float cos_axis = max(0.0, dot(-l, map_layers.layer[push.layer].axis));
        float omega_rel = cos_axis * cos_axis * cos_axis;
        float attenuation = light_falloff(li, l);
        // A texel beyond its cube face's 90° belongs to the neighbouring face.
        if (lights.light[li].layers > 1u && shadow_layer(li, -to_light) != push.layer) attenuation = 0.0;
        flux = albedo * light / max(strength, 1e-30) * attenuation * omega_rel;
        perpendicular_area = texel_measure * omega_rel * dist * dist;
        cos_surface = dot(n, l);
    }
    // In the frame's unit (1 for its strongest light: the image's bits).
    flux *= lights.light[li].flux_scale;
    out_position = vec4(p, perpendicular_area / max(cos_surface, MIN_PATCH_COS));
    out_normal = vec4(n, 1.0);
    out_flux = vec4(flux, 1.0);
}
