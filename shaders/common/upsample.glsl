// `upsample`'s recomputation (src/passes/upsample.rs): the pixels the
// interpolation (upsample_interpolate.comp) found no valid neighbour for,
// listed in `recompute`, each recomputed at full resolution with the
// frame's estimator `upsample_recompute(x, n)`, which the including shader
// defines after including this file. One invocation per listed pixel, an
// indirect dispatch sized by the interpolation. A recomputation too long
// for one dispatch (the exhaustive sum) is split into bands of RSM rows,
// one dispatch each: band 0 writes, each later band adds its rows' sum.
#ifndef UPSAMPLE_GLSL
#define UPSAMPLE_GLSL
#include "upsample_list.glsl"
#include "visibility.glsl"

layout(local_size_x = 64) in;
layout(set = 1, binding = 7, rgba32f) uniform image2D indirect;

// The frame's estimator at one pixel, defined by the including shader.
vec3 upsample_recompute(vec3 x, vec3 n);

void main() {
    uint base = recompute_list();
    uint count = recompute[base];
    // The dispatch has at most 65535 groups: beyond 64 × 65535 listed
    // pixels each invocation takes every (64 × 65535)th.
    for (uint i = gl_GlobalInvocationID.x; i < count; i += 64u * 65535u) {
        uint packed = recompute[base + 4u + i];
        ivec2 p = ivec2(packed & 0xffffu, packed >> 16);
        vec3 x = texelFetch(gbuffer_position, p, 0).xyz;
        vec3 n = normalize(texelFetch(gbuffer_normal, p, 0).xyz);
        vec3 e = upsample_recompute(x, n);
        if (push.band > 0u) e += imageLoad(indirect, p).rgb;
        imageStore(indirect, p, vec4(e, 1.0));
    }
    visibility_count(VISIBILITY_STAGE_UPSAMPLE, gl_GlobalInvocationID.x);
}

#endif
