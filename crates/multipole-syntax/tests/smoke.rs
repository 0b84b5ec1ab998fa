//! Smoke test of the parser on one file with every construct.
use multipole_syntax::{FileId, parse_file, print_file};

#[test]
fn everything_round_trips() {
    let src = include_str!("../../../tests/cases/model/ok/everything.spec");
    let (ast, diags) = parse_file(FileId(0), src);
    assert!(diags.is_empty(), "{diags:?}");
    let ast = ast.unwrap();
    let printed = print_file(&ast);
    let (again, diags) = parse_file(FileId(0), &printed);
    assert!(diags.is_empty(), "{diags:?}\n{printed}");
    assert_eq!(Some(ast), again, "{printed}");
    println!("{printed}");
}
