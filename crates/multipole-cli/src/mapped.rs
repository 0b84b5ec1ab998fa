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

/// Runs `f` on the text of `file` (a regular file of `len` bytes), mapped: `None` when it could
/// not be mapped (the caller reads it instead), an error when it is not UTF-8 (the error
/// reading it would give).
pub fn with_text<R>(file: &File, f: impl FnOnce(&str) -> R) -> Option<io::Result<R>> {
    if !file.metadata().ok()?.is_file() {
        return None;
    }
    // SAFETY: a read-only private map of a regular file, dropped when this function returns
    // (see the module's invariants for a file changed meanwhile).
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
