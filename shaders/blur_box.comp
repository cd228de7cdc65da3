#version 460
// `blur` of --reconstruction box: one axis of an edge-aware box over
// exactly the pattern's n pixels along the axis (src/passes/blur.rs). Any
// n consecutive pixels of a line hold each of the axis' n residues once, so
// after both axes every pixel of a surface averages every sub-buffer's
// estimate with equal weight: the full estimate at block resolution, with
// no blocks. The window is centred on the pixel: for odd n the n pixels
// within r = (n−1)/2; for even n the n + 1 within r = n/2, its two ends
// (the same residue) weighing 1/2 each. It never crosses a depth or normal
// edge (common/surface.glsl, the test the discontinuity pass applies):
// it stops there, normalised by the weight it kept (shifting it along the
// surface to keep every residue was measured: it trades the pixels' noise
// near edges for a larger bias, raising the error against exhaustive).
//
// Each invocation walks `chunk` pixels of one line keeping a running sum
// over the window and a look-ahead to the next edge: every pixel enters
// and leaves the window once, so the cost per pixel does not grow with the
// pattern (segmented running sums). The horizontal pass reads the lit
// sub-buffers where each pixel lies in them (the merge, folded in); the
// vertical pass reads the horizontal one's output in pixel order.
#include "frame.glsl"
#include "interleave.glsl"
#include "surface.glsl"

layout(local_size_x = 64) in;
layout(set = 1, binding = 0) uniform sampler2D source;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 2) uniform sampler2D gbuffer_normal;
layout(set = 1, binding = 3, rgba32f) uniform writeonly image2D target;
layout(push_constant) uniform BoxPush {
    // One pixel along the axis: (1, 0) or (0, 1).
    ivec2 step;
    // r: the window is [t − r, t + r].
    uint radius;
    // 1: the window's two end pixels weigh 1/2 (n even).
    uint half_ends;
    // Pixels of a line each invocation walks.
    uint chunk;
    // 1: `source` holds the lit sub-buffers (read at split_pixel).
    uint source_split;
    uint pad0;
    uint pad1;
} box;

// The pass' line (row or column) and, along the other axis, where that
// line lies in the sub-buffers and which G-buffer line it stands for.
int line, line_split, line_source;
// Along the axis: the pattern's n, the indirect size and its sub-buffers'
// widths (q, or q + 1 for the first `rem`), and the output size.
int n, low, q, rem, full;

// A pixel t along the axis and, kept without division as t steps by one,
// where it lies in the sub-buffers (`split`: residue i = t mod n, quotient
// a) and which G-buffer pixel it stands for (`source` = ⌊(2t + 1)·full /
// 2·low⌋, `rest` the remainder): the same as interleave_split and
// indirect_source_pixel, which integer divisions make slow per pixel.
struct Walk {
    int t;
    int i, a, split;
    int source, rest;
};

Walk walk_at(int t) {
    Walk w;
    w.t = t;
    w.i = t % n;
    w.a = t / n;
    w.split = w.i * q + min(w.i, rem) + w.a;
    int along = (2 * t + 1) * full;
    w.source = along / (2 * low);
    w.rest = along % (2 * low);
    return w;
}

void walk_next(inout Walk w) {
    ++w.t;
    if (++w.i == n) {
        w.i = 0;
        ++w.a;
        w.split = w.a;
    } else {
        w.split += q + (w.i - 1 < rem ? 1 : 0);
    }
    w.source += (2 * full) / (2 * low);
    w.rest += (2 * full) % (2 * low);
    if (w.rest >= 2 * low) {
        w.rest -= 2 * low;
        ++w.source;
    }
}

ivec2 place(int along, int across) {
    return box.step.x != 0 ? ivec2(along, across) : ivec2(across, along);
}

vec3 value(Walk w) {
    ivec2 p = box.source_split != 0u ? place(w.split, line_split) : place(w.t, line);
    return texelFetch(source, p, 0).rgb;
}

void surface(Walk w, out vec4 position, out vec4 normal) {
    ivec2 s = place(w.source, line_source);
    position = texelFetch(gbuffer_position, s, 0);
    normal = texelFetch(gbuffer_normal, s, 0);
}

void main() {
    bool horizontal = box.step.x != 0;
    ivec2 size = ivec2(frame.indirect_size);
    ivec2 pattern = ivec2(frame.interleave_pattern);
    ivec2 output_size = ivec2(frame.output_size);
    low = horizontal ? size.x : size.y;
    n = horizontal ? pattern.x : pattern.y;
    full = horizontal ? output_size.x : output_size.y;
    q = low / n;
    rem = low % n;
    int lines = horizontal ? size.y : size.x;
    int chunk = int(box.chunk);
    int chunks = (low + chunk - 1) / chunk;
    int id = int(gl_GlobalInvocationID.x);
    if (id >= chunks * lines) return;
    // Neighbouring invocations: the horizontal pass' walk runs of one row
    // (their reads share the row); the vertical pass', neighbouring columns
    // (their reads are adjacent texels).
    line = horizontal ? id / chunks : id % lines;
    int run = horizontal ? id % chunks : id / lines;
    uint across_n = horizontal ? uint(pattern.y) : uint(pattern.x);
    line_split = int(interleave_split(uint(line), uint(lines), across_n));
    line_source = horizontal ? indirect_source_pixel(ivec2(0, line)).y : indirect_source_pixel(ivec2(line, 0)).x;
    int t0 = run * chunk, t1 = min(t0 + chunk, low);
    int r = int(box.radius);
    if (r == 0) {
        // A window of one pixel: a copy (1x1 stays bit for bit the
        // non-interleaved image).
        for (Walk w = walk_at(t0); w.t < t1; walk_next(w)) imageStore(target, place(w.t, line), vec4(value(w), 1.0));
        return;
    }
    // The look-ahead: pixels t .. ahead.t lie on t's surface (sample pa,
    // na); `ahead_edge`: an edge follows ahead.t (the line's end is one),
    // and (pe, ne) is the sample after it.
    Walk ahead = walk_at(t0);
    vec4 pa, na, pe, ne;
    surface(ahead, pa, na);
    bool ahead_edge = t0 == low - 1;
    // The surface's first pixel: back from t0 to an edge, or to t0 − r
    // (no window of t0's reaches further).
    int start = t0;
    {
        vec4 p = pa, nr = na;
        while (start > max(t0 - r, 0)) {
            vec4 pp, nn;
            surface(walk_at(start - 1), pp, nn);
            if (!same_surface(pp, nn, p, nr)) break;
            --start;
            p = pp;
            nr = nn;
        }
    }
    // The window [lo.t, hi.t], its sum and its end values; both ends only
    // move forward along a surface.
    Walk lo = walk_at(start), hi = lo;
    vec3 v_lo = value(lo), v_hi = v_lo, sum = v_lo;
    for (int t = t0;;) {
        // Extend the look-ahead to t + r, stopping at the first edge.
        while (!ahead_edge && ahead.t < t + r) {
            Walk next = ahead;
            walk_next(next);
            vec4 pb, nb;
            surface(next, pb, nb);
            if (!same_surface(pa, na, pb, nb)) {
                ahead_edge = true;
                pe = pb;
                ne = nb;
                break;
            }
            ahead = next;
            pa = pb;
            na = nb;
            ahead_edge = ahead.t == low - 1;
        }
        // ahead.t is the surface's last pixel if an edge follows, else t + r.
        int first = max(start, t - r);
        int last = min(t + r, ahead.t);
        while (hi.t < last) {
            walk_next(hi);
            v_hi = value(hi);
            sum += v_hi;
        }
        while (lo.t < first) {
            sum -= v_lo;
            walk_next(lo);
            v_lo = value(lo);
        }
        vec3 s = sum;
        float w = float(hi.t - lo.t + 1);
        if (box.half_ends != 0u) {
            // n + 1 pixels of an even n: the two ends are one residue.
            if (lo.t == t - r) {
                s -= 0.5 * v_lo;
                w -= 0.5;
            }
            if (hi.t == t + r) {
                s -= 0.5 * v_hi;
                w -= 0.5;
            }
        }
        imageStore(target, place(t, line), vec4(s / w, 1.0));
        if (++t >= t1) break;
        if (t > ahead.t) {
            // Past an edge: a new surface starts at t.
            start = t;
            walk_next(ahead);
            pa = pe;
            na = ne;
            ahead_edge = t == low - 1;
            lo = hi = ahead;
            v_lo = v_hi = sum = value(ahead);
        }
    }
}
