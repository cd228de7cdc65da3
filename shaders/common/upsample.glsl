// `upsample`: the indirect buffer to output resolution. Each pixel
// interpolates the four nearest indirect samples bilinearly, keeping only
// those on the same surface (normals within frame.same_surface_normal_cos, and within
// frame.same_surface_plane_tolerance of the pixel's tangent plane); where none is kept it
// recomputes its own estimate at full resolution with the frame's
// estimator, `upsample_recompute(x, n)`, which the including shader
// defines after including this file, and counts itself. A recomputation
// too long for one dispatch (the exhaustive sum) is split into bands of RSM
// rows, one dispatch each (src/passes/upsample.rs): band 0 interpolates or
// recomputes over its rows; each later band repeats the (cheap,
// deterministic) validity test and adds its rows' sum to the pixels that
// recompute.
#ifndef UPSAMPLE_GLSL
#define UPSAMPLE_GLSL

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 6) uniform sampler2D indirect_lowres;
layout(set = 1, binding = 7, rgba32f) uniform image2D indirect;
layout(set = 1, binding = 8, std430) buffer Recomputed {
    uint recomputed[];
};
layout(push_constant) uniform UpsamplePush {
    uint slot;
    // The band: RSM layer and rows [row_begin, row_end) (the exhaustive
    // sum's recomputation), and its index (0: the first, which interpolates).
    uint layer;
    uint row_begin;
    uint row_end;
    uint band;
    uint pad0;
    uint pad1;
    uint pad2;
} push;

// The frame's estimator at one pixel, defined by the including shader.
vec3 upsample_recompute(vec3 x, vec3 n);

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(p), frame.output_size))) return;
    vec4 normal = texelFetch(gbuffer_normal, p, 0);
    if (normal.w == 0.0) {
        if (push.band == 0u) imageStore(indirect, p, vec4(0.0));
        return;
    }
    vec3 n = normalize(normal.xyz);
    vec4 position = texelFetch(gbuffer_position, p, 0);
    ivec2 low = ivec2(frame.indirect_size);
    vec2 u = (vec2(p) + 0.5) * vec2(low) / vec2(frame.output_size) - 0.5;
    ivec2 base = ivec2(floor(u));
    vec2 f = u - vec2(base);
    vec3 sum = vec3(0.0);
    float total = 0.0;
    for (int j = 0; j <= 1; ++j) {
        for (int i = 0; i <= 1; ++i) {
            float w = (i == 0 ? 1.0 - f.x : f.x) * (j == 0 ? 1.0 - f.y : f.y);
            ivec2 q = clamp(base + ivec2(i, j), ivec2(0), low - 1);
            if (w <= 0.0) continue;
            ivec2 src = indirect_source_pixel(q);
            vec4 nq = texelFetch(gbuffer_normal, src, 0);
            if (nq.w == 0.0 || dot(normalize(nq.xyz), n) < frame.same_surface_normal_cos) continue;
            vec3 xq = texelFetch(gbuffer_position, src, 0).xyz;
            if (abs(dot(n, xq - position.xyz)) > frame.same_surface_plane_tolerance * position.w) continue;
            sum += w * texelFetch(indirect_lowres, q, 0).rgb;
            total += w;
        }
    }
    if (push.band > 0u) {
        // A later band: only the recomputed pixels add their rows.
        if (total <= 0.0) imageStore(indirect, p, vec4(imageLoad(indirect, p).rgb + upsample_recompute(position.xyz, n), 1.0));
        return;
    }
    vec3 e;
    if (total > 0.0) {
        e = sum / total;
    } else {
        e = upsample_recompute(position.xyz, n);
        atomicAdd(recomputed[push.slot], 1u);
    }
    imageStore(indirect, p, vec4(e, 1.0));
}

#endif
