//! The passes and images of the indirect techniques, wired once per
//! renderer: the RSM, the estimator (gather, exhaustive sum or SII's VPL
//! selection and splats), interleaving's stages, and the upsample.
use super::{target, FRAMES_IN_FLIGHT};
use crate::domain::{Precision, Reconstruction, Settings, SplitMethod, Technique, VplVisibility};
use crate::formats::{IRRADIANCE_FORMAT, NORMAL_FORMAT, POSITION_FORMAT};
use crate::interleave::{self, Assignment, Layout, LightingDraw};
use crate::lights::{Budget, FrameLights};
use crate::passes::blur::{self, BlurInputs, BlurPass};
use crate::passes::exhaustive::ExhaustivePass;
use crate::passes::fullscreen::FullscreenPass;
use crate::passes::gather::{self, GatherSamples};
use crate::passes::ism::IsmPass;
use crate::passes::rsm::{RsmImages, RsmPass};
use crate::passes::splat::SplatPass;
use crate::passes::split::Rearrange;
use crate::passes::upsample::{UpsampleInputs, UpsamplePass};
use crate::passes::visibility::Visibility;
use crate::passes::vpl_select::{self, VplSelectPass};
use crate::passes::{merge, split, Samplers};
use crate::scene::Scene;
use crate::vk::{Gpu, Image, SetLayout};
use crate::{Error, Result};
use ash::vk as avk;
use std::sync::Arc;

/// The passes and images of the indirect techniques.
pub(super) struct Indirect {
    pub(super) rsm: RsmImages,
    pub(super) rsm_pass: RsmPass,
    /// The gather's disc offsets and their lights (the RSM gather and the
    /// exhaustive sum, whose upsample recomputes with the gather's code).
    pub(super) samples: Option<GatherSamples>,
    /// The indirect buffer at indirect resolution.
    pub(super) lowres: Image,
    pub(super) estimator: Estimator,
    /// The estimator's draws: one, or one per sub-buffer.
    pub(super) draws: Vec<LightingDraw>,
    pub(super) interleave: Option<Interleave>,
    pub(super) upsample: UpsamplePass,
    /// The VPLs' visibility (None: the thesis' none), which the estimator
    /// and the upsample's recomputation bind at set 2.
    pub(super) visibility: Option<Visibility>,
}

/// The interleaving stages and the images between them, all at indirect
/// resolution: [split →] (lighting into `lit`) → discontinuity → blur
/// (the box, reading `lit` in place, into `indirect.lowres`), or the
/// thesis' [split →] lighting → merge → discontinuity → Gaussian blur.
pub struct Interleave {
    pub layout: Layout,
    /// The split G-buffer (position, normal) the lighting reads, and the
    /// split; None where the lighting reads the G-buffer in place.
    pub split: Option<Split>,
    /// The lighting's output, in sub-buffers.
    pub lit: Image,
    /// The Gaussian reconstruction's merge (the box reads `lit` in place).
    pub merge: Option<Merge>,
    /// Per pixel, an edge to the right (bit 0) and below (bit 1).
    pub edges: Image,
    pub(super) discontinuity: FullscreenPass,
    pub blur: BlurPass,
}

/// The split pass and the split G-buffer it writes.
pub struct Split {
    pub receivers: [Image; 2],
    pub(super) pass: Rearrange,
}

/// The merge and the lit buffer in pixel order it writes.
pub struct Merge {
    pub(super) pass: Rearrange,
    pub merged: Image,
}

impl Interleave {
    /// Bytes of the split's and merge's lookup tables, and of their intermediate images.
    pub fn remap_memory(&self) -> (u64, u64) {
        let passes = self.split.iter().map(|s| &s.pass).chain(self.merge.iter().map(|m| &m.pass));
        passes.map(|p| p.memory()).fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    }

    /// What the lighting reads its receivers from: the split G-buffer, or the G-buffer itself.
    pub(super) fn receivers<'a>(&'a self, gbuffer: [&'a Image; 2]) -> [&'a Image; 2] {
        match &self.split {
            Some(s) => [&s.receivers[0], &s.receivers[1]],
            None => gbuffer,
        }
    }

    /// What the blur reads.
    pub(super) fn blur_inputs(&self) -> BlurInputs<'_> {
        blur_inputs(&self.merge, &self.lit, &self.edges)
    }
}

/// What the blur reads: the merged lit buffer (the Gaussian), or the lit
/// sub-buffers in place (the box, without a merge); and the edges.
fn blur_inputs<'a>(merge: &'a Option<Merge>, lit: &'a Image, edges: &'a Image) -> BlurInputs<'a> {
    match merge {
        Some(m) => BlurInputs::Gaussian { merged: &m.merged, edges },
        None => BlurInputs::Box { lit, edges },
    }
}

pub(super) enum Estimator {
    Gather(FullscreenPass),
    Exhaustive(ExhaustivePass),
    Splat(Box<Sii>),
}

/// SII's passes: the VPL selection, their imperfect shadow maps (with
/// `--vpl-visibility ism`) and the splats.
pub(super) struct Sii {
    pub(super) select: VplSelectPass,
    pub(super) ism: Option<IsmPass>,
    pub(super) splat: SplatPass,
}

impl Indirect {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        (rsm, rsm_pass): (RsmImages, RsmPass),
        budget: &Budget,
        lights: &FrameLights,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        scene: &Scene,
        gbuffer: [&Image; 2],
        indirect: &Image,
    ) -> Result<Indirect> {
        let (w, h) = (s.indirect_width, s.indirect_height);
        let layout = Layout::new(s.pattern, w, h);
        // Each VPL's or sample's light, dealt so that every run of them
        // holds every light's share (the interleaving's subsets take runs
        // or strides of them).
        let labels = crate::lights::deal(&budget.counts);
        // SII's grid cells: one grid over every layer (importance: the
        // warping shares them by flux), or a grid over each light's layers.
        let light_layers: Vec<(u32, u32)> = lights.lights.iter().map(|l| (l.first_layer, l.layers)).collect();
        let rsm_size = (s.rsm_width, s.rsm_height, lights.layer_count());
        let cells = |jitter| vpl_select::grid_cells(s.vpl_sampling, &budget.counts, &labels, &light_layers, rsm_size, jitter);
        // The points the VPLs stand at, in [0,1]² (for the coherent
        // assignment), and their measures (for the subsets' scales): the
        // gather's disc offsets, equally weighted, or SII's grid cells.
        let disc = matches!(s.technique, Technique::Rsm | Technique::Exhaustive).then(|| gather::disc_offsets(s.vpls, s.seed));
        let (points, measures): (Vec<[f32; 2]>, Vec<f32>) = match &disc {
            Some(d) => d.iter().map(|o| ([0.5 * (o[0] + 1.0), 0.5 * (o[1] + 1.0)], 1.0)).unzip(),
            None => cells(None).iter().map(|p| ([p[0], p[1]], p[2])).unzip(),
        };
        let mut assignment = if s.interleaved() {
            interleave::assign(s.pattern, s.vpl_assign, s.seed, &points, &measures)?
        } else {
            Assignment::whole(s.vpls)
        };
        if disc.is_some() && budget.counts.len() > 1 {
            // The gather's samples of each subset by light, so that a light's
            // constants are read once per run of its samples (vpl.glsl).
            for range in &assignment.subsets {
                assignment.order[range.start as usize..range.end as usize].sort_by_key(|&v| labels[v as usize]);
            }
        }
        let samples = match &disc {
            Some(d) => {
                let ordered: Vec<[f32; 2]> = assignment.order.iter().map(|&v| d[v as usize]).collect();
                let ordered_lights: Vec<u32> = assignment.order.iter().map(|&v| labels[v as usize]).collect();
                Some(GatherSamples {
                    offsets: gather::upload_offsets(gpu, &ordered, offsets_precision(s, lights)?)?,
                    lights: gather::upload_sample_lights(gpu, &gather::sample_light_runs(&ordered_lights, &assignment.subsets))?,
                })
            }
            None => None,
        };
        let lowres = target(gpu, "indirect.lowres", IRRADIANCE_FORMAT, w, h, avk::ImageUsageFlags::STORAGE)?;
        let interleave = if s.interleaved() {
            let storage = avk::ImageUsageFlags::STORAGE;
            let split = match s.split {
                SplitMethod::InPlace => None,
                method => {
                    let receivers = [
                        target(gpu, "split.position", POSITION_FORMAT, w, h, storage)?,
                        target(gpu, "split.normal", NORMAL_FORMAT, w, h, storage)?,
                    ];
                    let pass =
                        split::split(gpu, frame_layout, samplers, method, &layout, gbuffer, [&receivers[0], &receivers[1]])?;
                    Some(Split { receivers, pass })
                }
            };
            let lit = target(gpu, "interleave.lit", IRRADIANCE_FORMAT, w, h, avk::ImageUsageFlags::empty())?;
            let merge = match s.reconstruction {
                Reconstruction::Box => None,
                Reconstruction::Gaussian => {
                    let merged = target(gpu, "interleave.merged", IRRADIANCE_FORMAT, w, h, storage)?;
                    let pass = merge::merge(gpu, frame_layout, samplers, s.split, &layout, &lit, &merged)?;
                    Some(Merge { pass, merged })
                }
            };
            let edges = target(gpu, "discontinuity.edges", blur::EDGES_FORMAT, w, h, avk::ImageUsageFlags::empty())?;
            let discontinuity = blur::discontinuity(gpu, frame_layout, samplers, gbuffer, &edges)?;
            let inputs = blur_inputs(&merge, &lit, &edges);
            let blur = BlurPass::new(gpu, frame_layout, samplers, s.pattern, s.blur_sigma, &inputs, &lowres)?;
            Some(Interleave { layout, split, lit, merge, edges, discontinuity, blur })
        } else {
            None
        };
        let draws = interleave::lighting_draws(interleave.as_ref().map(|i| &i.layout), &assignment, s.subset_weights, w, h);
        // What the lighting reads (the G-buffer, or the split one) and writes
        // (the sub-buffers when interleaving).
        let (receivers, output) = match &interleave {
            Some(i) => (i.receivers(gbuffer), &i.lit),
            None => (gbuffer, &lowres),
        };
        let mut visibility = match s.vpl_visibility {
            VplVisibility::Rays => {
                // The gather and the splats count their rays from fragment
                // shaders; exhaustive and the upsample from compute.
                let from_fragments = s.technique != Technique::Exhaustive;
                Some(Visibility::rays(gpu, scene, FRAMES_IN_FLIGHT, from_fragments)?)
            }
            // Built with SII's VPLs, below.
            VplVisibility::Ism | VplVisibility::None => None,
        };
        let estimator = match (s.technique, &samples) {
            (Technique::Rsm, Some(samples)) => Estimator::Gather(gather::new(
                gpu,
                frame_layout,
                samplers,
                output,
                receivers,
                &rsm,
                samples,
                visibility.as_ref(),
            )?),
            (Technique::Exhaustive, _) => Estimator::Exhaustive(ExhaustivePass::new(
                gpu,
                frame_layout,
                samplers,
                &lowres,
                gbuffer,
                &rsm,
                s.dispatch_evaluations,
                visibility.as_ref(),
            )?),
            (Technique::Sii, _) => {
                // Slot k holds cell order[k] (interleaving's subsets are runs of slots).
                let cells = cells(s.vpl_jitter.then_some(s.seed));
                let ordered: Vec<[f32; 4]> = assignment.order.iter().map(|&c| cells[c as usize]).collect();
                let select = VplSelectPass::new(gpu, frame_layout, samplers, &rsm, &ordered, s.vpl_sampling, s.vpl_positions)?;
                let ism = match s.vpl_visibility {
                    VplVisibility::Ism => {
                        let ism = IsmPass::new(
                            gpu,
                            frame_layout,
                            samplers,
                            scene,
                            &rsm,
                            &select.positions,
                            &select.weights,
                            s.vpls,
                            (s.ism_points, s.ism_points_per_vpl, s.ism_size, s.ism_threads_per_vpl),
                            s.seed,
                        )?;
                        visibility = Some(Visibility::ism(gpu, &ism.maps)?);
                        Some(ism)
                    }
                    _ => None,
                };
                let splat = SplatPass::new(
                    gpu,
                    frame_layout,
                    samplers,
                    output,
                    receivers,
                    &rsm,
                    &select.positions,
                    &select.weights,
                    s.splat_draws,
                    s.splat_depth_tested(),
                    visibility.as_ref(),
                )?;
                Estimator::Splat(Box::new(Sii { select, ism, splat }))
            }
            (t, _) => return Err(Error::Unsupported(format!("--technique {} is not implemented yet", t.name()))),
        };
        let inputs = match (&estimator, &samples) {
            (Estimator::Splat(sii), _) => UpsampleInputs::Sii { positions: &sii.select.positions, weights: &sii.select.weights },
            (Estimator::Exhaustive(_), Some(samples)) => {
                UpsampleInputs::Exhaustive { samples, dispatch_evaluations: s.dispatch_evaluations }
            }
            (_, Some(samples)) => UpsampleInputs::Rsm { samples },
            _ => unreachable!("the gather and the exhaustive sum have offsets"),
        };
        let upsample = UpsamplePass::new(
            gpu,
            frame_layout,
            samplers,
            &lowres,
            indirect,
            gbuffer,
            &rsm,
            inputs,
            FRAMES_IN_FLIGHT,
            visibility.as_ref(),
        )?;
        Ok(Indirect { rsm, rsm_pass, samples, lowres, estimator, draws, interleave, upsample, visibility })
    }
}

/// The precision the gather's offsets are stored in (`--rsm-offsets`), or
/// the refusal of f16 where it would move a sample off its texel. The worst
/// light's error decides: f16 offsets must hold every light's samples. Also
/// checked before any map is allocated, so the refusal does not wait for
/// (or hide behind) the maps' memory check.
pub(super) fn offsets_precision(s: &Settings, lights: &FrameLights) -> Result<Precision> {
    let half_error = lights
        .lights
        .iter()
        .map(|l| gather::half_offset_error_texels(l.gather_radius, l.layers, (s.rsm_width, s.rsm_height)))
        .fold(0.0f32, f32::max);
    s.offsets_format.precision_for(half_error)
}
