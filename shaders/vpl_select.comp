#version 460
// `vpl_select`, second part: one invocation per VPL. The input point
// (u, v) is the centre of the VPL's cell of a regular grid over [0,1)², of
// measure m (vpl_select.rs). `grid` keeps it: the VPL is the atlas texel
// under it, with weight m·T (T texels). `importance` warps it through the
// flux hierarchy from the root down, at each level first vertically, then
// horizontally: the point goes to the upper half when v < f, the upper
// half's share of the flux, and v is rescaled to [0,1) within the half
// chosen; so the share of the grid in each half is the half's share of the
// flux. The VPL is the leaf texel p reached, with weight m·S/L_p (S the
// root, L_p the leaf): w_i = m_i / pmf(p_i), and Σ w_i E_{p_i} estimates
// the exhaustive sum.
#include "vpl_hierarchy.glsl"

layout(local_size_x = 64) in;
struct GridPoint {
    vec2 uv;
    float measure;
    float unused;
};
layout(set = 1, binding = 11, std430) readonly buffer Grid {
    GridPoint point[];
} grid;
layout(set = 1, binding = 9, std430) writeonly buffer VplWeights {
    float total_flux;
    float weight[];
} vpl_weights;
// Packed atlas positions, copied into the 1D positions texture: one
// packHalf2x16 word per VPL (R16G16_SFLOAT) or two float words (R32G32_SFLOAT).
layout(set = 1, binding = 12, std430) writeonly buffer Positions {
    uint word[];
} positions;
layout(push_constant) uniform SelectPush {
    uvec2 atlas;
    uint count;
    // Index of the root level.
    uint top;
    // 0: grid, 1: importance.
    uint importance;
    // 1: half-float positions.
    uint half_positions;
    uvec2 pad;
} push;

// One f16 coordinate inside texel i of n (the nearest to its centre that
// decodes to it): the nearest half float to the centre may fall in the
// neighbour texel, so step one half-float ulp back when it does.
uint half_in_texel(uint i, uint n) {
    uint bits = packHalf2x16(vec2((float(i) + 0.5) / float(n), 0.0)) & 0xffffu;
    for (int k = 0; k < 2; ++k) {
        int got = int(floor(unpackHalf2x16(bits).x * float(n)));
        if (got > int(i)) bits -= 1u;
        else if (got < int(i)) bits += 1u;
    }
    return bits;
}

// Splits v at f (the first half's share): whether it falls in the first
// half, with v rescaled to [0,1) within the half.
bool split(inout float v, float first, float second) {
    float total = first + second;
    float f = total > 0.0 ? first / total : 0.5;
    bool take_first = second <= 0.0 || (first > 0.0 && v < f);
    v = take_first ? v / max(f, 1e-30) : (v - f) / max(1.0 - f, 1e-30);
    v = clamp(v, 0.0, 0.99999994);
    return take_first;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint root = level_offset(push.atlas, push.top);
    float total = hierarchy.node[root];
    if (i == 0u) vpl_weights.total_flux = total;
    if (i >= push.count) return;
    GridPoint g = grid.point[i];
    uvec2 texel;
    float weight;
    if (push.importance == 0u) {
        texel = min(uvec2(g.uv * vec2(push.atlas)), push.atlas - 1u);
        weight = g.measure * float(push.atlas.x) * float(push.atlas.y);
    } else {
        vec2 u = g.uv;
        uvec2 at = uvec2(0u);
        for (int level = int(push.top); level > 0; --level) {
            uint below = level_offset(push.atlas, uint(level - 1));
            uvec2 size = level_size(push.atlas, uint(level - 1));
            uvec2 c = 2u * at;
            float n00 = hierarchy_node(below, size, c), n10 = hierarchy_node(below, size, c + uvec2(1, 0));
            float n01 = hierarchy_node(below, size, c + uvec2(0, 1)), n11 = hierarchy_node(below, size, c + uvec2(1, 1));
            // Vertically first (upper row: y = c.y), then within the row chosen.
            bool upper = split(u.y, n00 + n10, n01 + n11);
            uint y = upper ? c.y : c.y + 1u;
            bool left = upper ? split(u.x, n00, n10) : split(u.x, n01, n11);
            at = uvec2(left ? c.x : c.x + 1u, y);
        }
        texel = at;
        float leaf = hierarchy.node[at.y * push.atlas.x + at.x];
        weight = leaf > 0.0 ? g.measure * total / leaf : 0.0;
    }
    vpl_weights.weight[i] = weight;
    if (push.half_positions != 0u) {
        positions.word[i] = half_in_texel(texel.x, push.atlas.x) | (half_in_texel(texel.y, push.atlas.y) << 16);
    } else {
        vec2 uv = (vec2(texel) + 0.5) / vec2(push.atlas);
        positions.word[2u * i] = floatBitsToUint(uv.x);
        positions.word[2u * i + 1u] = floatBitsToUint(uv.y);
    }
}
