//! Output files, written atomically: each goes to a temporary file in the
//! same folder, then is renamed over the final name.
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `path` by way of `.NAME.tmp` beside it and a rename.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let err = |source| Error::Write { path: path.to_path_buf(), source };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(err)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

fn io_err(e: image::ImageError) -> std::io::Error {
    std::io::Error::other(e)
}

/// An RGB float32 OpenEXR image; `rgb` holds width·height·3 values, row 0 at the top.
pub fn write_exr(path: &Path, width: u32, height: u32, rgb: &[f32]) -> Result<()> {
    assert_eq!(rgb.len(), (width * height * 3) as usize);
    let img = image::Rgb32FImage::from_raw(width, height, rgb.to_vec()).expect("buffer size checked");
    write_atomic(path, |w| {
        let mut cursor = std::io::Cursor::new(Vec::new());
        img.write_to(&mut cursor, image::ImageFormat::OpenExr).map_err(io_err)?;
        w.write_all(cursor.get_ref())
    })
}

/// An 8-bit sRGB PNG; `rgb` holds width·height·3 bytes.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let img = image::RgbImage::from_raw(width, height, rgb.to_vec()).expect("buffer size checked");
    write_atomic(path, |w| {
        let mut cursor = std::io::Cursor::new(Vec::new());
        img.write_to(&mut cursor, image::ImageFormat::Png).map_err(io_err)?;
        w.write_all(cursor.get_ref())
    })
}

pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}

/// Reads a float RGB(A) image (an EXR) as linear RGB floats: width, height
/// and width·height·3 values, row 0 at the top; alpha is dropped. An 8-bit
/// image (a PNG) is refused: its values are display-encoded, not linear.
/// Errors name the file.
pub fn read_rgb32f(path: &Path) -> Result<(u32, u32, Vec<f32>)> {
    let err = |msg: String| Error::Read { path: path.to_path_buf(), msg };
    if !path.exists() {
        return Err(err("no such file".into()));
    }
    let img = image::open(path).map_err(|e| err(format!("not an image this build reads ({e})")))?;
    if !matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F) {
        return Err(err(format!("a {:?} image, not linear float RGB: give an EXR such as a render's indirect.exr", img.color())));
    }
    let img = img.to_rgb32f();
    Ok((img.width(), img.height(), img.into_raw()))
}
