#version 460
// `splat`: VPL gl_InstanceIndex as a screen-space rectangle (a strip of 4
// vertices, two triangles) over its lobe, at the depth of the lobe's
// farthest point, so that the depth test (GREATER_OR_EQUAL against the
// receivers' depths) drops the pixels behind it. The lobe d ≤ R √cosθ_p
// fits the box [−0.621R, 0.621R]² × [0, R] in the VPL's frame (its widest
// point, R·√cosθ·sinθ, is (1/3)^¼·√(2/3)·R = 0.6204R at cos²θ = 1/3).
// Interleaved, each sub-buffer's draw is its subset's instances, through
// a viewport that maps the whole view into the sub-buffer's tile.
#include "sii.glsl"
#include "subset.glsl"
#include "basis.glsl"

layout(location = 0) flat out vec4 out_position;
layout(location = 1) flat out vec3 out_normal;
layout(location = 2) flat out vec4 out_flux;
layout(location = 3) flat out uint out_index;

// Nothing drawn: every vertex at one point.
const vec4 NOTHING = vec4(2.0, 2.0, 2.0, 1.0);

void main() {
    Vpl v = sii_vpl(gl_InstanceIndex);
    out_position = vec4(v.position, v.area);
    out_normal = v.normal;
    out_index = v.index;
    // The subset's scale weights the VPL, not its lobe: R, set by τ, stays
    // the full estimate's (each of the subset's VPLs is one of N/scale).
    out_flux = vec4(v.flux * subset.scale, v.radius2);
    // The strip (1,0) (0,0) (1,1) (0,1): triangles (1,0) (0,0) (1,1) and
    // (0,0) (0,1) (1,1), the two a list of 6 drew, split along the same
    // diagonal, so the same pixels are covered once each.
    int corner = gl_VertexIndex % 4;
    vec2 at = vec2((corner & 1) == 0 ? 1.0 : 0.0, corner >= 2 ? 1.0 : 0.0);
    if (max(v.flux.r, max(v.flux.g, v.flux.b)) <= 0.0) {
        gl_Position = NOTHING;
        return;
    }
    // 1.001: the stored half-float normal's length is 1 ± 2.4·10⁻⁴, and the
    // lobe test's tip reaches R·√|n|; the box is built on the unit normal.
    float r = 1.001 * sqrt(v.radius2);
    // Unbounded (or a lobe far larger than the scene, or the whole buffer
    // asked for with --splat-coverage screen): every pixel, at the far plane
    // (passing any depth test).
    if (!sii_bounded() || !(r < 1e3 * frame.scene_diagonal) || frame.splat_whole_buffer != 0u) {
        gl_Position = vec4(at * 2.0 - 1.0, 1.0, 1.0);
        return;
    }
    vec3 n = normalize(v.normal);
    vec3 t1, t2;
    tangent_basis(n, t1, t2);
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    bool behind = false;
    float far_w = -1e30, far_z = 0.0;
    for (int k = 0; k < 8; ++k) {
        vec3 c = v.position + float(k & 1) * r * n + ((k & 2) != 0 ? 0.621 : -0.621) * r * t1
            + ((k & 4) != 0 ? 0.621 : -0.621) * r * t2;
        vec4 clip = frame.view_proj * vec4(c, 1.0);
        if (clip.w > far_w) {
            far_w = clip.w;
            far_z = clip.z / clip.w;
        }
        if (clip.w <= 0.0) {
            behind = true;
        } else {
            lo = min(lo, clip.xy / clip.w);
            hi = max(hi, clip.xy / clip.w);
        }
    }
    // The whole box behind the camera: nothing visible to light.
    if (far_w <= 0.0) {
        gl_Position = NOTHING;
        return;
    }
    if (behind) {
        lo = vec2(-1.0);
        hi = vec2(1.0);
    } else {
        // Each indirect pixel evaluates the output pixel under its centre,
        // up to half an output pixel away: pad by a whole one; interleaved,
        // by a whole tile pixel more, in case the device rounds the tile's
        // fractional viewport.
        vec2 pad = 2.0 / vec2(frame.output_size);
        if (frame.lighting_receivers != RECEIVERS_GBUFFER) pad += 2.0 * vec2(frame.interleave_pattern) / vec2(frame.indirect_size);
        lo = max(lo - pad, vec2(-1.0));
        hi = min(hi + pad, vec2(1.0));
        if (any(greaterThan(lo, hi))) {
            gl_Position = NOTHING;
            return;
        }
    }
    // Depth grows with distance along the view axis, which is largest at a
    // corner of the box: far_z bounds every receiver inside it.
    gl_Position = vec4(mix(lo, hi, at), clamp(far_z * (1.0 + 1e-5) + 1e-6, 0.0, 1.0), 1.0);
}
