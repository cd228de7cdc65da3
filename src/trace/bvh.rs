//! The scene's triangles in a bounding-volume hierarchy for the ground
//! truth's rays: built on the CPU by obvhs (PLOC, a binary BVH of up to a
//! few triangles per leaf), flattened into the layout that
//! shaders/common/bvh.glsl traverses, and traversed here by the same
//! algorithm (the tests compare the two, and both with brute force).
use crate::scene::Scene;
use glam::Vec3;
use std::time::Instant;

/// One node, as shaders/common/bvh.glsl reads it (std430, 32 bytes): a leaf
/// (`count` > 0) holds the BVH-ordered triangles `first..first + count`; an
/// inner node (`count` = 0) has its children at `first` and `first + 1`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BvhNode {
    pub min: [f32; 3],
    pub count: u32,
    pub max: [f32; 3],
    pub first: u32,
}

/// The hierarchy: nodes (the root first) and, per BVH-ordered triangle
/// slot, the scene triangle it holds (a triangle split over several leaves
/// has several slots).
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    pub triangles: Vec<u32>,
    /// Wall time of the build on the CPU, ms.
    pub build_ms: f64,
}

/// A ray's nearest hit: distance along the (unit) direction, the scene
/// triangle, and the barycentrics of its second and third vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub triangle: u32,
    pub u: f32,
    pub v: f32,
}

/// Most BVH levels a traversal's stack holds (shaders/common/bvh.glsl's
/// BVH_STACK): a build deeper than this is refused rather than traversed wrong.
pub const MAX_DEPTH: usize = 64;

impl Bvh {
    /// Builds the hierarchy over `scene`'s triangles.
    pub fn build(scene: &Scene) -> crate::Result<Bvh> {
        let started = Instant::now();
        let p = |i: u32| {
            let [x, y, z] = scene.positions[i as usize];
            obvhs_vec(x, y, z)
        };
        let what = "the ground truth's BVH";
        let corners = scene.indices.chunks_exact(3).map(|t| obvhs::triangle::Triangle { v0: p(t[0]), v1: p(t[1]), v2: p(t[2]) });
        let tris: Vec<obvhs::triangle::Triangle> = crate::memory::try_collect(scene.triangle_count(), corners, what)?;
        if tris.is_empty() {
            return Ok(Bvh { nodes: Vec::new(), triangles: Vec::new(), build_ms: 0.0 });
        }
        let mut params = obvhs::BvhBuildParams::medium_build();
        params.max_prims_per_leaf = 4;
        let bvh2 = obvhs::bvh2::builder::build_bvh2_from_tris(&tris, params, &mut std::time::Duration::default());
        drop(tris);
        let mut nodes = crate::memory::try_vec(bvh2.nodes.len(), what)?;
        for n in &bvh2.nodes {
            let (min, max) = (n.aabb.min, n.aabb.max);
            nodes.push(BvhNode {
                min: [min.x, min.y, min.z],
                count: n.prim_count,
                max: [max.x, max.y, max.z],
                first: n.first_index,
            });
        }
        let bvh = Bvh { nodes, triangles: bvh2.primitive_indices, build_ms: started.elapsed().as_secs_f64() * 1e3 };
        let depth = bvh.depth();
        if depth > MAX_DEPTH {
            return Err(crate::Error::scene(
                &scene.name,
                format!("its BVH is {depth} levels deep, more than the {MAX_DEPTH} the ground truth's traversal holds"),
            ));
        }
        Ok(bvh)
    }

    /// Levels from the root to the deepest leaf (0 for an empty scene).
    pub fn depth(&self) -> usize {
        if self.nodes.is_empty() {
            return 0;
        }
        let mut deepest = 0;
        let mut stack = vec![(0usize, 1usize)];
        while let Some((i, d)) = stack.pop() {
            deepest = deepest.max(d);
            let n = &self.nodes[i];
            if n.count == 0 {
                stack.push((n.first as usize, d + 1));
                stack.push((n.first as usize + 1, d + 1));
            }
        }
        deepest
    }

    /// The nearest hit of the ray `origin + t·dir`, 0 < t < `t_max`, by the
    /// traversal shaders/common/bvh.glsl does (nearer child first, a stack
    /// of nodes still to visit).
    pub fn intersect(&self, scene: &Scene, origin: Vec3, dir: Vec3, t_max: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = safe_direction(dir).recip();
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let n = &self.nodes[stack[top] as usize];
            if slab(n, origin, inv, t_best).is_none() {
                continue;
            }
            if n.count > 0 {
                for slot in n.first..n.first + n.count {
                    let tri = self.triangles[slot as usize];
                    if let Some((t, u, v)) = triangle_hit(scene, tri, origin, dir) {
                        if t < t_best {
                            t_best = t;
                            best = Some(Hit { t, triangle: tri, u, v });
                        }
                    }
                }
                continue;
            }
            let (a, b) = (n.first, n.first + 1);
            let ta = slab(&self.nodes[a as usize], origin, inv, t_best);
            let tb = slab(&self.nodes[b as usize], origin, inv, t_best);
            // Push the farther child first, so that the nearer is visited next.
            let order = match (ta, tb) {
                (Some(x), Some(y)) if x <= y => [Some(b), Some(a)],
                (Some(_), Some(_)) => [Some(a), Some(b)],
                (Some(_), None) => [None, Some(a)],
                (None, Some(_)) => [None, Some(b)],
                (None, None) => [None, None],
            };
            for c in order.into_iter().flatten() {
                stack[top] = c;
                top += 1;
            }
        }
        best
    }
}

/// obvhs builds with its own glam (0.34, renamed `glam_obvhs` in
/// Cargo.toml); only its vector type crosses over.
fn obvhs_vec(x: f32, y: f32, z: f32) -> glam_obvhs::Vec3A {
    glam_obvhs::Vec3A::new(x, y, z)
}

/// `dir` with zero components replaced by ±1e-30 (bvh.glsl's
/// `bvh_safe_direction`): the slab test then never multiplies 0 by ∞.
pub fn safe_direction(dir: Vec3) -> Vec3 {
    let f = |c: f32| if c.abs() < 1e-30 { 1e-30 } else { c };
    Vec3::new(f(dir.x), f(dir.y), f(dir.z))
}

/// Where the ray enters the node's box (None: it misses, or only beyond
/// `t_max`), by the slab test; as bvh.glsl's `bvh_slab`.
pub fn slab(n: &BvhNode, origin: Vec3, inv: Vec3, t_max: f32) -> Option<f32> {
    let t0 = (Vec3::from(n.min) - origin) * inv;
    let t1 = (Vec3::from(n.max) - origin) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(t_max);
    (near <= far).then_some(near)
}

/// Möller–Trumbore: (t, u, v) of the ray's hit of scene triangle `tri`
/// (t > 0), as bvh.glsl's `bvh_triangle`.
pub fn triangle_hit(scene: &Scene, tri: u32, origin: Vec3, dir: Vec3) -> Option<(f32, f32, f32)> {
    let i = 3 * tri as usize;
    let p = |k: usize| Vec3::from(scene.positions[scene.indices[i + k] as usize]);
    let (v0, v1, v2) = (p(0), p(1), p(2));
    let (e1, e2) = (v1 - v0, v2 - v0);
    let pv = dir.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv_det = 1.0 / det;
    let tv = origin - v0;
    let u = tv.dot(pv) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = dir.dot(qv) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv_det;
    (t > 0.0).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SplitMix64;

    /// The nearest hit by trying every triangle.
    fn brute_force(scene: &Scene, origin: Vec3, dir: Vec3) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for tri in 0..scene.triangle_count() as u32 {
            if let Some((t, u, v)) = triangle_hit(scene, tri, origin, dir) {
                if best.is_none_or(|b| t < b.t) {
                    best = Some(Hit { t, triangle: tri, u, v });
                }
            }
        }
        best
    }

    fn check_against_brute_force(scene: &Scene, rays: usize, seed: u64) -> usize {
        let bvh = Bvh::build(scene).unwrap();
        assert!(bvh.depth() <= MAX_DEPTH);
        // Every triangle is in some leaf.
        let mut seen = vec![false; scene.triangle_count()];
        for n in bvh.nodes.iter().filter(|n| n.count > 0) {
            for slot in n.first..n.first + n.count {
                seen[bvh.triangles[slot as usize] as usize] = true;
            }
        }
        assert!(seen.iter().all(|&s| s), "a triangle is in no leaf");
        let mut rng = SplitMix64(seed);
        let mut r = || rng.next_f64() as f32;
        let (lo, size) = (scene.bounds.min, scene.bounds.extent());
        let mut hits = 0;
        for _ in 0..rays {
            let origin = lo + Vec3::new(r(), r(), r()) * size;
            let dir = Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize();
            let (a, b) = (bvh.intersect(scene, origin, dir, f32::INFINITY), brute_force(scene, origin, dir));
            match (a, b) {
                (Some(a), Some(b)) => {
                    // A tie between triangles at one distance may pick either.
                    assert!(a.t == b.t, "BVH {a:?} vs brute force {b:?}");
                    hits += 1;
                }
                (a, b) => assert_eq!(a, b, "ray from {origin} along {dir}"),
            }
        }
        hits
    }

    #[test]
    fn the_bvh_finds_the_nearest_hit_of_every_ray() {
        let cornell = crate::scene::builtin::cornell_box();
        assert!(check_against_brute_force(&cornell, 5000, 1) > 4000);
        // A soup of 2000 small random triangles: deep trees, many leaves.
        let mut rng = SplitMix64(7);
        let mut r = || rng.next_f64() as f32;
        let mut positions = Vec::new();
        for _ in 0..2000 {
            let c = Vec3::new(r(), r(), r()) * 10.0;
            for _ in 0..3 {
                positions.push((c + Vec3::new(r(), r(), r()) * 0.5).to_array());
            }
        }
        let mut soup = crate::scene::builtin::cornell_box();
        soup.indices = (0..positions.len() as u32).collect();
        soup.normals = vec![[0.0, 1.0, 0.0]; positions.len()];
        soup.uvs = vec![[0.0, 0.0]; positions.len()];
        soup.bounds = crate::scene::Aabb::from_points(&positions);
        soup.positions = positions;
        let hits = check_against_brute_force(&soup, 5000, 2);
        assert!(hits > 500, "{hits} of 5000 rays hit the soup");
    }
}
