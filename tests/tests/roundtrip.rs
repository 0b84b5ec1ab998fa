//! Print, then parse again: the same tree, for every `.spec` file in the repository.

use multipole_syntax::{FileId, parse_file, print_file};
use multipole_tests::{repo_root, spec_files};

#[test]
fn print_parse_round_trip_over_every_spec() {
    let root = repo_root();
    let mut files = spec_files(&root.join("specs"));
    files.extend(spec_files(&root.join("tests")));
    let mut n = 0;
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let (Some(ast), first) = parse_file(FileId(0), &text) else {
            continue; // syntax error cases do not parse
        };
        if !first.is_empty() {
            continue; // parsed, with an error in it (a reserved word as a name)
        }
        let printed = print_file(&ast);
        let (again, diags) = parse_file(FileId(0), &printed);
        assert!(diags.is_empty(), "{}: {diags:?}\n{printed}", path.display());
        assert_eq!(again.as_ref(), Some(&ast), "{}:\n{printed}", path.display());
        // Printing is a fixed point.
        assert_eq!(print_file(&again.unwrap()), printed, "{}", path.display());
        n += 1;
    }
    assert!(n >= 40, "only {n} files round-tripped");
}
