#version 460
// `discontinuity`: per indirect pixel, whether it lies on another surface
// than its right neighbour (bit 0) and the pixel below (bit 1)
// (common/surface.glsl: a normal or depth edge, or background), or the
// buffer's edge. The blur (box or Gaussian) stops at these.
#include "frame.glsl"
#include "surface.glsl"

layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(location = 0) out uint out_edges;

bool same_surface(ivec2 a, ivec2 b) {
    ivec2 sa = indirect_source_pixel(a), sb = indirect_source_pixel(b);
    return same_surface(texelFetch(gbuffer_position, sa, 0), texelFetch(gbuffer_normal, sa, 0),
                        texelFetch(gbuffer_position, sb, 0), texelFetch(gbuffer_normal, sb, 0));
}

void main() {
    ivec2 q = ivec2(gl_FragCoord.xy);
    ivec2 size = ivec2(frame.indirect_size);
    uint edges = 0u;
    if (q.x + 1 >= size.x || !same_surface(q, q + ivec2(1, 0))) edges |= 1u;
    if (q.y + 1 >= size.y || !same_surface(q, q + ivec2(0, 1))) edges |= 2u;
    out_edges = edges;
}
