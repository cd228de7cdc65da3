// Per-frame uniforms, shared by every pass. Mirrors `FrameUniforms` in
// src/gpu_types.rs (std140; a test checks the offsets against this block).
#ifndef FRAME_GLSL
#define FRAME_GLSL
#include "udiv.glsl"

#define LIGHT_DIRECTIONAL 0u
#define LIGHT_SPOT 1u
#define LIGHT_POINT 2u
// A point of an emissive surface: intensity·cosθ about `direction` (its
// normal), on one side (cos_outer 0) or both, |cosθ| (cos_outer -1).
#define LIGHT_PATCH 3u
#define PI 3.14159265358979
#define ESTIMATOR_GATHER 0u
#define ESTIMATOR_EXHAUSTIVE 1u
// Where the lighting reads its receivers (frame.lighting_receivers).
#define RECEIVERS_GBUFFER 0u
#define RECEIVERS_SPLIT 1u
#define RECEIVERS_IN_PLACE 2u

layout(set = 0, binding = 0, std140) uniform FrameUniforms {
    mat4 view_proj;
    vec3 camera_position;
    // Multiplier on outgoing radiance before the tone map.
    float exposure;
    uvec2 output_size;
    uvec2 indirect_size;
    // The shadow map's (direct) or the RSM's size, and its layers: every
    // light's (1, or 6 cube faces for point lights and wide spots) one after
    // the other (map_layers.layer[]); the lights (lights.light[]).
    uvec2 light_map_size;
    uint light_layers;
    uint light_count;
    float shadow_normal_offset; // in light-map texels
    float direct_min_distance;  // m: clamps the direct term's 1/d²
    float scene_diagonal;
    // Φ_unit in W: the RSM's flux image holds Φ/Φ_unit (one unit for every
    // light: each light's flux_scale converts to it).
    float rsm_flux_unit;
    float vpl_disc_scale;       // k of the regularised kernel (vpl.glsl)
    float vpl_min_distance2;    // m²: the kernel's d² clamp
    // N: the gather's samples per pixel, or SII's VPLs.
    uint vpl_count;
    // The ground truth: 1 to cast a shadow ray to every light from a
    // surface a bounce ray meets, 0 to one light chosen by power.
    uint trace_every_light;
    uint gather_paper_weights;  // 1: the paper's ξ1²; 0: consistent
    uint upsample_estimator;    // ESTIMATOR_*: how the upsample recomputes
    // Same-surface test of the upsample and the discontinuity pass: least
    // cosine between the normals, and largest distance from the other's
    // tangent plane as a fraction of the camera distance.
    float same_surface_normal_cos;
    float same_surface_plane_tolerance;
    // SII: the splat cut t (0: unbounded splats; see sii.glsl), the scene's
    // surface area (m²), the VPL disc (1: its texel's; 0: the area it
    // stands for), and 1 to draw every bounded splat over the whole buffer
    // (its lobe test unchanged: the same image).
    float splat_threshold;
    float scene_area;
    uint vpl_texel_disc;
    uint splat_whole_buffer;
    // Where the lighting pass's pixel finds its receiver (vpl.glsl's
    // receiver_pixel): RECEIVERS_GBUFFER (not interleaved), RECEIVERS_SPLIT
    // (the split G-buffer), RECEIVERS_IN_PLACE (interleaved, no split: the
    // G-buffer at the sub-buffer pixel's place); the interleaving pattern
    // N, M (1x1: not interleaved).
    uint lighting_receivers;
    // The discontinuity pass's least cosine between neighbours' normals.
    float edge_normal_cos;
    uvec2 interleave_pattern;
    // Imperfect shadow maps (ism.glsl): each VPL's map side in texels, the
    // floats of one map with its pyramid, and the depth test's bias in m.
    uint ism_size;
    uint ism_map_texels;
    float ism_bias;
    // The unit of gbuffer.emission (W/(m²·sr)): the brightest material's
    // emission, so that half floats hold any (1 where none emits).
    float emission_unit;
} frame;

// One punctual light (SPEC §3; `GpuLight` in src/gpu_types.rs).
struct Light {
    vec3 position;
    uint type;              // LIGHT_*
    // The unit direction the light travels (spot, directional).
    vec3 direction;
    float cos_outer;        // a spot's outer cone (-1: no cone)
    // Irradiance E_L (directional) or intensity I (spot, point).
    vec3 color;
    float cos_inner;        // a spot's inner cone (1: no cone)
    // Its layers of the shadow map or RSM: [first_layer, first_layer + layers).
    uint first_layer;
    uint layers;
    // World size of a light-map texel (directional), or per unit distance
    // (spot, point).
    float texel_size;
    // Area of an RSM texel: m² perpendicular to a directional light; on the
    // plane at unit distance along the layer's axis for a spot or point
    // light, where a texel θ off the axis subtends measure·cos³θ sr.
    float texel_measure;
    // Its flux unit over frame.rsm_flux_unit.
    float flux_scale;
    // SII: the multiplier on its texels' flux in the importance hierarchy.
    float importance_scale;
    // The gather: N / n_i, n_i its samples of the N.
    float gather_scale;
    // The ground truth: the probability of choosing it, and the sum of
    // those of the lights up to it.
    float select_probability;
    float select_cdf;
    // The gather's radius: RSM texels (one layer) or radians of the cap (cube).
    float gather_radius;
    uint pad0, pad1;
    // A sun's rectangle (upstream of the scene, perpendicular to its light):
    // a corner and its two edges.
    vec4 sun_origin;
    vec4 sun_edge_u;
    vec4 sun_edge_v;
};

// One layer of the shadow map or RSM (`GpuLightLayer`).
struct LightLayer {
    mat4 view_proj;
    // The layer's unit view axis (a cube face's, or a single map's light direction).
    vec3 axis;
    uint light;
};

layout(set = 0, binding = 1, std430) readonly buffer FrameLights {
    Light light[];
} lights;

layout(set = 0, binding = 2, std430) readonly buffer FrameLightLayers {
    LightLayer layer[];
} map_layers;

// The full-resolution G-buffer pixel an indirect-buffer pixel stands for:
// the one under its centre.
ivec2 indirect_source_pixel(ivec2 q) {
    uvec2 full = frame.output_size;
    uvec2 low = frame.indirect_size;
    uvec2 n = (2u * uvec2(q) + 1u) * full;
    return ivec2(udiv(n.x, 2u * low.x), udiv(n.y, 2u * low.y));
}

#endif
