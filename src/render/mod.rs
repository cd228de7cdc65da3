//! `vplab render`: load the scene, render K frames after W warm-up, read the
//! outputs back, and write them (SPEC §2).
use crate::domain::{Exposure, GpuRequest, RenderJob, Technique, VplDiscArea, VplSampling};
use crate::formats::{ALBEDO_FORMAT, DEPTH_FORMAT, FINAL_FORMAT, IRRADIANCE_FORMAT, NORMAL_FORMAT, POSITION_FORMAT};
use crate::output::{write_exr, write_json, write_png};
use crate::passes::rsm::{RSM_NORMAL_FORMAT, RSM_POSITION_FORMAT};
use crate::renderer::{InterleaveReadback, Outputs, Renderer, RsmReadback, VplReadback};
use crate::scene::{builtin, Camera, Light};
use crate::timings::Timings;
use crate::vk::{DeviceInfo, Gpu, GpuOptions, StageSample, Validation};
use crate::{Error, Result};
use serde_json::json;
use std::path::Path;

mod parameters;
mod staging;
use parameters::{emitter_model, emitters_json, interleave_json, lights_json};
pub use staging::{prepare_scene, Staged};

pub struct RenderRun {
    pub outputs: Outputs,
    pub timings: Timings,
    pub device: DeviceInfo,
    pub parameters: serde_json::Value,
    pub validation_errors: u32,
    pub validation_warnings: u32,
    /// Allocations still alive after the renderer was dropped (a leak).
    pub leaked: Vec<String>,
    /// Every light of the frame.
    pub lights: Vec<Light>,
    pub camera: Camera,
    /// The RSM, read back when asked for (tests).
    pub rsm: Option<RsmReadback>,
    /// SII's VPLs, read back with the RSM.
    pub vpls: Option<VplReadback>,
    /// The interleaving stages' images, read back with the RSM.
    pub interleave: Option<InterleaveReadback>,
    /// The measured frames' stage samples (timestamps from the frame's
    /// first query), for traces: every frame of a run of at most
    /// `timings::KEPT_FRAMES`, else the first and the last half of that.
    pub samples: Vec<Vec<StageSample>>,
    /// RenderDoc capture files written (`--renderdoc-capture`).
    pub captures: Vec<std::path::PathBuf>,
    /// The parameters as lines for a person (device, sizes, the estimator's
    /// options), which `vplab render` prints after its result.
    pub summary: Vec<String>,
    /// How the ground truth's run went (samples, rays, error reached).
    pub groundtruth: Option<crate::renderer::GroundTruthRun>,
}

impl RenderRun {
    pub fn timings_json(&self) -> serde_json::Value {
        self.timings.to_json(&self.device, self.parameters.clone(), (self.validation_errors, self.validation_warnings))
    }
}

/// The lines `vplab info` prints for a scene of several lights: each one's
/// share of the reflected flux, measured as `job` (a technique with an RSM)
/// measures it, and its VPLs of the job's N under its budget.
pub fn light_shares(job: &RenderJob) -> Result<Vec<String>> {
    let staged = prepare_scene(job, true)?;
    let gpu = open_gpu(&job.gpu, Validation::Off)?;
    let renderer = Renderer::new(&gpu, staged.scene, staged.lights, staged.camera, job.settings())?;
    let budget = renderer.budget.as_ref().expect("sii measures the budget");
    let s = &renderer.settings;
    let mut lines = vec![format!(
        "reflected flux, measured in each light's RSM ({}x{}, each texel's largest channel) on {}:",
        s.rsm_width, s.rsm_height, gpu.info.name
    )];
    for (i, ((name, flux), (share, n))) in
        staged.light_names.iter().zip(&budget.flux).zip(budget.flux_shares().iter().zip(&budget.counts)).enumerate()
    {
        lines.push(format!(
            "  {i} '{name}': {:.4e}, {:.4e}, {:.4e} W (RGB), share {:.2} %: {n} of {} VPLs (--light-budget {})",
            flux[0],
            flux[1],
            flux[2],
            100.0 * share,
            s.vpls,
            s.light_budget.name()
        ));
    }
    Ok(lines)
}

/// Renders as `job` says, with the given validation mode; prints progress
/// unless `quiet`.
pub fn render(job: &RenderJob, validation: Validation, quiet: bool) -> Result<RenderRun> {
    render_with(job, validation, quiet, false)
}

/// `render`, also reading the RSM (and SII's VPLs, and the interleaving
/// stages' images) back when `keep_rsm`.
pub fn render_with(job: &RenderJob, validation: Validation, quiet: bool, keep_rsm: bool) -> Result<RenderRun> {
    job.check()?;
    let gpu = open_gpu(&job.gpu, validation)?;
    let mut run = render_on(&gpu, job, quiet, keep_rsm)?;
    run.summary.insert(0, describe_device(&gpu.info));
    Ok(run)
}

/// The device `gpu` asks for, with validation as `--validation` says, else
/// as `validation`.
pub fn open_gpu(gpu: &GpuRequest, validation: Validation) -> Result<std::sync::Arc<Gpu>> {
    Gpu::new(&gpu_options(gpu, validation))
}

/// `open_gpu`'s options (the viewer adds its surface extensions).
pub fn gpu_options(gpu: &GpuRequest, validation: Validation) -> GpuOptions {
    GpuOptions {
        validation: if gpu.validation { Validation::Required } else { validation },
        device: gpu.device.clone(),
        renderdoc: gpu.renderdoc_capture.is_some(),
        ..Default::default()
    }
}

/// One line naming the device, its driver and whether validation is on.
pub fn describe_device(device: &DeviceInfo) -> String {
    format!(
        "device {}: {} ({}, driver {} {}, Vulkan {}){}",
        device.index,
        device.name,
        device.device_type,
        device.driver_name,
        device.driver_info,
        device.vulkan_version,
        if device.validation { ", validation on" } else { "" }
    )
}

/// `render_with` on a device already open (the bench renders every
/// configuration on one). The validation counts are this render's own.
pub fn render_on(gpu: &std::sync::Arc<Gpu>, job: &RenderJob, quiet: bool, keep_rsm: bool) -> Result<RenderRun> {
    job.check()?;
    let (frames, warmup) = job.frames_and_warmup();
    let Staged { scene, lights, light_names, light_source, camera, emitters } = prepare_scene(job, quiet)?;
    let settings = job.settings();
    let device = gpu.info.clone();
    let (errors_before, warnings_before) = (gpu.validation_errors(), gpu.validation_warnings());
    let mut summary = Vec::new();
    {
        let maps = if settings.technique == Technique::Groundtruth {
            format!(
                "shadow and bounce rays through a BVH, up to {} samples per pixel (stopping at a relative standard error of {})",
                settings.spp, settings.target_error
            )
        } else if settings.technique.uses_rsm() {
            format!(
                "RSM {}x{} (its depth shadows), indirect buffer {}x{}",
                settings.rsm_width, settings.rsm_height, settings.indirect_width, settings.indirect_height
            )
        } else {
            format!("shadow map {}²", settings.shadow_size)
        };
        let frames = if settings.technique == Technique::Groundtruth {
            String::new()
        } else {
            format!(", {frames} frames after {warmup} warm-up")
        };
        let patches = lights.iter().filter(|l| matches!(l, crate::scene::Light::Patch { .. })).count();
        let of_them = match patches {
            0 => String::new(),
            n if settings.technique == Technique::Groundtruth => {
                format!(", {n} of them emitter patches, which it does not trace")
            }
            n => format!(", {n} of them emitter patches"),
        };
        summary.push(format!(
            "render: scene {} ({} triangles, {} light{}{of_them}), technique {}, size {}x{}, {maps}{frames}",
            job.scene,
            scene.triangle_count(),
            lights.len(),
            if lights.len() == 1 { "" } else { "s" },
            settings.technique.name(),
            settings.width,
            settings.height,
        ));
        if settings.technique == Technique::Rsm {
            summary.push(format!(
                "gather: {} samples, r_max {} of the RSM diagonal, {} weights, {} offsets, {} flux",
                settings.vpls,
                settings.rsm_radius,
                settings.gather_weights.name(),
                settings.offsets_format.name(),
                settings.flux_precision.name()
            ));
        }
    }
    if settings.technique == Technique::Sii {
        summary.push(format!(
            "sii: {} VPLs by {} sampling, {} draws, splat threshold {}{}, {} flux",
            settings.vpls,
            settings.vpl_sampling.name(),
            settings.splat_draws.name(),
            settings.splat_threshold,
            if settings.splat_depth_tested() { ", depth-tested" } else { "" },
            settings.flux_precision.name()
        ));
    }
    if settings.interleaved() {
        summary.push(format!(
            "interleave: pattern {}x{}, split {}, VPL assignment {}, subset weights {}, reconstruction {}{}",
            settings.pattern.0,
            settings.pattern.1,
            settings.split.name(),
            settings.vpl_assign.name(),
            settings.subset_weights.name(),
            settings.reconstruction.name(),
            if settings.reconstruction == crate::domain::Reconstruction::Gaussian {
                format!(" (σ {} × the pattern)", settings.blur_sigma)
            } else {
                String::new()
            }
        ));
    }
    let emitters_json = emitters_json(&emitters, &settings);
    if !emitters.is_empty() {
        summary.push(format!("emitters: {}", emitter_model(&emitters, &settings)));
    }
    let diagonal = scene.bounds.diagonal();
    let parameters = json!({
        "scene": job.scene,
        "scene_triangles": scene.triangle_count(),
        "scene_bounds": { "min": scene.bounds.min.to_array(), "max": scene.bounds.max.to_array(), "diagonal": diagonal },
        "technique": settings.technique.name(),
        "size": [settings.width, settings.height],
        "indirect_size": [settings.indirect_width, settings.indirect_height],
        "rsm_size": [settings.rsm_width, settings.rsm_height],
        "vpls": settings.vpls,
        "pattern": format!("{}x{}", settings.pattern.0, settings.pattern.1),
        "seed": settings.seed,
        "frames": frames,
        "warmup": warmup,
        "serialize_stages": job.gpu.serialize_stages,
        "stage_timing": stage_timing(job.gpu.serialize_stages),
        "light_source": light_source,
        "emitter_samples": settings.emitter_samples,
        "camera": camera.to_json(),
        "builtin_cornell_light": if job.scene == "cornell" { builtin::cornell_light().to_json() } else { serde_json::Value::Null },
        "tone_map": "ACES (Narkowicz fit), sRGB",
        "shadow_size": if settings.technique == Technique::Direct { json!(settings.shadow_size) } else { serde_json::Value::Null },
        "shadow_map": match settings.technique {
            Technique::Direct => format!("shadow.map, {0}x{0}", settings.shadow_size),
            Technique::Groundtruth => "none: one shadow ray per pixel".to_string(),
            _ => format!("rsm.depth, {}x{}", settings.rsm_width, settings.rsm_height),
        },
        "shadow_normal_offset_texels": settings.shadow_normal_offset,
        "dispatch_evaluations": settings.dispatch_evaluations,
        "shadow_depth_bias": { "constant": crate::passes::shadow::SHADOW_DEPTH_BIAS.0, "slope": crate::passes::shadow::SHADOW_DEPTH_BIAS.1 },
        "shadow_pcf": "3x3 bilinear comparisons",
        "direct_min_distance": settings.direct_min_distance * diagonal,
        "direct_min_distance_fraction_of_diagonal": settings.direct_min_distance,
        "formats": {
            "position": format!("{POSITION_FORMAT:?}"), "normal": format!("{NORMAL_FORMAT:?}"), "albedo": format!("{ALBEDO_FORMAT:?}"),
            "depth": format!("{DEPTH_FORMAT:?}"), "irradiance": format!("{IRRADIANCE_FORMAT:?}"), "final": format!("{FINAL_FORMAT:?}"),
            "rsm_position": format!("{RSM_POSITION_FORMAT:?}"), "rsm_normal": format!("{RSM_NORMAL_FORMAT:?}"),
            "rsm_flux": format!("{:?}", settings.flux_precision.rgba()), "rsm_offsets": settings.offsets_format,
        },
    });
    let mut renderer = Renderer::new(gpu, scene, lights.clone(), camera, settings)?;
    let (w, h) = (renderer.settings.width, renderer.settings.height);
    crate::memory::check(&format!("reading back the {w}x{h} outputs"), renderer.output_bytes())?;
    renderer.set_serialize_stages(job.gpu.serialize_stages);
    if let Some(frame) = job.gpu.renderdoc_capture {
        let default = || job.out.join(format!("{}_frame{frame}", job.settings.technique.name()));
        let template = job.gpu.renderdoc_out.clone().unwrap_or_else(default);
        renderer.capture = Some(crate::renderdoc::CaptureRequest { frame, template });
    }
    let mut parameters = parameters;
    parameters["lights"] = lights_json(&renderer, &light_names);
    parameters["emitters"] = emitters_json;
    if let Some(b) = &renderer.budget {
        parameters["light_budget"] = json!({
            "mode": b.mode,
            "measured": "each light's reflected flux summed over its own RSM's texels, rendered once before the first frame",
            "share_by": "each texel's largest flux channel (the importance SII's VPLs follow)",
            "at_least_one": "every light whose RSM holds any flux gets one VPL or gather sample at least",
            "sii_importance": "one grid warped through the flux hierarchy of every light's layers together (each light's texels scaled by its importance_scale: 1 under the flux budget)",
            "sii_grid": "a grid of n_i cells over each light's own layers",
            "gather": "light i's n_i samples, each weighted N / n_i, dealt across the N slots so that every run of slots holds every light's share to within one",
        });
    }
    // What the renderer derived (texel measure, flux unit, layers), from its uniforms.
    let (settings, u) = (&renderer.settings, &renderer.uniforms);
    if settings.technique.uses_rsm() {
        parameters["indirect"] = json!({
            "rsm_layers": u.light_layers,
            "rsm_flux_unit_w": u.rsm_flux_unit,
            "vpl_kernel": if settings.technique == Technique::Sii && settings.vpl_disc_area == VplDiscArea::Represented { "w·Φ·max(0,cosθp)·max(0,cosθx) / (π·max(d², d_min²) + k·w·A_patch), w the VPL's weight" } else if settings.technique == Technique::Sii { "w·Φ·max(0,cosθp)·max(0,cosθx) / (π·max(d², d_min²) + k·A_patch), w the VPL's weight" } else { "Φ·max(0,cosθp)·max(0,cosθx) / (π·max(d², d_min²) + k·A_patch)" },
            "vpl_disc_scale_k": settings.vpl_disc_scale,
            "vpl_patch_area": "texel footprint / max(cos(light, normal), 0.01), in rsm.position.w",
            "vpl_min_distance_m": settings.vpl_min_distance * diagonal,
            "vpl_min_distance_fraction_of_diagonal": settings.vpl_min_distance,
            "vpl_offset_along_normal": 0.0,
            "indirect_source_pixel": "the output pixel under each indirect pixel's centre",
            "upsample": "bilinear over the 4 nearest indirect samples on the same surface; recompute where none",
            "upsample_normal_cos": settings.upsample_normal_cos,
            "upsample_plane_tolerance_fraction_of_camera_distance": settings.upsample_plane_tolerance,
            "upsample_dispatches": renderer.upsample_dispatches(),
        });
        let technique_keys = if settings.technique == Technique::Rsm {
            let f16_error = renderer
                .frame_lights
                .lights
                .iter()
                .map(|l| {
                    crate::passes::gather::half_offset_error_texels(
                        l.gather_radius,
                        l.layers,
                        (settings.rsm_width, settings.rsm_height),
                    )
                })
                .fold(0.0f32, f32::max);
            json!({
                "gather_samples": settings.vpls,
                "gather_radius_fraction_of_rsm_diagonal": settings.rsm_radius,
                "gather_samples_evaluated_per_pixel": settings.vpls,
                "gather_sampling": "every sample lands on a texel: the disc is truncated to the map along each direction (folded back in where the centre lies on an edge), or, for a cube RSM, a cap of directions over all six faces; pdf renormalised (shaders/common/vpl.glsl)",
                "gather_weights": settings.gather_weights,
                "gather_offsets": settings.offsets_format,
                "gather_offsets_format": renderer.offsets_format().map(|f| format!("{f:?}")),
                "gather_offsets_f16_error_texels": f16_error,
                "gather_seed": settings.seed,
                "gather_disc_centre": "one layer: the receiver's projection into the RSM, clamped to the map (the map's centre behind a spot); cube RSM: the receiver's direction from the light",
            })
        } else if settings.technique == Technique::Sii {
            json!({
                "vpl_sampling": settings.vpl_sampling,
                "vpl_sampling_density": match settings.vpl_sampling {
                    VplSampling::Grid => "uniform over the RSM atlas (layers stacked), the texel under each of N grid cells; weight = the cell's area in texels",
                    VplSampling::Importance => "∝ the texel's largest flux channel, by hierarchical warping of the grid; weight = cell measure × S / L_p",
                },
                "vpl_disc_area": settings.vpl_disc_area,
                "vpl_disc_area_bias": match settings.vpl_disc_area {
                    VplDiscArea::Represented => "biased low at finite N (measured −4…−16% of exhaustive's energy at 64 VPLs, −0.1…−2.6% at 1024; README), consistent as N grows",
                    VplDiscArea::Texel => "none: the exhaustive kernel (unbiased)",
                },
                "vpl_jitter": settings.vpl_jitter,
                "vpl_points": if settings.vpl_jitter { "one per grid cell, uniform in the cell, drawn from the seed (stratified)" } else { "the grid cells' centres (a fixed quadrature)" },
                "vpl_positions_format": if renderer.vpl_half_positions() { "R16G16_SFLOAT" } else { "R32G32_SFLOAT" },
                "splat_draws": settings.splat_draws,
                "splat_threshold": settings.splat_threshold,
                "splat_cut": "a bounded splat drops its VPL where w·max(Φ)·cosθp/(π d²) < τ = t·S/(N·A_scene), t = splat_threshold",
                "splat_shape": "screen rectangle over the lobe's box [-0.621R,0.621R]²×[0,R] in the VPL's frame, padded by one output pixel",
                "splat_depth_test": settings.splat_depth_tested(),
                "splat_coverage": settings.splat_coverage,
                "scene_surface_area_m2": u.scene_area,
            })
        } else {
            json!({})
        };
        if let (Some(dst), serde_json::Value::Object(src)) = (parameters["indirect"].as_object_mut(), technique_keys) {
            dst.extend(src);
        }
        parameters["interleave"] = interleave_json(&renderer);
    }
    if let Some(stats) = renderer.trace_stats() {
        summary.push(format!(
            "groundtruth: BVH of {} triangles ({} slots), {} nodes, depth {}, built in {:.1} ms; {} bytes on the GPU",
            stats.triangles, stats.triangle_slots, stats.nodes, stats.depth, stats.build_ms, stats.bytes
        ));
    }
    if let Some(stats) = renderer.trace_stats() {
        parameters["groundtruth"] = json!({
            "estimator": "E(x) = ∫ (ρ(y)/π) E_d(y) V cosθ_x dω at each G-buffer pixel x: per sample, a cosine-weighted direction about x's normal and a ray from the light (a point light's sphere, a spot's cone in proportion to its falloff, a sun's rectangle over the scene) connected to x by a visibility ray, combined by multiple importance sampling (balance heuristic); at each surface y the light's irradiance by SPEC §3 (lighting.glsl) with a shadow ray, times the albedo at y (base colour factor × texture, bilinear at level 0, clamped to [0, 1]); the two directions from Halton's sequence in 4 independently rotated groups of samples, whose means' spread is the standard error",
            "direct": "direct.exr is the light's irradiance at each pixel with one shadow ray (no shadow map)",
            "stderr": "indirect_stderr.exr: per pixel and channel, the sample standard deviation over √N",
            "spp_max": settings.spp,
            "target_error": settings.target_error,
            "target_error_measure": "relative_stderr: over the pixels whose indirect luminance is above zero, √(mean of luminance(stderr)²) / mean of luminance(mean), checked after every frame from 64 samples per pixel on",
            "zero_pixel_bound": "a pixel with geometry whose every sample was zero gets, in indirect_stderr.exr, the standard error one sample of the image's largest channel value would have given it (that value / spp), or, when every sample of the image was zero, one sample of the largest value a sample can take (2 × the light's largest irradiance, at the distance clamp): a bound, not an estimate",
            "samples_per_frame": crate::trace::SAMPLES_PER_FRAME,
            "rays_per_dispatch_max": crate::trace::RAYS_PER_DISPATCH,
            "ray_offset": "along the normal (geometric at a hit, the G-buffer's at a pixel) by 2 × Σ|n_c|·ulp(p_c) (four times the point's rounding off its plane: G-buffer positions are interpolated relative to the camera, hits rebuilt along their triangle's edges) + 1e-6 × the scene's diagonal; shadow rays run to the light itself",
            "bvh": "obvhs PLOC BVH2, up to 4 triangles per leaf, traversed nearer child first (shaders/common/bvh.glsl)",
            "bvh_triangles": stats.triangles,
            "bvh_triangle_slots": stats.triangle_slots,
            "bvh_nodes": stats.nodes,
            "bvh_depth": stats.depth,
            "bvh_build_ms": stats.build_ms,
            "gpu_bytes": stats.bytes,
        });
    }
    let mut groundtruth = None;
    let (measured, warmup) = if settings.technique == Technique::Groundtruth {
        let (measured, run) = renderer.render_groundtruth()?;
        let gt = &mut parameters["groundtruth"];
        gt["spp"] = json!(run.spp);
        gt["frames"] = json!(run.frames);
        gt["rays"] = json!(run.rays);
        gt["rays_by_kind"] = crate::passes::trace::RAY_KINDS
            .iter()
            .zip(run.rays_by_kind)
            .map(|(k, n)| (k.to_string(), json!(n)))
            .collect::<serde_json::Map<_, _>>()
            .into();
        gt["non_finite_ray_origins"] = json!(run.non_finite_ray_origins);
        gt["loops_cut"] = json!(run.loops_cut);
        gt["rays_counted"] = json!("on the GPU, where each ray is cast (a group's sum, one atomic add per kind)");
        gt["trace_ms"] = json!(run.trace_ms);
        gt["rays_per_second"] = json!(run.rays_per_second());
        gt["relative_stderr"] = json!(run.relative_stderr);
        gt["zero_pixels"] = json!(run.zero_pixels);
        gt["zero_pixel_stderr"] = json!(run.zero_pixel_stderr);
        gt["lit_pixels"] = json!(run.lit_pixels);
        gt["reached_target"] = json!(run.reached_target);
        groundtruth = Some(run);
        (measured, 0)
    } else {
        (renderer.render(frames, warmup)?, warmup)
    };
    if job.exposure == Exposure::Auto {
        renderer.auto_expose()?;
    }
    let exposure = renderer.settings.exposure;
    parameters["exposure"] = json!(exposure);
    parameters["exposure_mode"] =
        json!(if job.exposure == Exposure::Auto { "auto (95th percentile of direct radiance → 0.8)" } else { "fixed" });
    let outputs = renderer.read_back()?;
    let lit = lit_fraction(&outputs);
    parameters["direct_lit_fraction"] = json!(lit);
    if let Some(f) = lit.filter(|&f| f < LIT_WARNING && !quiet) {
        eprintln!("warning: {}", unlit_warning(f));
    }
    let rsm = if keep_rsm { renderer.read_rsm()? } else { None };
    let vpls = renderer.read_vpls()?;
    if let Some(v) = &vpls {
        // The total the last frame's VPLs were chosen from, and its cut-off.
        parameters["indirect"]["vpl_total_flux_w"] = json!(v.total_flux);
        parameters["indirect"]["splat_cut_irradiance_w_m2"] = json!(v.cut_irradiance);
    }
    let vpls = if keep_rsm { vpls } else { None };
    let interleave = if keep_rsm { renderer.read_interleave()? } else { None };
    let ism_parameters = renderer.ism_layout().map(|l| l.parameters_json(&job.settings));
    let captures = std::mem::take(&mut renderer.captures);
    if let Some(c) = &renderer.capture {
        // RenderDoc's hooks make every call slower: the times are not representative.
        parameters["renderdoc"] = json!({ "capture_frame": c.frame, "files": captures, "note": "timed with RenderDoc loaded: its hooks add CPU overhead to every call" });
    }
    drop(renderer);
    gpu.wait_idle()?;
    let leaked = gpu.live_allocations();
    let timings = measured.timings(warmup);
    if job.settings.technique.uses_rsm() {
        parameters["visibility"] = crate::passes::visibility::parameters_json(&job.settings, &timings, ism_parameters);
    }
    // A non-finite point or normal under a pixel or a VPL: the rays from it
    // were not cast (counted on the GPU; the tests fail on any).
    let non_finite_origins = parameters["groundtruth"]["non_finite_ray_origins"].as_u64().unwrap_or(0)
        + parameters["visibility"]["rays"]["non_finite_origins"].as_u64().unwrap_or(0);
    if non_finite_origins > 0 && !quiet {
        eprintln!("warning: {non_finite_origins} rays had an origin that was not finite (a non-finite position or normal in the G-buffer or the RSM) and were not cast");
    }
    let cut = parameters["visibility"]["rays"]["loops_cut"].as_u64().unwrap_or(0);
    if cut > 0 && !quiet {
        eprintln!("warning: the driver ended the VPL loops of {cut} invocations early (lavapipe ends an invocation's loops after 65535 iterations): those pixels miss VPLs; fewer VPLs per pixel (--vpls, or a --pattern, which gives each pixel N/(n·m) of them) avoid it");
    }
    let cut = parameters["groundtruth"]["loops_cut"].as_u64().unwrap_or(0);
    if cut > 0 && !quiet {
        eprintln!("warning: the driver ended the ground truth's loops in {cut} invocations early (lavapipe ends an invocation's loops after 65535 iterations): those pixels' samples are wrong");
    }
    Ok(RenderRun {
        outputs,
        timings,
        device,
        parameters,
        validation_errors: gpu.validation_errors() - errors_before,
        validation_warnings: gpu.validation_warnings() - warnings_before,
        leaked,
        lights,
        camera,
        rsm,
        vpls,
        interleave,
        samples: measured.kept_frames(),
        captures,
        summary,
        groundtruth,
    })
}

/// `vplab render`'s first line: what was rendered and what it cost (or,
/// for the ground truth, the noise it reached).
pub fn result_line(job: &RenderJob, run: &RenderRun) -> String {
    let s = &job.settings;
    let what = match s.technique {
        Technique::Rsm | Technique::Sii => {
            format!("{} {}x{}, {} VPLs", s.technique.name(), s.pattern.0, s.pattern.1, s.vpls)
        }
        t => t.name().to_string(),
    };
    let t = &run.timings;
    if let Some(gt) = &run.groundtruth {
        let trace_s = gt.trace_ms * 1e-3;
        let zero = if gt.zero_pixels > 0 {
            format!(" ({} pixels with every sample zero: standard error bounded by {:.3e})", gt.zero_pixels, gt.zero_pixel_stderr)
        } else {
            String::new()
        };
        return format!(
            "{what} on {}: {} samples per pixel in {} frames ({trace_s:.1} s of tracing), relative standard error {:.4} over {} lit pixels{zero}{}; {:.1} Mrays/s",
            job.scene,
            gt.spp,
            gt.frames,
            gt.relative_stderr,
            gt.lit_pixels,
            if gt.reached_target { " (the target)" } else { "" },
            gt.rays_per_second() * 1e-6
        );
    }
    let ms = |name: &str, v: Option<crate::timings::Summary>| v.map(|v| format!("{name} {:.2} ms", v.median));
    let spans: Vec<String> =
        [ms("indirect_ms", t.indirect_ms), ms("thesis_ms", t.thesis_ms), ms("frame", t.frame_ms)].into_iter().flatten().collect();
    let of = if t.frames < 2 {
        "one frame: not a timing".to_string()
    } else {
        format!("medians of {} frames after {} warm-up", t.frames, t.warmup)
    };
    format!("{what} on {}: {} ({of}, {})", job.scene, spans.join(", "), run.device.name)
}

/// What a stage's span measures (timings.json's `stage_timing`).
pub fn stage_timing(serialized: bool) -> &'static str {
    if serialized {
        "serialized (--serialize-stages): a full memory barrier (ALL_COMMANDS → ALL_COMMANDS, memory read and write) before each stage's first timestamp, both at BOTTOM_OF_PIPE: no stage overlaps the one before it, and its span is its own cost"
    } else {
        "critical path: both timestamps at BOTTOM_OF_PIPE, so a stage's span begins when all earlier work has finished and ends when its own has: what it adds to the frame past the earlier work; any of its work that ran alongside earlier stages is not in its span (--serialize-stages times each stage on its own)"
    }
}

/// Below this fraction of the visible surfaces lit directly, a render
/// warns: the light hardly reaches what the camera sees.
pub const LIT_WARNING: f64 = 0.01;

/// The fraction of the visible surfaces (pixels with geometry) that the
/// light reaches directly (None: no geometry in view).
pub fn lit_fraction(o: &Outputs) -> Option<f64> {
    let px = |v: &[f32], i: usize| [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
    let (mut surface, mut lit) = (0u64, 0u64);
    for i in 0..(o.width * o.height) as usize {
        if px(&o.normal, i) != [0.0; 3] {
            surface += 1;
            lit += px(&o.direct, i).iter().any(|&c| c > 0.0) as u64;
        }
    }
    (surface > 0).then(|| lit as f64 / surface as f64)
}

/// The warning for a render whose light reaches `fraction` of the visible
/// surfaces.
pub fn unlit_warning(fraction: f64) -> String {
    format!(
        "the light reaches {:.2}% of the visible surfaces directly, so the image is (almost) black: an enclosed scene (a sky box, a room) \
         may block the default sun; give a light inside it (--point, --spot) or choose one of the scene's",
        100.0 * fraction
    )
}

/// Counts the NaN/Inf values of each float output; an empty list is clean.
pub fn non_finite(outputs: &Outputs) -> Vec<(&'static str, usize)> {
    outputs
        .float_buffers()
        .iter()
        .map(|(name, v)| (*name, v.iter().filter(|x| !x.is_finite()).count()))
        .filter(|(_, n)| *n > 0)
        .collect()
}

/// Writes every output of SPEC §2 into `dir`, atomically.
pub fn write_outputs(dir: &Path, run: &RenderRun) -> Result<()> {
    let bad = non_finite(&run.outputs);
    if !bad.is_empty() {
        return Err(Error::Device(format!("internal error: non-finite values in the outputs {bad:?}; nothing written")));
    }
    let o = &run.outputs;
    write_png(&dir.join("final.png"), o.width, o.height, &o.final_rgb8)?;
    for (name, data) in o.float_buffers() {
        write_exr(&dir.join(format!("{name}.exr")), o.width, o.height, data)?;
    }
    write_json(&dir.join("timings.json"), &run.timings_json())
}

/// Prints the per-stage table of a run.
pub fn print_timings(t: &Timings) {
    println!(
        "{:<12} {:>10} {:>10} {:>10} {:>14} {:>14}",
        "stage", "median ms", "min ms", "max ms", "vertex inv.", "fragment inv."
    );
    for s in &t.stages {
        // Compute stages count no vertices or fragments; "-" where nothing was queried.
        let (v, f) = match s.statistics {
            Some(st) => (st.vertex_shader_invocations.to_string(), st.fragment_shader_invocations.to_string()),
            None => ("-".into(), "-".into()),
        };
        println!("{:<12} {:>10.3} {:>10.3} {:>10.3} {:>14} {:>14}", s.name, s.ms.median, s.ms.min, s.ms.max, v, f);
    }
    // SPEC §5: the thesis' span (to the blur or the lighting stage) and the
    // whole indirect cost (with the upsample).
    if let Some(f) = t.thesis_ms {
        println!(
            "{:<12} {:>10.3} {:>10.3} {:>10.3}   (thesis_ms: after rsm to blur, no upsample)",
            "thesis", f.median, f.min, f.max
        );
    }
    if let Some(f) = t.indirect_ms {
        println!("{:<12} {:>10.3} {:>10.3} {:>10.3}   (indirect_ms: thesis_ms + upsample)", "indirect", f.median, f.min, f.max);
    }
    if let Some(f) = t.frame_ms {
        println!("{:<12} {:>10.3} {:>10.3} {:>10.3}", "frame", f.median, f.min, f.max);
    }
    if t.frames < 2 {
        println!("(one measured frame: its times are not a measurement; use --frames K --warmup W for timings)");
    }
    if let Some(r) = t.upsample_recomputed_pixels {
        println!("upsample recomputed {} pixels per frame (median; min {}, max {})", r.median, r.min, r.max);
    }
    if let Some(rays) = t.visibility_rays {
        let [lighting, upsample] = rays.last;
        println!("visibility: {lighting} shadow rays in the lighting, {upsample} in the upsample (the last frame)");
    }
}
