//! The examples of `docs/language.md` are true: every `spec` block parses, and every `spec check`
//! block is accepted without any diagnostic.

use multipole_syntax::{FileId, parse_file};
use multipole_tests::{check_text, repo_root};

#[test]
fn language_reference_examples_parse_and_check() {
    let doc = std::fs::read_to_string(repo_root().join("docs/language.md")).unwrap();
    let mut blocks = Vec::new();
    let mut current: Option<(bool, String)> = None;
    for line in doc.lines() {
        match (&mut current, line.trim_end()) {
            (None, "```spec") => current = Some((false, String::new())),
            (None, "```spec check") => current = Some((true, String::new())),
            (Some(_), "```") => blocks.extend(current.take()),
            (Some((_, text)), l) => {
                text.push_str(l);
                text.push('\n');
            }
            _ => {}
        }
    }
    assert!(blocks.len() >= 12, "only {} examples", blocks.len());
    for (check, text) in &blocks {
        let (ast, diags) = parse_file(FileId(0), text);
        assert!(ast.is_some() && diags.is_empty(), "{diags:?}\n{text}");
        if *check {
            let checked = check_text(text);
            assert!(checked.diags.is_empty(), "{:#?}\n{text}", checked.diags);
        }
    }
}
