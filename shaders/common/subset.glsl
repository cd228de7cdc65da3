// The VPL subset a lighting draw uses (SubsetPush in src/gpu_types.rs):
// slots [first, first + count) of the reordered VPLs, each `scale` times
// its weight in the full estimate. Not interleaved: every VPL, scale 1.
// And where the draw's receivers are (receiver_pixel).
#ifndef SUBSET_GLSL
#define SUBSET_GLSL
#include "frame.glsl"

layout(push_constant) uniform SubsetPush {
    uint first;
    uint count;
    float scale;
    uint unused;
    // The draw's tile: its first pixel in the target (xy) and the residue
    // (i, j) of the pixels it holds (zw); zero when not interleaved.
    uvec4 tile;
} subset;

// The G-buffer pixel a lighting pass's pixel q reads: q itself in the
// split G-buffer (when interleaving with a split pass it holds the
// G-buffer as the lighting reads it, at indirect resolution), else the
// output pixel under the centre of the indirect pixel that q holds: q
// itself, or (interleaved in place) pixel (q − tile start)·N + residue of
// the draw's tile. From the draw's tile rather than the split layout's
// inverse, which costs five divisions per axis and per fragment (a third
// of the in-place splats on lavapipe, where they are scalar).
ivec2 receiver_pixel(ivec2 q) {
    if (frame.lighting_receivers == RECEIVERS_SPLIT) return q;
    uvec2 p = (uvec2(q) - subset.tile.xy) * frame.interleave_pattern + subset.tile.zw;
    return indirect_source_pixel(ivec2(p));
}

#endif
