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
// pattern (segmented running sums). The first (horizontal) pass reads the
// lit sub-buffers where each pixel lies in them (the merge, folded in),
// tests the edges on the G-buffer, right and below, and writes them into
// its output's alpha; the passes after (src/passes/blur.rs: the same box
// again, then twice down the columns) read the edges from there.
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
    // 0: edges are tested on the G-buffer; 1: read from the source's alpha
    // (bit 0: an edge to the right, bit 1: below), as the first pass wrote
    // them.
    uint edges_from_source;
    // 1: write the edges into the output's alpha for the passes after
    // (the first pass tests both axes'; later ones pass them on).
    uint write_edges;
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

// An edge between pixels t and t + 1 of the line: this axis' bit.
uint axis_bit() {
    return box.step.x != 0 ? 1u : 2u;
}

uint edges_at(Walk w) {
    ivec2 p = box.source_split != 0u ? place(w.split, line_split) : place(w.t, line);
    return uint(texelFetch(source, p, 0).a);
}

// Whether an edge follows pixel `ahead` (G-buffer sample pa, na); from the
// G-buffer, the next pixel's sample in (pb, nb).
bool edge_after(Walk ahead, vec4 pa, vec4 na, out vec4 pb, out vec4 nb) {
    pb = pa;
    nb = na;
    if (ahead.t == low - 1) return true;
    if (box.edges_from_source != 0u) return (edges_at(ahead) & axis_bit()) != 0u;
    Walk next = ahead;
    walk_next(next);
    surface(next, pb, nb);
    return !same_surface(pa, na, pb, nb);
}

// The first pass' edge below pixel w of its row: the G-buffer one row down
// (the last row has one).
bool edge_below(Walk w, int lines) {
    if (line == lines - 1) return true;
    vec4 pa, na, pb, nb;
    surface(w, pa, na);
    ivec2 s = ivec2(w.source, indirect_source_pixel(ivec2(0, line + 1)).y);
    pb = texelFetch(gbuffer_position, s, 0);
    nb = texelFetch(gbuffer_normal, s, 0);
    return !same_surface(pa, na, pb, nb);
}

// The alpha the pass writes at pixel `w`: the edges for the passes after,
// or 1 (the last); `right`: this horizontal pass' edge after w.
float alpha_at(Walk w, bool right, int lines) {
    if (box.write_edges == 0u) return 1.0;
    if (box.edges_from_source != 0u) return float(edges_at(w));
    return float(uint(right) | (uint(edge_below(w, lines)) << 1));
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
        for (Walk w = walk_at(t0); w.t < t1; walk_next(w)) {
            imageStore(target, place(w.t, line), vec4(value(w), alpha_at(w, w.t == low - 1, lines)));
        }
        return;
    }
    // The look-ahead: pixels t .. ahead.t lie on t's surface (G-buffer
    // sample pa, na); `ahead_edge`: an edge follows ahead.t (the line's end
    // is one), and (pb, nb) is the G-buffer sample after it.
    Walk ahead = walk_at(t0);
    vec4 pa = vec4(0.0), na = vec4(0.0), pb, nb;
    if (box.edges_from_source == 0u) surface(ahead, pa, na);
    bool ahead_edge = edge_after(ahead, pa, na, pb, nb);
    // The surface's first pixel: back from t0 to an edge, or to t0 − r
    // (no window of t0's reaches further).
    int start = t0;
    {
        vec4 p = pa, nr = na;
        while (start > max(t0 - r, 0)) {
            Walk before = walk_at(start - 1);
            vec4 pp = vec4(0.0), nn = vec4(0.0), pq, nq;
            if (box.edges_from_source == 0u) surface(before, pp, nn);
            if (edge_after(before, pp, nn, pq, nq)) break;
            --start;
        }
    }
    // The window [lo.t, hi.t], its sum and its end values; both ends only
    // move forward along a surface.
    Walk lo = walk_at(start), hi = lo, at_t = walk_at(t0);
    vec3 v_lo = value(lo), v_hi = v_lo, sum = v_lo;
    for (int t = t0; t < t1; ++t) {
        bool restart = t == t0;
        if (t > ahead.t) {
            // Past an edge: a new surface starts at t.
            restart = true;
            start = t;
            walk_next(ahead);
            pa = pb;
            na = nb;
            ahead_edge = edge_after(ahead, pa, na, pb, nb);
            lo = hi = ahead;
            v_lo = v_hi = sum = value(ahead);
        }
        if (restart) {
            // A window's start: the look-ahead to t + r (stopping at the
            // first edge) and the sum to the window's end.
            while (!ahead_edge && ahead.t < t + r) {
                walk_next(ahead);
                pa = pb;
                na = nb;
                ahead_edge = edge_after(ahead, pa, na, pb, nb);
            }
            while (hi.t < min(t + r, ahead.t)) {
                walk_next(hi);
                v_hi = value(hi);
                sum += v_hi;
            }
        } else {
            // From one pixel to the next, the look-ahead and both ends of
            // the window [max(start, t − r), min(t + r, ahead.t)] move by
            // one pixel at most: no loops.
            if (!ahead_edge && ahead.t < t + r) {
                walk_next(ahead);
                pa = pb;
                na = nb;
                ahead_edge = edge_after(ahead, pa, na, pb, nb);
            }
            if (hi.t < min(t + r, ahead.t)) {
                walk_next(hi);
                v_hi = value(hi);
                sum += v_hi;
            }
            if (lo.t < max(start, t - r)) {
                sum -= v_lo;
                walk_next(lo);
                v_lo = value(lo);
            }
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
        imageStore(target, place(t, line), vec4(s / w, alpha_at(at_t, t == ahead.t && ahead_edge, lines)));
        walk_next(at_t);
    }
}
