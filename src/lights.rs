//! The frame's lights on the GPU and how they share its work (plain Rust).
//!
//! Every light of a frame has its own layers of the shadow map and the RSM
//! (one, or six cube faces), stacked one after the other in one array
//! image: light i's are `[first_layer, first_layer + layers)`. The flux
//! images of every light share one unit (`flux_unit`), so that the RSM is
//! one atlas of texels whose fluxes compare: SII's importance warping over
//! it follows the flux of every light together, and `exhaustive` sums
//! every texel of every layer.
//!
//! The VPL budget (`--light-budget`): N VPLs (SII) or gather samples per
//! receiver (RSM) shared by the lights in proportion to each one's
//! reflected flux, measured in its own RSM (`flux`), or equally (`equal`);
//! every light whose RSM holds any flux gets one at least (`allot`). The
//! gather's samples carry their light (`deal`), each weighted by N / n_i;
//! SII's grid sampling lays a grid of n_i cells over each light's layers;
//! SII's importance sampling warps one grid over every layer, each light's
//! texels' flux times `importance_scale` (1 under the flux budget unless a
//! light would get less than one VPL).
use crate::domain::{LightBudget, Settings};
use crate::gpu_types::{GpuLight, GpuLightLayer, LIGHT_DIRECTIONAL, LIGHT_PATCH, LIGHT_POINT, LIGHT_SPOT};
use crate::scene::{Aabb, Light};
use crate::view;
use crate::{Error, Result};
use glam::Vec3;

/// The ground truth casts a shadow ray to every light from each surface a
/// bounce ray meets while a frame has at most this many lights: its cost
/// per sample then grows by one ray a light, and at 32 lights a sample's
/// rays are already about ten times a single light's. Beyond, it chooses
/// one light per surface by power (the same choice as its light-side
/// strategy's), whose noise does not grow with the lights' count.
pub const TRACE_EVERY_LIGHT_MAX: usize = 32;

/// A light's emitted power towards the scene (W, the mean of its colour's
/// channels): what the ground truth chooses a light by. A point light's
/// 4π I; a spot's I ∫ falloff dω (shaders/trace.comp's cap and ring); a
/// sun's E times the rectangle its light crosses to reach `bounds`.
pub fn power(light: &Light, bounds: &Aabb) -> f64 {
    let mean = |c: Vec3| (c.x as f64 + c.y as f64 + c.z as f64) / 3.0;
    match *light {
        Light::Directional { direction, irradiance } => {
            let [_, u, v] = sun_rectangle(direction, bounds);
            let area = Vec3::from_slice(&u[..3]).cross(Vec3::from_slice(&v[..3])).length() as f64;
            mean(irradiance) * area
        }
        Light::Point { intensity, .. } => mean(intensity) * 4.0 * std::f64::consts::PI,
        Light::Spot { intensity, inner_cone, outer_cone, .. } => {
            let (cos_outer, cos_inner) = (outer_cone.cos() as f64, inner_cone.min(outer_cone).cos() as f64);
            let d = (cos_inner - cos_outer).max(0.001);
            let cap = (1.0 - (cos_outer + d)).max(0.0);
            let top = (1.0f64).min(cos_outer + d) - cos_outer;
            let ring = top * top * top / (3.0 * d * d);
            mean(intensity) * 2.0 * std::f64::consts::PI * (cap + ring)
        }
        // ∫ I·cosθ dω over the hemisphere: π I (one side).
        Light::Patch { intensity, two_sided, .. } => mean(intensity) * std::f64::consts::PI * if two_sided { 2.0 } else { 1.0 },
    }
}

/// The rectangle perpendicular to a sun's `direction` that every ray of it
/// reaching the scene crosses, upstream of `bounds`: a corner and its two
/// edges. Its area is what shaders/trace.comp's light sampling divides by.
pub fn sun_rectangle(direction: Vec3, bounds: &Aabb) -> [[f32; 4]; 3] {
    let d = direction.normalize();
    let helper = if d.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let u = d.cross(helper).normalize();
    let v = d.cross(u);
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for c in bounds.corners() {
        let q = Vec3::new(c.dot(u), c.dot(v), c.dot(d));
        lo = lo.min(q);
        hi = hi.max(q);
    }
    // A margin of 1% of the scene on each side, and the plane before it.
    let margin = 0.01 * bounds.diagonal().max(1e-30);
    let origin = u * (lo.x - margin) + v * (lo.y - margin) + d * (lo.z - margin);
    let edge_u = u * (hi.x - lo.x + 2.0 * margin);
    let edge_v = v * (hi.y - lo.y + 2.0 * margin);
    [origin.extend(0.0).to_array(), edge_u.extend(0.0).to_array(), edge_v.extend(0.0).to_array()]
}

/// Shares `n` among lights of `weights` (≥ 0) in proportion, by largest
/// remainder, every light of positive weight getting one at least (taken
/// from the largest counts). Lights of zero weight get none; with no
/// weight at all, the first light gets every one. An error when `n` is
/// smaller than the lights of positive weight.
pub fn allot(weights: &[f64], n: u32) -> std::result::Result<Vec<u32>, String> {
    let positive = weights.iter().filter(|&&w| w > 0.0).count();
    let total: f64 = weights.iter().filter(|w| **w > 0.0).sum();
    if weights.is_empty() {
        return Ok(vec![]);
    }
    if positive == 0 || !total.is_finite() {
        let mut counts = vec![0; weights.len()];
        counts[0] = n;
        return Ok(counts);
    }
    if (n as usize) < positive {
        return Err(format!("{n} cannot give each of the {positive} lights whose RSM holds flux one"));
    }
    let exact: Vec<f64> = weights.iter().map(|&w| if w > 0.0 { w / total * n as f64 } else { 0.0 }).collect();
    let mut counts: Vec<u32> = exact.iter().map(|&e| e.floor() as u32).collect();
    let mut left = n - counts.iter().sum::<u32>();
    let mut by_remainder: Vec<usize> = (0..weights.len()).collect();
    by_remainder.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())).then(a.cmp(&b)));
    for &i in by_remainder.iter().filter(|&&i| weights[i] > 0.0) {
        if left == 0 {
            break;
        }
        counts[i] += 1;
        left -= 1;
    }
    // One at least for every light that has flux, from the largest.
    while let Some(i) = (0..weights.len()).find(|&i| weights[i] > 0.0 && counts[i] == 0) {
        let largest = (0..counts.len()).max_by_key(|&j| (counts[j], std::cmp::Reverse(j))).expect("a light");
        counts[largest] -= 1;
        counts[i] += 1;
    }
    Ok(counts)
}

/// The light of each of Σ counts slots, light i in counts[i] of them,
/// dealt by smooth weighted round robin: every run of consecutive slots
/// holds each light's share of it to within one, so that any subset of
/// slots interleaving takes by runs or strides gets every light in
/// proportion.
pub fn deal(counts: &[u32]) -> Vec<u32> {
    let total: i64 = counts.iter().map(|&c| c as i64).sum();
    let mut current = vec![0i64; counts.len()];
    let mut out = Vec::with_capacity(total as usize);
    for _ in 0..total {
        for (c, &w) in current.iter_mut().zip(counts) {
            *c += w as i64;
        }
        // The largest current value; ties to the lowest index.
        let best = (0..counts.len()).max_by_key(|&i| (current[i], std::cmp::Reverse(i))).expect("a light");
        current[best] -= total;
        out.push(best as u32);
    }
    out
}

/// Refuses maps that do not fit: `layers[i]` layers of `bytes_per_layer`
/// for light i, against `limit_bytes` (whose limit `limit_is` says: "the
/// device's memory", "what this process may use") and `max_layers` (the
/// device's array layers); the sentence names how many of the lights fit at
/// these sizes.
pub fn check_maps(
    what: &str,
    layers: &[u32],
    bytes_per_layer: u64,
    (limit_bytes, limit_is): (u64, &str),
    max_layers: u32,
) -> std::result::Result<(), String> {
    let total_layers: u64 = layers.iter().map(|&l| l as u64).sum();
    let total = total_layers * bytes_per_layer;
    if total <= limit_bytes && total_layers <= max_layers as u64 {
        return Ok(());
    }
    let (mut fit, mut used_layers) = (0usize, 0u64);
    for &l in layers {
        if (used_layers + l as u64) * bytes_per_layer > limit_bytes || used_layers + l as u64 > max_layers as u64 {
            break;
        }
        used_layers += l as u64;
        fit += 1;
    }
    if layers.len() == 1 {
        return Err(format!(
            "the light's {what} need {total_layers} layer{} of {} ({} in all), beyond {limit_is} ({}) or the device's \
             {max_layers} layers: give smaller maps",
            if total_layers == 1 { "" } else { "s" },
            crate::memory::size(bytes_per_layer),
            crate::memory::size(total),
            crate::memory::size(limit_bytes),
        ));
    }
    Err(format!(
        "the {} lights' {what} need {total_layers} layers of {} ({} in all), beyond {limit_is} ({}) or the device's \
         {max_layers} layers: \
         {fit} of these lights {} at these sizes (fewer lights, or smaller maps)",
        layers.len(),
        crate::memory::size(bytes_per_layer),
        crate::memory::size(total),
        crate::memory::size(limit_bytes),
        if fit == 1 { "fits" } else { "fit" },
    ))
}

/// How a frame's lights share its VPLs.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    pub mode: LightBudget,
    /// Per light, its RSM's reflected flux (W, RGB) and the importance SII
    /// samples by (Σ of each texel's largest channel, W); zero where no
    /// RSM was rendered.
    pub flux: Vec<[f64; 3]>,
    pub importance: Vec<f64>,
    /// Per light, its VPLs or gather samples of the N.
    pub counts: Vec<u32>,
}

impl Budget {
    /// Shares `n` by `mode` among lights whose RSMs hold `flux` and `importance`.
    pub fn new(mode: LightBudget, flux: Vec<[f64; 3]>, importance: Vec<f64>, n: u32) -> Result<Budget> {
        let weights: Vec<f64> = match mode {
            LightBudget::Flux => importance.clone(),
            LightBudget::Equal => importance.iter().map(|&i| if i > 0.0 { 1.0 } else { 0.0 }).collect(),
        };
        let counts = allot(&weights, n).map_err(|e| Error::arg("--vpls", e))?;
        Ok(Budget { mode, flux, importance, counts })
    }

    /// Each light's share of the reflected flux (by `importance`).
    pub fn flux_shares(&self) -> Vec<f64> {
        let total: f64 = self.importance.iter().sum();
        self.importance.iter().map(|&i| if total > 0.0 { i / total } else { 0.0 }).collect()
    }

    /// SII's importance multiplier per light: 1 where the union's warping
    /// gives light i its n_i VPLs in expectation (the flux budget, every
    /// light's share at least one VPL), else n_i / (N · share_i), normalised
    /// so that the scaled flux sums to the true one (the hierarchy's root
    /// stays the RSM's total flux).
    pub fn importance_scales(&self) -> Vec<f32> {
        let n: u32 = self.counts.iter().sum();
        let shares = self.flux_shares();
        let union_holds = self.mode == LightBudget::Flux && shares.iter().all(|&s| s == 0.0 || s * n as f64 >= 1.0);
        if union_holds || self.counts.len() == 1 {
            return vec![1.0; self.counts.len()];
        }
        let raw: Vec<f64> =
            shares.iter().zip(&self.counts).map(|(&s, &c)| if s > 0.0 { c as f64 / (n as f64 * s) } else { 1.0 }).collect();
        let scaled: f64 = raw.iter().zip(&shares).map(|(r, s)| r * s).sum();
        raw.iter().map(|r| (r / scaled.max(1e-300)) as f32).collect()
    }

    /// The gather's weight multiplier N / n_i per light (1 for a light with none).
    pub fn gather_scales(&self) -> Vec<f32> {
        let n: u32 = self.counts.iter().sum();
        self.counts.iter().map(|&c| if c > 0 { (n as f64 / c as f64) as f32 } else { 1.0 }).collect()
    }
}

/// The lights as the frame's buffers hold them, and the flux unit.
pub struct FrameLights {
    pub lights: Vec<GpuLight>,
    pub layers: Vec<GpuLightLayer>,
    /// Φ_unit (W): the largest light's max(colour) × texel measure.
    pub flux_unit: f32,
}

impl FrameLights {
    /// `lights` fitted to `bounds` for maps of `s.light_map_size()`.
    pub fn new(lights: &[Light], bounds: &Aabb, s: &Settings) -> FrameLights {
        let (map_w, map_h) = s.light_map_size();
        let frusta: Vec<_> = lights.iter().map(|l| view::light_frustum(l, bounds, map_w, map_h)).collect();
        let strength = |l: &Light| match *l {
            Light::Directional { irradiance, .. } => irradiance.max_element(),
            Light::Spot { intensity, .. } | Light::Point { intensity, .. } | Light::Patch { intensity, .. } => {
                intensity.max_element()
            }
        };
        let units: Vec<f32> = lights.iter().zip(&frusta).map(|(l, f)| strength(l) * f.texel_measure).collect();
        let flux_unit = units.iter().copied().fold(0.0f32, f32::max);
        // The ground truth chooses among the punctual lights only: it
        // samples emissive surfaces themselves, never their patches.
        let powers: Vec<f64> =
            lights.iter().map(|l| if matches!(l, Light::Patch { .. }) { 0.0 } else { power(l, bounds) }).collect();
        let total_power: f64 = powers.iter().sum();
        let mut cdf = 0.0f64;
        let last_chosen = powers.iter().rposition(|&p| p > 0.0).unwrap_or(0);
        let mut out = Vec::with_capacity(lights.len());
        let mut layers = Vec::new();
        for (i, (light, f)) in lights.iter().zip(&frusta).enumerate() {
            // Position, type, direction, cos(outer cone), colour, cos(inner cone).
            let (position, kind, direction, cos_outer, color, cos_inner) = match *light {
                Light::Directional { direction, irradiance } => (Vec3::ZERO, LIGHT_DIRECTIONAL, direction, -1.0, irradiance, 1.0),
                Light::Spot { position, direction, intensity, inner_cone, outer_cone } => {
                    (position, LIGHT_SPOT, direction.normalize(), outer_cone.cos(), intensity, inner_cone.min(outer_cone).cos())
                }
                Light::Point { position, intensity } => (position, LIGHT_POINT, Vec3::NEG_Y, -1.0, intensity, 1.0),
                // cos_outer says the sides: 0 one (cosθ > 0), -1 both (|cosθ|).
                Light::Patch { position, normal, intensity, two_sided } => {
                    (position, LIGHT_PATCH, normal.normalize(), if two_sided { -1.0 } else { 0.0 }, intensity, 1.0)
                }
            };
            let count = f.view_proj.len() as u32;
            let first_layer = layers.len() as u32;
            for (vp, axis) in f.view_proj.iter().zip(&f.axes) {
                // A single map's axis is the direction the shaders read.
                let axis = if count == 1 { direction } else { *axis };
                layers.push(GpuLightLayer { view_proj: vp.to_cols_array_2d(), axis: axis.to_array(), light: i as u32 });
            }
            // Exactly 1 for a frame of one light (or its strongest): its bits as before.
            let flux_scale = if units[i] == flux_unit { 1.0 } else { (units[i] as f64 / flux_unit as f64) as f32 };
            // None chosen where no punctual light emits (the trace then skips
            // its light-side strategy).
            let probability = if total_power > 0.0 { powers[i] / total_power } else { 0.0 };
            cdf += probability;
            let sun = match *light {
                Light::Directional { direction, .. } => sun_rectangle(direction, bounds),
                _ => [[0.0; 4]; 3],
            };
            out.push(GpuLight {
                position: position.to_array(),
                kind,
                direction: direction.to_array(),
                cos_outer,
                color: color.to_array(),
                cos_inner,
                first_layer,
                layers: count,
                texel_size: f.texel_size,
                texel_measure: f.texel_measure,
                flux_scale,
                importance_scale: 1.0,
                gather_scale: 1.0,
                select_probability: probability as f32,
                // 1 from the last light that may be chosen on: rounding
                // never chooses one of probability 0 after it.
                select_cdf: if i >= last_chosen { 1.0 } else { cdf as f32 },
                gather_radius: s.gather_radius(count),
                _pad: [0; 2],
                sun_origin: sun[0],
                sun_edge_u: sun[1],
                sun_edge_v: sun[2],
            });
        }
        FrameLights { lights: out, layers, flux_unit }
    }

    /// Sets each light's shares of the VPLs from `budget`.
    pub fn apply(&mut self, budget: &Budget) {
        for ((l, i), g) in self.lights.iter_mut().zip(budget.importance_scales()).zip(budget.gather_scales()) {
            l.importance_scale = i;
            l.gather_scale = g;
        }
    }

    /// The suns' rectangles around `bounds` (the ground truth's traced scene).
    pub fn fit_suns(&mut self, bounds: &Aabb) {
        for l in self.lights.iter_mut().filter(|l| l.kind == LIGHT_DIRECTIONAL) {
            let [o, u, v] = sun_rectangle(Vec3::from(l.direction), bounds);
            (l.sun_origin, l.sun_edge_u, l.sun_edge_v) = (o, u, v);
        }
    }

    /// Layers of every light together.
    pub fn layer_count(&self) -> u32 {
        self.layers.len() as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allotting_follows_the_weights_and_gives_every_lit_light_one() {
        assert_eq!(allot(&[20.0, 5.0, 1.0], 1024).unwrap(), vec![788, 197, 39]);
        assert_eq!(allot(&[20.0, 5.0, 1.0], 1024).unwrap().iter().sum::<u32>(), 1024);
        // A light of 1e-6 the others' still gets one, from the largest.
        assert_eq!(allot(&[1.0, 1e-6, 0.0], 16).unwrap(), vec![15, 1, 0]);
        assert_eq!(allot(&[0.0, 0.0], 8).unwrap(), vec![8, 0]);
        assert_eq!(allot(&[1.0], 7).unwrap(), vec![7]);
        assert!(allot(&[1.0, 1.0, 1.0], 2).is_err());
        // Every sign of rounding: the counts always sum to n.
        for n in 3..200 {
            let c = allot(&[0.37, 2.1, 0.005], n).unwrap();
            assert_eq!(c.iter().sum::<u32>(), n);
            assert!(c.iter().all(|&x| x >= 1), "{n}: {c:?}");
        }
    }

    #[test]
    fn dealt_runs_hold_every_light_in_proportion() {
        let counts = [788u32, 197, 39];
        let labels = deal(&counts);
        assert_eq!(labels.len(), 1024);
        for (i, &c) in counts.iter().enumerate() {
            assert_eq!(labels.iter().filter(|&&l| l == i as u32).count(), c as usize);
        }
        // Every run of 64 consecutive slots (a sub-buffer of 8x8 at 1024,
        // contiguous) holds each light's share to within one.
        for start in 0..=1024 - 64 {
            for (i, &c) in counts.iter().enumerate() {
                let got = labels[start..start + 64].iter().filter(|&&l| l == i as u32).count() as f64;
                let want = c as f64 * 64.0 / 1024.0;
                assert!((got - want).abs() <= 1.5, "run at {start}, light {i}: {got} vs {want}");
            }
        }
        assert_eq!(deal(&[3]), vec![0, 0, 0]);
    }

    #[test]
    fn scales_keep_the_single_light_exact_and_the_flux_total() {
        let b = Budget::new(LightBudget::Flux, vec![[0.0; 3]; 3], vec![20.0, 5.0, 1.0], 1024).unwrap();
        assert_eq!(b.importance_scales(), vec![1.0; 3]);
        let g = b.gather_scales();
        assert!((g[0] - 1024.0 / 788.0).abs() < 1e-6 && (g[2] - 1024.0 / 39.0).abs() < 1e-5, "{g:?}");
        let e = Budget::new(LightBudget::Equal, vec![[0.0; 3]; 3], vec![20.0, 5.0, 1.0], 1024).unwrap();
        assert_eq!(e.counts, vec![342, 341, 341]);
        let s = e.importance_scales();
        let shares = e.flux_shares();
        // The scaled flux sums to the true one, and each light's scaled
        // share is its share of the VPLs.
        let total: f64 = s.iter().zip(&shares).map(|(a, b)| *a as f64 * b).sum();
        assert!((total - 1.0).abs() < 1e-6, "{total}");
        for i in 0..3 {
            let got = s[i] as f64 * shares[i];
            assert!((got - e.counts[i] as f64 / 1024.0).abs() < 1e-6, "{i}: {got}");
        }
        // One light's scales are exactly 1: its frame has the bits of a
        // frame before lights were shared.
        let one = Budget::new(LightBudget::Flux, vec![[0.3, 0.2, 0.1]], vec![0.3], 64).unwrap();
        assert_eq!((one.counts.clone(), one.gather_scales(), one.importance_scales()), (vec![64], vec![1.0], vec![1.0]));
    }

    #[test]
    fn maps_that_do_not_fit_name_how_many_lights_do() {
        assert!(check_maps("RSM", &[1, 6, 1], 10, (80, "memory"), 2048).is_ok());
        let e = check_maps("RSM", &[1, 6, 1, 6], 10, (80, "memory"), 2048).unwrap_err();
        assert!(e.contains("the 4 lights' RSM need 14 layers") && e.contains("3 of these lights fit"), "{e}");
        let e = check_maps("shadow maps", &[6, 6, 6], 1, (1 << 40, "memory"), 12).unwrap_err();
        assert!(e.contains("2 of these lights fit"), "{e}");
        let e = check_maps("RSM", &[6, 6], 10, (80, "what this process may use"), 2048).unwrap_err();
        assert!(e.contains("beyond what this process may use") && e.contains("1 of these lights fits"), "{e}");
    }

    #[test]
    fn powers_are_the_emitted_flux() {
        let bounds = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        let point = Light::Point { position: Vec3::splat(0.5), intensity: Vec3::ONE };
        assert!((power(&point, &bounds) - 4.0 * std::f64::consts::PI).abs() < 1e-9);
        // A hard-edged spot of half-angle 60°: I · 2π (1 − cos 60°) = π, to the falloff's 0.001 ramp.
        let spot = Light::Spot {
            position: Vec3::splat(0.5),
            direction: Vec3::NEG_Y,
            intensity: Vec3::ONE,
            inner_cone: 60f32.to_radians(),
            outer_cone: 60f32.to_radians(),
        };
        assert!((power(&spot, &bounds) - std::f64::consts::PI).abs() < 0.01, "{}", power(&spot, &bounds));
        // A sun straight down onto the unit box: E × (1 + 2%)², its rectangle with the margins.
        let sun = Light::Directional { direction: Vec3::NEG_Y, irradiance: Vec3::splat(2.0) };
        let margin = 0.01 * 3f64.sqrt();
        assert!((power(&sun, &bounds) - 2.0 * (1.0 + 2.0 * margin).powi(2)).abs() < 1e-4, "{}", power(&sun, &bounds));
    }
}
