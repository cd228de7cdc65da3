//! Reading the files a user names (scenes, their buffers and images):
//! regular files only, and never more bytes than the caller can use. A
//! FIFO would block the open or the read forever, and a device such as
//! /dev/zero never ends (`--scene /dev/zero` once read until the kernel
//! killed vplab at 20.8 GB).
use std::fs::File;
use std::io::{self, Read};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// The most bytes a glTF file (or an image or buffer it refers to without a
/// stated length) is read for: a GLB's header states its length in 32 bits.
pub const MAX_FILE_BYTES: u64 = u32::MAX as u64;

/// O_NONBLOCK (Linux): opening a FIFO without a writer then returns at once
/// instead of waiting for one; a regular file reads the same with it.
const O_NONBLOCK: i32 = 0o4000;

/// What a path is when it is not a regular file, in a few words.
fn kind(t: std::fs::FileType) -> Option<&'static str> {
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_fifo() {
        Some("a FIFO (named pipe)")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("not a regular file")
    }
}

fn not_regular(what: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, format!("it is {what}, not a regular file"))
}

/// The bytes of the regular file at `path`, at most `limit` of them (its
/// first `limit`: a buffer reads no more than its declared length). Errors
/// are io::Errors, NotFound kept, whose text says what a non-regular path
/// is.
pub fn read_regular(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    // Checked before opening, which would block on a FIFO without
    // O_NONBLOCK; and again on the opened file, which the path may no
    // longer be.
    if let Some(k) = kind(std::fs::metadata(path)?.file_type()) {
        return Err(not_regular(k));
    }
    let file = File::options().read(true).custom_flags(O_NONBLOCK).open(path)?;
    let meta = file.metadata()?;
    if let Some(k) = kind(meta.file_type()) {
        return Err(not_regular(k));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(limit) as usize);
    file.take(limit).read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_files_read_up_to_the_limit_and_nothing_else_reads() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.bin");
        std::fs::write(&p, b"0123456789").unwrap();
        assert_eq!(read_regular(&p, 4).unwrap(), b"0123");
        assert_eq!(read_regular(&p, 100).unwrap(), b"0123456789");
        assert_eq!(read_regular(&dir.path().join("none"), 1).unwrap_err().kind(), io::ErrorKind::NotFound);
        let e = read_regular(dir.path(), 1).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let e = read_regular(Path::new("/dev/zero"), 1 << 40).unwrap_err();
        assert!(e.to_string().contains("a character device"), "{e}");
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        // Returns at once (a blocking open would hang the test).
        let e = read_regular(&fifo, 1).unwrap_err();
        assert!(e.to_string().contains("FIFO"), "{e}");
    }
}
