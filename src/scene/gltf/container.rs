//! The file container and its URIs: the .glb chunks, relative and data: URIs,
//! the buffers and the byte ranges of buffer views.
use super::Loader;
use crate::Result;

/// Splits a binary glTF into its JSON chunk and optional BIN chunk.
pub(super) fn split_glb(data: &[u8]) -> std::result::Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| u32::from_le_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]]) as usize;
    if data.len() < 12 {
        return Err(format!("truncated binary glTF: the file has {} bytes, fewer than the 12-byte header", data.len()));
    }
    let version = u32_at(4);
    if version != 2 {
        return Err(format!("binary glTF version {version} is not supported (only version 2)"));
    }
    let total = u32_at(8);
    if total > data.len() {
        return Err(format!("truncated binary glTF: the header declares {total} bytes but the file has only {}", data.len()));
    }
    if total < 20 {
        return Err(format!("corrupt binary glTF: the header declares a total length of {total} bytes"));
    }
    let data = &data[..total];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < data.len() {
        if data.len() - at < 8 {
            return Err(format!("truncated binary glTF: incomplete chunk header at byte {at}"));
        }
        let len = u32_at(at);
        let kind = &data[at + 4..at + 8];
        let start = at + 8;
        if len > data.len() - start {
            let name = String::from_utf8_lossy(kind).trim_end_matches('\0').to_string();
            return Err(format!(
                "truncated binary glTF: the {name} chunk at byte {at} declares {len} bytes but only {} remain",
                data.len() - start
            ));
        }
        let chunk = &data[start..start + len];
        if json.is_none() {
            if kind != b"JSON" {
                return Err(format!(
                    "corrupt binary glTF: the first chunk has type {:?}, expected JSON",
                    String::from_utf8_lossy(kind)
                ));
            }
            json = Some(chunk);
        } else if kind == b"BIN\0" && bin.is_none() {
            bin = Some(chunk);
        } // Unknown chunk types are skipped, as the specification asks.
        at = start + len;
    }
    match json {
        Some(json) => Ok((json, bin)),
        None => Err("truncated binary glTF: no JSON chunk".to_string()),
    }
}

/// Decodes `%XX` escapes of a relative URI.
fn percent_decode(uri: &str) -> Vec<u8> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    out
}

/// Whether a URI starts with a scheme (`http:`, `https:`, ...). A one-letter
/// "scheme" is taken as a Windows drive letter.
fn has_scheme(uri: &str) -> bool {
    match uri.split_once(':') {
        Some((scheme, _)) => {
            scheme.len() > 1
                && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        }
        None => false,
    }
}

impl Loader<'_> {
    /// Reads a relative (or data:) URI's bytes: at most `limit` of a file
    /// (a regular file only; crate::input).
    pub(super) fn read_uri(&self, uri: &str, what: &str, limit: u64) -> Result<Vec<u8>> {
        if uri.starts_with("data:") {
            return match gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None) {
                Ok(data) => Ok(data.0),
                Err(e) => Err(self.err(format!("{what} has an invalid base64 data URI ({e})"))),
            };
        }
        let rel = if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
            rest
        } else if has_scheme(uri) {
            return Err(
                self.err(format!("{what} has URI '{uri}', whose scheme is not supported (only relative files and data: URIs)"))
            );
        } else {
            uri
        };
        let decoded = percent_decode(rel);
        let rel = String::from_utf8_lossy(&decoded).to_string();
        let file = self.base.join(&rel);
        crate::input::read_regular(&file, limit).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => self.err(format!("{what} file '{uri}' not found (looked for {})", file.display())),
            _ => self.err(format!("{what} file '{}' cannot be read: {e}", file.display())),
        })
    }

    pub(super) fn load_buffers(&mut self, mut blob: Option<&[u8]>) -> Result<()> {
        let mut buffers = Vec::new();
        for buffer in self.doc.buffers() {
            let i = buffer.index();
            let what = format!("buffer {i}");
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => match blob.take() {
                    Some(b) => b.to_vec(),
                    None => return Err(self.err(format!("{what} refers to the binary chunk, but the file has none"))),
                },
                // No more than the declared length, which is all it is used for.
                gltf::buffer::Source::Uri(uri) => self.read_uri(uri, &what, buffer.length() as u64)?,
            };
            if data.len() < buffer.length() {
                return Err(self.err(format!(
                    "{what} holds {} bytes but declares byteLength {} (truncated data?)",
                    data.len(),
                    buffer.length()
                )));
            }
            buffers.push(data);
        }
        self.buffers = buffers;
        Ok(())
    }

    /// The bytes of a buffer view, after checking it lies inside its buffer.
    pub(super) fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8]> {
        let buffer = view.buffer();
        let (offset, length) = (view.offset() as u128, view.length() as u128);
        let size = buffer.length() as u128;
        if offset + length > size {
            return Err(self.err(format!(
                "buffer view {} (bytes {offset}..{}) is out of range of buffer {}, which has {size} bytes",
                view.index(),
                offset + length,
                buffer.index()
            )));
        }
        Ok(&self.buffers[buffer.index()][view.offset()..view.offset() + view.length()])
    }
}
