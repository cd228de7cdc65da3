#version 460
// `exhaustive`: every RSM texel is a VPL. One dispatch sums a band of RSM
// rows into the indirect buffer (adding to the earlier bands), so that no
// dispatch runs long enough to trip a GPU watchdog.
#include "vpl.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 7, rgba32f) uniform image2D indirect_lowres;
layout(push_constant) uniform ExhaustivePush {
    uint layer;
    uint row_begin;
    uint row_end;
    uint accumulate;
} push;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(q), frame.indirect_size))) return;
    ivec2 src = indirect_source_pixel(q);
    vec4 normal = texelFetch(gbuffer_normal, src, 0);
    vec3 sum = vec3(0.0);
    if (normal.w != 0.0) {
        vec3 x = texelFetch(gbuffer_position, src, 0).xyz;
        sum = rsm_sum_rows(x, normalize(normal.xyz), push.layer, push.row_begin, push.row_end);
    }
    if (push.accumulate != 0u) sum += imageLoad(indirect_lowres, q).rgb;
    imageStore(indirect_lowres, q, vec4(sum, 1.0));
    visibility_count(VISIBILITY_STAGE_LIGHTING, uint(q.x + q.y));
}
