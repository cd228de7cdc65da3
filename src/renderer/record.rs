//! `Renderer::record`: the whole frame, every stage in order, each through
//! `Recorder` (its label, timestamps and barriers).
use super::indirect::Estimator;
use super::{shadow_depth, Renderer};
use crate::frame::Recorder;
use crate::passes::rsm::RsmImages;
use crate::vk::{Access, Image};
use ash::vk as avk;

/// What every estimator reads: its receivers (position, normal) and the RSM.
fn vpl_reads<'a>(receivers: [&'a Image; 2], r: &'a RsmImages, access: Access) -> [(&'a Image, Access); 5] {
    [(receivers[0], access), (receivers[1], access), (&r.position, access), (&r.normal, access), (&r.flux, access)]
}

impl Renderer {
    /// Records frame `index` into `cb` (frame slot `slot`): every stage, in order.
    pub(super) fn record(&self, cb: avk::CommandBuffer, slot: usize, index: u64) {
        let set = self.frames.set(slot);
        let (scene, gs) = (&self.scene, &self.gpu_scene);
        let shadow_depth = shadow_depth(&self.shadow, &self.indirect_passes);
        let mut profiler = self.frames.profiler.borrow_mut();
        let mut rec = Recorder::new(&self.gpu, cb, &mut profiler);
        use Access::*;
        if let Some(v) = self.indirect_passes.as_ref().and_then(|ind| ind.visibility.as_ref()) {
            // Outside every stage: the rays' counters, zeroed for this frame.
            v.record_reset(&self.gpu, cb);
        }
        // Per light, its layers of the shadow map or the RSM: a stage each.
        let lights = &self.frame_lights.lights;
        let layers = |l: &crate::gpu_types::GpuLight| l.first_layer..l.first_layer + l.layers;
        if let Some(shadow) = &self.shadow {
            for (i, l) in lights.iter().enumerate() {
                rec.pass(&light_stage("shadow", i, lights.len()), &[(&shadow.map, DepthAttachment)], |g, cb| {
                    shadow.pass.record(g, cb, set, scene, gs, layers(l))
                });
            }
        }
        if let Some(ind) = &self.indirect_passes {
            let r = &ind.rsm;
            for (i, l) in lights.iter().enumerate() {
                rec.pass(
                    &light_stage("rsm", i, lights.len()),
                    &[
                        (&r.position, ColorAttachment),
                        (&r.normal, ColorAttachment),
                        (&r.flux, ColorAttachment),
                        (&r.depth, DepthAttachment),
                    ],
                    |g, cb| ind.rsm_pass.record(g, cb, set, scene, gs, layers(l)),
                );
            }
        }
        rec.pass(
            "gbuffer",
            &[
                (&self.gbuffer.position, ColorAttachment),
                (&self.gbuffer.normal, ColorAttachment),
                (&self.gbuffer.albedo, ColorAttachment),
                (&self.gbuffer.emission, ColorAttachment),
                (&self.gbuffer.depth, DepthAttachment),
            ],
            |g, cb| self.gbuffer.pass.record(g, cb, set, scene, gs),
        );
        if let (Some(pass), Some(shadow_depth)) = (&self.direct.pass, shadow_depth) {
            rec.pass(
                "direct",
                &[
                    (&self.gbuffer.position, SampledFragment),
                    (&self.gbuffer.normal, SampledFragment),
                    (shadow_depth, SampledFragment),
                    (&self.direct.irradiance, ColorAttachment),
                ],
                |g, cb| pass.record(g, cb, set),
            );
        }
        if let Some(gt) = &self.groundtruth {
            // The ground truth: its own direct light (shadow rays) and indirect light.
            let written = [&gt.sum, &gt.peak, &self.direct.irradiance, &self.indirect, &gt.stderr, &gt.direct_sum, &gt.group_sum];
            let uses: Vec<_> = [(&self.gbuffer.position, SampledCompute), (&self.gbuffer.normal, SampledCompute)]
                .into_iter()
                .chain(written.iter().map(|&i| (i, StorageCompute)))
                .collect();
            rec.compute_pass("trace", &uses, |g, cb| gt.pass.record(g, cb, set, index, &written));
        }
        if let Some(ind) = &self.indirect_passes {
            let r = &ind.rsm;
            let gbuffer = [&self.gbuffer.position, &self.gbuffer.normal];
            // What the lighting reads its receivers from, and writes.
            let (receivers, lit) = match &ind.interleave {
                Some(il) => (il.receivers(gbuffer), &il.lit),
                None => (gbuffer, &ind.lowres),
            };
            // What every estimator reads: its receivers and the RSM.
            let vpl_reads = |receivers, access| vpl_reads(receivers, r, access);
            if let Estimator::Splat(sii) = &ind.estimator {
                rec.compute_pass("vpl_select", &sii.select.accesses(r), |g, cb| sii.select.record(g, cb, set));
                if let Some(ism) = &sii.ism {
                    rec.compute_pass("ism", &ism.accesses(r, &sii.select.positions), |g, cb| ism.record(g, cb, set));
                }
            }
            if let Some(split) = ind.interleave.as_ref().and_then(|il| il.split.as_ref()) {
                let pass = &split.pass;
                rec.stage("split", pass.kind(), &pass.accesses(&gbuffer, &receivers), |g, cb| {
                    pass.record(g, cb, set, &receivers)
                });
            }
            // The estimator's own inputs, which the upsample reads again.
            let mut estimator_reads = Vec::new();
            match &ind.estimator {
                Estimator::Gather(pass) => {
                    let samples = ind.samples.as_ref().expect("the gather has samples");
                    rec.pass(
                        "gather",
                        &[
                            &vpl_reads(receivers, SampledFragment)[..],
                            &[(&samples.offsets, SampledFragment), (&samples.lights, SampledFragment), (lit, ColorAttachment)],
                        ]
                        .concat(),
                        |g, cb| pass.record_draws(g, cb, set, &ind.draws),
                    );
                }
                Estimator::Splat(sii) => {
                    let (select, splat) = (&sii.select, &sii.splat);
                    if let Some(depth) = splat.depth_image() {
                        rec.pass(
                            "splat_depth",
                            &[(receivers[0], SampledGraphics), (receivers[1], SampledGraphics), (depth, DepthAttachment)],
                            |g, cb| splat.record_depth(g, cb, set, &ind.draws),
                        );
                    }
                    rec.pass(
                        "splat",
                        &[
                            &vpl_reads(receivers, SampledGraphics)[..],
                            &[(&select.positions, SampledGraphics)],
                            &splat.accesses(lit)[..],
                        ]
                        .concat(),
                        |g, cb| splat.record(g, cb, set, &ind.draws),
                    );
                    estimator_reads.push(&select.positions);
                }
                Estimator::Exhaustive(pass) => rec.compute_pass(
                    "exhaustive",
                    &[&vpl_reads(gbuffer, SampledCompute)[..], &[(&ind.lowres, StorageCompute)]].concat(),
                    |g, cb| pass.record(g, cb, set, &ind.lowres),
                ),
            }
            if let Some(il) = &ind.interleave {
                if let Some(m) = &il.merge {
                    let pass = &m.pass;
                    rec.stage("merge", pass.kind(), &pass.accesses(&[lit], &[&m.merged]), |g, cb| {
                        pass.record(g, cb, set, &[&m.merged])
                    });
                }
                rec.pass(
                    "discontinuity",
                    &[(gbuffer[0], SampledFragment), (gbuffer[1], SampledFragment), (&il.edges, ColorAttachment)],
                    |g, cb| il.discontinuity.record(g, cb, set),
                );
                let inputs = il.blur_inputs();
                rec.compute_pass("blur", &il.blur.accesses(&inputs), |g, cb| il.blur.record(g, cb, set, &ind.lowres));
            }
            estimator_reads.extend(ind.samples.iter().flat_map(|s| [&s.offsets, &s.lights]));
            let estimator_reads: Vec<_> = estimator_reads.into_iter().map(|i| (i, SampledCompute)).collect();
            rec.compute_pass(
                "upsample",
                &[
                    &vpl_reads(gbuffer, SampledCompute)[..],
                    &estimator_reads[..],
                    &[(&ind.lowres, SampledCompute), (&self.indirect, StorageCompute)],
                ]
                .concat(),
                |g, cb| {
                    ind.upsample.record(g, cb, set, slot);
                    // The recomputed-pixel counter's copy to the host is the
                    // upsample's cost too: timed inside its stage.
                    ind.upsample.record_readback(g, cb, slot);
                },
            );
            if let Some(v) = &ind.visibility {
                // Outside every stage, as their reset: the rays' counters,
                // after the last stage that casts them (no stage's time).
                v.record_readback(&self.gpu, cb, slot);
            }
        }
        rec.pass(
            "composite",
            &[
                (&self.direct.irradiance, SampledFragment),
                (&self.indirect, SampledFragment),
                (&self.gbuffer.albedo, SampledFragment),
                (&self.gbuffer.normal, SampledFragment),
                (&self.gbuffer.emission, SampledFragment),
                (&self.composite.final_color, ColorAttachment),
            ],
            |g, cb| self.composite.pass.record(g, cb, set),
        );
    }
}

/// The stage of light `i` of `count` for a pass drawn per light: its own
/// name for a frame of one light (SPEC §5's), `NAME.lightI` otherwise.
pub fn light_stage(name: &str, i: usize, count: usize) -> String {
    if count == 1 {
        name.to_string()
    } else {
        format!("{name}.light{i}")
    }
}
