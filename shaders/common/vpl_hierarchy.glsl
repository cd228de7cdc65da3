// The flux hierarchy of `vpl_select`: level 0 holds, per texel of the RSM
// atlas (the layers stacked one under the other), its largest flux channel;
// each level above halves both sides (rounding up) and holds the sums of
// the up to 2×2 nodes below. Levels are stored one after the other, level 0
// first, rows first within a level; the root is the last node.
#ifndef VPL_HIERARCHY_GLSL
#define VPL_HIERARCHY_GLSL

layout(set = 1, binding = 10, std430) buffer FluxHierarchy {
    float node[];
} hierarchy;

// Size of `level` for an atlas of `atlas` texels.
uvec2 level_size(uvec2 atlas, uint level) {
    return max((atlas + (1u << level) - 1u) >> level, uvec2(1u));
}

// Index of the first node of `level`.
uint level_offset(uvec2 atlas, uint level) {
    uint offset = 0u;
    for (uint l = 0u; l < level; ++l) {
        uvec2 s = level_size(atlas, l);
        offset += s.x * s.y;
    }
    return offset;
}

// Node (x, y) of a level at `offset` with `size`; 0 outside it.
float hierarchy_node(uint offset, uvec2 size, uvec2 at) {
    return all(lessThan(at, size)) ? hierarchy.node[offset + at.y * size.x + at.x] : 0.0;
}

#endif
