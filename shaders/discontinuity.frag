#version 460
// `discontinuity`: per indirect pixel, whether it lies on another surface
// than its right neighbour (bit 0) and the pixel below (bit 1): a normal
// edge (normals further apart than frame.same_surface_normal_cos) or a depth edge
// (either farther than frame.same_surface_plane_tolerance × its camera distance from the
// other's tangent plane), background, or the buffer's edge. The blur
// stops at these.
#include "frame.glsl"

layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(location = 0) out uint out_edges;

bool same_surface(ivec2 a, ivec2 b) {
    ivec2 sa = indirect_source_pixel(a), sb = indirect_source_pixel(b);
    vec4 na = texelFetch(gbuffer_normal, sa, 0), nb = texelFetch(gbuffer_normal, sb, 0);
    if (na.w == 0.0 || nb.w == 0.0) return false;
    vec3 ua = normalize(na.xyz), ub = normalize(nb.xyz);
    if (dot(ua, ub) < frame.same_surface_normal_cos) return false;
    vec4 pa = texelFetch(gbuffer_position, sa, 0), pb = texelFetch(gbuffer_position, sb, 0);
    vec3 d = pb.xyz - pa.xyz;
    return abs(dot(ua, d)) <= frame.same_surface_plane_tolerance * pa.w && abs(dot(ub, d)) <= frame.same_surface_plane_tolerance * pb.w;
}

void main() {
    ivec2 q = ivec2(gl_FragCoord.xy);
    ivec2 size = ivec2(frame.indirect_size);
    uint edges = 0u;
    if (q.x + 1 >= size.x || !same_surface(q, q + ivec2(1, 0))) edges |= 1u;
    if (q.y + 1 >= size.y || !same_surface(q, q + ivec2(0, 1))) edges |= 2u;
    out_edges = edges;
}
