#version 460
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
// COLOR_0 (white where the scene has none).
layout(location = 3) in vec4 in_color;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;
layout(location = 3) out vec4 v_color;

void main() {
    // Interpolated relative to the camera, whose neighbourhood the pixels
    // sample: the interpolation's rounding is that of the offsets (small
    // near the camera), not of coordinates far from the origin (at 1e3 a
    // few ulps of 1e3 off the surface, more than the rays' offset covered).
    // The fragment shader adds the camera back, rounding once.
    v_position = in_position - frame.camera_position;
    v_normal = in_normal;
    v_uv = in_uv;
    v_color = in_color;
    gl_Position = frame.view_proj * vec4(in_position, 1.0);
}
