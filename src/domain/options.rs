//! Every option a render chooses among, with its names and help. Methods
//! that need the GPU's types (formats) live beside the passes that use them.
use super::choice;
use crate::{Error, Result};

choice! {
    /// The technique a render runs (SPEC §1).
    pub enum Technique {
        /// Direct light alone, through a shadow map
        Direct = "direct",
        /// Reflective shadow maps: N samples of the RSM gathered per indirect pixel
        Rsm = "rsm",
        /// Splatting indirect illumination: N VPLs chosen from the RSM, each splatted over the pixels it lights
        Sii = "sii",
        /// Every RSM texel a VPL, summed per pixel: what rsm and sii converge to (the reference)
        Exhaustive = "exhaustive",
        /// One bounce with visibility, by rays through a BVH, with its standard error per pixel
        Groundtruth = "groundtruth",
    }
}

impl Technique {
    /// Whether the technique renders a reflective shadow map (whose depth
    /// then also shadows the direct light).
    pub fn uses_rsm(self) -> bool {
        matches!(self, Technique::Rsm | Technique::Sii | Technique::Exhaustive)
    }
}

choice! {
    /// The bench's presets (SPEC §7).
    pub enum Preset {
        /// The thesis' sizes: 1280x768, indirect 512x512, RSM 1280x768; 10 frames after 3.
        Thesis = "thesis",
        /// The same grid at 3/8 of the sizes (480x288, indirect 192x192, RSM 480x288); 5 frames after 2: about 2.5 minutes on 2 CPU cores under lavapipe, the ground truth included.
        Quick = "quick",
    }
}

choice! {
    /// Precision of a stored quantity (the RSM's flux, the gather's offsets).
    pub enum Precision {
        F16 = "f16",
        F32 = "f32",
    }
}

choice! {
    /// The weights of the gather's samples (SPEC §4).
    pub enum GatherWeights {
        /// 2π r_max² ξ1 / N: the inverse of the density the offsets are drawn
        /// with, a consistent (and unbiased) estimator of the sum over the disc.
        Consistent = "consistent",
        /// The paper's ξ1², normalised to the same total (3π r_max² ξ1² / N).
        Paper = "paper",
    }
}

choice! {
    /// The format of the stored gather offsets (`--rsm-offsets`).
    pub enum OffsetFormat {
        /// R16G16_SFLOAT (the thesis') where rounding to half floats moves no
        /// sample by more than half a texel, else R32G32_SFLOAT.
        Auto = "auto",
        F16 = "f16",
        F32 = "f32",
    }
}

impl OffsetFormat {
    /// The precision the offsets are stored in when f16 would move a sample
    /// by `half_error` texels; an error when f16 is asked for and moves one
    /// by more than half a texel (the sample would read a neighbour).
    pub fn precision_for(self, half_error: f32) -> Result<Precision> {
        let fits = half_error <= 0.5;
        match self {
            OffsetFormat::Auto if fits => Ok(Precision::F16),
            OffsetFormat::Auto | OffsetFormat::F32 => Ok(Precision::F32),
            OffsetFormat::F16 if fits => Ok(Precision::F16),
            OffsetFormat::F16 => Err(Error::arg(
                "--rsm-offsets",
                format!(
                    "f16 offsets would move a gather sample by up to {half_error:.2} texels at this RSM size and radius \
                     (more than half a texel): use f32 or auto"
                ),
            )),
        }
    }
}

choice! {
    /// How SII chooses its VPLs (`--vpl-sampling`).
    pub enum VplSampling {
        /// The texels under a regular grid of N cells.
        Grid = "grid",
        /// The grid warped through the flux hierarchy (probability ∝ flux).
        Importance = "importance",
    }
}

choice! {
    /// How a frame's lights share its N VPLs or gather samples (`--light-budget`).
    pub enum LightBudget {
        /// In proportion to each light's reflected flux, measured in its own RSM (one each at least)
        Flux = "flux",
        /// Equally among the lights whose RSM holds any flux
        Equal = "equal",
    }
}

choice! {
    /// The disc a selected VPL's kernel spreads it over (`--vpl-disc-area`):
    /// k × this area in the denominator of Φ cos cos / (π d² + k·area).
    pub enum VplDiscArea {
        /// w·A_p: the area of the w texels the VPL stands for. Bounded near the
        /// receiver as the texels are (no VPL brighter than its texel's disc),
        /// biased low within about √(k·w·A_p) of a VPL.
        Represented = "represented",
        /// A_p: the texel's own patch, as the exhaustive sum. Unbiased, but a VPL
        /// carrying w texels' flux next to a receiver is w times too bright there.
        Texel = "texel",
    }
}

choice! {
    /// The format of the VPL positions texture (`--vpl-positions`).
    pub enum PositionFormat {
        /// R16G16_SFLOAT where it addresses every texel of the atlas (both
        /// sides at most 2048 texels), else R32G32_SFLOAT.
        Auto = "auto",
        F16 = "f16",
        F32 = "f32",
    }
}

/// Largest atlas side whose texels R16G16_SFLOAT coordinates in [0,1) tell
/// apart: a half float's spacing in [0.5, 1) is 2⁻¹¹, so each texel of a side
/// of 2048 still holds one value.
pub const HALF_POSITIONS_MAX_SIDE: u32 = 2048;

impl PositionFormat {
    /// Whether positions are half floats for an atlas of `atlas` texels; an
    /// error when f16 is asked for an atlas it cannot address.
    pub fn half_for(self, atlas: (u32, u32)) -> Result<bool> {
        let fits = atlas.0 <= HALF_POSITIONS_MAX_SIDE && atlas.1 <= HALF_POSITIONS_MAX_SIDE;
        match self {
            PositionFormat::Auto => Ok(fits),
            PositionFormat::F32 => Ok(false),
            PositionFormat::F16 if fits => Ok(true),
            PositionFormat::F16 => Err(Error::arg(
                "--vpl-positions",
                format!(
                    "f16 cannot address an RSM atlas of {}x{} texels (half floats tell apart at most {HALF_POSITIONS_MAX_SIDE} \
                     texels a side; layers stack vertically): use f32 or auto",
                    atlas.0, atlas.1
                ),
            )),
        }
    }
}

choice! {
    /// VPL-to-receiver visibility (`--vpl-visibility`, SPEC §3).
    pub enum VplVisibility {
        /// None: every VPL lights every receiver it faces (the thesis)
        None = "none",
        /// A shadow ray per (receiver, VPL) pair through the ground truth's BVH
        Rays = "rays",
        /// Imperfect shadow maps (Ritschel et al. 2008), one per VPL, from points over the scene
        Ism = "ism",
    }
}

choice! {
    /// How the splats are drawn (`--splat-draws`).
    pub enum SplatDraws {
        /// One instanced draw of all VPLs.
        Instanced = "instanced",
        /// One draw call per VPL (the thesis' implementation).
        PerVpl = "per-vpl",
    }
}

choice! {
    /// What a bounded splat's geometry covers (`--splat-coverage`). The image
    /// is the same either way (the fragment shader tests the lobe); `screen`
    /// measures what the bound saves, and checks that it covers the lobe.
    pub enum SplatCoverage {
        /// The screen rectangle over the lobe's box, at its far depth.
        Lobe = "lobe",
        /// The whole buffer, at the far plane.
        Screen = "screen",
    }
}

choice! {
    /// How the G-buffer is split (`--split`).
    pub enum SplitMethod {
        /// No split pass: the lighting reads the G-buffer where each
        /// sub-buffer pixel lies (the layout's inverse, computed per pixel)
        InPlace = "none",
        /// One compute pass that computes the addresses from the pattern.
        Direct = "direct",
        /// Segovia et al.'s two passes (local blocks, then block translation),
        /// each a copy driven by a lookup texture, as the thesis did.
        Remap = "remap",
    }
}

choice! {
    /// How the lit sub-buffers become one image (`--reconstruction`).
    pub enum Reconstruction {
        /// The box over exactly the pattern's block convolved with itself (a
        /// tent), edge-aware, read from the lit sub-buffers in place: every
        /// pixel of a surface weighs every sub-buffer's estimate alike (no
        /// blocks); no merge pass
        Box = "box",
        /// The thesis' stages: merge, discontinuity, then a separable
        /// geometry-aware Gaussian of σ = --blur-sigma × the pattern
        Gaussian = "gaussian",
    }
}

choice! {
    /// Which VPLs light each sub-buffer (`--vpl-assign`). Every subset lists
    /// its VPLs in increasing index order, so 1x1 sums as the full estimate does.
    pub enum VplAssign {
        /// Sub-buffer k gets the k-th of N·M consecutive runs of VPL indices.
        Contiguous = "contiguous",
        /// VPL i goes to sub-buffer i mod N·M.
        Strided = "strided",
        /// A seeded random permutation, then dealt in turn.
        Random = "random",
        /// VPLs in Hilbert order of their position (RSM texel or disc offset:
        /// similar position and normal), dealt in turn along a serpentine path
        /// through the pattern's block: neighbours on the curve light
        /// neighbouring pixels, and every subset spans the whole RSM.
        Coherent = "coherent",
    }
}

choice! {
    /// What each VPL of a subset weighs (`--subset-weights`).
    pub enum SubsetWeights {
        /// Σ_all m / Σ_{S_k} m times its weight in the full estimate (m: a
        /// VPL's measure; N_vpl/|S_k| for equal measures): every pixel still
        /// estimates the full sum (SPEC §4).
        Scaled = "scaled",
        /// Its weight in the full estimate (the thesis' SII): a pixel sees
        /// about 1/(N·M) of the light. Kept to show why the weights exist.
        Unscaled = "unscaled",
    }
}

choice! {
    /// When the interleaving stages run (`--interleave`).
    pub enum InterleaveStages {
        /// For patterns other than 1x1 (1x1 is not interleaved).
        Auto = "auto",
        /// Always, 1x1 included: measures their fixed cost (the image is the
        /// non-interleaved one, bit for bit).
        Always = "always",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Choice;

    #[test]
    fn names_round_trip_and_help_is_one_line() {
        fn check<T: Choice + std::fmt::Debug + serde::Serialize + serde::de::DeserializeOwned>() {
            for &c in T::ALL {
                assert_eq!(T::from_name(c.name()), Some(c));
                let json = serde_json::to_string(&c).unwrap();
                assert_eq!(json, format!("\"{}\"", c.name()));
                assert_eq!(serde_json::from_str::<T>(&json).unwrap(), c);
                if let Some(h) = c.help() {
                    assert!(!h.contains('\n') && !h.ends_with('.') && !h.starts_with(' '), "{c:?}: {h:?}");
                }
            }
            assert!(serde_json::from_str::<T>("\"no-such-value\"").is_err());
        }
        check::<Technique>();
        check::<Preset>();
        check::<Precision>();
        check::<GatherWeights>();
        check::<OffsetFormat>();
        check::<VplSampling>();
        check::<LightBudget>();
        check::<VplDiscArea>();
        check::<PositionFormat>();
        check::<SplatDraws>();
        check::<SplatCoverage>();
        check::<SplitMethod>();
        check::<Reconstruction>();
        check::<VplAssign>();
        check::<SubsetWeights>();
        check::<InterleaveStages>();
        assert_eq!(SplatDraws::PerVpl.name(), "per-vpl");
        assert_eq!(
            GatherWeights::Paper.help().as_deref(),
            Some("The paper's ξ1², normalised to the same total (3π r_max² ξ1² / N)")
        );
    }
}
