//! Recording a frame: every pass goes through `Recorder::pass`, which opens
//! the pass's debug label and timestamp/statistics scope, records the
//! barriers its declared image uses need, records the pass, and closes both.
//! Stage names (SPEC §5) are given once, here, and nowhere numbered.
use crate::vk::{Access, Gpu, Image, Profiler, StageKind};
use ash::vk;
use std::ffi::CString;

pub struct Recorder<'a> {
    pub gpu: &'a Gpu,
    pub cb: vk::CommandBuffer,
    profiler: &'a mut Profiler,
}

/// Opens a debug-utils label (shown by RenderDoc and validation messages).
pub fn begin_label(gpu: &Gpu, cb: vk::CommandBuffer, name: &str) {
    let name = CString::new(name).unwrap_or_default();
    let label = vk::DebugUtilsLabelEXT::default().label_name(&name).color([0.4, 0.7, 1.0, 1.0]);
    unsafe { gpu.debug.cmd_begin_debug_utils_label(cb, &label) };
}

pub fn end_label(gpu: &Gpu, cb: vk::CommandBuffer) {
    unsafe { gpu.debug.cmd_end_debug_utils_label(cb) };
}

/// Records `body` for each of one light's `layers` of a map: one layer,
/// or six cube faces, each under a label `PASS.face+x` … `PASS.face-z`.
pub fn for_each_layer(gpu: &Gpu, cb: vk::CommandBuffer, pass: &str, layers: std::ops::Range<u32>, mut body: impl FnMut(u32)) {
    let cube = layers.len() > 1;
    for layer in layers.clone() {
        if cube {
            begin_label(gpu, cb, &format!("{pass}.face{}", crate::view::CUBE_FACE_NAMES[(layer - layers.start) as usize]));
        }
        body(layer);
        if cube {
            end_label(gpu, cb);
        }
    }
}

impl<'a> Recorder<'a> {
    pub fn new(gpu: &'a Gpu, cb: vk::CommandBuffer, profiler: &'a mut Profiler) -> Self {
        Recorder { gpu, cb, profiler }
    }

    /// Records one graphics stage named `name` that uses `images` as declared.
    pub fn pass(&mut self, name: &str, images: &[(&Image, Access)], body: impl FnOnce(&Gpu, vk::CommandBuffer)) {
        self.stage(name, StageKind::Graphics, images, body)
    }

    /// Records one compute stage.
    pub fn compute_pass(&mut self, name: &str, images: &[(&Image, Access)], body: impl FnOnce(&Gpu, vk::CommandBuffer)) {
        self.stage(name, StageKind::Compute, images, body)
    }

    /// Records one stage of `kind` (for passes whose kind is chosen at run time).
    pub fn stage(
        &mut self,
        name: &str,
        kind: StageKind,
        images: &[(&Image, Access)],
        body: impl FnOnce(&Gpu, vk::CommandBuffer),
    ) {
        begin_label(self.gpu, self.cb, name);
        let scope = self.profiler.begin_stage(self.cb, name, kind);
        for (image, access) in images {
            image.transition(self.cb, *access);
        }
        body(self.gpu, self.cb);
        self.profiler.end_stage(self.cb, scope);
        end_label(self.gpu, self.cb);
    }
}
