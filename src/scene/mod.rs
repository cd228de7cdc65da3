//! Scenes: the built-in Cornell box and corner, and glTF 2.0 files, all
//! flattened into one world-space triangle list. Only the attributes the passes
//! read are kept: position, normal, the base colour texture's coordinates (its
//! KHR_texture_transform applied) and, where a file has them, COLOR_0.
use glam::Vec3;
use std::path::Path;

pub mod builtin;
pub mod emitters;
pub mod export;
pub mod gltf;
pub mod info;
pub mod overrides;

pub use overrides::{parse_camera, parse_point, parse_spot, parse_sun};

/// One draw: a contiguous index range sharing a material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Draw {
    pub first_index: u32,
    pub index_count: u32,
    pub material: u32,
}

/// How a texture coordinate outside [0, 1] wraps (glTF sampler wrapS/wrapT).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// Between mip levels (glTF's minFilter names it with the in-level filter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Mipmaps {
    /// Level 0 only (minFilter NEAREST or LINEAR).
    None,
    Nearest,
    #[default]
    Linear,
}

/// A base colour texture's sampler (glTF `samplers`). The default, where a
/// file names none or leaves a filter out: repeat, linear, linear mipmaps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    /// magFilter NEAREST.
    pub mag_nearest: bool,
    /// minFilter NEAREST, NEAREST_MIPMAP_*.
    pub min_nearest: bool,
    pub mipmaps: Mipmaps,
}

/// Lambertian material: albedo = base_color_factor × texture (sRGB-decoded)
/// × the vertex colour (COLOR_0, white where a scene has none).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA.
    pub base_color_factor: [f32; 4],
    /// Index into `Scene::textures`.
    pub base_color_texture: Option<u32>,
    /// How `base_color_texture` is sampled.
    pub sampler: Sampler,
    /// glTF alphaMode MASK: fragments whose alpha (factor × texture) is
    /// below this are not surface, in the G-buffer, the shadow map and the
    /// RSM. None: opaque.
    pub alpha_cutoff: Option<f32>,
    /// Emitted radiance, W/(m²·sr) (SPEC §3; a glTF file's cd/m², the
    /// photometric scale of its punctual lights): emissiveFactor ×
    /// KHR_materials_emissive_strength. Zero: the material emits nothing.
    pub emissive: [f32; 3],
    /// × this texture (sRGB-decoded), read at the base colour's coordinates.
    pub emissive_texture: Option<u32>,
    /// glTF doubleSided: it emits from both sides; otherwise from the side
    /// its triangles' winding faces (counter-clockwise seen from the front).
    pub double_sided: bool,
}

impl Material {
    /// A Lambertian material of linear RGB `albedo` that emits nothing.
    pub fn diffuse(name: &str, albedo: [f32; 3]) -> Material {
        Material {
            name: name.into(),
            base_color_factor: [albedo[0], albedo[1], albedo[2], 1.0],
            base_color_texture: None,
            sampler: Sampler::default(),
            alpha_cutoff: None,
            emissive: [0.0; 3],
            emissive_texture: None,
            double_sided: false,
        }
    }

    /// Whether it emits light.
    pub fn is_emissive(&self) -> bool {
        self.emissive.iter().any(|&c| c > 0.0)
    }

    /// How many sides emit: 1, or 2 where it is double-sided.
    pub fn emitting_sides(&self) -> u32 {
        1 + self.double_sided as u32
    }

    /// The cutoff the passes' push constants carry: alpha below it is cut
    /// (-1 for opaque materials: no alpha is below it).
    pub fn shader_alpha_cutoff(&self) -> f32 {
        self.alpha_cutoff.unwrap_or(-1.0)
    }
}

/// An 8-bit RGBA texture whose colour channels are sRGB-encoded (glTF
/// baseColorTexture); the GPU decodes them.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

impl Texture {
    /// An sRGB-encoded 8-bit channel as a linear value in [0, 1].
    pub fn srgb_to_linear(c: u8) -> f64 {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }
}

/// Light sources, with the radiometric meaning of SPEC §3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// `irradiance` (intensity × colour) on a surface facing the light;
    /// `direction` is the unit direction the light travels.
    Directional { direction: Vec3, irradiance: Vec3 },
    /// Radiant intensity (per steradian) along `direction` (unit), with the
    /// glTF cone falloff between `inner_cone` and `outer_cone` (radians).
    Spot { position: Vec3, direction: Vec3, intensity: Vec3, inner_cone: f32, outer_cone: f32 },
    /// Isotropic radiant intensity.
    Point { position: Vec3, intensity: Vec3 },
    /// A point of an emissive surface standing for a patch of it
    /// (`emitters::patch_lights`): radiant intensity `intensity`·cosθ about
    /// its unit `normal` (the emitting side), or `intensity`·|cosθ| on both
    /// sides where `two_sided`.
    Patch { position: Vec3, normal: Vec3, intensity: Vec3, two_sided: bool },
}

/// A perspective camera. `yfov` is the vertical field of view in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub yfov: f32,
}

impl Light {
    /// The light as timings.json and `vplab info --export` record it (the
    /// units above; cone half-angles in degrees).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        match *self {
            Light::Directional { direction, irradiance } => {
                json!({"type": "directional", "direction": direction.to_array(), "irradiance": irradiance.to_array()})
            }
            Light::Spot { position, direction, intensity, inner_cone, outer_cone } => json!({
                "type": "spot", "position": position.to_array(), "direction": direction.to_array(),
                "intensity": intensity.to_array(), "inner_cone_deg": inner_cone.to_degrees(), "outer_cone_deg": outer_cone.to_degrees(),
            }),
            Light::Point { position, intensity } => {
                json!({"type": "point", "position": position.to_array(), "intensity": intensity.to_array()})
            }
            Light::Patch { position, normal, intensity, two_sided } => json!({
                "type": "patch", "position": position.to_array(), "normal": normal.to_array(),
                "intensity": intensity.to_array(), "two_sided": two_sided,
            }),
        }
    }
}

impl Camera {
    /// The camera as timings.json and `vplab info --export` record it.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "eye": self.eye.to_array(), "target": self.target.to_array(), "up": self.up.to_array(), "yfov_deg": self.yfov.to_degrees(),
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn empty() -> Self {
        Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) }
    }
    pub fn from_points(points: &[[f32; 3]]) -> Self {
        let mut b = Aabb::empty();
        for p in points {
            b.min = b.min.min(Vec3::from(*p));
            b.max = b.max.max(Vec3::from(*p));
        }
        b
    }
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
    /// Length of the diagonal: the scene's scale for offsets and clamps.
    pub fn diagonal(&self) -> f32 {
        self.extent().length()
    }
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }
}

/// The largest world coordinate a scene may have (m): squared distances
/// (up to 4·3·MAX²) and triangle areas stay far inside f32's range, where
/// a node scaled by 1e19 once rendered black with exit 0.
pub const MAX_COORDINATE: f32 = 1e15;

/// A scene flattened to world space. Invariants (checked by `validate`):
/// `positions`, `normals` and `uvs` have the same length, `colors` that
/// length or none; every index is in
/// range; `draws` cover `indices` without overlap; normals are unit length;
/// every value is finite.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    /// Linear RGBA vertex colours (COLOR_0) as 16-bit unorm, multiplying the
    /// base colour; empty where no primitive has any (the GPU then reads
    /// one white colour for every vertex, storing none).
    pub colors: Vec<[u16; 4]>,
    pub indices: Vec<u32>,
    pub draws: Vec<Draw>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub lights: Vec<Light>,
    /// Each light's name (the file's, else "light N"), as `lights`.
    pub light_names: Vec<String>,
    /// Every perspective camera, in node order, with its name (the file's,
    /// else "camera N").
    pub cameras: Vec<(String, Camera)>,
    pub bounds: Aabb,
    /// What the loader approximated or ignored, one sentence each (also
    /// printed as notes when the scene loads).
    pub notes: Vec<String>,
}

impl Scene {
    /// The first of `cameras`: the one rendered unless another is chosen.
    pub fn camera(&self) -> Option<Camera> {
        self.cameras.first().map(|c| c.1)
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The unit the G-buffer holds emitted radiance in: the largest channel
    /// of any material's emission (W/(m²·sr)), 1 where none emits.
    pub fn emission_unit(&self) -> f32 {
        let max = self.materials.iter().flat_map(|m| m.emissive).fold(0.0f32, f32::max);
        if max > 0.0 {
            max
        } else {
            1.0
        }
    }

    /// The total area of the scene's triangles, m² (one side each).
    pub fn surface_area(&self) -> f64 {
        let p = |i: u32| glam::DVec3::from(self.positions[i as usize].map(|c| c as f64));
        self.indices.chunks_exact(3).map(|t| 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length()).sum()
    }

    /// Checks the invariants stated on [`Scene`], plus that draws and
    /// materials reference existing materials and textures, and that each
    /// texture holds width × height RGBA8 texels. Returns the first broken
    /// one as a sentence.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.normals.len() != n || self.uvs.len() != n {
            return Err(format!("{} positions, {} normals and {} uvs: the counts differ", n, self.normals.len(), self.uvs.len()));
        }
        if !self.colors.is_empty() && self.colors.len() != n {
            return Err(format!("{n} positions but {} colours", self.colors.len()));
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!("{} indices is not a multiple of 3", self.indices.len()));
        }
        if let Some((i, v)) = self.indices.iter().enumerate().find(|(_, &v)| v as usize >= n) {
            return Err(format!("index {i} is {v}, out of range for {n} vertices"));
        }
        let mut covered = 0u64;
        for (d, draw) in self.draws.iter().enumerate() {
            if draw.first_index as u64 != covered {
                return Err(format!("draw {d} starts at index {}, expected {covered}", draw.first_index));
            }
            if !draw.index_count.is_multiple_of(3) {
                return Err(format!("draw {d} has {} indices, not a multiple of 3", draw.index_count));
            }
            if draw.material as usize >= self.materials.len() {
                return Err(format!("draw {d} uses material {}, but there are {}", draw.material, self.materials.len()));
            }
            covered += draw.index_count as u64;
        }
        if covered != self.indices.len() as u64 {
            return Err(format!("the draws cover {covered} of {} indices", self.indices.len()));
        }
        for (m, material) in self.materials.iter().enumerate() {
            if material.base_color_factor.iter().any(|v| !v.is_finite()) {
                return Err(format!("material {m} has a non-finite base colour factor"));
            }
            if material.emissive.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(format!("material {m}'s emission {:?} is not finite and ≥ 0", material.emissive));
            }
            if let Some(t) = material.emissive_texture.filter(|&t| t as usize >= self.textures.len()) {
                return Err(format!("material {m} emits through texture {t}, but there are {}", self.textures.len()));
            }
            if let Some(t) = material.base_color_texture {
                if t as usize >= self.textures.len() {
                    return Err(format!("material {m} uses texture {t}, but there are {}", self.textures.len()));
                }
            }
        }
        for (t, texture) in self.textures.iter().enumerate() {
            if texture.rgba8.len() as u64 != texture.width as u64 * texture.height as u64 * 4 {
                return Err(format!(
                    "texture {t} is {}x{} but holds {} bytes",
                    texture.width,
                    texture.height,
                    texture.rgba8.len()
                ));
            }
        }
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        if let Some(i) = self.positions.iter().position(|p| !finite(p)) {
            return Err(format!("position {i} is not finite"));
        }
        if let Some(i) = self.uvs.iter().position(|p| !finite(p)) {
            return Err(format!("uv {i} is not finite"));
        }
        if let Some(i) = self.normals.iter().position(|v| !finite(v) || (Vec3::from(*v).length() - 1.0).abs() > 1e-3) {
            return Err(format!("normal {i} ({:?}) is not unit length", self.normals[i]));
        }
        Ok(())
    }

    /// The names of the built-in scenes (any other `--scene` is a path).
    pub const BUILTIN: [&str; 3] = ["cornell", "corner", "cornell-lights"];

    /// Loads `cornell`, `corner`, `cornell-lights` or a .gltf/.glb path.
    pub fn load(spec: &str) -> crate::Result<Scene> {
        match spec {
            "cornell" => Ok(builtin::cornell_box()),
            "cornell-lights" => Ok(builtin::cornell_box_lights()),
            "corner" => Ok(builtin::corner()),
            path => gltf::load(Path::new(path)),
        }
    }

    /// A camera framing the whole scene: looking at the bounds' centre from
    /// the -z side (glTF's front), slightly above, with the bounding sphere
    /// filling the vertical field of view.
    pub fn auto_camera(&self) -> Camera {
        let yfov = 45f32.to_radians();
        let center = self.bounds.center();
        let radius = (self.bounds.diagonal() * 0.5).max(1e-6);
        let dist = radius / (yfov * 0.5).sin();
        let dir = Vec3::new(0.0, 0.35, 1.0).normalize();
        Camera { eye: center + dir * dist, target: center, up: Vec3::Y, yfov }
    }

    /// The light to render with: the first light of the scene, or a stated
    /// default sun (from above, slightly from the front-left).
    pub fn default_light() -> Light {
        Light::Directional { direction: Vec3::new(0.3, -1.0, -0.4).normalize(), irradiance: Vec3::splat(3.0) }
    }
}
