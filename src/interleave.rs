//! Interleaved sampling's layout (SPEC §4): how an NxM pattern splits a
//! W×H buffer into N·M sub-buffers, where each sub-buffer is drawn, and
//! which VPLs light it. Pure functions, shared by the passes that build the
//! lookup tables and the tests that check the GPU against them.
//!
//! Sub-buffer (i, j), 0 ≤ i < N, 0 ≤ j < M, holds the pixels (x, y) with
//! x ≡ i (mod N) and y ≡ j (mod M), in their order: pixel (x, y) goes to
//! (start_i + x/N, start_j + y/M). The sub-buffers tile a W×H buffer, so
//! any W and H work; where N does not divide W the first W mod N columns of
//! tiles are one pixel wider (partial blocks at the edges).
use crate::domain::{SubsetWeights, VplAssign};
use crate::gpu_types::SubsetPush;
use crate::sampling::SplitMix64;
use crate::{Error, Result};
use ash::vk;

/// One axis of the split layout: `size` pixels in `n` residues.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Axis {
    pub size: u32,
    pub n: u32,
}

impl Axis {
    pub fn new(size: u32, n: u32) -> Axis {
        assert!(n >= 1, "a pattern has at least one column and row");
        Axis { size, n }
    }

    /// Pixels of residue i (the width of its tiles).
    pub fn count(&self, i: u32) -> u32 {
        (self.size + self.n - 1 - i) / self.n
    }

    /// First split coordinate of residue i.
    pub fn start(&self, i: u32) -> u32 {
        let (q, r) = (self.size / self.n, self.size % self.n);
        i * q + i.min(r)
    }

    /// Split coordinate of pixel x.
    pub fn split(&self, x: u32) -> u32 {
        self.start(x % self.n) + x / self.n
    }

    /// Pixel at split coordinate s (the inverse of `split`).
    pub fn unsplit(&self, s: u32) -> u32 {
        let (i, a) = residue_of(s, self.size, self.n);
        a * self.n + i
    }

    /// Region width of the remap's first pass: about 32 pixels, a multiple
    /// of n, so that a region's residues are the buffer's.
    pub fn region(&self) -> u32 {
        self.n * 32u32.div_ceil(self.n)
    }

    /// Coordinate after the remap's first pass: each region split on its
    /// own (the local, cache-friendly step).
    pub fn regional(&self, x: u32) -> u32 {
        let r = self.region();
        let base = x / r * r;
        let width = r.min(self.size - base);
        let local = x - base;
        let (q, rem) = (width / self.n, width % self.n);
        let i = local % self.n;
        base + i * q + i.min(rem) + local / self.n
    }

    /// Pixel at regional coordinate s (the inverse of `regional`).
    pub fn unregional(&self, s: u32) -> u32 {
        let r = self.region();
        let base = s / r * r;
        let width = r.min(self.size - base);
        let (i, a) = residue_of(s - base, width, self.n);
        base + a * self.n + i
    }
}

/// (residue, index within it) of split coordinate s of a `size`-pixel axis.
fn residue_of(s: u32, size: u32, n: u32) -> (u32, u32) {
    let (q, r) = (size / n, size % n);
    let wide = r * (q + 1);
    if s < wide {
        (s / (q + 1), s % (q + 1))
    } else {
        let q = q.max(1);
        (r + (s - wide) / q, (s - wide) % q)
    }
}

/// A pattern of `columns` × `rows` on a `width` × `height` buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub x: Axis,
    pub y: Axis,
}

/// One sub-buffer: where the lighting draws it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tile {
    /// Sub-buffer index k = j·N + i.
    pub index: u32,
    /// Its pixels in the split buffer: x, y, width, height.
    pub rect: [u32; 4],
    /// A viewport that puts each of its pixel centres where the pixel lies
    /// in the unsplit buffer: the whole view in the tile, shifted by the
    /// pixel's offset within the block (fractional).
    pub viewport: [f32; 4],
}

impl Layout {
    pub fn new(pattern: (u32, u32), width: u32, height: u32) -> Layout {
        Layout { x: Axis::new(width, pattern.0), y: Axis::new(height, pattern.1) }
    }

    pub fn subbuffers(&self) -> u32 {
        self.x.n * self.y.n
    }

    /// The non-empty tiles, in sub-buffer order.
    pub fn tiles(&self) -> Vec<Tile> {
        let mut tiles = Vec::new();
        for j in 0..self.y.n {
            for i in 0..self.x.n {
                let (w, h) = (self.x.count(i), self.y.count(j));
                if w == 0 || h == 0 {
                    continue;
                }
                let (x0, y0) = (self.x.start(i), self.y.start(j));
                let shift = |start: u32, r: u32, n: u32| start as f32 + 0.5 - (r as f32 + 0.5) / n as f32;
                tiles.push(Tile {
                    index: j * self.x.n + i,
                    rect: [x0, y0, w, h],
                    viewport: [
                        shift(x0, i, self.x.n),
                        shift(y0, j, self.y.n),
                        self.x.size as f32 / self.x.n as f32,
                        self.y.size as f32 / self.y.n as f32,
                    ],
                });
            }
        }
        tiles
    }

    /// The remap's lookup tables, per split-buffer pixel (row 0 first) the
    /// pixel it copies: (regions, tiles) of the split, whose first pass
    /// copies (the G-buffer pixel under) each indirect pixel into regional
    /// order and whose second moves each region's tiles into place; and
    /// (tiles, regions) of the merge, the reverse.
    pub fn remap_tables(&self) -> RemapTables {
        let (w, h) = (self.x.size, self.y.size);
        let table = |f: &dyn Fn(u32, u32) -> [u32; 2]| -> Vec<[u16; 2]> {
            (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| f(x, y).map(|c| c as u16)).collect()
        };
        let (x, y) = (self.x, self.y);
        RemapTables {
            split_regions: table(&|s, t| [x.unregional(s), y.unregional(t)]),
            split_tiles: table(&|s, t| [x.regional(x.unsplit(s)), y.regional(y.unsplit(t))]),
            merge_tiles: table(&|s, t| [x.split(x.unregional(s)), y.split(y.unregional(t))]),
            merge_regions: table(&|s, t| [x.regional(s), y.regional(t)]),
        }
    }
}

/// See `Layout::remap_tables`.
pub struct RemapTables {
    pub split_regions: Vec<[u16; 2]>,
    pub split_tiles: Vec<[u16; 2]>,
    pub merge_tiles: Vec<[u16; 2]>,
    pub merge_regions: Vec<[u16; 2]>,
}

/// The VPLs of every sub-buffer: slot s of the reordered VPL list holds
/// VPL `order[s]`; sub-buffer k's are the slots `subsets[k]`, whose
/// weights are scaled by `scales[k]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub order: Vec<u32>,
    pub subsets: Vec<std::ops::Range<u32>>,
    /// The measure of every VPL over the measure of the subset's: Σ_all m /
    /// Σ_{S_k} m (N/|S_k| for equal measures), so that the subset's scaled
    /// weights cover the whole domain as the full estimate's do.
    pub scales: Vec<f64>,
}

impl Assignment {
    /// One subset of every VPL in order: the non-interleaved estimate.
    pub fn whole(count: u32) -> Assignment {
        Assignment { order: (0..count).collect(), subsets: std::iter::once(0..count).collect(), scales: vec![1.0] }
    }

    /// The weight multiplier of sub-buffer k's VPLs.
    pub fn scale(&self, k: usize, weights: SubsetWeights) -> f32 {
        match weights {
            SubsetWeights::Scaled if !self.subsets[k].is_empty() => self.scales[k] as f32,
            _ => 1.0,
        }
    }
}

/// One draw of a lighting pass (gather or splat): where, and with which VPLs.
#[derive(Clone, Copy, Debug)]
pub struct LightingDraw {
    pub viewport: vk::Viewport,
    pub scissor: vk::Rect2D,
    pub subset: SubsetPush,
}

impl LightingDraw {
    /// Sets the draw's viewport, scissor and subset, inside a render pass
    /// of `pipeline` (whose viewport and scissor are dynamic).
    pub fn set(&self, gpu: &crate::vk::Gpu, cb: vk::CommandBuffer, pipeline: &crate::vk::Pipeline) {
        pipeline.push(gpu, cb, &self.subset);
        // SAFETY: `cb` is recording inside a render pass with `pipeline` bound.
        unsafe {
            gpu.device.cmd_set_viewport(cb, 0, &[self.viewport]);
            gpu.device.cmd_set_scissor(cb, 0, &[self.scissor]);
        }
    }
}

/// The lighting draws of a `width`×`height` indirect buffer: one per
/// sub-buffer of `layout` with its subset, or (None) one over the whole
/// buffer with every VPL.
pub fn lighting_draws(
    layout: Option<&Layout>,
    assignment: &Assignment,
    weights: SubsetWeights,
    width: u32,
    height: u32,
) -> Vec<LightingDraw> {
    let draw = |rect: [u32; 4], viewport: [f32; 4], k: usize| {
        let range = &assignment.subsets[k];
        let pattern = layout.map_or(1, |l| l.x.n) as usize;
        let tile = [rect[0], rect[1], (k % pattern) as u32, (k / pattern) as u32];
        LightingDraw {
            viewport: vk::Viewport {
                x: viewport[0],
                y: viewport[1],
                width: viewport[2],
                height: viewport[3],
                min_depth: 0.0,
                max_depth: 1.0,
            },
            scissor: vk::Rect2D {
                offset: vk::Offset2D { x: rect[0] as i32, y: rect[1] as i32 },
                extent: vk::Extent2D { width: rect[2], height: rect[3] },
            },
            subset: SubsetPush {
                first: range.start,
                count: range.len() as u32,
                scale: assignment.scale(k, weights),
                _pad: 0,
                tile,
            },
        }
    };
    match layout {
        Some(l) => l.tiles().iter().map(|t| draw(t.rect, t.viewport, t.index as usize)).collect(),
        None => vec![draw([0, 0, width, height], [0.0, 0.0, width as f32, height as f32], 0)],
    }
}

/// Hilbert-curve index of (x, y) on a 2¹⁶ × 2¹⁶ grid.
fn hilbert(mut x: u32, mut y: u32) -> u64 {
    let mut d = 0u64;
    let mut s = 1u32 << 15;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += s as u64 * s as u64 * ((3 * rx) ^ ry) as u64;
        if ry == 0 {
            if rx == 1 {
                x = (s - 1).wrapping_sub(x) & 0xffff;
                y = (s - 1).wrapping_sub(y) & 0xffff;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s >>= 1;
    }
    d
}

/// Position of p ∈ [0,1]² along the Hilbert curve.
fn curve_key(p: [f32; 2]) -> u64 {
    let q = |c: f32| (c.clamp(0.0, 1.0) * 65535.0).round() as u32;
    hilbert(q(p[0]), q(p[1]))
}

/// Assigns `positions.len()` VPLs (each at a point of [0,1]²: its grid
/// cell or disc offset; and of a measure: its grid cell's area, or 1 for
/// the gather's equally weighted samples) to the sub-buffers of `pattern`.
pub fn assign(
    pattern: (u32, u32),
    strategy: VplAssign,
    seed: u64,
    positions: &[[f32; 2]],
    measures: &[f32],
) -> Result<Assignment> {
    assert_eq!(positions.len(), measures.len(), "a measure per VPL");
    let count = positions.len() as u32;
    let k = pattern.0 * pattern.1;
    if count < k {
        return Err(Error::arg(
            "--vpls",
            format!("{count} VPLs cannot light the {k} sub-buffers of a {}x{} pattern (one at least each)", pattern.0, pattern.1),
        ));
    }
    // Sub-buffer of the t-th VPL dealt, in turn.
    let dealt = |t: u32| t % k;
    let mut of = vec![0u32; count as usize];
    match strategy {
        VplAssign::Contiguous => {
            for sub in 0..k as u64 {
                let run = sub * count as u64 / k as u64..(sub + 1) * count as u64 / k as u64;
                run.for_each(|v| of[v as usize] = sub as u32);
            }
        }
        VplAssign::Strided => (0..count).for_each(|v| of[v as usize] = dealt(v)),
        VplAssign::Random => {
            let mut rng = SplitMix64(seed ^ 0x5EED_1A7E_4C0D_E000);
            let mut perm: Vec<u32> = (0..count).collect();
            for i in (1..perm.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                perm.swap(i, j);
            }
            for (t, &v) in perm.iter().enumerate() {
                of[v as usize] = dealt(t as u32);
            }
        }
        VplAssign::Coherent => {
            let mut by_curve: Vec<u32> = (0..count).collect();
            by_curve.sort_by_key(|&v| (curve_key(positions[v as usize]), v));
            let (n, m) = pattern;
            for (t, &v) in by_curve.iter().enumerate() {
                // Serpentine through the block: row r left to right, then back.
                let step = dealt(t as u32);
                let (r, c) = (step / n, step % n);
                let i = if r % 2 == 0 { c } else { n - 1 - c };
                debug_assert!(r < m);
                of[v as usize] = r * n + i;
            }
        }
    }
    let mut order = Vec::with_capacity(count as usize);
    let mut subsets = Vec::with_capacity(k as usize);
    let mut scales = Vec::with_capacity(k as usize);
    let measure = |vs: &mut dyn Iterator<Item = u32>| vs.map(|v| measures[v as usize] as f64).sum::<f64>();
    let total = measure(&mut (0..count));
    for sub in 0..k {
        let first = order.len() as u32;
        order.extend((0..count).filter(|&v| of[v as usize] == sub));
        let own = measure(&mut order[first as usize..].iter().copied());
        subsets.push(first..order.len() as u32);
        scales.push(if own > 0.0 { total / own } else { 1.0 });
    }
    Ok(Assignment { order, subsets, scales })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PATTERNS: [(u32, u32); 7] = [(1, 1), (2, 2), (2, 4), (3, 5), (4, 4), (8, 8), (7, 1)];
    const SIZES: [u32; 9] = [1, 2, 3, 7, 8, 31, 289, 511, 512];

    #[test]
    fn split_is_a_bijection_that_keeps_residues_together() {
        for (n, _) in PATTERNS {
            for size in SIZES {
                let a = Axis::new(size, n);
                let split: Vec<u32> = (0..size).map(|x| a.split(x)).collect();
                let mut seen = vec![false; size as usize];
                for (x, &s) in split.iter().enumerate() {
                    assert!(s < size && !seen[s as usize], "n {n} size {size}: {x} → {s}");
                    seen[s as usize] = true;
                    assert_eq!(a.unsplit(s), x as u32);
                    let i = x as u32 % n;
                    assert!((a.start(i)..a.start(i) + a.count(i)).contains(&s), "residue {i} outside its tile");
                }
                assert_eq!((0..n).map(|i| a.count(i)).sum::<u32>(), size);
            }
        }
    }

    #[test]
    fn the_two_remap_passes_compose_to_the_split_and_its_inverse() {
        for (n, m) in PATTERNS {
            for (w, h) in [(512, 512), (511, 289), (1, 1), (7, 3), (100, 33)] {
                let l = Layout::new((n, m), w, h);
                let t = l.remap_tables();
                for y in 0..h {
                    for x in 0..w {
                        let at = |table: &[[u16; 2]], p: [u32; 2]| table[(p[1] * w + p[0]) as usize].map(u32::from);
                        let s = [l.x.split(x), l.y.split(y)];
                        // split[s] = regions[tiles[s]] = gbuffer[split_regions[tiles[s]]]
                        assert_eq!(at(&t.split_regions, at(&t.split_tiles, s)), [x, y]);
                        // merged[p] = regional[merge_regions[p]] = lit[merge_tiles[merge_regions[p]]]
                        assert_eq!(at(&t.merge_tiles, at(&t.merge_regions, [x, y])), s);
                        // The first split pass stays within a region.
                        let r = [l.x.regional(x), l.y.regional(y)];
                        assert_eq!(r[0] / l.x.region(), x / l.x.region());
                        assert_eq!(r[1] / l.y.region(), y / l.y.region());
                    }
                }
            }
        }
    }

    #[test]
    fn tile_viewports_put_pixel_centres_where_the_pixels_are() {
        let l = Layout::new((3, 5), 511, 289);
        for tile in l.tiles() {
            let (i, j) = (tile.index % 3, tile.index / 3);
            for a in 0..tile.rect[2] {
                // Framebuffer x of the tile's pixel a, from the unsplit NDC of pixel 3a + i.
                let x = 3 * a + i;
                let ndc01 = (x as f32 + 0.5) / 511.0;
                let fb = ndc01 * tile.viewport[2] + tile.viewport[0];
                assert!((fb - (tile.rect[0] + a) as f32 - 0.5).abs() < 1e-3, "tile {i},{j} pixel {a}: {fb}");
            }
        }
        assert_eq!(Layout::new((8, 8), 7, 3).tiles().len(), 7 * 3);
    }

    #[test]
    fn every_assignment_partitions_the_vpls_in_near_equal_sorted_subsets() {
        let positions: Vec<[f32; 2]> = (0..1000).map(|i| [(i % 40) as f32 / 40.0, (i / 40) as f32 / 25.0]).collect();
        // Unequal measures (as grid rows of different lengths have).
        let measures: Vec<f32> = (0..1000).map(|i| if i % 7 == 0 { 2.0 } else { 1.0 }).collect();
        let total: f64 = measures.iter().map(|&m| m as f64).sum();
        for strategy in [VplAssign::Contiguous, VplAssign::Strided, VplAssign::Random, VplAssign::Coherent] {
            for pattern in [(1, 1), (2, 2), (3, 5), (8, 8)] {
                let a = assign(pattern, strategy, 7, &positions, &measures).unwrap();
                let mut sorted = a.order.clone();
                sorted.sort();
                assert_eq!(sorted, (0..1000).collect::<Vec<_>>(), "{strategy:?} {pattern:?}");
                let k = (pattern.0 * pattern.1) as usize;
                assert_eq!(a.subsets.len(), k);
                for s in &a.subsets {
                    let len = s.len();
                    assert!(len == 1000 / k || len == 1000 / k + 1, "{strategy:?} {pattern:?}: subset of {len}");
                    assert!(a.order[s.start as usize..s.end as usize].windows(2).all(|w| w[0] < w[1]));
                }
                for (sub, range) in a.subsets.iter().enumerate() {
                    // The subset's scaled measures cover the whole, though
                    // its share of the heavier VPLs varies.
                    let scale = a.scale(sub, SubsetWeights::Scaled) as f64;
                    let own: f64 =
                        a.order[range.start as usize..range.end as usize].iter().map(|&v| measures[v as usize] as f64).sum();
                    assert!((scale * own / total - 1.0).abs() < 1e-6, "{strategy:?} {pattern:?} subset {sub}: {scale} × {own}");
                    assert_eq!(a.scale(sub, SubsetWeights::Unscaled), 1.0);
                }
            }
        }
        assert_eq!(assign((1, 1), VplAssign::Random, 3, &positions, &measures).unwrap().order, (0..1000).collect::<Vec<_>>());
        assert_eq!(assign((1, 1), VplAssign::Random, 3, &positions, &measures).unwrap().scales, vec![1.0]);
        assert!(assign((8, 8), VplAssign::Strided, 1, &positions[..63], &measures[..63]).is_err());
    }

    #[test]
    fn the_hilbert_curve_steps_to_a_neighbour() {
        // The points of a 16×16 lattice in curve order: each is a 4-neighbour
        // of the one before (true at every level of the curve).
        let mut points: Vec<(u32, u32)> = (0..256).map(|i| (i % 16, i / 16)).collect();
        points.sort_by_key(|&(x, y)| hilbert(x << 12, y << 12));
        for w in points.windows(2) {
            let d = w[0].0.abs_diff(w[1].0) + w[0].1.abs_diff(w[1].1);
            assert_eq!(d, 1, "{:?} → {:?}", w[0], w[1]);
        }
    }

    #[test]
    fn coherent_assignment_sends_curve_neighbours_to_neighbouring_pixels() {
        let positions: Vec<[f32; 2]> = (0..256).map(|i| [(i % 16) as f32 / 15.0, (i / 16) as f32 / 15.0]).collect();
        let a = assign((4, 4), VplAssign::Coherent, 1, &positions, &[1.0; 256]).unwrap();
        let sub_of = |v: u32| a.subsets.iter().position(|s| a.order[s.start as usize..s.end as usize].contains(&v)).unwrap();
        let mut by_curve: Vec<u32> = (0..256).collect();
        by_curve.sort_by_key(|&v| (curve_key(positions[v as usize]), v));
        for w in by_curve.windows(2) {
            let (p, q) = (sub_of(w[0]), sub_of(w[1]));
            let (dx, dy) = ((p % 4) as i32 - (q % 4) as i32, (p / 4) as i32 - (q / 4) as i32);
            // Adjacent in the block, except where the path restarts at the corner.
            assert!(dx.abs() + dy.abs() == 1 || (p, q) == (12, 0), "{} → {}: sub-buffers {p} → {q}", w[0], w[1]);
        }
    }
}
