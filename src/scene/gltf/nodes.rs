//! The node hierarchy: the scene's roots, world transforms, and the cameras
//! and lights found on nodes (meshes are handed to mesh.rs). A node hidden
//! by KHR_node_visibility hides its meshes and lights and those of every
//! node below it; its cameras stay (as the extension says).
use super::mesh::PrimitiveShape;
use super::{Camera, Light, Loader};
use crate::memory::try_vec;
use crate::Result;
use glam::{Mat4, Quat, Vec3};
use std::collections::HashMap;

impl<'a> Loader<'a> {
    fn roots(&self) -> Vec<gltf::Node<'a>> {
        if let Some(scene) = self.doc.default_scene().or_else(|| self.doc.scenes().next()) {
            return scene.nodes().collect();
        }
        let mut is_child = vec![false; self.doc.nodes().len()];
        for node in self.doc.nodes() {
            for child in node.children() {
                is_child[child.index()] = true;
            }
        }
        self.doc.nodes().filter(|n| !is_child[n.index()]).collect()
    }

    /// Checks every primitive of every mesh instance in what needs no
    /// memory (primitive_shape), then refuses, before any buffer is read, a
    /// scene whose flattened world-space copy would not fit in what this
    /// process may use (a mesh instanced 2,000 times once aborted on a
    /// failed allocation), and records how much the loader will hold so
    /// that it can reserve it once.
    pub(super) fn check_memory(&mut self) -> Result<()> {
        let mut shapes: HashMap<usize, Vec<(Option<usize>, PrimitiveShape)>> = HashMap::new();
        let mut seen = vec![false; self.doc.nodes().len()];
        let mut stack: Vec<gltf::Node> = self.roots().into_iter().rev().collect();
        let (mut vertices, mut indices, mut instances, mut colored) = (0u64, 0u64, 0u64, false);
        let mut per_material: HashMap<Option<usize>, u64> = HashMap::new();
        // The most one primitive holds while it is read: its accessors as
        // f64, file and world positions, normals as read and generated (80
        // bytes a vertex), and its indices as f64, u32 and unrolled (16).
        let mut transient = 0u64;
        while let Some(node) = stack.pop() {
            if std::mem::replace(&mut seen[node.index()], true) {
                continue; // walk refuses a node reached twice
            }
            if matches!(self.node_visible(&node), Ok(false)) {
                continue; // hidden with everything below it
            }
            if let Some(mesh) = node.mesh() {
                instances += 1;
                if let std::collections::hash_map::Entry::Vacant(entry) = shapes.entry(mesh.index()) {
                    let n = mesh.primitives().len();
                    let mut list = Vec::with_capacity(n);
                    for p in mesh.primitives() {
                        let label = super::mesh::mesh_label(&mesh, p.index(), n);
                        list.push((p.material().index(), self.primitive_shape(&p, &label)?));
                    }
                    entry.insert(list);
                }
                for (material, s) in &shapes[&mesh.index()] {
                    vertices += s.vertices as u64;
                    indices += s.indices as u64;
                    colored |= s.colored;
                    *per_material.entry(*material).or_default() += s.indices as u64;
                    transient = transient.max(80 * s.vertices as u64 + 16 * s.indices as u64);
                }
            }
            let children: Vec<_> = node.children().collect();
            stack.extend(children.into_iter().rev());
        }
        // Held while loading: the buffers as read, per vertex a position,
        // normal and uv (32 bytes; a colour, 8 more: once one primitive has
        // colours, every vertex does), per index 4 in its material's list,
        // and 4 more while finish joins the lists. Then GpuScene::new holds
        // the scene and its device copy (host memory on a CPU device) and,
        // at its peak, either the interleaved attributes (20 bytes a
        // vertex) with their staging and device copy after the positions'
        // device copy, or the indices' staging and device copy. Measured on
        // lavapipe, 39.2M vertices and 203M indices: 3.18 GB at the
        // loader's peak and 5.19 GB at the upload's, with about 0.25 GB of
        // Vulkan's own; this gives 2.88 and 4.95 GB.
        let colors = if colored { 8 } else { 0 };
        let buffers: u64 = self.doc.buffers().map(|b| b.length() as u64).sum();
        let scene = (32 + colors) * vertices + 4 * indices;
        let load = buffers + scene + transient.max(4 * indices);
        let upload = scene + (72 * vertices).max(32 * vertices + 8 * indices) + 2 * colors * vertices;
        let what = format!(
            "the scene, flattened to {vertices} vertices and {indices} indices in {instances} mesh instances, to load and upload to the GPU"
        );
        crate::memory::check(&what, load.max(upload)).map_err(self.refused())?;
        self.expected_vertices = usize::try_from(vertices).unwrap_or(usize::MAX);
        self.expected_indices = per_material.into_iter().map(|(m, n)| (m, usize::try_from(n).unwrap_or(usize::MAX))).collect();
        let v = self.expected_vertices;
        let what = "the scene's vertices";
        let (positions, normals, uvs) = (try_vec(v, what), try_vec(v, what), try_vec(v, what));
        let refused = self.refused();
        (self.positions, self.normals, self.uvs) =
            (positions.map_err(refused)?, normals.map_err(refused)?, uvs.map_err(refused)?);
        Ok(())
    }

    pub(super) fn walk(&mut self) -> Result<()> {
        let doc = self.doc;
        let roots = self.roots();
        let mut visited = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4, bool)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY, true)).collect();
        let mut hidden = 0usize;
        while let Some((node, parent, parent_visible)) = stack.pop() {
            let i = node.index();
            if visited[i] {
                return Err(self.err(format!(
                    "node {i} is reached twice in the node hierarchy (a node may have only one parent, and no cycles)"
                )));
            }
            visited[i] = true;
            let local = match node.transform() {
                gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                    let q = Quat::from_array(rotation);
                    let q = if q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
                    Mat4::from_scale_rotation_translation(scale.into(), q, translation.into())
                }
            };
            let world = parent * local;
            if !world.is_finite() {
                return Err(self.err(format!("node {} has a non-finite transform", node_label(&node))));
            }
            let visible = parent_visible && self.node_visible(&node)?;
            if let Some(camera) = node.camera() {
                self.add_camera(&node, &camera, &world)?;
            }
            if !visible {
                hidden += (node.mesh().is_some() || node.light().is_some()) as usize;
            } else {
                if let Some(light) = node.light() {
                    self.add_light(&node, &light, &world)?;
                }
                if let Some(mesh) = node.mesh() {
                    self.add_mesh(&mesh, &world)?;
                }
            }
            let children: Vec<_> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, world, visible));
            }
        }
        self.hidden_nodes = hidden;
        if hidden > 0 {
            let nodes = if hidden == 1 { "node with a mesh or a light is" } else { "nodes with a mesh or a light are" };
            self.notes.push(format!(
                "{hidden} {nodes} hidden by KHR_node_visibility (visible: false on them or above) and not rendered"
            ));
        }
        Ok(())
    }

    /// KHR_node_visibility's `visible` of `node` (default true).
    fn node_visible(&self, node: &gltf::Node) -> Result<bool> {
        let Some(ext) = node.extension_value("KHR_node_visibility") else { return Ok(true) };
        match ext.get("visible") {
            None => Ok(true),
            Some(serde_json::Value::Bool(v)) => Ok(*v),
            Some(other) => {
                Err(self.err(format!("node {}'s KHR_node_visibility.visible is {other}, not a boolean", node_label(node))))
            }
        }
    }

    fn add_camera(&mut self, node: &gltf::Node, camera: &gltf::Camera, world: &Mat4) -> Result<()> {
        let name = camera.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", camera.index()));
        match camera.projection() {
            gltf::camera::Projection::Orthographic(_) => {
                if self.ignored_ortho.is_none() {
                    self.ignored_ortho = Some(name);
                }
            }
            gltf::camera::Projection::Perspective(p) => {
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(
                        self.err(format!("camera {name} has a vertical field of view of {yfov} radians (it must lie in (0, π))"))
                    );
                }
                let eye = world.transform_point3(Vec3::ZERO);
                let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                let mut up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                if forward == Vec3::ZERO {
                    return Err(self.err(format!(
                        "camera {name} on node {} has a degenerate transform (no view direction)",
                        node_label(node)
                    )));
                }
                if up == Vec3::ZERO || up.cross(forward).length() < 1e-4 {
                    up = if forward.y.abs() < 0.99 { Vec3::Y } else { Vec3::Z };
                }
                let label = camera.name().map(str::to_string).unwrap_or_else(|| format!("camera {}", camera.index()));
                self.cameras.push((label, Camera { eye, target: eye + forward, up, yfov }));
            }
        }
        Ok(())
    }

    fn add_light(&mut self, node: &gltf::Node, light: &gltf::khr_lights_punctual::Light, world: &Mat4) -> Result<()> {
        use gltf::khr_lights_punctual::Kind;
        let name = light.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", light.index()));
        let power = Vec3::from(light.color()) * light.intensity();
        if !power.is_finite() || power.min_element() < 0.0 {
            let [r, g, b] = power.to_array().map(super::number);
            return Err(self.err(format!("light {name} has a negative or non-finite colour × intensity [{r}, {g}, {b}]")));
        }
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let needs_direction = !matches!(light.kind(), Kind::Point);
        if needs_direction && direction == Vec3::ZERO {
            return Err(self.err(format!("light {name} on node {} has a degenerate transform (no direction)", node_label(node))));
        }
        self.light_names.push(light.name().map(str::to_string).unwrap_or_else(|| format!("light {}", light.index())));
        self.lights.push(match light.kind() {
            Kind::Directional => Light::Directional { direction, irradiance: power },
            Kind::Point => Light::Point { position, intensity: power },
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                let (inner, outer) = (inner_cone_angle, outer_cone_angle);
                if !(outer > 0.0 && outer <= std::f32::consts::FRAC_PI_2 + 1e-6 && inner >= 0.0 && inner <= outer) {
                    return Err(self.err(format!(
                        "spot light {name} has cone angles inner {inner} and outer {outer} radians (need 0 ≤ inner ≤ outer ≤ π/2, outer > 0)"
                    )));
                }
                Light::Spot { position, direction, intensity: power, inner_cone: inner, outer_cone: outer }
            }
        });
        Ok(())
    }
}

fn node_label(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("{} ('{n}')", node.index()),
        None => node.index().to_string(),
    }
}
