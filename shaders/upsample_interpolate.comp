#version 460
// `upsample`: the indirect buffer to output resolution. Each pixel
// interpolates the four nearest indirect samples bilinearly, keeping only
// those on the same surface (normals within frame.same_surface_normal_cos,
// and within frame.same_surface_plane_tolerance of the pixel's tangent
// plane); where none is kept it lists itself for the recomputation
// (common/upsample.glsl), counting one more invocation group for its
// indirect dispatch every 64 pixels (at most 65535). The recomputation's code is in
// another pipeline: beside the interpolation it made this pass three times
// slower on lavapipe even where no pixel ran it (measured: 183 → 64 ms at
// 1280x768).
#include "upsample_list.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(set = 1, binding = 6) uniform sampler2D indirect_lowres;
layout(set = 1, binding = 7, rgba32f) uniform writeonly image2D indirect;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(p), frame.output_size))) return;
    // lavapipe runs every branch, and stores one lane at a time: the
    // pixel's one store comes after every test, and the background's
    // pixels take the same path (no sample is kept, nothing is listed).
    vec4 normal = texelFetch(gbuffer_normal, p, 0);
    bool background = normal.w == 0.0;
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
            ivec2 src = indirect_source_pixel(q);
            vec4 nq = texelFetch(gbuffer_normal, src, 0);
            vec3 xq = texelFetch(gbuffer_position, src, 0).xyz;
            bool kept = w > 0.0 && nq.w != 0.0 && dot(normalize(nq.xyz), n) >= frame.same_surface_normal_cos
                        && abs(dot(n, xq - position.xyz)) <= frame.same_surface_plane_tolerance * position.w;
            if (kept) {
                sum += w * texelFetch(indirect_lowres, q, 0).rgb;
                total += w;
            }
        }
    }
    bool interpolated = total > 0.0 && !background;
    imageStore(indirect, p, interpolated ? vec4(sum / total, 1.0) : vec4(0.0));
    if (interpolated || background) return;
    uint list = recompute_list();
    uint i = atomicAdd(recompute[list], 1u);
    // One more group every 64 pixels, up to the 65535 a dispatch may have
    // (the recomputation's invocations then take several pixels each).
    if (i % 64u == 0u && i / 64u < 65535u) atomicAdd(recompute[list + 1u], 1u);
    recompute[list + 4u + i] = uint(p.x) | (uint(p.y) << 16);
}
