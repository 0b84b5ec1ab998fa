//! A large spec file's text, mapped while it is parsed rather than copied.
//!
//! Reading a file copies it into memory the process has never touched, which the kernel must
//! first clear: at the 10⁶-volume mesh, 364 MB written twice before the parser sees a byte
//! (0.28–0.32 s here, against 0.04–0.06 s to map it and touch every page). A mapped file's
//! pages are those of the kernel's page cache, already there; the map is dropped once the file
//! is parsed and its checksum taken ([`crate::load`] releases a large file's text).
//!
//! The command's only `unsafe` is here (the crate denies `unsafe_code`; this module allows
//! it). Its invariants:
//! - only a regular file is mapped, read-only, and only for as long as
//!   [`with_text`]'s closure runs; nothing of the map outlives it (the syntax tree owns its
//!   strings, and the closure's result cannot borrow the text);
//! - the mapped bytes are checked to be UTF-8 before they are read as text;
//! - a file changed by another program while it is mapped is the one hazard: a change of its
//!   bytes is caught afterwards by the length and checksum [`crate::load`] keeps (the text is
//!   read again for a diagnostic and refused if different), a truncation while it is parsed ends
//!   the process with `SIGBUS`, as it does for other tools that map their input (rustc's crate
//!   metadata, ripgrep's search). A spec file is not expected to be rewritten while it is
//!   checked.

use std::fs::File;
use std::io;

/// Runs `f` on the text of `file`, mapped, if it is a regular file of `at_least` bytes or more:
/// `None` when it is not, or could not be mapped (the caller reads it instead), an error when it
/// is not UTF-8 (the error reading it would give).
pub fn with_text<R>(
    file: &File,
    at_least: u64,
    f: impl FnOnce(&str) -> R,
) -> Option<io::Result<R>> {
    let meta = file.metadata().ok()?;
    if !meta.is_file() || meta.len() < at_least {
        return None;
    }
    // SAFETY: a read-only map of a regular file, dropped when this function returns (see the
    // module's invariants for a file changed meanwhile).
    #[allow(unsafe_code)]
    let map = unsafe { memmap2::MmapOptions::new().map(file) }.ok()?;
    // The parser reads the text once from start to end.
    let _ = map.advise(memmap2::Advice::Sequential);
    Some(match std::str::from_utf8(&map) {
        Ok(text) => Ok(f(text)),
        Err(_) => Err(io::Error::new(
            io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A regular file long enough is mapped and read as written; one shorter, or a folder, is
    /// left to be read; bytes that are not UTF-8 are refused as reading refuses them.
    #[test]
    fn a_regular_file_long_enough_is_mapped_as_written() {
        let dir = std::env::temp_dir().join(format!("multipole-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.spec");
        let text = "class A { pole p: Pa; }\n".repeat(1000);
        std::fs::write(&path, &text).unwrap();
        let file = File::open(&path).unwrap();
        let len = text.len() as u64;
        let seen = with_text(&file, len, str::to_string)
            .expect("mapped")
            .unwrap();
        assert_eq!(seen, text);
        assert!(with_text(&file, len + 1, |_| ()).is_none());
        assert!(with_text(&File::open(&dir).unwrap(), 0, |_| ()).is_none());
        let mut bad = text.into_bytes();
        bad[3] = 0xff;
        std::fs::write(&path, &bad).unwrap();
        let mapped = with_text(&File::open(&path).unwrap(), 0, |_| ()).expect("mapped");
        let read = std::fs::read_to_string(&path).unwrap_err();
        let mapped = mapped.unwrap_err();
        assert_eq!(mapped.kind(), read.kind());
        assert_eq!(mapped.to_string(), read.to_string());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
