#version 460
// Deferred direct irradiance Σ_lights E_L · max(0, n·l) · V (SPEC §3), per
// G-buffer pixel: each light's shadow lookup in its own layers of the map.
#include "frame.glsl"
#include "lighting.glsl"

layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(set = 1, binding = 2) uniform sampler2DArrayShadow shadow_map;

layout(location = 0) out vec4 out_direct;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 normal = texelFetch(gbuffer_normal, px, 0);
    if (normal.w == 0.0) {
        out_direct = vec4(0.0);
        return;
    }
    vec3 p = texelFetch(gbuffer_position, px, 0).xyz;
    vec3 n = normalize(normal.xyz);
    vec3 sum = vec3(0.0);
    for (uint li = 0u; li < frame.light_count; ++li) {
        vec3 l;
        vec3 e = light_behind(normal.w, li) ? vec3(0.0) : light_irradiance(li, p, n, l);
        float v = max(e.r, max(e.g, e.b)) > 0.0 ? shadow_visibility(li, shadow_map, p, n) : 0.0;
        sum += e * v;
    }
    out_direct = vec4(sum, 1.0);
}
