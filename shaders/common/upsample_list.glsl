// What the upsample's two dispatches share (src/passes/upsample.rs): the
// push constants, and per frame slot the list of pixels to recompute.
#ifndef UPSAMPLE_LIST_GLSL
#define UPSAMPLE_LIST_GLSL
#include "frame.glsl"

// Per frame slot: count, the recomputation's group count and 1, 1 (a
// VkDispatchIndirectCommand), then the listed pixels (x | y << 16).
layout(set = 1, binding = 8, std430) buffer Recompute {
    uint recompute[];
};
layout(push_constant) uniform UpsamplePush {
    uint slot;
    // The band: RSM layer and rows [row_begin, row_end) (the exhaustive
    // sum's recomputation), and its index (0: the first, which writes).
    uint layer;
    uint row_begin;
    uint row_end;
    uint band;
    uint pad0;
    uint pad1;
    uint pad2;
} push;

// The first word of this frame slot's list (`list_words` in upsample.rs).
uint recompute_list() {
    return push.slot * (4u + frame.output_size.x * frame.output_size.y);
}

#endif
