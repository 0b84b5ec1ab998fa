//! The data-driven cases under `tests/cases/<phase>/{ok,err}/`: every `ok` file is clean, every
//! `err` file reports each code it states at the line and column it states.

use multipole_tests::{check_with_library, expectations, line_col, repo_root, spec_files};

#[test]
fn ok_cases_are_clean() {
    let root = repo_root().join("tests").join("cases");
    let mut n = 0;
    for phase in ["syntax", "model", "plan"] {
        for path in spec_files(&root.join(phase).join("ok")) {
            let checked = check_with_library(&path);
            assert!(
                checked.diags.is_empty(),
                "{}: {:#?}",
                path.display(),
                checked.diags
            );
            n += 1;
        }
    }
    assert!(n >= 3, "too few ok cases: {n}");
}

#[test]
fn err_cases_report_the_expected_code_at_the_expected_place() {
    let root = repo_root().join("tests").join("cases");
    let mut n = 0;
    let mut failures = Vec::new();
    for phase in ["syntax", "model", "plan"] {
        for path in spec_files(&root.join(phase).join("err")) {
            let text = std::fs::read_to_string(&path).unwrap();
            let expected = expectations(&text);
            assert!(
                !expected.is_empty(),
                "{} states no expectation",
                path.display()
            );
            let checked = check_with_library(&path);
            let found: Vec<(String, usize, usize)> = checked
                .diags
                .iter()
                .filter(|d| d.primary.file.0 == 0)
                .map(|d| {
                    let (l, c) = line_col(&text, d.primary.start as usize);
                    (d.code.as_str().to_string(), l, c)
                })
                .collect();
            for e in &expected {
                if !found.contains(&(e.code.clone(), e.line, e.col)) {
                    failures.push(format!(
                        "{}: expected {} at {}:{}, found {:?}",
                        path.display(),
                        e.code,
                        e.line,
                        e.col,
                        found
                    ));
                }
            }
            assert!(
                checked.diags.iter().any(|d| d.is_error()),
                "{} was accepted",
                path.display()
            );
            n += 1;
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(n >= 40, "too few err cases: {n}");
}

#[test]
fn every_code_has_an_error_case_and_a_documented_example() {
    let root = repo_root();
    let mut stated = String::new();
    for path in spec_files(&root.join("tests").join("cases")) {
        stated.push_str(&std::fs::read_to_string(path).unwrap());
    }
    let doc = std::fs::read_to_string(root.join("docs").join("diagnostics.md")).unwrap();
    for code in multipole_syntax::Code::ALL {
        let c = code.as_str();
        if matches!(
            code,
            multipole_syntax::Code::UnknownScheme
                | multipole_syntax::Code::UnknownGoal
                | multipole_syntax::Code::RunSetup
                | multipole_syntax::Code::CannotWrite
        ) {
            // Not about a file: the command line names a scheme, a goal, a setting or an
            // output folder; tested in the CLI's tests.
            continue;
        }
        assert!(
            doc.contains(&format!("## {c} {}", code.name())),
            "docs/diagnostics.md has no section `## {c} {}`",
            code.name()
        );
        assert!(
            stated.contains(&format!("error[{c}]")) || stated.contains(&format!("warning[{c}]")),
            "no case states {c}"
        );
    }
}

#[test]
fn the_library_and_the_example_schemes_are_clean() {
    let root = repo_root().join("specs");
    let files = spec_files(&root);
    assert!(!files.is_empty());
    for path in files {
        let checked = check_with_library(&path);
        assert!(
            checked.diags.is_empty(),
            "{}: {:#?}",
            path.display(),
            checked.diags
        );
    }
}
