//! Emissive surfaces (SPEC §3): each material that emits is one emitter,
//! its triangles with their areas and fluxes; how the ground truth chooses
//! among them (an alias table by flux) and how the VPL techniques stand
//! for an emitter by K points (`patch_lights`).
//!
//! Units: radiance L in W/(m²·sr) (glTF's cd/m²); a triangle of area A
//! whose mean radiance is L̄ emits Φ = π·A·L̄ from each emitting side.
//! Fluxes that choose (`weight`) are the mean of the colour's channels, as
//! `lights::power` chooses punctual lights.
use super::{Light, Material, Scene, Texture, Wrap};
use glam::{DVec3, Vec3};

/// One emissive triangle of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmissiveTriangle {
    /// The scene triangle (index into `Scene::indices` / 3).
    pub triangle: u32,
    /// Its material (an index into `Scene::materials`): its emitter.
    pub material: u32,
    /// m², one side.
    pub area: f64,
    /// The mean radiance over the triangle (emissive × its texture), rgb.
    pub radiance: [f64; 3],
    /// 1 or 2: the sides that emit.
    pub sides: u32,
}

impl EmissiveTriangle {
    /// Its emitted flux, W per channel: π·A·L̄ per emitting side.
    pub fn flux(&self) -> [f64; 3] {
        self.radiance.map(|l| std::f64::consts::PI * self.area * l * self.sides as f64)
    }

    /// The flux it is chosen by: the mean of its channels.
    pub fn weight(&self) -> f64 {
        let f = self.flux();
        (f[0] + f[1] + f[2]) / 3.0
    }
}

/// An emitter: the triangles of one emitting material.
#[derive(Clone, Debug, PartialEq)]
pub struct Emitter {
    pub material: u32,
    pub name: String,
    pub triangles: Vec<EmissiveTriangle>,
}

impl Emitter {
    /// m², one side.
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| t.area).sum()
    }
    /// W per channel, every emitting side.
    pub fn flux(&self) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for t in &self.triangles {
            for (s, f) in sum.iter_mut().zip(t.flux()) {
                *s += f;
            }
        }
        sum
    }
    pub fn double_sided(&self) -> bool {
        self.triangles.first().is_some_and(|t| t.sides == 2)
    }
}

/// Points per triangle at which a textured emitter's mean radiance is
/// measured (a stratified grid in barycentric coordinates).
const TEXTURE_SAMPLES_PER_SIDE: u32 = 8;

/// The scene's emitters, in material order; none without emission.
pub fn emitters(scene: &Scene) -> Vec<Emitter> {
    let mut out: Vec<Emitter> = Vec::new();
    for draw in &scene.draws {
        let material = &scene.materials[draw.material as usize];
        if !material.is_emissive() {
            continue;
        }
        let first = draw.first_index / 3;
        let triangles: Vec<EmissiveTriangle> = (first..first + draw.index_count / 3)
            .filter_map(|t| {
                let area = triangle_area(scene, t);
                let radiance = mean_radiance(scene, material, t);
                (area > 0.0 && radiance.iter().any(|&c| c > 0.0)).then_some(EmissiveTriangle {
                    triangle: t,
                    material: draw.material,
                    area,
                    radiance,
                    sides: material.emitting_sides(),
                })
            })
            .collect();
        match out.iter_mut().find(|e| e.material == draw.material) {
            Some(e) => e.triangles.extend(triangles),
            None if !triangles.is_empty() => {
                out.push(Emitter { material: draw.material, name: material.name.clone(), triangles })
            }
            None => {}
        }
    }
    out.sort_by_key(|e| e.material);
    out
}

fn vertex(scene: &Scene, t: u32, k: usize) -> DVec3 {
    DVec3::from(scene.positions[scene.indices[3 * t as usize + k] as usize].map(|c| c as f64))
}

fn triangle_area(scene: &Scene, t: u32) -> f64 {
    let (a, b, c) = (vertex(scene, t, 0), vertex(scene, t, 1), vertex(scene, t, 2));
    0.5 * (b - a).cross(c - a).length()
}

/// The unit normal of triangle t's winding (its front, counter-clockwise).
pub fn front_normal(scene: &Scene, t: u32) -> DVec3 {
    let (a, b, c) = (vertex(scene, t, 0), vertex(scene, t, 1), vertex(scene, t, 2));
    (b - a).cross(c - a).normalize_or_zero()
}

/// The point of triangle t at barycentrics (u, v) (weights of vertices 1, 2).
fn point_at(scene: &Scene, t: u32, u: f64, v: f64) -> DVec3 {
    let a = vertex(scene, t, 0);
    a + u * (vertex(scene, t, 1) - a) + v * (vertex(scene, t, 2) - a)
}

/// The emitted radiance of `material` at barycentrics (u, v) of triangle t:
/// its emissive factor times its texture (nearest texel, level 0).
pub fn radiance_at(scene: &Scene, material: &Material, t: u32, u: f64, v: f64) -> [f64; 3] {
    let e = material.emissive.map(|c| c as f64);
    let Some(tex) = material.emissive_texture else { return e };
    let uv = |k: usize| {
        let [s, t] = scene.uvs[scene.indices[3 * t as usize + k] as usize];
        (s as f64, t as f64)
    };
    let (uv0, uv1, uv2) = (uv(0), uv(1), uv(2));
    let w = 1.0 - u - v;
    let s = w * uv0.0 + u * uv1.0 + v * uv2.0;
    let tt = w * uv0.1 + u * uv1.1 + v * uv2.1;
    let c = texel(&scene.textures[tex as usize], s, tt, material.sampler.wrap_s, material.sampler.wrap_t);
    [e[0] * c[0], e[1] * c[1], e[2] * c[2]]
}

/// Texel (s, t) of `texture`, nearest, wrapped, sRGB-decoded.
fn texel(texture: &Texture, s: f64, t: f64, wrap_s: Wrap, wrap_t: Wrap) -> [f64; 3] {
    let wrap = |x: f64, n: u32, mode: Wrap| -> usize {
        let n = n as f64;
        let i = (x * n).floor();
        let r = match mode {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2.0 * n);
                if m < n {
                    m
                } else {
                    2.0 * n - 1.0 - m
                }
            }
            Wrap::ClampToEdge => i.clamp(0.0, n - 1.0),
        };
        if r.is_finite() {
            r.clamp(0.0, n - 1.0) as usize
        } else {
            0
        }
    };
    let (x, y) = (wrap(s, texture.width, wrap_s), wrap(t, texture.height, wrap_t));
    let i = 4 * (y * texture.width as usize + x);
    let decode = Texture::srgb_to_linear;
    [decode(texture.rgba8[i]), decode(texture.rgba8[i + 1]), decode(texture.rgba8[i + 2])]
}

/// The mean radiance of triangle t: exact without a texture, else the mean
/// over a stratified grid of points in it.
fn mean_radiance(scene: &Scene, material: &Material, t: u32) -> [f64; 3] {
    if material.emissive_texture.is_none() {
        return material.emissive.map(|c| c as f64);
    }
    let n = TEXTURE_SAMPLES_PER_SIDE;
    let mut sum = [0.0; 3];
    for i in 0..n {
        for j in 0..n {
            let (u, v) = square_to_triangle((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            let l = radiance_at(scene, material, t, u, v);
            for k in 0..3 {
                sum[k] += l[k];
            }
        }
    }
    sum.map(|s| s / (n * n) as f64)
}

/// A uniform point of the unit square as barycentrics (u, v) of a triangle
/// (uniform in its area): u = √a·(1 − b), v = √a·b.
pub fn square_to_triangle(a: f64, b: f64) -> (f64, f64) {
    let r = a.sqrt();
    (r * (1.0 - b), r * b)
}

/// Van der Corput's radical inverse in base 2 of k.
fn radical_inverse(k: u32) -> f64 {
    k.reverse_bits() as f64 / 4294967296.0
}

/// Walker's alias table over `weights` (≥ 0, some > 0): draw i with
/// probability weights[i] / Σ by one uniform u: slot ⌊u·n⌋, kept when the
/// fraction is below its `threshold`, else its `alias`.
#[derive(Clone, Debug, PartialEq)]
pub struct AliasTable {
    pub threshold: Vec<f32>,
    pub alias: Vec<u32>,
    /// Each entry's probability, weights[i] / Σ.
    pub probability: Vec<f64>,
}

impl AliasTable {
    pub fn new(weights: &[f64]) -> AliasTable {
        let n = weights.len();
        let total: f64 = weights.iter().sum();
        let probability: Vec<f64> = weights.iter().map(|w| if total > 0.0 { w / total } else { 1.0 / n as f64 }).collect();
        let mut scaled: Vec<f64> = probability.iter().map(|p| p * n as f64).collect();
        let mut threshold = vec![1.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            threshold[s] = scaled[s] as f32;
            alias[s] = l as u32;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What rounding leaves in either list keeps itself (threshold 1).
        AliasTable { threshold, alias, probability }
    }

    /// The entry a uniform u ∈ [0, 1) draws.
    pub fn draw(&self, u: f64) -> usize {
        let n = self.threshold.len();
        let x = u * n as f64;
        let slot = (x as usize).min(n - 1);
        if ((x - slot as f64) as f32) < self.threshold[slot] {
            slot
        } else {
            self.alias[slot] as usize
        }
    }
}

/// `emitter` as `k` lights for the VPL techniques (SPEC §3): points
/// stratified by flux over its triangles (sample i at the cumulative flux
/// (i + ½)/k, its place within the triangle by the radical inverse of i),
/// each a cosine-lobed point light on the surface (one-sided, or |cos| on
/// both sides) whose intensity along the normal, L(p)·A_t·Φ/(k·Φ_t), is
/// its share of the emitter's: the k lights' mean is an unbiased estimate
/// of the emitter's intensity in every direction, and their powers sum to
/// its flux exactly where it is untextured.
pub fn patch_lights(scene: &Scene, emitter: &Emitter, k: u32) -> Vec<Light> {
    let weights: Vec<f64> = emitter.triangles.iter().map(EmissiveTriangle::weight).collect();
    let total: f64 = weights.iter().sum();
    if k == 0 || total <= 0.0 {
        return Vec::new();
    }
    let material = &scene.materials[emitter.material as usize];
    let mut lights = Vec::with_capacity(k as usize);
    let mut t = 0usize;
    let mut below = 0.0f64;
    for i in 0..k {
        let target = (i as f64 + 0.5) / k as f64 * total;
        while t + 1 < weights.len() && below + weights[t] <= target {
            below += weights[t];
            t += 1;
        }
        let tri = &emitter.triangles[t];
        let a = ((target - below) / weights[t]).clamp(0.0, 1.0);
        let (u, v) = square_to_triangle(a, radical_inverse(i));
        let p = point_at(scene, tri.triangle, u, v);
        let l = radiance_at(scene, material, tri.triangle, u, v);
        let scale = tri.area * total / (k as f64 * weights[t]);
        lights.push(Light::Patch {
            position: p.as_vec3(),
            normal: front_normal(scene, tri.triangle).as_vec3(),
            intensity: Vec3::new((l[0] * scale) as f32, (l[1] * scale) as f32, (l[2] * scale) as f32),
            two_sided: tri.sides == 2,
        });
    }
    lights
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_alias_table_draws_by_weight() {
        let w = [1.0, 0.0, 3.0, 0.5, 2.5];
        let table = AliasTable::new(&w);
        let n = 100_000;
        let mut counts = [0usize; 5];
        for i in 0..n {
            counts[table.draw((i as f64 + 0.5) / n as f64)] += 1;
        }
        for (c, w) in counts.iter().zip(w) {
            let want = w / 7.0;
            assert!((*c as f64 / n as f64 - want).abs() < 1e-3, "{counts:?}");
        }
        assert_eq!(counts[1], 0);
        let one = AliasTable::new(&[2.0]);
        assert_eq!((one.draw(0.0), one.draw(0.999)), (0, 0));
    }

    #[test]
    fn square_to_triangle_stays_inside() {
        for (a, b) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.25, 0.5), (0.999, 0.001)] {
            let (u, v) = square_to_triangle(a, b);
            assert!(u >= 0.0 && v >= 0.0 && u + v <= 1.0 + 1e-12, "{a} {b}: {u} {v}");
        }
    }
}
