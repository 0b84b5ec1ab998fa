//! Reading spec files and finding the component library.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use multipole_model::ParsedFile;
use multipole_syntax::{Diagnostic, FileId, parse_file};

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded_lib.rs"));
}

/// Where library classes come from.
#[derive(Clone, Debug, Default)]
pub struct Roots {
    /// Library folders, in the order searched.
    pub dirs: Vec<PathBuf>,
    /// The standard library built into the binary: used when no folder is given or found.
    pub embedded: bool,
}

impl Roots {
    /// Where classes were looked for, for a note on a class not found.
    pub fn describe(&self) -> String {
        let mut places: Vec<String> = vec!["the files given".to_string()];
        places.extend(self.dirs.iter().map(|d| format!("`{}`", d.display())));
        if self.embedded {
            places.push("the standard library built into multipole".to_string());
        }
        format!(
            "classes are looked up in {}; give a library folder with `--lib DIR` or `MULTIPOLE_LIB`",
            places.join(", ")
        )
    }
}

/// The name under which an embedded library file is shown in diagnostics.
pub const EMBEDDED_PREFIX: &str = "<multipole>/lib/";

/// A text this large or larger is released once parsed (see [`Text`]).
pub const RELEASE_FROM: usize = 8 << 20;

/// A file's text: held, or, for a large file once parsed, released and read again when a
/// diagnostic or a generated crate needs it. The syntax tree owns everything a later phase
/// reads, so a large generated scheme's text (186 MB at the 10⁶-volume chain) is not held
/// beside its tree and its flat model. Read again, it must be the text that was parsed: the
/// same length and CRC-32.
enum Text {
    Held(String),
    Released { path: PathBuf, len: usize, crc: u32 },
}

/// Reads and parses the file at `path` as file `id`: a large one mapped while it is parsed
/// ([`crate::mapped`]) and released, a small one read and held.
fn read_and_parse(
    path: &Path,
    id: FileId,
) -> std::io::Result<(
    Option<multipole_syntax::ast::SourceFile>,
    Vec<Diagnostic>,
    Text,
)> {
    let file = std::fs::File::open(path)?;
    let released = |text: &str| Text::Released {
        path: path.to_path_buf(),
        len: text.len(),
        crc: crc32fast::hash(text.as_bytes()),
    };
    if let Some(parsed) = crate::mapped::with_text(&file, RELEASE_FROM as u64, |text| {
        let (ast, d) = parse_file(id, text);
        (ast, d, released(text))
    }) {
        return parsed;
    }
    let text = std::io::read_to_string(file)?;
    let (ast, d) = parse_file(id, &text);
    let text = match text.len() >= RELEASE_FROM {
        true => released(&text),
        false => Text::Held(text),
    };
    Ok((ast, d, text))
}

/// Every file read, by [`FileId`], and what rendering their diagnostics needs to remember.
#[derive(Default)]
pub struct Sources {
    /// Each file's name as shown, and its text.
    files: Vec<(String, Text)>,
    given: usize,
    /// Where library classes were looked for.
    pub roots: Roots,
    /// Diagnostics shown so far (they are capped).
    pub shown: std::cell::Cell<usize>,
    /// Whether a class not found has been told where classes are looked for.
    pub told_where: std::cell::Cell<bool>,
}

impl Sources {
    /// How many files were read.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// The name of file `id` as shown.
    pub fn name(&self, id: FileId) -> &str {
        &self.files[id.0 as usize].0
    }

    /// The text of file `id` as it was parsed: held, or read again; an error when it can no
    /// longer be read or has changed since.
    pub fn text(&self, id: FileId) -> Result<std::borrow::Cow<'_, str>, String> {
        match &self.files[id.0 as usize].1 {
            Text::Held(text) => Ok(text.as_str().into()),
            Text::Released { path, len, crc } => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("cannot read `{}` again: {e}", path.display()))?;
                if text.len() != *len || crc32fast::hash(text.as_bytes()) != *crc {
                    return Err(format!(
                        "`{}` has changed since it was read",
                        path.display()
                    ));
                }
                Ok(text.into())
            }
        }
    }

    /// Every file's name and text, for what embeds them (a generated crate).
    pub fn texts(&self) -> Result<Vec<(String, String)>, String> {
        (0..self.files.len())
            .map(|i| {
                let id = FileId(i as u32);
                Ok((self.name(id).to_string(), self.text(id)?.into_owned()))
            })
            .collect()
    }

    /// The ids of the files named on the command line.
    pub fn given(&self) -> impl Iterator<Item = FileId> + use<> {
        (0..self.given as u32).map(FileId)
    }

    /// Reads and parses the given files, then every `.spec` file under the library roots that is
    /// not one of them, and the files that any of them loads (`use "other.spec";`), each once.
    pub fn load(
        &mut self,
        given: &[PathBuf],
        roots: &Roots,
    ) -> Result<(Vec<ParsedFile>, Vec<Diagnostic>), String> {
        let mut seen = HashSet::new();
        let mut paths = Vec::new();
        let mut expanded = Vec::new();
        for p in given {
            if p.is_dir() {
                let mut found = Vec::new();
                collect_specs(p, &mut found);
                found.sort();
                expanded.extend(found);
            } else {
                expanded.push(p.clone());
            }
        }
        for p in &expanded {
            let canon = p
                .canonicalize()
                .map_err(|e| format!("cannot read `{}`: {e}", p.display()))?;
            if seen.insert(canon) {
                paths.push(p.clone());
            }
        }
        self.given = paths.len();
        self.roots = roots.clone();
        for root in &roots.dirs {
            let mut found = Vec::new();
            collect_specs(root, &mut found);
            found.sort();
            for p in found {
                if let Ok(canon) = p.canonicalize()
                    && seen.insert(canon)
                {
                    paths.push(p);
                }
            }
        }
        let mut parsed = Vec::new();
        let mut diags = Vec::new();
        // The files in order; a file's `use "other.spec";` adds the other at the end, once.
        let mut queue: std::collections::VecDeque<PathBuf> = paths.into();
        while let Some(p) = queue.pop_front() {
            let cannot = |e: std::io::Error| format!("cannot read `{}`: {e}", p.display());
            let id = FileId(self.files.len() as u32);
            let (ast, d, text) = read_and_parse(&p, id).map_err(cannot)?;
            diags.extend(d);
            self.files.push((p.display().to_string(), text));
            if let Some(ast) = ast {
                let dir = p.parent().unwrap_or(Path::new("."));
                for u in multipole_model::file_uses(&ast) {
                    let other = dir.join(&u.path);
                    match other.canonicalize() {
                        Ok(canon) => {
                            if seen.insert(canon) {
                                queue.push_back(other);
                            }
                        }
                        Err(e) => diags.push(multipole_model::file_not_found(u, &other, &e)),
                    }
                }
                parsed.push(ParsedFile { file: id, ast });
            }
        }
        if roots.embedded {
            for (path, text) in embedded::EMBEDDED {
                let id = FileId(self.files.len() as u32);
                let (ast, d) = parse_file(id, text);
                diags.extend(d);
                self.files.push((
                    format!("{EMBEDDED_PREFIX}{path}"),
                    Text::Held((*text).to_string()),
                ));
                if let Some(ast) = ast {
                    parsed.push(ParsedFile { file: id, ast });
                }
            }
        }
        Ok((parsed, diags))
    }
}

/// Whether a folder holds a `.spec` file within `depth` levels (links not followed).
fn holds_specs(dir: &Path, depth: u32) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let p = e.path();
        match e.file_type() {
            Ok(t) if t.is_dir() => depth > 1 && holds_specs(&p, depth - 1),
            Ok(t) if t.is_file() => p.extension().is_some_and(|x| x == "spec"),
            _ => false,
        }
    })
}

fn collect_specs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        // Symbolic links to folders are not followed: no cycles, no wandering off.
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            collect_specs(&p, out);
        } else if p.extension().is_some_and(|x| x == "spec") {
            out.push(p);
        }
    }
}

/// The library folders: those given with `--lib`, those in `MULTIPOLE_LIB` (separated like
/// `PATH`), and, unless turned off, the first `lib` or `specs/lib` folder holding `.spec` files
/// found in the folders above the first given file (so the system's `/lib` is never taken).
/// When none is given or found (and the default is not turned off), the standard library built
/// into the binary.
pub fn library_roots(files: &[PathBuf], explicit: &[PathBuf], no_default: bool) -> Roots {
    let dirs = library_dirs(files, explicit, no_default);
    Roots {
        embedded: !no_default && dirs.is_empty(),
        dirs,
    }
}

fn library_dirs(files: &[PathBuf], explicit: &[PathBuf], no_default: bool) -> Vec<PathBuf> {
    let mut roots: Vec<PathBuf> = explicit.to_vec();
    if let Some(paths) = std::env::var_os("MULTIPOLE_LIB") {
        roots.extend(std::env::split_paths(&paths));
    }
    if !no_default && let Some(first) = files.first().and_then(|f| f.canonicalize().ok()) {
        for dir in first.ancestors().skip(1) {
            let candidates = [dir.join("lib"), dir.join("specs").join("lib")];
            if let Some(found) = candidates
                .into_iter()
                .find(|c| c.is_dir() && holds_specs(c, 3))
            {
                roots.push(found);
                break;
            }
        }
    }
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scheme file of at least [`RELEASE_FROM`] bytes, padded with comments, whose last
    /// class reads a name that does not exist.
    fn large_file(dir: &Path) -> (PathBuf, String) {
        std::fs::create_dir_all(dir).unwrap();
        let path = dir.join("large.spec");
        let mut text = String::with_capacity(RELEASE_FROM + 100);
        while text.len() < RELEASE_FROM {
            text.push_str("// a comment that makes the file large enough to be released\n");
        }
        text.push_str("class A { pole p: Pa; p = zz; }\n");
        std::fs::write(&path, &text).unwrap();
        (path, text)
    }

    /// A large file in a folder of its own (`multipole-{tag}-{pid}`), loaded: the folder, the
    /// file, its text, the sources and what loading gave.
    #[allow(clippy::type_complexity)]
    fn load_large(
        tag: &str,
    ) -> (
        PathBuf,
        PathBuf,
        String,
        Sources,
        Vec<ParsedFile>,
        Vec<Diagnostic>,
    ) {
        let dir = std::env::temp_dir().join(format!("multipole-{tag}-{}", std::process::id()));
        let (path, text) = large_file(&dir);
        let mut sources = Sources::default();
        let (parsed, diags) = sources
            .load(std::slice::from_ref(&path), &Roots::default())
            .unwrap();
        (dir, path, text, sources, parsed, diags)
    }

    #[test]
    fn a_large_text_is_read_again_as_parsed_and_refused_once_changed() {
        let (dir, path, text, sources, parsed, _) = load_large("release");
        assert_eq!(parsed.len(), 1);
        let id = FileId(0);
        assert!(matches!(sources.files[0].1, Text::Released { .. }));
        assert_eq!(sources.text(id).unwrap(), text);
        // The same length, one byte changed: refused, and a diagnostic in it still renders.
        let changed = text.replacen("zz", "zy", 1);
        std::fs::write(&path, &changed).unwrap();
        let e = sources.text(id).unwrap_err();
        assert!(e.contains("has changed since it was read"), "{e}");
        let d = Diagnostic::new(
            multipole_syntax::Code::UnknownName,
            multipole_syntax::Span::new(id, text.len() - 5, text.len() - 3),
            "unknown",
        );
        assert!(crate::render::emit(&sources, &[d]));
        std::fs::remove_file(&path).unwrap();
        let e = sources.text(id).unwrap_err();
        assert!(e.contains("cannot read"), "{e}");
        // Diagnostics read again only the files they point into.
        let elsewhere = multipole_syntax::Span::new(FileId(1), 0, 1);
        let texts = crate::render::texts_of(&sources, std::iter::once(elsewhere));
        assert!(matches!(&texts[0], Ok(t) if t.is_empty()), "{:?}", texts[0]);
        let here = multipole_syntax::Span::new(id, 0, 1);
        let texts = crate::render::texts_of(&sources, std::iter::once(here));
        assert!(texts[0].is_err());
        // A small file is held.
        let small = dir.join("small.spec");
        std::fs::write(&small, "class B { pole p: Pa; }\n").unwrap();
        let mut sources = Sources::default();
        sources.load(&[small], &Roots::default()).unwrap();
        assert!(matches!(sources.files[0].1, Text::Held(_)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A large file, mapped, parses as its text read into memory does; one that is not UTF-8
    /// is refused as a small one is, with the same message.
    #[test]
    fn a_mapped_file_parses_as_its_text_and_is_refused_as_a_read_one_is() {
        let (dir, path, text, _, parsed, diags) = load_large("mapped");
        let (ast, read_diags) = parse_file(FileId(0), &text);
        assert_eq!(Some(&parsed[0].ast), ast.as_ref());
        assert_eq!(format!("{diags:?}"), format!("{read_diags:?}"));
        let mut bad = text.into_bytes();
        bad[10] = 0xff;
        let small = dir.join("small.spec");
        std::fs::write(&path, &bad).unwrap();
        std::fs::write(&small, &bad[..100]).unwrap();
        let refused = |p: &Path| {
            let Err(e) = Sources::default().load(&[p.to_path_buf()], &Roots::default()) else {
                panic!("{} is not UTF-8 and was read", p.display());
            };
            e.replace(&p.display().to_string(), "FILE")
        };
        let (large, small) = (refused(&path), refused(&small));
        assert_eq!(large, small);
        assert!(large.contains("valid UTF-8"), "{large}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
