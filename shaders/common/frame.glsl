// Per-frame uniforms, shared by every pass. Mirrors `FrameUniforms` in
// src/gpu_types.rs (std140; a test checks the offsets against this block).
#ifndef FRAME_GLSL
#define FRAME_GLSL

#define LIGHT_DIRECTIONAL 0u
#define LIGHT_SPOT 1u
#define LIGHT_POINT 2u
#define PI 3.14159265358979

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
    // xy: output size; zw: shadow map size.
    uvec4 sizes;
} frame;

#endif
