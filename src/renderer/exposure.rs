//! final.png's exposure: fixed, or measured from the last frame's direct
//! light and applied by compositing again.
use super::Renderer;
use crate::vk::{one_shot, Access};
use crate::Result;

impl Renderer {
    /// Sets the exposure of final.png from the next frame on. Call between
    /// `render` calls only: no frame may be in flight.
    pub fn set_exposure(&mut self, exposure: f32) {
        self.settings.exposure = exposure;
        self.uniforms.exposure = exposure;
        self.frames.write_all(&self.uniforms, &self.frame_lights);
    }

    /// After `render`: sets the exposure that maps the 95th percentile of
    /// directly lit outgoing radiance (luminance) to 0.8 (1 when nothing is
    /// lit), and composites the last frame again with it; returns it.
    pub fn auto_expose(&mut self) -> Result<f32> {
        let o = self.read_back()?;
        let mut lum: Vec<f32> = (0..(o.width * o.height) as usize)
            .map(|i| {
                let c = |k: usize| o.albedo[3 * i + k] * o.direct[3 * i + k] / std::f32::consts::PI;
                0.2126 * c(0) + 0.7152 * c(1) + 0.0722 * c(2)
            })
            .filter(|&l| l > 0.0 && l.is_finite())
            .collect();
        let exposure = if lum.is_empty() {
            1.0
        } else {
            lum.sort_by(f32::total_cmp);
            0.8 / lum[(lum.len() - 1) * 95 / 100]
        };
        self.set_exposure(exposure);
        self.recomposite()?;
        Ok(exposure)
    }

    /// Runs the composite pass alone on the images of the last frame.
    fn recomposite(&self) -> Result<()> {
        let gpu = &self.gpu;
        one_shot(gpu, "recomposite", |cb| {
            crate::frame::begin_label(gpu, cb, "composite");
            for image in
                [&self.direct.irradiance, &self.indirect, &self.gbuffer.albedo, &self.gbuffer.normal, &self.gbuffer.emission]
            {
                image.transition(cb, Access::SampledFragment);
            }
            self.composite.final_color.transition(cb, Access::ColorAttachment);
            self.composite.pass.record(gpu, cb, self.frames.set(0));
            crate::frame::end_label(gpu, cb);
        })
    }
}
