//! Snapshots of flattened models of small schemes, in the readable text form and, for one, RON.

use multipole_model::flat_text;
use multipole_tests::{check_with_library, repo_root};

fn flat(case: &str) -> multipole_model::FlatModel {
    let path = repo_root().join("tests/cases/model/ok").join(case);
    let mut checked = check_with_library(&path);
    assert!(checked.diags.is_empty(), "{:#?}", checked.diags);
    assert_eq!(checked.models.len(), 1);
    checked.models.remove(0)
}

#[test]
fn laminar_resistor_between_two_sources() {
    let m = flat("laminar_resistor.spec");
    insta::assert_snapshot!(flat_text(&m));
    insta::assert_ron_snapshot!(m);
}

#[test]
fn two_resistors_and_a_volume() {
    insta::assert_snapshot!(flat_text(&flat("two_resistors_volume.spec")));
}

#[test]
fn a_scheme_using_extends() {
    let m = flat("extends.spec");
    // The motor redeclares the inherited displacement with its own default.
    assert_eq!(
        m.var(m.var_by_name("motor.V1").unwrap()).value.get(),
        Some(28e-6)
    );
    assert_eq!(
        m.var(m.var_by_name("pump.V1").unwrap()).value.get(),
        Some(56e-6)
    );
    insta::assert_snapshot!(flat_text(&m));
}
