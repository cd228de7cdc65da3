//! `Settings`: everything that decides what the renderer's frame computes
//! (sizes, estimator options, interleaving), with what follows from them.
use super::options::*;

/// `--emitter-samples`' default: the lights an emitter becomes (chosen
/// from the measured convergence of docs/techniques.md's "Emitters").
pub const DEFAULT_EMITTER_SAMPLES: u32 = 8;

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Settings {
    pub technique: Technique,
    pub width: u32,
    pub height: u32,
    /// Shadow map size of the direct technique (the others shadow with the RSM's depth).
    pub shadow_size: u32,
    pub indirect_width: u32,
    pub indirect_height: u32,
    pub rsm_width: u32,
    pub rsm_height: u32,
    /// Samples per pixel of the RSM gather.
    pub vpls: u32,
    /// Gather disc radius r_max as a fraction of the RSM's diagonal (1
    /// covers the whole map from any texel).
    pub rsm_radius: f32,
    pub gather_weights: GatherWeights,
    pub offsets_format: OffsetFormat,
    pub flux_precision: Precision,
    pub seed: u64,
    /// k of the regularised VPL kernel Φ cos cos / (π d² + k·A_patch).
    pub vpl_disc_scale: f32,
    /// Smallest VPL-to-receiver distance the kernel's d² sees, as a
    /// fraction of the scene's bounding-box diagonal.
    pub vpl_min_distance: f32,
    /// Least cosine between the normals of a pixel and a low-resolution
    /// neighbour it interpolates from.
    pub upsample_normal_cos: f32,
    /// Largest distance of such a neighbour from the pixel's tangent plane,
    /// as a fraction of the pixel's distance to the camera.
    pub upsample_plane_tolerance: f32,
    /// The discontinuity pass (interleaving's reconstruction): least cosine
    /// between the normals of neighbours on one surface.
    pub edge_normal_cos: f32,
    /// How SII chooses its VPLs.
    pub vpl_sampling: VplSampling,
    /// How the lights share the N VPLs or gather samples.
    pub light_budget: LightBudget,
    /// Lights each emissive surface becomes for the VPL techniques and the
    /// rasterised direct light (`scene::emitters::patch_lights`); the
    /// ground truth samples the surfaces themselves.
    pub emitter_samples: u32,
    /// Format of SII's VPL positions texture.
    pub vpl_positions: PositionFormat,
    /// The disc SII's kernel spreads a selected VPL over.
    pub vpl_disc_area: VplDiscArea,
    /// One instanced draw of all splats, or one draw per VPL.
    pub splat_draws: SplatDraws,
    /// t: a splat covers its VPL's lobe where the VPL adds at least t × its
    /// share (1/N) of the bounce's mean exitance over the scene's surface
    /// (τ = t·S/(N·A_scene)); 0 draws every splat over the whole buffer.
    pub splat_threshold: f32,
    /// Depth-test bounded splats against the receivers (`splat_depth`);
    /// unbounded splats (threshold 0) never are.
    pub splat_depth_test: bool,
    /// What a bounded splat's geometry covers (the image is the same).
    pub splat_coverage: SplatCoverage,
    /// Interleaving pattern (N columns, M rows); 1x1 is not interleaved.
    pub pattern: (u32, u32),
    /// When the interleaving stages run (always: 1x1 too, to time them).
    pub interleave: InterleaveStages,
    /// How the G-buffer is split for the lighting (or not: read in place).
    pub split: SplitMethod,
    /// How the lit sub-buffers are merged and blurred into one image.
    pub reconstruction: Reconstruction,
    /// Which VPLs (SII) or gather samples (RSM) light each sub-buffer.
    pub vpl_assign: VplAssign,
    /// What a subset's VPLs weigh.
    pub subset_weights: SubsetWeights,
    /// σ of the Gaussian reconstruction's blur, as a fraction of the pattern's size along each axis.
    pub blur_sigma: f32,
    /// Multiplier on outgoing radiance before the tone map.
    pub exposure: f32,
    /// Shadow lookup offset along the normal, in shadow-map texels.
    pub shadow_normal_offset: f32,
    /// SII: each grid cell's point uniform in the cell (from `seed`), else its centre.
    pub vpl_jitter: bool,
    /// Most kernel evaluations per dispatch of the exhaustive sum and its
    /// upsample's recomputation (bands of RSM rows, against GPU watchdogs).
    pub dispatch_evaluations: u64,
    /// Nearest light distance the direct term's 1/d² sees, as a fraction of
    /// the scene's bounding-box diagonal.
    pub direct_min_distance: f32,
    /// VPL-to-receiver visibility of rsm, sii and exhaustive (none: the thesis).
    pub vpl_visibility: VplVisibility,
    /// ISM: points spread uniformly over the scene's area, once per scene
    /// (None: N × ism_points_per_vpl, `passes::ism::point_count`).
    pub ism_points: Option<u32>,
    /// ISM: points each VPL's map is rendered from (its own subset of them).
    pub ism_points_per_vpl: u32,
    /// ISM: side of each VPL's paraboloid map, in texels.
    pub ism_size: u32,
    /// ISM: invocations per VPL's map, 1 or 64 (None: by the device,
    /// `passes::ism::threads_per_vpl`).
    pub ism_threads_per_vpl: Option<u32>,
    /// ISM: depth-test bias, as a fraction of the scene's bounding-box diagonal.
    pub ism_bias: f32,
    /// Ground truth: most samples per pixel (each a bounce ray and a ray from
    /// the light, combined by MIS).
    pub spp: u32,
    /// Ground truth: stop once the relative standard error over lit
    /// pixels is at most this (0: run all `spp`).
    pub target_error: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            technique: Technique::Direct,
            width: 1280,
            height: 768,
            shadow_size: 2048,
            indirect_width: 512,
            indirect_height: 512,
            rsm_width: 1280,
            rsm_height: 768,
            vpls: 256,
            rsm_radius: 1.0,
            gather_weights: GatherWeights::Consistent,
            offsets_format: OffsetFormat::Auto,
            flux_precision: Precision::F16,
            seed: 1,
            vpl_disc_scale: 2.0,
            vpl_min_distance: 1e-5,
            upsample_normal_cos: 0.9,
            upsample_plane_tolerance: 0.02,
            edge_normal_cos: 0.5,
            vpl_sampling: VplSampling::Importance,
            light_budget: LightBudget::Flux,
            emitter_samples: DEFAULT_EMITTER_SAMPLES,
            vpl_positions: PositionFormat::Auto,
            vpl_disc_area: VplDiscArea::Represented,
            splat_draws: SplatDraws::Instanced,
            splat_threshold: 0.1,
            splat_depth_test: true,
            splat_coverage: SplatCoverage::Lobe,
            pattern: (1, 1),
            interleave: InterleaveStages::Auto,
            split: SplitMethod::InPlace,
            reconstruction: Reconstruction::Box,
            vpl_assign: VplAssign::Strided,
            subset_weights: SubsetWeights::Scaled,
            blur_sigma: 0.5,
            exposure: 1.0,
            shadow_normal_offset: 1.5,
            vpl_jitter: true,
            dispatch_evaluations: 1 << 30,
            direct_min_distance: 1e-4,
            vpl_visibility: VplVisibility::None,
            ism_points: None,
            ism_threads_per_vpl: None,
            ism_points_per_vpl: 4096,
            ism_size: 32,
            ism_bias: 0.01,
            spp: 512,
            target_error: 0.01,
        }
    }
}

impl Settings {
    /// The light map's size: the RSM's for the indirect techniques (its depth
    /// is their shadow map), else the square shadow map's.
    pub fn light_map_size(&self) -> (u32, u32) {
        if self.technique.uses_rsm() {
            (self.rsm_width, self.rsm_height)
        } else {
            (self.shadow_size, self.shadow_size)
        }
    }

    /// Whether SII's splats are depth-tested: asked for, and bounded
    /// (unbounded splats lie at the far plane, where no test drops one).
    pub fn splat_depth_tested(&self) -> bool {
        self.splat_depth_test && self.splat_threshold > 0.0
    }

    /// Whether the indirect technique runs the interleaving stages.
    pub fn interleaved(&self) -> bool {
        matches!(self.technique, Technique::Rsm | Technique::Sii)
            && (self.pattern != (1, 1) || self.interleave == InterleaveStages::Always)
    }

    /// r_max in RSM texels.
    pub fn rsm_radius_texels(&self) -> f32 {
        self.rsm_radius * (self.rsm_width as f32).hypot(self.rsm_height as f32)
    }

    /// The gather's radius in its map's own measure (shaders/common/vpl.glsl):
    /// r_max in texels for a one-layer RSM, the cap's half-angle α_max in
    /// radians for a cube RSM of `layers` faces (`rsm_radius` × π, at most π:
    /// 1 reaches every direction, as the diagonal reaches every texel).
    pub fn gather_radius(&self, layers: u32) -> f32 {
        if layers > 1 {
            self.rsm_radius.min(1.0) * std::f32::consts::PI
        } else {
            self.rsm_radius_texels()
        }
    }
}
