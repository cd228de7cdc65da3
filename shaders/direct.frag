#version 460
// Deferred direct irradiance E_L · max(0, n·l) · V (SPEC §3), per G-buffer pixel.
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
    vec3 l;
    vec3 e = normal.w == GBUFFER_LIGHT_BEHIND ? vec3(0.0) : light_irradiance(p, n, l);
    float v = max(e.r, max(e.g, e.b)) > 0.0 ? shadow_visibility(shadow_map, p, n) : 0.0;
    out_direct = vec4(e * v, 1.0);
}
