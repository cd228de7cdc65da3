// Per-frame uniforms, shared by every pass. Mirrors `FrameUniforms` in
// src/gpu_types.rs (std140; a test checks the offsets against this block).
#ifndef FRAME_GLSL
#define FRAME_GLSL

#define LIGHT_DIRECTIONAL 0u
#define LIGHT_SPOT 1u
#define LIGHT_POINT 2u
#define PI 3.14159265358979
#define ESTIMATOR_GATHER 0u
#define ESTIMATOR_EXHAUSTIVE 1u

layout(set = 0, binding = 0, std140) uniform FrameUniforms {
    mat4 view_proj;
    // Light view-projection per shadow-map layer (one, or six for a point light).
    mat4 light_view_proj[6];
    vec4 camera_position;
    // xyz: light position; w: light type (LIGHT_*).
    vec4 light_position;
    // xyz: unit direction the light travels; w: cos(outer cone).
    vec4 light_direction;
    // rgb: irradiance E_L (directional) or intensity I (spot, point); w: cos(inner cone).
    vec4 light_color;
    // x: normal offset in shadow texels; y: world size of a shadow texel
    // (directional) or per unit distance (spot, point); z: minimum light
    // distance (clamps 1/d² of the direct term); w: shadow-map layers (1, or
    // 6 cube faces for point lights and wide spots).
    vec4 shadow;
    // x: exposure; y: scene bounding-box diagonal; zw: unused.
    vec4 params;
    // xy: output size; zw: shadow map (or RSM) size.
    uvec4 sizes;
    // x: area of an RSM texel (m² perpendicular to a directional light; on
    //    the plane at unit distance along the layer's axis for a spot or
    //    point light, where a texel θ off the axis subtends x·cos³θ sr);
    // y: flux unit Φ_unit in W (the RSM's flux image holds Φ/Φ_unit);
    // z: VPL disc-area scale k of the regularised kernel (vpl.glsl);
    // w: VPL minimum distance squared (m², the kernel's d² clamp).
    vec4 rsm;
    // x: samples N per pixel; y: disc radius r_max in RSM texels;
    // z: weights (0: consistent 2π r_max² ξ1, 1: the paper's ξ1²);
    // w: estimator (ESTIMATOR_*) the upsample recomputes pixels with.
    vec4 gather;
    // x: least cosine between the normals of a pixel and a neighbour it
    //    interpolates from; y: largest distance of the neighbour from the
    //    pixel's tangent plane, as a fraction of the pixel's camera distance.
    vec4 upsample;
    // xy: indirect buffer size; zw: RSM size.
    uvec4 indirect_sizes;
    // x: splat threshold t (0: unbounded splats; see sii.glsl); y: the
    //    scene's surface area (m²); z: SII's VPL disc (0: the area a VPL
    //    stands for, 1: its texel's); w: 1 draws every bounded splat over
    //    the whole buffer (its lobe test unchanged: the same image).
    vec4 splat;
    // x, y: interleaving pattern N, M (1x1: not interleaved); z: 1 when the
    //    lighting reads the split G-buffer (interleave.glsl); w: unused.
    uvec4 interleave;
} frame;

// The full-resolution G-buffer pixel an indirect-buffer pixel stands for:
// the one under its centre.
ivec2 indirect_source_pixel(ivec2 q) {
    uvec2 full = frame.sizes.xy;
    uvec2 low = frame.indirect_sizes.xy;
    return ivec2((2u * uvec2(q) + 1u) * full / (2u * low));
}

#endif
