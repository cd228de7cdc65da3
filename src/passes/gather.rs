//! `gather`: the RSM gather (shaders/gather.frag) into the indirect buffer,
//! with its disc offsets precomputed once and stored in a 1D texture
//! (R16G16_SFLOAT as the thesis does, or R32G32_SFLOAT).
use super::fullscreen::FullscreenPass;
use super::rsm::RsmImages;
use super::visibility::Visibility;
use super::Samplers;
use crate::domain::Precision;
use crate::sampling::SplitMix64;
use crate::vk::{Gpu, Image, ImageDesc, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// Half the spacing of half floats in [0.5, 1): the most rounding an
/// offset component to f16 moves it.
pub const HALF_OFFSET_ROUNDING: f32 = 1.0 / 4096.0;

/// Most RSM texels per radian of a cube face (shaders/common/vpl.glsl's
/// cap), per texel of the face's shorter side: the face's 90° spans about
/// that many texels of tangent 2, and the tangent grows at most 2.12 times
/// as fast as the angle (at the face's corners).
const CUBE_TEXELS_PER_RADIAN: f32 = 1.06;

/// How far, in texels along either axis, rounding the offsets to f16 moves
/// a sample at most: `radius` is the gather's (texels for one layer,
/// radians of the cap for a cube RSM of `layers` faces, see
/// Settings::gather_radius), `map` the RSM's size.
pub fn half_offset_error_texels(radius: f32, layers: u32, map: (u32, u32)) -> f32 {
    let texels_per_unit_offset = if layers > 1 { radius * CUBE_TEXELS_PER_RADIAN * map.0.min(map.1) as f32 } else { radius };
    HALF_OFFSET_ROUNDING * texels_per_unit_offset
}

/// `count` offsets (ξ1 sin 2πξ2, ξ1 cos 2πξ2) in the unit disc (SPEC §4).
pub fn disc_offsets(count: u32, seed: u64) -> Vec<[f32; 2]> {
    let mut rng = SplitMix64(seed);
    (0..count)
        .map(|_| {
            let (xi1, xi2) = (rng.next_f64(), rng.next_f64());
            let a = std::f64::consts::TAU * xi2;
            [(xi1 * a.sin()) as f32, (xi1 * a.cos()) as f32]
        })
        .collect()
}

/// The offsets as the texture stores them (bytes of `precision.rg()` texels).
pub fn offset_texels(offsets: &[[f32; 2]], precision: Precision) -> Vec<u8> {
    match precision {
        Precision::F32 => bytemuck::cast_slice(offsets).to_vec(),
        Precision::F16 => offsets.iter().flatten().flat_map(|&v| half::f16::from_f32(v).to_le_bytes()).collect(),
    }
}

/// Uploads the offsets into a 1D texture named `rsm.offsets`.
pub fn upload_offsets(gpu: &Arc<Gpu>, offsets: &[[f32; 2]], precision: Precision) -> Result<Image> {
    let width = offsets.len().max(1) as u32;
    let mut bytes = offset_texels(offsets, precision);
    bytes.resize(width as usize * if precision == Precision::F16 { 4 } else { 8 }, 0);
    let desc = ImageDesc::new_1d(precision.rg(), width, vk::ImageUsageFlags::empty());
    Image::sampled_from(gpu, "rsm.offsets", desc, &bytes)
}

/// The format of `rsm.sample_lights`: each gather sample's light and the
/// end of the run of that light's samples it lies in.
pub const SAMPLE_LIGHT_FORMAT: vk::Format = vk::Format::R32G32_UINT;

/// Each slot's (light, end of its run): a run is a maximal range of
/// consecutive slots of one light inside one of `subsets`.
pub fn sample_light_runs(lights: &[u32], subsets: &[std::ops::Range<u32>]) -> Vec<[u32; 2]> {
    let mut out = vec![[0u32; 2]; lights.len()];
    for range in subsets {
        let mut end = range.end;
        for s in (range.start..range.end).rev() {
            if s + 1 < range.end && lights[s as usize] != lights[s as usize + 1] {
                end = s + 1;
            }
            out[s as usize] = [lights[s as usize], end];
        }
    }
    out
}

/// Uploads each gather sample's light and run (in the offsets' order,
/// `sample_light_runs`) into a 1D texture named `rsm.sample_lights`
/// (shaders/common/vpl.glsl's `rsm_sample_lights`).
pub fn upload_sample_lights(gpu: &Arc<Gpu>, runs: &[[u32; 2]]) -> Result<Image> {
    let width = runs.len().max(1) as u32;
    let mut words: Vec<[u32; 2]> = runs.to_vec();
    words.resize(width as usize, [0, 0]);
    let desc = ImageDesc::new_1d(SAMPLE_LIGHT_FORMAT, width, vk::ImageUsageFlags::empty());
    Image::sampled_from(gpu, "rsm.sample_lights", desc, &words)
}

/// The gather's samples: each one's disc offset and light, in slot order.
pub struct GatherSamples {
    pub offsets: Image,
    pub lights: Image,
}

impl GatherSamples {
    /// As descriptor inputs at bindings 5 and 6.
    pub fn resources(&self, samplers: &Samplers) -> [(u32, crate::vk::Resource); 2] {
        let s = samplers.nearest.raw;
        [(5, crate::vk::Resource::Sampled(self.offsets.view, s)), (6, crate::vk::Resource::Sampled(self.lights.view, s))]
    }
}

/// `output`: the indirect buffer at indirect resolution, or the split one;
/// `receivers`: the G-buffer, or the split G-buffer; `visibility`: the
/// VPLs' (none: the thesis' gather).
#[allow(clippy::too_many_arguments)]
pub fn new(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    output: &Image,
    receivers: [&Image; 2],
    rsm: &RsmImages,
    samples: &GatherSamples,
    visibility: Option<&Visibility>,
) -> Result<FullscreenPass> {
    let mut inputs = super::rsm::vpl_inputs(samplers, receivers, rsm).to_vec();
    inputs.push((samples.offsets.view, samplers.nearest.raw));
    inputs.push((samples.lights.view, samplers.nearest.raw));
    let push = std::mem::size_of::<crate::gpu_types::SubsetPush>() as u32;
    FullscreenPass::with_visibility(gpu, "gather", "gather.frag", &[output], frame_layout, &inputs, push, visibility)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::OffsetFormat;

    #[test]
    fn runs_end_where_the_light_or_the_subset_changes() {
        let runs = sample_light_runs(&[0, 0, 1, 1, 0, 2], &[0..3, 3..6]);
        assert_eq!(runs, vec![[0, 2], [0, 2], [1, 3], [1, 4], [0, 5], [2, 6]]);
    }

    #[test]
    fn half_offsets_move_samples_as_measured() {
        // The largest move of f16 offsets, measured over 65536 offsets, is
        // the stated bound (to 1%) times r_max: 0.36 texels at 1280x768's
        // diagonal, 0.70 at 2048², 1.40 at 4096² (issue 15).
        let offsets = disc_offsets(65536, 7);
        let worst = offsets.iter().flatten().map(|&v| (half::f16::from_f32(v).to_f32() - v).abs()).fold(0.0f32, f32::max);
        assert!(worst <= HALF_OFFSET_ROUNDING && worst > 0.99 * HALF_OFFSET_ROUNDING, "{worst}");
        for ((w, h), texels) in [((1280u32, 768u32), 0.364), ((2048, 2048), 0.707), ((4096, 4096), 1.414)] {
            let got = half_offset_error_texels((w as f32).hypot(h as f32), 1, (w, h));
            assert!((got - texels).abs() < 0.005, "{w}x{h}: {got}");
        }
        // Auto keeps the thesis' f16 at its size and falls back to f32 beyond half a texel.
        let at = |w: u32, h: u32, layers: u32| {
            let radius = if layers > 1 { std::f32::consts::PI } else { (w as f32).hypot(h as f32) };
            half_offset_error_texels(radius, layers, (w, h))
        };
        assert_eq!(OffsetFormat::Auto.precision_for(at(1280, 768, 1)).unwrap(), Precision::F16);
        assert_eq!(OffsetFormat::Auto.precision_for(at(2048, 2048, 1)).unwrap(), Precision::F32);
        assert_eq!(OffsetFormat::Auto.precision_for(at(512, 512, 6)).unwrap(), Precision::F16);
        assert_eq!(OffsetFormat::Auto.precision_for(at(1280, 768, 6)).unwrap(), Precision::F32);
        assert!(OffsetFormat::F16.precision_for(at(4096, 4096, 1)).is_err());
        assert_eq!(OffsetFormat::F32.precision_for(0.0).unwrap(), Precision::F32);
    }
}
