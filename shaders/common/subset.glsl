// The VPL subset a lighting draw uses (SubsetPush in src/gpu_types.rs):
// slots [first, first + count) of the reordered VPLs, each `scale` times
// its weight in the full estimate. Not interleaved: every VPL, scale 1.
#ifndef SUBSET_GLSL
#define SUBSET_GLSL

layout(push_constant) uniform SubsetPush {
    uint first;
    uint count;
    float scale;
    uint unused;
} subset;

#endif
