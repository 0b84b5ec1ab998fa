//! A fuzzer of the path `multipole check` takes (parse, class table, flatten, plan, verify),
//! run for a bounded time: `FUZZ_SECONDS` (30 by default; CI gives 60), from `FUZZ_SEED` (a
//! fixed seed by default, so a run is repeatable).
//!
//! Seeds: every `.spec` in the repository, and generated pathological shapes (deep
//! inheritance, relations connected to their own inputs, parameters that are not numbers,
//! many instances, deep nesting). Each case is a seed mutated at byte, token or line level,
//! checked alone or with the standard library beside it. A case that panics, or whose plan
//! fails `verify` (the check path panics then), is written to `tests/cases/fuzz/` and fails
//! the test; the files there are checked first, every run, as regression cases.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use proptest::prelude::Rng as _;
use proptest::test_runner::{RngAlgorithm, TestRng};

use multipole_tests::{check, library, repo_root, spec_files};

/// A small deterministic generator over proptest's ChaCha.
struct Rng(TestRng);

impl Rng {
    fn new(seed: u64) -> Rng {
        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        Rng(TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
    }

    /// A number in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Tokens: names and numbers, single punctuation, runs of blanks (so that joining gives the
/// text back).
fn tokens(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let class = |c: char| {
        if c.is_alphanumeric() || c == '_' || c == '.' {
            0
        } else if c.is_whitespace() {
            1
        } else {
            2
        }
    };
    let mut prev: Option<u8> = None;
    for (i, c) in text.char_indices() {
        let k = class(c);
        if let Some(p) = prev
            && (p != k || k == 2)
        {
            out.push(&text[start..i]);
            start = i;
        }
        prev = Some(k);
    }
    if start < text.len() {
        out.push(&text[start..]);
    }
    out
}

/// Replacement words: what the language and the library use, and what breaks things.
const WORDS: &[&str] = &[
    "class",
    "scheme",
    "extends",
    "param",
    "pole",
    "var",
    "input",
    "state",
    "der",
    "limit",
    "split",
    "mode",
    "rel",
    "let",
    "if",
    "then",
    "else",
    "repeat",
    "break",
    "connect",
    "static",
    "dynamic",
    "sweep",
    "record",
    "plot",
    "iterate",
    "method",
    "bdf",
    "rk4",
    "until",
    "step",
    "init",
    "equilibrium",
    "steady",
    "0/0",
    "1e308",
    "-1e308",
    "1e-320",
    "NaN",
    "inf",
    "0",
    "-1",
    "sqrt(-1)",
    "interp(0/0, [0, 1], [0, 1])",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ";",
    "=",
    ",",
    ".",
    "*",
    "/",
    "^",
    "x",
    "p1",
    "Q",
    "a.b",
    "Pa",
    "m3/s",
    "from",
    "to",
    "points",
    "over",
    "each",
    "every",
    "against",
    "time",
    "use",
    "package",
    "on",
    "off",
    "start",
];

fn mutate(rng: &mut Rng, text: &str, corpus: &[String]) -> String {
    match rng.below(3) {
        // Bytes: replace, insert or delete a few.
        0 => {
            let mut bytes = text.as_bytes().to_vec();
            for _ in 0..1 + rng.below(4) {
                let at = rng.below(bytes.len() + 1);
                match rng.below(3) {
                    0 if at < bytes.len() => bytes[at] = rng.below(128) as u8,
                    1 => bytes.insert(at, *rng.pick(b"{}()[];=,.*/^-+<>!&|\"#\n 0123456789ae_")),
                    _ if at < bytes.len() => {
                        bytes.remove(at);
                    }
                    _ => {}
                }
            }
            String::from_utf8_lossy(&bytes).into_owned()
        }
        // Tokens: delete, repeat, replace or swap.
        1 => {
            let mut toks: Vec<String> = tokens(text).into_iter().map(str::to_string).collect();
            if toks.is_empty() {
                return (*rng.pick(WORDS)).to_string();
            }
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(toks.len());
                match rng.below(4) {
                    0 => {
                        toks.remove(i);
                        if toks.is_empty() {
                            break;
                        }
                    }
                    1 => {
                        let t = toks[i].clone();
                        toks.insert(i, t);
                    }
                    2 => toks[i] = (*rng.pick(WORDS)).to_string(),
                    _ => {
                        let j = rng.below(toks.len());
                        toks.swap(i, j);
                    }
                }
            }
            toks.concat()
        }
        // Lines: delete, repeat, swap, or take one from another seed.
        _ => {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let i = rng.below(lines.len());
            match rng.below(4) {
                0 => {
                    lines.remove(i);
                }
                1 => {
                    let l = lines[i].clone();
                    lines.insert(i, l);
                }
                2 => {
                    let j = rng.below(lines.len());
                    lines.swap(i, j);
                }
                _ => {
                    let other: Vec<&str> = rng.pick(corpus).lines().collect();
                    if !other.is_empty() {
                        let l = other[rng.below(other.len())].to_string();
                        lines.insert(i, l);
                    }
                }
            }
            lines.join("\n")
        }
    }
}

/// Pathological shapes, each a whole file.
fn shapes() -> Vec<String> {
    let mut out = Vec::new();
    // Deep inheritance, one parameter per level.
    let mut deep = String::from("class C0 { param p0 = 1; pole x; x = p0; }\n");
    for i in 1..300 {
        deep.push_str(&format!(
            "class C{i} extends C{} {{ param p{i} = p{} + 1; }}\n",
            i - 1,
            i - 1
        ));
    }
    deep.push_str("scheme Deep { c: C299; static { record c.x; } }\n");
    out.push(deep);
    // Relations connected to their own inputs, alone and in rings.
    out.push(
        "class L { pole a; pole b; rel b from (a) { b = sin(a) + 1; } }\n\
         scheme Loop { x0: L; x1: L; x2: L; connect x0.b = x0.a; connect x1.b = x2.a; connect x2.b = x1.a; static { record x0.a, x1.a; } }\n"
            .to_string(),
    );
    // Parameters that are not numbers.
    out.push(
        "class N { param t = 0/0; param y = interp(t, [0, 1], [0, 1]); param z = clamp(t, 0, 1); pole p; p = y + z + sqrt(-1); }\n\
         scheme Nan { n: N; static { record n.p; } }\n"
            .to_string(),
    );
    // Many instances.
    let mut many = String::from(
        "class R { pole p1; pole p2; pole Q; param R = 1; p1 - p2 = R * Q; }\nclass S { pole p; p = 1; }\nscheme Many {\n    s: S;\n",
    );
    for i in 0..500 {
        many.push_str(&format!("    r{i}: R;\n"));
    }
    many.push_str("    connect s.p = r0.p1;\n");
    for i in 0..499 {
        many.push_str(&format!("    connect r{i}.p2 = r{}.p1;\n", i + 1));
    }
    many.push_str("    static { record r0.Q; }\n}\n");
    out.push(many);
    // Deep nesting.
    out.push(format!(
        "class D {{ pole x; x = {}1{}; }}\nscheme Nest {{ d: D; static {{ record d.x; }} }}\n",
        "(".repeat(500),
        ")".repeat(500)
    ));
    out
}

/// Checks `text` (with the library when `with_lib`); the panic message if it panics.
fn run_case(text: &str, with_lib: Option<&[(String, String)]>) -> Option<String> {
    let mut sources = vec![("fuzz.spec".to_string(), text.to_string())];
    if let Some(lib) = with_lib {
        sources.extend(lib.iter().cloned());
    }
    catch_unwind(AssertUnwindSafe(|| {
        check(&sources, 1);
    }))
    .err()
    .map(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".to_string())
    })
}

/// A name for a crash case from its text.
fn digest(text: &str) -> u64 {
    use std::hash::{DefaultHasher, Hash, Hasher};
    let mut h = DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

#[test]
fn the_check_path_survives_mutated_and_pathological_input() {
    let root = repo_root();
    let kept = root.join("tests/cases/fuzz");
    let lib = library();
    // The regression cases first.
    for path in spec_files(&kept) {
        let text = std::fs::read_to_string(&path).unwrap();
        for with in [None, Some(lib.as_slice())] {
            if let Some(msg) = run_case(&text, with) {
                panic!("{}: {msg}", path.display());
            }
        }
    }
    let mut corpus: Vec<String> = spec_files(&root.join("specs"))
        .into_iter()
        .chain(spec_files(&root.join("tests/cases")))
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .collect();
    corpus.extend(shapes());
    let seconds: u64 = std::env::var("FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let seed: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2026);
    let mut rng = Rng::new(seed);
    let started = Instant::now();
    let (mut cases, mut slowest) = (0u64, (Duration::ZERO, String::new()));
    let mut crashes = Vec::new();
    while started.elapsed() < Duration::from_secs(seconds) {
        let mut text = rng.pick(&corpus).clone();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&mut rng, &text, &corpus);
        }
        let with = (rng.below(4) == 0).then_some(lib.as_slice());
        let t = Instant::now();
        let crash = run_case(&text, with);
        let took = t.elapsed();
        if took > slowest.0 {
            slowest = (took, text.chars().take(200).collect());
        }
        cases += 1;
        if let Some(msg) = crash {
            std::fs::create_dir_all(&kept).unwrap();
            let path = kept.join(format!("crash-{:016x}.spec", digest(&text)));
            std::fs::write(&path, &text).unwrap();
            crashes.push(format!("{}: {msg}", path.display()));
        }
    }
    println!(
        "fuzz: {cases} cases in {:.1} s from seed {seed}; slowest {:.3} s",
        started.elapsed().as_secs_f64(),
        slowest.0.as_secs_f64()
    );
    assert!(
        crashes.is_empty(),
        "crashes (kept under tests/cases/fuzz):\n{}",
        crashes.join("\n")
    );
}
