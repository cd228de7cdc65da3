#version 460
// G-buffer: world position, unit normal facing the camera, linear albedo.
#include "frame.glsl"
#include "lighting.glsl"
#include "material.glsl"

// Relative to the camera (gbuffer.vert).
layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;
// COLOR_0, multiplying the base colour (glTF).
layout(location = 3) in vec4 v_color;

layout(set = 1, binding = 0) uniform sampler2D base_color_texture;
// × the emission (white where the material has no emissive texture).
layout(set = 1, binding = 1) uniform sampler2D emissive_texture;
layout(push_constant) uniform MaterialPush {
    vec4 base_color;
    // rgb: emitted radiance over frame.emission_unit; w: the sides that
    // emit (0, 1 the front, 2 both).
    vec4 emissive;
    // Alpha below it is not surface (glTF MASK; -1: opaque).
    float alpha_cutoff;
} material;

// xyz: world position; w: distance to the camera.
layout(location = 0) out vec4 out_position;
// xyz: unit normal; w: 0 on background (cleared), on geometry
// gbuffer_side(the lights behind the side seen) (lighting.glsl).
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_albedo;
// rgb: the radiance the surface emits towards the camera, over
// frame.emission_unit (composite.frag adds it to the image).
layout(location = 3) out vec4 out_emission;

void main() {
    vec3 position = v_position + frame.camera_position;
    vec3 to_eye = -v_position;
    vec3 n = v_normal;
    float len = length(n);
    // Zero-length (degenerate) interpolated normals fall back to the
    // geometric normal of the triangle.
    // Derivatives in uniform control flow, used only where needed.
    vec3 geometric = normalize(cross(dFdx(v_position), dFdy(v_position)));
    n = len > 1e-12 ? n / len : geometric;
    if (any(isnan(n))) n = normalize(to_eye);
    // Scenes are double-sided: the normal faces the viewer.
    if (dot(n, to_eye) < 0.0) n = -n;
    // The side seen is the geometric normal's towards the camera; a light
    // behind it lights the other side alone.
    uint behind = 0u;
    if (!any(isnan(geometric))) {
        vec3 g = dot(geometric, to_eye) < 0.0 ? -geometric : geometric;
        uint marked = min(frame.light_count, GBUFFER_BEHIND_LIGHTS);
        for (uint li = 0u; li < marked; ++li)
            if (dot(g, light_vector(li, position)) < 0.0) behind |= 1u << li;
    }
    out_position = vec4(position, length(to_eye));
    out_normal = vec4(n, gbuffer_side(behind));
    vec4 albedo = material.base_color * v_color * texture(base_color_texture, v_uv);
    if (alpha_cut(material.base_color.a * v_color.a, material.alpha_cutoff, base_color_texture, v_uv)) discard;
    out_albedo = vec4(clamp(albedo.rgb, 0.0, 1.0), 1.0);
    // A one-sided emitter is seen emitting from its front (the winding's
    // counter-clockwise side, the pipeline's front face) alone.
    bool emits = material.emissive.w > 1.5 || (material.emissive.w > 0.5 && gl_FrontFacing);
    out_emission = vec4(emits ? material.emissive.rgb * texture(emissive_texture, v_uv).rgb : vec3(0.0), 1.0);
}
