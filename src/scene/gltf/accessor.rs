//! Accessors: component types and sizes, normalisation, strides, sparse
//! substitution and zero-filled accessors, read into floats or indices.
use super::Loader;
use crate::Result;
use gltf::accessor::{DataType, Dimensions};

/// Accessors without a buffer view are zero-filled; above this many elements
/// such an accessor is taken as corrupt rather than allocated.
const MAX_ZERO_FILLED_ELEMENTS: usize = 1 << 24;

pub(super) fn dims_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

fn dims_count(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component as f64 (exact for every glTF component type), with the
/// glTF normalisation rules applied when `normalized`.
fn read_component(b: &[u8], t: DataType, normalized: bool) -> f64 {
    match t {
        DataType::I8 => {
            let v = b[0] as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => {
            let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
            if normalized {
                v / u32::MAX as f64
            } else {
                v
            }
        }
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// Where an accessor's elements lie, checked without reading anything.
pub(super) struct AccessorLayout {
    ncomp: usize,
    ty: DataType,
    csize: usize,
    elem: usize,
    stride: usize,
    /// Elements.
    pub count: usize,
}

impl Loader<'_> {
    /// Checks an accessor's type against `dims` and its elements against
    /// its buffer view's declared length (or, without a view, the bound on
    /// zero-filled accessors): everything that needs no memory, so that
    /// check_memory can do it for every primitive before anything is read.
    pub(super) fn accessor_layout(&self, acc: &gltf::Accessor, what: &str, dims: &[Dimensions]) -> Result<AccessorLayout> {
        let label = format!("accessor {} ({what})", acc.index());
        let d = acc.dimensions();
        if !dims.contains(&d) {
            let expected: Vec<_> = dims.iter().map(|d| dims_name(*d)).collect();
            return Err(self.err(format!("{label} has type {}, expected {}", dims_name(d), expected.join(" or "))));
        }
        let ncomp = dims_count(d);
        let ty = acc.data_type();
        let csize = component_size(ty);
        let elem = csize * ncomp;
        let count = acc.count();
        let mut stride = elem;
        if let Some(view) = acc.view() {
            stride = match view.stride() {
                Some(s) if s != 0 => s,
                _ => elem,
            };
            if stride < elem {
                return Err(self.err(format!(
                    "{label} has {elem}-byte elements but buffer view {} has a byteStride of {stride}",
                    view.index()
                )));
            }
            let offset = acc.offset();
            if count > 0 {
                let end = offset as u128 + stride as u128 * (count as u128 - 1) + elem as u128;
                if end > view.length() as u128 {
                    return Err(self.err(format!(
                        "{label} reads past the end of buffer view {} (it needs bytes {offset}..{end}, the view has {})",
                        view.index(),
                        view.length()
                    )));
                }
            }
        } else if count > MAX_ZERO_FILLED_ELEMENTS {
            return Err(self.err(format!("{label} has no buffer view and an implausible count of {count}")));
        }
        Ok(AccessorLayout { ncomp, ty, csize, elem, stride, count })
    }

    /// Reads an accessor as f64 components (count × components), checking
    /// every range first. `what` names its use, e.g. "POSITION of mesh 'box'".
    fn read_accessor(&self, acc: &gltf::Accessor, what: &str, dims: &[Dimensions]) -> Result<(Vec<f64>, usize)> {
        let label = format!("accessor {} ({what})", acc.index());
        let AccessorLayout { ncomp, ty, csize, elem, stride, count } = self.accessor_layout(acc, what, dims)?;
        let normalized = acc.normalized();
        let mut out;
        if let Some(view) = acc.view() {
            let bytes = self.view_bytes(&view)?;
            let offset = acc.offset();
            out = crate::memory::try_vec(count * ncomp, &label).map_err(self.refused())?;
            for i in 0..count {
                let e = &bytes[offset + i * stride..offset + i * stride + elem];
                for c in 0..ncomp {
                    out.push(read_component(&e[c * csize..], ty, normalized));
                }
            }
        } else {
            out = crate::memory::try_filled(count * ncomp, 0.0, &label).map_err(self.refused())?;
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let idx = sparse.indices();
            let itype = match idx.index_type() {
                gltf::accessor::sparse::IndexType::U8 => DataType::U8,
                gltf::accessor::sparse::IndexType::U16 => DataType::U16,
                gltf::accessor::sparse::IndexType::U32 => DataType::U32,
            };
            let isize = component_size(itype);
            let ibytes = self.view_bytes(&idx.view())?;
            let iend = idx.offset() as u128 + n as u128 * isize as u128;
            if iend > ibytes.len() as u128 {
                return Err(
                    self.err(format!("the sparse indices of {label} read past the end of buffer view {}", idx.view().index()))
                );
            }
            let vals = sparse.values();
            let vbytes = self.view_bytes(&vals.view())?;
            let vend = vals.offset() as u128 + n as u128 * elem as u128;
            if vend > vbytes.len() as u128 {
                return Err(
                    self.err(format!("the sparse values of {label} read past the end of buffer view {}", vals.view().index()))
                );
            }
            for k in 0..n {
                let at = idx.offset() + k * isize;
                let target = read_component(&ibytes[at..at + isize], itype, false) as usize;
                if target >= count {
                    return Err(self.err(format!("sparse index {target} of {label} is out of range for its {count} elements")));
                }
                let v = &vbytes[vals.offset() + k * elem..vals.offset() + (k + 1) * elem];
                for c in 0..ncomp {
                    out[target * ncomp + c] = read_component(&v[c * csize..], ty, normalized);
                }
            }
        }
        Ok((out, ncomp))
    }

    /// Reads a float vector attribute; non-finite values are an error unless
    /// `allow_non_finite`.
    pub(super) fn read_vec<const N: usize>(
        &self,
        acc: &gltf::Accessor,
        what: &str,
        dims: Dimensions,
        allow_non_finite: bool,
    ) -> Result<Vec<[f32; N]>> {
        let (flat, ncomp) = self.read_accessor(acc, what, &[dims])?;
        debug_assert_eq!(ncomp, N);
        let mut out = crate::memory::try_vec(flat.len() / N, what).map_err(self.refused())?;
        for (i, chunk) in flat.chunks_exact(N).enumerate() {
            let mut v = [0f32; N];
            for c in 0..N {
                v[c] = chunk[c] as f32;
                if !allow_non_finite && !v[c].is_finite() {
                    return Err(self.err(format!(
                        "accessor {} ({what}) contains a non-finite value (NaN or infinity) at element {i}",
                        acc.index()
                    )));
                }
            }
            out.push(v);
        }
        Ok(out)
    }

    /// An index accessor's layout, after the checks only indices have.
    pub(super) fn index_layout(&self, acc: &gltf::Accessor, what: &str) -> Result<AccessorLayout> {
        match acc.data_type() {
            DataType::U8 | DataType::U16 | DataType::U32 => {}
            t => {
                return Err(self.err(format!(
                    "accessor {} ({what}) has component type {t:?}; indices must be unsigned integers",
                    acc.index()
                )))
            }
        }
        if acc.normalized() {
            // Normalised, every index would read as a fraction in [0, 1].
            return Err(self.err(format!("accessor {} ({what}) is normalized, which glTF forbids for indices", acc.index())));
        }
        self.accessor_layout(acc, what, &[Dimensions::Scalar])
    }

    pub(super) fn read_indices(&self, acc: &gltf::Accessor, what: &str) -> Result<Vec<u32>> {
        self.index_layout(acc, what)?;
        let (flat, _) = self.read_accessor(acc, what, &[Dimensions::Scalar])?;
        crate::memory::try_collect(flat.len(), flat.iter().map(|&v| v as u32), what).map_err(self.refused())
    }
}
