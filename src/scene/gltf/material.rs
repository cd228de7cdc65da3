//! Materials and textures: a glTF material's base colour, and the decoding
//! of its base colour image, each made once and shared by index.
use super::{Loader, Material, Texture};
use crate::scene::{Mipmaps, Sampler, Wrap};
use crate::Result;

impl Loader<'_> {
    pub(super) fn material_index(&mut self, material: &gltf::Material) -> Result<u32> {
        if let Some(&m) = self.material_map.get(&material.index()) {
            return Ok(m);
        }
        let m = match material.index() {
            None => Material::diffuse("default", [1.0; 3]),
            Some(i) => {
                let pbr = material.pbr_metallic_roughness();
                let factor = pbr.base_color_factor();
                if factor.iter().any(|v| !v.is_finite()) {
                    return Err(self.err(format!("material {i} has a non-finite baseColorFactor")));
                }
                if factor.iter().any(|v| !(0.0..=1.0).contains(v)) {
                    // An albedo above 1 reflects more than it receives.
                    return Err(
                        self.err(format!("material {i}'s baseColorFactor {factor:?} lies outside [0, 1], as glTF requires"))
                    );
                }
                let (texture, sampler) = match pbr.base_color_texture() {
                    Some(info) => (self.texture_index(&info.texture().source())?, sampler(&info.texture())),
                    None => (None, Sampler::default()),
                };
                let name = material.name().map(str::to_string).unwrap_or_else(|| format!("material {i}"));
                let alpha_cutoff = match material.alpha_mode() {
                    gltf::material::AlphaMode::Opaque => None,
                    gltf::material::AlphaMode::Mask => {
                        let cutoff = material.alpha_cutoff().unwrap_or(0.5);
                        if !(cutoff.is_finite() && cutoff >= 0.0) {
                            return Err(self.err(format!(
                                "material {i}'s alphaCutoff {} is not a finite number ≥ 0",
                                super::number(cutoff)
                            )));
                        }
                        Some(cutoff)
                    }
                    // Blending needs sorted transparent surfaces, which a
                    // G-buffer and an RSM (one surface per texel) cannot hold.
                    gltf::material::AlphaMode::Blend => {
                        self.notes.push(format!(
                            "material {i} ('{name}') has alphaMode BLEND, rendered as MASK with alphaCutoff 0.5 (one surface per pixel and RSM texel)"
                        ));
                        Some(0.5)
                    }
                };
                let (emissive, emissive_texture) = self.emission(material, i, &name, texture)?;
                Material {
                    name,
                    base_color_factor: factor,
                    base_color_texture: texture,
                    sampler,
                    alpha_cutoff,
                    emissive,
                    emissive_texture,
                    double_sided: material.double_sided(),
                }
            }
        };
        let index = self.materials.len() as u32;
        self.materials.push(m);
        self.triangles.push(Vec::new());
        self.material_map.insert(material.index(), index);
        Ok(index)
    }

    /// Material `i`'s emitted radiance (W/(m²·sr), the file's cd/m²):
    /// emissiveFactor × KHR_materials_emissive_strength, and its
    /// emissiveTexture where it can be read at the coordinates the base
    /// colour's texture uses (`base_texture`; its set and transform).
    /// Elsewhere the texture's mean colour multiplies the factor, which a
    /// note says: the scene keeps one set of texture coordinates.
    fn emission(
        &mut self,
        material: &gltf::Material,
        i: usize,
        name: &str,
        base_texture: Option<u32>,
    ) -> Result<([f32; 3], Option<u32>)> {
        let factor = material.emissive_factor();
        let strength = material.emissive_strength().unwrap_or(1.0);
        if !factor.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(self.err(format!("material {i}'s emissiveFactor {factor:?} is not finite and ≥ 0")));
        }
        if !(strength.is_finite() && strength >= 0.0) {
            return Err(self.err(format!(
                "material {i}'s KHR_materials_emissive_strength {} is not a finite number ≥ 0",
                super::number(strength)
            )));
        }
        let mut radiance = factor.map(|c| c * strength);
        if !radiance.iter().all(|v| v.is_finite()) {
            return Err(self.err(format!("material {i}'s emission (emissiveFactor × strength {strength}) overflows f32")));
        }
        let Some(info) = material.emissive_texture() else { return Ok((radiance, None)) };
        if radiance.iter().all(|&c| c == 0.0) {
            return Ok((radiance, None));
        }
        let Some(texture) = self.texture_index(&info.texture().source())? else { return Ok((radiance, None)) };
        // Which coordinates the base colour's texture reads (or, without
        // one, the emissive texture: base_color_coordinates falls back to it).
        let same_coordinates = match material.pbr_metallic_roughness().base_color_texture() {
            None => true,
            Some(base) => {
                let transform =
                    |t: Option<gltf::texture::TextureTransform>| t.map(|t| (t.offset(), t.rotation(), t.scale(), t.tex_coord()));
                base.tex_coord() == info.tex_coord() && transform(base.texture_transform()) == transform(info.texture_transform())
            }
        };
        if same_coordinates && (base_texture.is_some() || material.pbr_metallic_roughness().base_color_texture().is_none()) {
            return Ok((radiance, Some(texture)));
        }
        let mean = mean_linear_color(&self.textures[texture as usize]);
        for (c, m) in radiance.iter_mut().zip(mean) {
            *c *= m;
        }
        self.notes.push(format!(
            "material {i} ('{name}') reads its emissiveTexture at other coordinates than its base colour's: its emission is the texture's mean colour times emissiveFactor"
        ));
        Ok((radiance, None))
    }

    /// The scene texture of `image`, or None where it cannot be decoded
    /// (a KTX2 or WebP image, say): its materials then use their factor
    /// alone, which a note says.
    fn texture_index(&mut self, image: &gltf::Image) -> Result<Option<u32>> {
        let i = image.index();
        if let Some(&t) = self.texture_map.get(&i) {
            return Ok(t);
        }
        let what = match image.name() {
            Some(n) => format!("image {i} ('{n}')"),
            None => format!("image {i}"),
        };
        let (bytes, uri_name) = match image.source() {
            gltf::image::Source::View { view, .. } => (self.view_bytes(&view)?.to_vec(), None),
            gltf::image::Source::Uri { uri, .. } => {
                let short = if uri.starts_with("data:") { None } else { Some(uri.to_string()) };
                (self.read_uri(uri, &what, crate::input::MAX_FILE_BYTES)?, short)
            }
        };
        // The image's size from its header, before it is decoded: decoded
        // (up to 8 bytes a pixel, 16-bit RGBA), as RGBA8, and on the GPU
        // with its mip chain and staging (4 · 4/3 + 4).
        let header = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .ok()
            .and_then(|r| r.into_dimensions().ok());
        if let Some((w, h)) = header {
            let need = w as u64 * h as u64 * (8 + 4 + 6 + 4);
            crate::memory::check(&format!("{what}, {w}x{h} pixels,"), need).map_err(self.refused())?;
        }
        let decoded = match image::load_from_memory(&bytes) {
            Ok(d) => d,
            Err(e) => {
                self.notes.push(format!(
                    "{what} cannot be decoded as a PNG or JPEG image ({e}); the materials using it have their baseColorFactor alone"
                ));
                self.texture_map.insert(i, None);
                return Ok(None);
            }
        };
        let rgba = decoded.to_rgba8();
        let texture = Texture {
            name: image.name().map(str::to_string).or(uri_name).unwrap_or_else(|| format!("image {i}")),
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        };
        let index = self.textures.len() as u32;
        self.textures.push(texture);
        self.texture_map.insert(i, Some(index));
        Ok(Some(index))
    }

    /// The texture coordinate set `material`'s base colour texture reads
    /// (0 without one) and its KHR_texture_transform, if any, as the affine
    /// map (a, b, c, d, e, f) of mesh.rs's `VertexSources::uv_transform`:
    /// the extension's translation × rotation × scale.
    /// Without a base colour texture, the emissive texture's (`emission`
    /// reads it there).
    pub(super) fn base_color_coordinates(&self, material: &gltf::Material) -> Result<(u32, Option<[f32; 6]>)> {
        let info = match material.pbr_metallic_roughness().base_color_texture() {
            Some(base) => base,
            None => match material.emissive_texture() {
                Some(emissive) => emissive,
                None => return Ok((0, None)),
            },
        };
        let Some(transform) = info.texture_transform() else { return Ok((info.tex_coord(), None)) };
        let ([ox, oy], rotation, [sx, sy]) = (transform.offset(), transform.rotation(), transform.scale());
        if ![ox, oy, rotation, sx, sy].iter().all(|v| v.is_finite()) {
            let which = material.index().map_or("the default material".to_string(), |i| format!("material {i}"));
            return Err(self.err(format!("{which}'s KHR_texture_transform has a non-finite offset, rotation or scale")));
        }
        let (sin, cos) = rotation.sin_cos();
        let map = [cos * sx, sin * sy, -sin * sx, cos * sy, ox, oy];
        Ok((transform.tex_coord().unwrap_or(info.tex_coord()), Some(map)))
    }

    /// Adds `note` to the scene's notes unless an equal one is there.
    pub(super) fn note_once(&mut self, note: String) {
        if !self.notes.contains(&note) {
            self.notes.push(note);
        }
    }
}

/// A texture's mean linear colour (its texels sRGB-decoded).
pub fn mean_linear_color(t: &Texture) -> [f32; 3] {
    let decode = Texture::srgb_to_linear;
    let mut sum = [0.0f64; 3];
    for px in t.rgba8.chunks_exact(4) {
        for k in 0..3 {
            sum[k] += decode(px[k]);
        }
    }
    let n = (t.rgba8.len() / 4).max(1) as f64;
    sum.map(|s| (s / n) as f32)
}

/// The glTF sampler of `texture`, as the passes sample it.
fn sampler(texture: &gltf::Texture) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let s = texture.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    };
    let (min_nearest, mipmaps) = match s.min_filter() {
        None | Some(MinFilter::LinearMipmapLinear) => (false, Mipmaps::Linear),
        Some(MinFilter::Nearest) => (true, Mipmaps::None),
        Some(MinFilter::Linear) => (false, Mipmaps::None),
        Some(MinFilter::NearestMipmapNearest) => (true, Mipmaps::Nearest),
        Some(MinFilter::LinearMipmapNearest) => (false, Mipmaps::Nearest),
        Some(MinFilter::NearestMipmapLinear) => (true, Mipmaps::Linear),
    };
    Sampler {
        wrap_s: wrap(s.wrap_s()),
        wrap_t: wrap(s.wrap_t()),
        mag_nearest: s.mag_filter() == Some(MagFilter::Nearest),
        min_nearest,
        mipmaps,
    }
}
