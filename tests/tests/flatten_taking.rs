//! Flattening that takes a scheme's own items out of the library and frees each once it is used
//! (`flatten_taking`: what `multipole check` does for its last scheme and a run for its scheme)
//! makes the same model and the same diagnostics as flattening that borrows them, on every spec
//! of the repository: derived schemes and their amended processes, loops and modifications of a
//! scheme, arrays, composite classes and the error cases included.

use multipole_model::{Library, ParsedFile, flatten, flatten_taking};
use multipole_syntax::{FileId, parse_file};
use multipole_tests::{repo_root, spec_files, with_library};

fn library_of(sources: &[(String, String)]) -> Library {
    let parsed = sources
        .iter()
        .enumerate()
        .filter_map(|(i, (_, text))| {
            let (ast, _) = parse_file(FileId(i as u32), text);
            Some(ParsedFile {
                file: FileId(i as u32),
                ast: ast?,
            })
        })
        .collect();
    Library::new(parsed).0
}

#[test]
fn taking_the_items_flattens_as_borrowing_them() {
    let root = repo_root();
    let mut files = spec_files(&root.join("specs/schemes"));
    files.extend(spec_files(&root.join("tests/cases/model")));
    files.extend(spec_files(&root.join("tests/cases/compose")));
    files.extend(spec_files(&root.join("tests/cases/run")));
    let (mut schemes, mut with_errors, mut derived, mut taken_away) = (0, 0, 0, 0);
    for path in &files {
        let (sources, _) = with_library(path);
        let shared = library_of(&sources);
        for scheme in shared.schemes_in(FileId(0)) {
            let (borrowed, borrowed_diags) = flatten(&shared, &scheme);
            let mut own = library_of(&sources);
            let (taken, taken_diags) = flatten_taking(&mut own, &scheme);
            let what = format!("{} in {}", scheme, path.display());
            // As text: a parameter may be NaN, which equals nothing.
            assert_eq!(format!("{borrowed:?}"), format!("{taken:?}"), "{what}");
            assert_eq!(
                format!("{borrowed_diags:?}"),
                format!("{taken_diags:?}"),
                "{what}"
            );
            // The items are gone from the library that gave them: flattened again, the scheme
            // has only what its bases give it (or fails for the instances it lost).
            let (again, _) = flatten(&own, &scheme);
            if let Some(b) = &borrowed {
                let left = again.as_ref().map_or(0, |a| a.instances.len());
                assert!(left <= b.instances.len(), "{what}");
                taken_away += usize::from(left < b.instances.len());
            }
            schemes += 1;
            with_errors += usize::from(borrowed.is_none());
            let extends = format!(
                "scheme {} extends ",
                scheme.rsplit('.').next().unwrap_or("")
            );
            derived += usize::from(
                sources[0]
                    .1
                    .lines()
                    .any(|l| l.trim_start().starts_with(&extends)),
            );
        }
    }
    // What the comparison covered.
    assert!(schemes > 60, "{schemes} schemes");
    assert!(with_errors > 10, "{with_errors} schemes with errors");
    assert!(derived > 3, "{derived} derived schemes");
    assert!(taken_away > 40, "{taken_away} schemes lost instances");
}
