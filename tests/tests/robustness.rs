//! Robustness: random bytes and random mutations of valid specs (tokens deleted, duplicated,
//! swapped) never make the parser or the model panic, and every rejection carries a span inside
//! the text.

use std::sync::LazyLock;

use proptest::prelude::*;

use multipole_tests::{check_text, repo_root, spec_files};

/// The valid specs that mutations start from.
static SEEDS: LazyLock<Vec<String>> = LazyLock::new(|| {
    let root = repo_root();
    let mut files = spec_files(&root.join("specs"));
    files.extend(spec_files(&root.join("tests/cases/model/ok")));
    files
        .into_iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
});

/// Splits text into tokens: words, numbers, single punctuation characters and whitespace runs.
fn tokens(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let bytes = text.as_bytes();
    let class = |b: u8| {
        if b.is_ascii_alphanumeric() || b == b'_' || b == b'.' {
            0
        } else if b.is_ascii_whitespace() {
            1
        } else {
            2
        }
    };
    for i in 1..=bytes.len() {
        let boundary =
            i == bytes.len() || class(bytes[i]) != class(bytes[i - 1]) || class(bytes[i]) == 2;
        if boundary && text.is_char_boundary(i) {
            out.push(&text[start..i]);
            start = i;
        }
    }
    out
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
}

fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut toks: Vec<&str> = tokens(text);
    for m in mutations {
        if toks.is_empty() {
            break;
        }
        let n = toks.len();
        match *m {
            Mutation::Delete(i) => {
                toks.remove(i % n);
            }
            Mutation::Duplicate(i) => {
                let t = toks[i % n];
                toks.insert(i % n, t);
            }
            Mutation::Swap(i, j) => toks.swap(i % n, j % n),
        }
    }
    toks.concat()
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

/// The checks every input must pass.
fn check_input(text: &str) -> Result<(), TestCaseError> {
    let checked = check_text(text);
    for d in &checked.diags {
        prop_assert!(
            d.primary.file.0 == 0,
            "diagnostic in an unknown file: {d:?}"
        );
        prop_assert!(
            d.primary.start <= d.primary.end && (d.primary.end as usize) <= text.len(),
            "span out of the text: {d:?}"
        );
        prop_assert!(
            text.is_char_boundary(d.primary.start as usize),
            "span inside a character: {d:?}"
        );
        for l in &d.labels {
            prop_assert!(
                (l.span.end as usize) <= text.len(),
                "label out of the text: {d:?}"
            );
        }
    }
    // A rejection says why.
    let (ast, parse_diags) = multipole_syntax::parse_file(multipole_syntax::FileId(0), text);
    if ast.is_none() {
        prop_assert!(!parse_diags.is_empty(), "rejected without a diagnostic");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_specs_never_panic(seed in 0usize..1000, ms in prop::collection::vec(mutation(), 1..6)) {
        let text = &SEEDS[seed % SEEDS.len()];
        let mutated = mutate(text, &ms);
        check_input(&mutated)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2_000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        check_input(&text)?;
    }

    #[test]
    fn random_token_soup_never_panics(toks in prop::collection::vec(prop::sample::select(vec![
        "class", "scheme", "A", "B", "{", "}", "(", ")", ";", "=", "pole", "param", "state", "der",
        "x", "y", "1", "2e5", "+", "*", "/", "^", "-", "rel", "from", "if", "else", "let", "connect",
        "a.x", ":", "Pa", "[", "]", ",", "static", "dynamic", "sweep", "record", "to", "points",
        "split", "limit", "in", "mode", "on", "off", "extends", "use", "package", "\n", " ",
        "port", "flow", "for", "..", "shared", "t[1]", "t[*].p", "t[i+1].a", "T[3]",
    ]), 0..80)) {
        let text = toks.join(" ");
        check_input(&text)?;
    }
}

#[test]
fn mutations_change_the_text() {
    let text = "class A { pole p; p = 1; }";
    assert_ne!(mutate(text, &[Mutation::Delete(3)]), text);
    assert_eq!(tokens(text).concat(), text);
}

/// A misspelt keyword at the start of a declaration or a process item is named, with the
/// keyword meant and the caret on the word (not a list of operators on the line before); a name
/// that is not near any keyword gets the ordinary message.
#[test]
fn a_misspelt_keyword_is_named_with_the_keyword_meant() {
    let cases = [
        ("class C {\n    parm m: kg;\n}\n", "parm", "param"),
        (
            "class C {\n    pole p;\n    stat x = 0;\n}\n",
            "stat",
            "state",
        ),
        (
            "scheme S {\n    static {\n        recrod x.y;\n    }\n}\n",
            "recrod",
            "record",
        ),
        (
            "scheme S {\n    a: A;\n    conect a.x = a.y;\n}\n",
            "conect",
            "connect",
        ),
    ];
    for (text, typo, meant) in cases {
        let (_, diags) = multipole_syntax::parse_file(multipole_syntax::FileId(0), text);
        assert_eq!(diags.len(), 1, "{text}: {diags:?}");
        let d = &diags[0];
        assert_eq!(
            d.message,
            format!("unknown keyword `{typo}`; did you mean `{meant}`?"),
            "{text}"
        );
        assert_eq!(&text[d.primary.range()], typo, "{text}");
    }
    let (_, diags) =
        multipole_syntax::parse_file(multipole_syntax::FileId(0), "class C {\n    zzzzzz m;\n}\n");
    assert!(
        !diags[0].message.contains("unknown keyword"),
        "{:?}",
        diags[0]
    );
}

/// Hints rank what the user can have meant: among names as near, the one of the same shape (a
/// capital for a capital) and a given parameter before a derived one, so `K` on a tube hints
/// the wall's modulus `E`, not the diameter `d` or the derived area `A`; a class name near
/// several names several of them, the one that shares most of its parts first (`IEH4_12_3`,
/// three ports with one in and two out, hints the junction `IEH3_12` before the nearer
/// `IEH4_13`).
#[test]
fn hints_rank_names_of_the_same_shape_and_kind_first() {
    let text = "use hydraulics.tubes.*;\nuse hydraulics.junctions.*;\nscheme H {\n    t: TubeG(K = 2e9);\n    j: IEH4_12_3;\n}\n";
    let mut sources = vec![("input.spec".to_string(), text.to_string())];
    sources.extend(multipole_tests::library());
    let c = multipole_tests::check(&sources, 1);
    let notes = |code: &str| -> Vec<String> {
        c.diags
            .iter()
            .filter(|d| d.code.as_str() == code && d.primary.file.0 == 0)
            .flat_map(|d| d.notes.clone())
            .collect()
    };
    assert!(
        notes("E0122").contains(&"did you mean `E`?".to_string()),
        "{:?}",
        c.diags
    );
    let class = notes("E0101");
    assert!(
        class
            .iter()
            .any(|n| n.starts_with("did you mean `IEH3_12`, ")),
        "{class:?}"
    );
}

/// A large scheme full of misspelt instance names is checked in a time of its size: every
/// misspelling is reported, and the "did you mean", which looks through every instance's name,
/// is given to the first hundred only (a 100 x 100 mesh with 9,900 such ends took 104 s to
/// check when each had its hint, and 0.4 s now).
#[test]
fn misspelt_instances_by_the_thousand_are_reported_each_and_hinted_a_hundred_times() {
    let text = multipole_tests::generate::mesh(40, "bdf", 0.01);
    let mut wrong = 0;
    let text: String = text
        .lines()
        .map(|l| {
            match l
                .strip_prefix("    connect h")
                .and_then(|r| r.split_once(".p1 = n"))
            {
                Some((link, node)) => {
                    wrong += 1;
                    format!("    connect h{link}.p1 = m{node}\n")
                }
                None => format!("{l}\n"),
            }
        })
        .collect();
    assert_eq!(wrong, 40 * 39);
    let c = check_text(&text);
    let unknown: Vec<_> = with_code(&c, "E0120");
    assert_eq!(unknown.len(), wrong, "{:?}", &c.diags[..3]);
    let hinted: Vec<usize> = (0..unknown.len())
        .filter(|&i| {
            unknown[i]
                .notes
                .iter()
                .any(|n| n.starts_with("did you mean"))
        })
        .collect();
    assert_eq!(hinted, (0..100).collect::<Vec<_>>());
    // `m0_0` is one letter from the node `n0_0` and from the links `h0_0` and `v0_0`.
    assert!(
        unknown[0].message.contains("`m0_0`")
            && unknown[0].notes.iter().any(|n| n.contains("`n0_0`")),
        "{:?}",
        unknown[0]
    );
}

/// A node where thousands of flows meet (a manifold, a bus) is one equation of as many terms.
/// Solving it for its one unknown peeled the sum by searching the rest of it at each of its
/// terms, quadratic in the node: a star of 10⁵ branches took 103 s to check. The flow into the
/// star is the branches' sum, worked out by hand.
#[test]
fn a_node_of_twenty_thousand_flows_is_solved_for_its_unknown() {
    let n = 20_000;
    let mut text = String::from(
        "class R {
             param k: Pa*s/m3 = 1e9;
             pole p1: Pa; pole p2: Pa; pole Q: m3/s;
             port a = (p1, flow Q);
             port b = (p2, flow -Q);
             p1 - p2 = k * Q;
         }
         class Supply { param p0: Pa = 2e5; pole p: Pa; pole Q: m3/s; port b = (p, flow -Q); p = p0; }
         class Drain { pole p: Pa; pole Q: m3/s; port a = (p, flow Q); p = 0; }
         scheme Star {
             s: Supply;
             d: Drain;
",
    );
    for i in 0..n {
        text.push_str(&format!("    r{i}: R(k = {});\n", 1e9 * (1 + i % 3) as f64));
    }
    for i in 0..n {
        text.push_str(&format!(
            "    connect s.b = r{i}.a;\n    connect r{i}.b = d.a;\n"
        ));
    }
    text.push_str("    static { record s.Q, d.Q; }\n}\n");
    let c = check_text(&text);
    assert!(c.diags.is_empty(), "{:?}", &c.diags[..c.diags.len().min(3)]);
    let (model, plan) = (&c.models[0], &c.plans[0]);
    let x = multipole_tests::run_machine(model, plan).unwrap();
    let q = |name: &str| x[model.var_by_name(name).unwrap().index()];
    let expected: f64 = (0..n).map(|i| 2e5 / (1e9 * (1 + i % 3) as f64)).sum();
    for name in ["s.Q", "d.Q"] {
        assert!(
            (q(name) - expected).abs() <= 1e-12 * expected,
            "{name} = {} against {expected}",
            q(name)
        );
    }
}

/// One connection of a thousand ends (a bus written in one statement) with one end written
/// twice: the repeat is reported where it is written again, with the first as its label, as in
/// a connection of three, and the rest are bound.
#[test]
fn a_pole_repeated_in_a_connection_of_a_thousand_ends_is_reported_at_its_repeat() {
    let n = 1000;
    let mut head = String::from(
        "class V { param g: m3/(s*Pa) = 1e-9; pole p: Pa; pole Q: m3/s; Q = g * p; }
         class Source { param p0: Pa = 1e5; pole p: Pa; p = p0; }
         scheme Bus {
             s: Source;
",
    );
    for i in 0..n {
        head.push_str(&format!("    v{i}: V;\n"));
    }
    let mut ends: Vec<String> = (0..n).map(|i| format!("v{i}.p")).collect();
    ends.push("s.p".into());
    // The thousand and one distinct ends are one value: a thousand bindings.
    let c = check_text(&format!("{head}    connect {};\n}}\n", ends.join(" = ")));
    assert!(c.diags.is_empty(), "{:?}", c.diags);
    assert_eq!(c.models[0].bindings.len(), n);
    // Without the source the value is computed by nothing: the note names ten of the ends it
    // is connected to, not a thousand.
    let c = check_text(&format!(
        "{head}    connect {};\n}}\n",
        ends[..n].join(" = ")
    ));
    let d = &c.diags[0];
    assert_eq!(d.code.as_str(), "E0201", "{d:?}");
    assert!(
        d.notes.iter().any(|n| n.ends_with(", v10.p and 989 more")),
        "{:?}",
        d.notes
    );
    ends.insert(700, "v3.p".into());
    let text = format!("{head}    connect {};\n}}\n", ends.join(" = "));
    let c = check_text(&text);
    assert_eq!(c.diags.len(), 1, "{:?}", c.diags);
    let d = &c.diags[0];
    assert_eq!(d.code.as_str(), "E0124");
    let first = text.find("= v3.p =").unwrap() + 2;
    let again = text.rfind("= v3.p =").unwrap() + 2;
    assert!(first < again);
    assert_eq!(d.primary.start as usize, again, "{d:?}");
    assert_eq!(d.labels[0].span.start as usize, first, "{d:?}");
}

/// A name has at most 255 characters: one longer is an error where it is written (the fast
/// parser leaves it to pest's, which reports it), and one of 255 is a name like any other. A
/// name of 10,000 letters in a connection that a loop repeats 10⁷ times made the check run out
/// of time and memory, since each full name and each message copies it.
#[test]
fn a_name_past_255_characters_is_an_error_where_it_is_written() {
    for len in [255, 256, 10_000] {
        let name = "v".repeat(len);
        let text = format!(
            "class Src {{ pole p: Pa; p = 1e5; }}\n\
             class Load {{ pole p: Pa; var q: Pa = 2 * p; }}\n\
             scheme S {{\n    {name}: Src;\n    w: Load;\n    connect w.p = {name}.p;\n}}\n"
        );
        let c = check_text(&text);
        let long: Vec<(usize, usize)> = c
            .diags
            .iter()
            .filter(|d| d.code.as_str() == "E0001")
            .map(|d| {
                assert_eq!(d.message, format!("a name of {len} characters"));
                assert_eq!(d.primary.end - d.primary.start, len as u32);
                multipole_tests::line_col(&text, d.primary.start as usize)
            })
            .collect();
        if len <= 255 {
            assert!(c.diags.is_empty(), "{len}: {:?}", c.diags);
        } else {
            assert_eq!(long, [(4, 5), (6, 19)], "{len}: {:?}", c.diags);
        }
    }
}

/// The diagnostics of one code.
fn with_code<'c>(
    c: &'c multipole_tests::Checked,
    code: &str,
) -> Vec<&'c multipole_syntax::Diagnostic> {
    c.diags.iter().filter(|d| d.code.as_str() == code).collect()
}

/// A mistake in a loop's body fails once an iteration: at most three diagnostics are kept at
/// one place, and the first says how many there were. A loop of 2 × 10⁶ made as many
/// diagnostics, 1.3 GB and 8 s; with the 10⁷ items a scheme's loops may unroll, more memory
/// than there is where each message was long.
#[test]
fn a_mistake_repeated_by_a_loop_is_kept_three_times_and_counted() {
    let n = 100_000;
    let scheme = |body: &str| {
        format!(
            "class T {{ pole a: Pa; pole b: Pa; a = b; }}\n\
             scheme S {{\n    t: T[2];\n    for i in 1..{n} {{\n        {body}\n    }}\n}}\n"
        )
    };
    // Past the end from the third iteration on: a message of its own each time.
    let c = check_text(&scheme("connect t[i].b = t[1].a;"));
    let past: Vec<_> = with_code(&c, "E0129");
    let messages: Vec<&str> = past.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            "index 3 is out of range",
            "index 4 is out of range",
            "index 5 is out of range"
        ]
    );
    let count = format!("{} like this one here in all", n - 2);
    assert!(
        past[0].notes.iter().any(|m| m.starts_with(&count)),
        "{:?}",
        past[0].notes
    );
    assert!(past[1..].iter().all(|d| d.notes.is_empty()));
    // The same message each time: one, with the count of all.
    let c = check_text(&scheme("connect u.b = t[1].a;"));
    let unknown: Vec<_> = with_code(&c, "E0120");
    assert_eq!(unknown.len(), 1, "{:?}", c.diags);
    let count = format!("{n} like this one here in all");
    assert!(
        unknown[0].notes.iter().any(|m| m.starts_with(&count)),
        "{:?}",
        unknown[0].notes
    );
    // A modification's argument that reads the loop's variable is lowered each iteration, and
    // its mistake kept once, counted; one that reads none is lowered once for the loop.
    for body in ["t[i](b = zz * i);", "t[i](b = zz);"] {
        let c = check_text(
            &scheme(body)
                .replace("T[2]", &format!("T[{n}]"))
                .replace("pole b: Pa;", "param b: Pa = 1;")
                .replace("a = b;", "a = b * 2;"),
        );
        let unknown: Vec<_> = with_code(&c, "E0106");
        assert_eq!(unknown.len(), 1, "{body}: {:?}", c.diags);
        let notes = &unknown[0].notes;
        let count = format!("{n} like this one here in all");
        match body.contains('*') {
            true => assert!(notes.iter().any(|m| m.starts_with(&count)), "{notes:?}"),
            false => assert!(
                !notes.iter().any(|m| m.contains("like this one")),
                "{notes:?}"
            ),
        }
    }
    // A modification of an instance whose class is unknown is not reported again.
    let c = check_text(
        "scheme S {\n    v: Nope[3];\n    for i in 1..3 { v[i](k = 1); }\n    v[2](k = 2);\n    \
         u: Nope;\n    u(k = 3);\n}\n",
    );
    let codes: Vec<&str> = c.diags.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["E0101"], "{:#?}", c.diags);
    // A mistake in a class is found once for each instance of it, and counted the same way.
    let mut text = String::from(
        "class T { pole a: Pa; pole b: Pa; a = b; }\nclass Pair { x: T; connect x.a = y.b; }\nscheme P {\n",
    );
    for i in 0..1000 {
        text.push_str(&format!("    p{i}: Pair;\n"));
    }
    text.push_str("}\n");
    let c = check_text(&text);
    let unknown: Vec<_> = with_code(&c, "E0120");
    assert!(
        (1..=3).contains(&unknown.len())
            && unknown[0]
                .notes
                .iter()
                .any(|m| m.starts_with("1000 like this one here in all")),
        "{unknown:?}"
    );
}
