#version 460
// `vpl_select`, first part: one level of the flux hierarchy per dispatch
// (common/vpl_hierarchy.glsl), level 0 from the RSM's flux: every light's
// layers, each texel's largest channel times its light's importance_scale
// (1 under the flux budget: the VPLs follow the flux of every light).
#include "frame.glsl"
#include "vpl_hierarchy.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 4) uniform sampler2DArray rsm_flux;
layout(push_constant) uniform HierarchyPush {
    // RSM atlas size: width, height × layers.
    uvec2 atlas;
    // Height of one RSM layer.
    uint layer_height;
    uint level;
} push;

void main() {
    uvec2 at = gl_GlobalInvocationID.xy;
    uvec2 size = level_size(push.atlas, push.level);
    if (any(greaterThanEqual(at, size))) return;
    uint offset = level_offset(push.atlas, push.level);
    float value;
    if (push.level == 0u) {
        uint layer = at.y / push.layer_height;
        vec3 flux = texelFetch(rsm_flux, ivec3(at.x, at.y % push.layer_height, layer), 0).rgb;
        value = max(0.0, max(flux.r, max(flux.g, flux.b))) * lights.light[map_layers.layer[layer].light].importance_scale;
    } else {
        uint below = level_offset(push.atlas, push.level - 1u);
        uvec2 below_size = level_size(push.atlas, push.level - 1u);
        uvec2 c = 2u * at;
        // In a fixed order, so that the sums are deterministic.
        value = (hierarchy_node(below, below_size, c) + hierarchy_node(below, below_size, c + uvec2(1, 0)))
            + (hierarchy_node(below, below_size, c + uvec2(0, 1)) + hierarchy_node(below, below_size, c + uvec2(1, 1)));
    }
    hierarchy.node[offset + at.y * size.x + at.x] = value;
}
