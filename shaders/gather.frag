#version 460
// `gather`: RSM gather per indirect-buffer pixel, at the G-buffer pixel it
// stands for, with the draw's sample subset (one draw per sub-buffer when
// interleaving).
#define USE_RSM_OFFSETS
#include "vpl.glsl"
#include "subset.glsl"

layout(location = 0) out vec4 out_indirect;

void main() {
    ivec2 src = receiver_pixel(ivec2(gl_FragCoord.xy));
    vec4 normal = texelFetch(gbuffer_normal, src, 0);
    if (normal.w == 0.0) {
        out_indirect = vec4(0.0);
        return;
    }
    vec3 x = texelFetch(gbuffer_position, src, 0).xyz;
    out_indirect = vec4(rsm_gather_subset(x, normalize(normal.xyz), subset.first, subset.count, subset.scale), 1.0);
    visibility_count(VISIBILITY_STAGE_LIGHTING, uint(gl_FragCoord.x) + uint(gl_FragCoord.y));
}
