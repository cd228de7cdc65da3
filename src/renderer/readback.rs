//! Images back to the host: the outputs `render` writes, and for tests and
//! tools the RSM, SII's VPLs and the interleaving stages' images.
use super::indirect::{Estimator, Indirect};
use super::Renderer;
use crate::formats::texel_bytes;
use crate::memory;
use crate::passes::vpl_select;
use crate::vk::{one_shot, Access, Buffer, Gpu, Image};
use crate::Result;
use ash::vk as avk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Everything `render` writes, read back from the GPU; RGB, row 0 at the top.
pub struct Outputs {
    pub width: u32,
    pub height: u32,
    pub final_rgb8: Vec<u8>,
    pub direct: Vec<f32>,
    pub indirect: Vec<f32>,
    pub position: Vec<f32>,
    pub normal: Vec<f32>,
    pub albedo: Vec<f32>,
    /// The ground truth's standard error of `indirect` per pixel and channel.
    pub indirect_stderr: Option<Vec<f32>>,
}

impl Outputs {
    /// The float buffers by output name, for writing and checking.
    pub fn float_buffers(&self) -> Vec<(&'static str, &[f32])> {
        let mut out: Vec<(&'static str, &[f32])> = vec![
            ("direct", &self.direct),
            ("indirect", &self.indirect),
            ("position", &self.position),
            ("normal", &self.normal),
            ("albedo", &self.albedo),
        ];
        if let Some(e) = &self.indirect_stderr {
            out.push(("indirect_stderr", e));
        }
        out
    }
}

/// SII's VPLs read back: per VPL its RSM texel and weight.
pub struct VplReadback {
    /// (s, t, layer) of each VPL's texel, decoded from the positions texture.
    pub texels: Vec<[u32; 3]>,
    pub weights: Vec<f32>,
    /// S: Σ over the RSM of each texel's largest flux channel, in W.
    pub total_flux: f64,
    /// τ: the irradiance below which a bounded splat cuts its VPL off (W/m²;
    /// 0 for unbounded splats).
    pub cut_irradiance: f64,
}

/// The interleaving stages' images read back (RGBA; edges one byte per
/// pixel), all at indirect resolution, row 0 first.
pub struct InterleaveReadback {
    pub width: u32,
    pub height: u32,
    /// The split G-buffer (None without a split pass).
    pub split_position: Option<Vec<f32>>,
    pub split_normal: Option<Vec<f32>>,
    pub lit: Vec<f32>,
    /// The lit buffer in pixel order: the merge's output, or (the box,
    /// which reads `lit` in place) `lit` rearranged here by the layout.
    pub merged: Vec<f32>,
    /// The discontinuity pass's edges.
    pub edges: Vec<u8>,
    /// After the blur.
    pub blurred: Vec<f32>,
}

/// The RSM read back: per texel of every layer (layer-major, row 0 first).
pub struct RsmReadback {
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    /// xyz: world position; w: patch area (m²).
    pub position: Vec<[f32; 4]>,
    pub normal: Vec<[f32; 3]>,
    /// Flux Φ in W (the stored value times the flux unit).
    pub flux: Vec<[f32; 3]>,
}

/// The first `channels` channels of tightly packed RGBA texels of
/// `format`, as f32, in memory that is allocated fallibly.
fn decode(format: avk::Format, bytes: &[u8], channels: usize) -> Result<Vec<f32>> {
    let texels = bytes.chunks_exact(texel_bytes(format) as usize);
    let mut out = memory::try_vec(texels.len() * channels, "a read-back image")?;
    match format {
        avk::Format::R32G32B32A32_SFLOAT => {
            out.extend(texels.flat_map(|p| {
                (0..channels).map(move |c| f32::from_le_bytes([p[4 * c], p[4 * c + 1], p[4 * c + 2], p[4 * c + 3]]))
            }))
        }
        avk::Format::R16G16B16A16_SFLOAT => out
            .extend(texels.flat_map(|p| (0..channels).map(move |c| half::f16::from_le_bytes([p[2 * c], p[2 * c + 1]]).to_f32()))),
        avk::Format::R8G8B8A8_UNORM => out.extend(texels.flat_map(|p| (0..channels).map(move |c| p[c] as f32 / 255.0))),
        f => unreachable!("no float decoding for {f:?}"),
    }
    Ok(out)
}

/// The RGBA channels of tightly packed texels of `format`, as f32.
pub(super) fn decode_rgba(format: avk::Format, bytes: &[u8]) -> Result<Vec<f32>> {
    decode(format, bytes, 4)
}

/// The RGB channels of tightly packed RGBA texels of `format`, as f32.
pub(super) fn decode_rgb(format: avk::Format, bytes: &[u8]) -> Result<Vec<f32>> {
    decode(format, bytes, 3)
}

impl Renderer {
    /// Copies every layer of `images` to the host: tightly packed texels,
    /// layer after layer, row 0 first.
    pub fn download(&self, images: &[&Image]) -> Result<Vec<Vec<u8>>> {
        download(&self.gpu, images)
    }
}

/// Copies every layer of `images` to the host: tightly packed texels,
/// layer after layer, row 0 first.
pub(super) fn download(gpu: &Arc<Gpu>, images: &[&Image]) -> Result<Vec<Vec<u8>>> {
    let bytes = |d: &crate::vk::ImageDesc| d.width as u64 * d.height as u64 * d.layers as u64 * texel_bytes(d.format);
    // Host memory twice: the mapped readback buffers, and the copies.
    let total: u64 = images.iter().map(|img| 2 * bytes(&img.desc)).sum();
    let names: Vec<&str> = images.iter().map(|img| img.name.as_str()).collect();
    memory::check(&format!("reading back {}", names.join(", ")), total)?;
    let buffers = images
        .iter()
        .map(|img| {
            let name = format!("readback.{}", img.name);
            Buffer::new(gpu, &name, bytes(&img.desc), avk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)
        })
        .collect::<Result<Vec<_>>>()?;
    one_shot(gpu, "readback", |cb| {
        crate::frame::begin_label(gpu, cb, "readback");
        for (img, buf) in images.iter().zip(&buffers) {
            img.transition(cb, Access::TransferSrc);
            let copy = avk::BufferImageCopy::default()
                .image_subresource(avk::ImageSubresourceLayers {
                    aspect_mask: avk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: img.desc.layers,
                })
                .image_extent(avk::Extent3D { width: img.desc.width, height: img.desc.height, depth: 1 });
            unsafe {
                gpu.device.cmd_copy_image_to_buffer(cb, img.handle, avk::ImageLayout::TRANSFER_SRC_OPTIMAL, buf.handle, &[copy])
            };
        }
        // Make the copies visible to the host (a fence alone does not).
        let to_host = avk::MemoryBarrier::default()
            .src_access_mask(avk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(avk::AccessFlags::HOST_READ);
        unsafe {
            gpu.device.cmd_pipeline_barrier(
                cb,
                avk::PipelineStageFlags::TRANSFER,
                avk::PipelineStageFlags::HOST,
                avk::DependencyFlags::empty(),
                &[to_host],
                &[],
                &[],
            )
        };
        crate::frame::end_label(gpu, cb);
    })?;
    let mut copies = Vec::with_capacity(buffers.len());
    for (b, img) in buffers.into_iter().zip(images) {
        let mut copy = memory::try_vec(b.size as usize, &format!("the read-back {}", img.name))?;
        copy.extend_from_slice(b.read_bytes());
        copies.push(copy);
        b.free_now();
    }
    Ok(copies)
}

impl Renderer {
    /// The images `read_back` copies: the final image, then the float
    /// outputs in Outputs' order (the ground truth's standard error last).
    fn output_images(&self) -> Vec<&Image> {
        let mut images = vec![
            &self.composite.final_color,
            &self.direct.irradiance,
            &self.indirect,
            &self.gbuffer.position,
            &self.gbuffer.normal,
            &self.gbuffer.albedo,
        ];
        images.extend(self.groundtruth.as_ref().map(|gt| &gt.stderr));
        images
    }

    /// Host memory `read_back` needs at its peak: the RGB outputs decoded
    /// so far and the largest download (held twice, mapped and copied).
    /// `render` checks it before the first frame, so that a size too large
    /// to read back is refused before the rendering, not after it.
    pub fn output_bytes(&self) -> u64 {
        let images = self.output_images();
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let download = |i: &&Image| 2 * i.desc.width as u64 * i.desc.height as u64 * texel_bytes(i.desc.format);
        images.iter().map(download).max().unwrap_or(0) + pixels * (3 + 12 * (images.len() as u64 - 1))
    }

    /// Copies the output images to the host and converts them to RGB.
    pub fn read_back(&self) -> Result<Outputs> {
        let (w, h) = (self.settings.width, self.settings.height);
        let images = self.output_images();
        // One image at a time, each decoded and its bytes freed before the
        // next is copied: the peak holds one download, not all of them.
        let rgb = |i: usize| -> Result<Vec<f32>> { decode_rgb(images[i].desc.format, &self.download(&[images[i]])?[0]) };
        let final_bytes = self.download(&[images[0]])?.remove(0);
        let final_rgb8 =
            memory::try_collect(3 * (w * h) as usize, final_bytes.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]), "final.png")?;
        drop(final_bytes);
        let (direct, indirect, position, normal, albedo) = (rgb(1)?, rgb(2)?, rgb(3)?, rgb(4)?, rgb(5)?);
        let mut indirect_stderr = if images.len() > 6 { Some(rgb(6)?) } else { None };
        // The ground truth's pixels with geometry whose samples were all
        // zero: their stated bound, not the 0 their samples give.
        if let (Some(se), Some(bound)) = (&mut indirect_stderr, self.groundtruth.as_ref().and_then(|gt| gt.zero_pixel_stderr)) {
            for ((e, m), n) in se.chunks_exact_mut(3).zip(indirect.chunks_exact(3)).zip(normal.chunks_exact(3)) {
                if n != [0.0; 3] && m == [0.0; 3] {
                    e.fill(bound);
                }
            }
        }
        Ok(Outputs { width: w, height: h, final_rgb8, direct, indirect, position, normal, albedo, indirect_stderr })
    }

    /// Copies the RSM to the host (None for the direct technique), flux in W.
    pub fn read_rsm(&self) -> Result<Option<RsmReadback>> {
        let Some(ind) = &self.indirect_passes else { return Ok(None) };
        let r = &ind.rsm;
        let bytes = self.download(&[&r.position, &r.normal, &r.flux])?;
        let rgba = |format: avk::Format, b: &[u8]| -> Result<Vec<[f32; 4]>> {
            let flat = decode_rgba(format, b)?;
            Ok(memory::try_collect(flat.len() / 4, flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]), "the read-back RSM")?)
        };
        let rgb = |format: avk::Format, b: &[u8], scale: f32| -> Result<Vec<[f32; 3]>> {
            let flat = decode_rgb(format, b)?;
            let texels = flat.chunks_exact(3).map(|c| [c[0] * scale, c[1] * scale, c[2] * scale]);
            Ok(memory::try_collect(flat.len() / 3, texels, "the read-back RSM")?)
        };
        let unit = self.uniforms.rsm_flux_unit;
        let d = &r.position.desc;
        Ok(Some(RsmReadback {
            width: d.width,
            height: d.height,
            layers: d.layers,
            position: rgba(r.position.desc.format, &bytes[0])?,
            normal: rgb(r.normal.desc.format, &bytes[1], 1.0)?,
            flux: rgb(r.flux.desc.format, &bytes[2], unit)?,
        }))
    }

    /// The interleaving stages' images as the last frame left them (None
    /// when they do not run).
    pub fn read_interleave(&self) -> Result<Option<InterleaveReadback>> {
        let (Some(il), Some(ind)) = (self.interleave(), &self.indirect_passes) else { return Ok(None) };
        let mut images = vec![&il.lit, &ind.lowres];
        images.extend(il.split.iter().flat_map(|s| &s.receivers));
        images.push(&il.edges);
        images.extend(il.merge.iter().map(|m| &m.merged));
        let mut bytes = self.download(&images)?;
        let rgba = |i: usize| decode_rgba(images[i].desc.format, &bytes[i]);
        let (lit, blurred) = (rgba(0)?, rgba(1)?);
        let split = if il.split.is_some() { Some((rgba(2)?, rgba(3)?)) } else { None };
        let next = if split.is_some() { 4 } else { 2 };
        let merged = match &il.merge {
            Some(_) => rgba(next + 1)?,
            None => unsplit(&il.layout, &lit)?,
        };
        let edges = std::mem::take(&mut bytes[next]);
        let (split_position, split_normal) = split.unzip();
        Ok(Some(InterleaveReadback {
            width: il.lit.desc.width,
            height: il.lit.desc.height,
            split_position,
            split_normal,
            lit,
            merged,
            edges,
            blurred,
        }))
    }

    /// SII's VPLs as the last frame chose them (None for other techniques).
    pub fn read_vpls(&self) -> Result<Option<VplReadback>> {
        let Some(Indirect { estimator: Estimator::Splat(sii), .. }) = &self.indirect_passes else { return Ok(None) };
        let select = &sii.select;
        let gpu = &self.gpu;
        let positions = &self.download(&[&select.positions])?[0];
        let weights = &select.weights;
        let readback = Buffer::new(
            gpu,
            "readback.vpl.weights",
            weights.size,
            avk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        one_shot(gpu, "readback.vpl", |cb| {
            use avk::{AccessFlags as A, PipelineStageFlags as S};
            crate::vk::memory_barrier(&gpu.device, cb, (S::ALL_COMMANDS, A::SHADER_WRITE), (S::TRANSFER, A::TRANSFER_READ));
            let region = avk::BufferCopy { src_offset: 0, dst_offset: 0, size: weights.size };
            // SAFETY: `cb` is recording outside a render pass; both buffers hold `weights.size` bytes.
            unsafe { gpu.device.cmd_copy_buffer(cb, weights.handle, readback.handle, &[region]) };
            crate::vk::memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
        })?;
        let words: Vec<f32> =
            readback.read_bytes().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        let (w, h, layers) = (self.settings.rsm_width, self.settings.rsm_height, self.uniforms.light_layers);
        let texels = vpl_select::decode_positions(positions, select.positions.desc.format, (w, h, layers));
        let unit = self.uniforms.rsm_flux_unit as f64;
        let total_flux = words[0] as f64 * unit;
        let (t, area, n) = (self.uniforms.splat_threshold as f64, self.uniforms.scene_area as f64, self.settings.vpls as f64);
        Ok(Some(VplReadback {
            texels,
            weights: words[1..].to_vec(),
            total_flux,
            cut_irradiance: if area > 0.0 { t * total_flux / (n * area) } else { 0.0 },
        }))
    }
}

/// `split` (RGBA, in sub-buffers) back in pixel order: pixel (x, y) is
/// split pixel (layout.x.split(x), layout.y.split(y)).
fn unsplit(layout: &crate::interleave::Layout, split: &[f32]) -> Result<Vec<f32>> {
    let (w, h) = (layout.x.size as usize, layout.y.size as usize);
    let mut out = memory::try_filled(w * h * 4, 0.0, "the unsplit lit buffer")?;
    for y in 0..h {
        let sy = layout.y.split(y as u32) as usize;
        for x in 0..w {
            let s = (sy * w + layout.x.split(x as u32) as usize) * 4;
            out[(y * w + x) * 4..][..4].copy_from_slice(&split[s..s + 4]);
        }
    }
    Ok(out)
}
