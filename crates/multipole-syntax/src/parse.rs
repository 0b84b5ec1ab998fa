//! The parser: pest pairs into the syntax tree, and pest errors into diagnostics (here, once).

use std::sync::LazyLock;

use pest::Parser as _;
use pest::iterators::{Pair, Pairs};
use pest::pratt_parser::{Assoc, Op, PrattParser};

use crate::ast::*;
use crate::{Code, Diagnostic, FileId, Span};

#[derive(pest_derive::Parser)]
#[grammar = "grammar.pest"]
struct SpecParser;

static PRATT: LazyLock<PrattParser<Rule>> = LazyLock::new(|| {
    PrattParser::new()
        .op(Op::infix(Rule::or, Assoc::Left))
        .op(Op::infix(Rule::and, Assoc::Left))
        .op(Op::infix(Rule::eq, Assoc::Left) | Op::infix(Rule::ne, Assoc::Left))
        .op(Op::infix(Rule::lt, Assoc::Left)
            | Op::infix(Rule::le, Assoc::Left)
            | Op::infix(Rule::gt, Assoc::Left)
            | Op::infix(Rule::ge, Assoc::Left))
        .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
        .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
        .op(Op::prefix(Rule::neg) | Op::prefix(Rule::not))
        .op(Op::infix(Rule::pow, Assoc::Right))
});

/// Parses one file. Returns the tree when the text follows the grammar, and the diagnostics found.
/// Never panics, whatever the input.
pub fn parse_file(file: FileId, src: &str) -> (Option<SourceFile>, Vec<Diagnostic>) {
    if let Some(tree) = crate::fast::parse(file, src) {
        return (Some(tree), Vec::new());
    }
    parse_with_pest(file, src)
}

/// [`parse_file`] by pest alone: the reference that the fast parser is tested against, and the
/// parser of every text the fast one leaves (with its diagnostics).
pub(crate) fn parse_with_pest(file: FileId, src: &str) -> (Option<SourceFile>, Vec<Diagnostic>) {
    pest::set_error_detail(false);
    match SpecParser::parse(Rule::file, src) {
        Ok(mut pairs) => {
            let mut cx = Cx {
                file,
                src,
                diags: Vec::new(),
                depth: 0,
                reported_depth: false,
            };
            let Some(top) = pairs.next() else {
                return (None, vec![]);
            };
            let tree = cx.file(top);
            (Some(tree), cx.diags)
        }
        Err(err) => {
            // Parse again with error detail, which makes pest keep the literal tokens it tried
            // (`;`, `=`), not only rule names; it slows parsing, so only a failed text pays.
            pest::set_error_detail(true);
            let detailed = SpecParser::parse(Rule::file, src).err().unwrap_or(err);
            pest::set_error_detail(false);
            (None, vec![syntax_diagnostic(file, src, detailed)])
        }
    }
}

fn syntax_diagnostic(file: FileId, src: &str, err: pest::error::Error<Rule>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let (start, end) = match err.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((s, e)) => (s, e),
    };
    // Point at the offending character (or token) rather than at nothing.
    let end = if end > start {
        end
    } else {
        let rest = &src[start.min(src.len())..];
        start + rest.chars().next().map_or(0, char::len_utf8)
    };
    if let Some(d) = keyword_typo(file, src, start) {
        return d;
    }
    let found = describe_found(&src[start.min(src.len())..]);
    let mut expected: Vec<String> = Vec::new();
    if let ErrorVariant::ParsingError { positives, .. } = &err.variant {
        expected.extend(
            positives
                .iter()
                .filter_map(|r| rule_name(*r))
                .map(str::to_string),
        );
    }
    if let Some(attempts) = err.parse_attempts() {
        for t in attempts.expected_tokens() {
            // Punctuation only: keywords are covered by the rule names, ranges are not helpful.
            let token = t.to_string();
            if !token.is_empty()
                && !token.contains("..")
                && !["/*", "//", "///", "_", ".", "%", "\"", "\\"].contains(&token.as_str())
                && !token
                    .chars()
                    .any(|c| c.is_alphanumeric() || c.is_whitespace())
            {
                expected.push(format!("`{token}`"));
            }
        }
    }
    expected.sort_unstable();
    expected.dedup();
    let message = match &err.variant {
        ErrorVariant::CustomError { message } => message.clone(),
        ErrorVariant::ParsingError { .. } if expected.is_empty() => format!("unexpected {found}"),
        ErrorVariant::ParsingError { .. } => {
            let list: Vec<&str> = expected.iter().map(String::as_str).collect();
            format!("expected {}, found {found}", join_or(&list))
        }
    };
    // When the offending token starts a new line, the mistake is usually at the end of the line
    // before (a missing `;`): point there, and at the token too.
    let before = &src[..start.min(src.len())];
    let trimmed = before.trim_end();
    if before[trimmed.len()..].contains('\n') && !trimmed.is_empty() {
        let at = trimmed.len();
        return Diagnostic::new(Code::Syntax, Span::new(file, at, at), message)
            .with_primary_label("expected here")
            .with_label(Span::new(file, start, end), format!("found {found}"));
    }
    Diagnostic::new(Code::Syntax, Span::new(file, start, end), message).with_primary_label("here")
}

/// The reserved words: never a name (`docs/language.md`'s list).
pub(crate) const RESERVED: &[&str] = &[
    "package", "use", "class", "scheme", "extends", "param", "pole", "var", "input", "state",
    "der", "limit", "split", "mode", "rel", "let", "if", "then", "else", "repeat", "break",
    "connect", "static", "dynamic", "true", "false",
];

/// Whether `name` is one of [`RESERVED`]; most names of a large scheme (`r12`, `p1`, `Q`) are
/// told apart by their length or a character no keyword has, before any comparison.
pub(crate) fn is_reserved(name: &str) -> bool {
    (2..=7).contains(&name.len())
        && name.bytes().all(|c| c.is_ascii_lowercase())
        && RESERVED.contains(&name)
}

/// The words that begin a declaration, a statement or a process item.
const STATEMENT_WORDS: &[&str] = &[
    "package",
    "use",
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
    "step",
    "until",
    "init",
    "tolerance",
    "on",
    "off",
];

/// A misspelt keyword at the start of the statement where parsing failed (`parm m: kg;`): a
/// name that is no keyword, followed by another name, and near one of [`STATEMENT_WORDS`].
fn keyword_typo(file: FileId, src: &str, at: usize) -> Option<Diagnostic> {
    let at = at.min(src.len());
    let start = src[..at].rfind([';', '{', '}']).map_or(0, |i| i + 1);
    // Past blanks and line comments to the statement's first word.
    let mut word_at = start;
    loop {
        let rest = &src[word_at..at];
        let trimmed = rest.trim_start();
        word_at += rest.len() - trimmed.len();
        if trimmed.starts_with("//") {
            word_at += trimmed.find('\n').unwrap_or(trimmed.len());
        } else {
            break;
        }
    }
    let rest = &src[word_at..];
    let len = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    let word = &rest[..len];
    if word.is_empty() || word_at > at || STATEMENT_WORDS.contains(&word) {
        return None;
    }
    let after = rest[len..].trim_start_matches([' ', '\t']);
    if !after.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        return None;
    }
    let limit = (word.len() / 3).max(1);
    let (_, meant) = STATEMENT_WORDS
        .iter()
        .map(|k| (strsim::damerau_levenshtein(word, k), *k))
        .filter(|(d, _)| *d <= limit)
        .min()?;
    Some(
        Diagnostic::new(
            Code::Syntax,
            Span::new(file, word_at, word_at + len),
            format!("unknown keyword `{word}`; did you mean `{meant}`?"),
        )
        .with_primary_label("not a keyword"),
    )
}

fn describe_found(rest: &str) -> String {
    let rest = rest.trim_start_matches([' ', '\t']);
    match rest.chars().next() {
        None => "end of file".to_string(),
        Some('\n' | '\r') => "end of line".to_string(),
        Some(c) if c.is_alphanumeric() || c == '_' => {
            let word: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '.')
                .take(24)
                .collect();
            format!("`{word}`")
        }
        Some(c) => format!("`{c}`"),
    }
}

fn join_or(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Readable names of the rules that appear in "expected ..." lists; `None` hides a rule.
fn rule_name(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "end of file",
        Rule::ident => "a name",
        Rule::path => "a name",
        Rule::number | Rule::quantity => "a number",
        Rule::integer => "an integer",
        Rule::string => "a string",
        Rule::boolean => "`true` or `false`",
        Rule::expr => "an expression",
        Rule::unit => "a unit",
        Rule::unit_factor | Rule::unit_base | Rule::unit_name => "a unit",
        Rule::kw_package => "`package`",
        Rule::kw_use | Rule::use_decl | Rule::use_file => "`use`",
        Rule::kw_class | Rule::class_decl => "`class`",
        Rule::kw_scheme | Rule::scheme_decl => "`scheme`",
        Rule::kw_extends | Rule::extends => "`extends`",
        Rule::param_decl | Rule::kw_param => "`param`",
        Rule::pole_decl | Rule::kw_pole => "`pole`",
        Rule::var_decl | Rule::kw_var => "`var`",
        Rule::input_decl | Rule::kw_input | Rule::source_item => "`input`",
        Rule::state_decl | Rule::kw_state => "`state`",
        Rule::der_decl | Rule::kw_der => "`der`",
        Rule::limit_decl | Rule::kw_limit => "`limit`",
        Rule::split_decl | Rule::kw_split => "`split`",
        Rule::mode_decl | Rule::kw_mode => "`mode`",
        Rule::rel_decl | Rule::kw_rel => "`rel`",
        Rule::equation => "an equation",
        Rule::kw_let | Rule::let_stmt => "`let`",
        Rule::kw_if | Rule::if_stmt | Rule::if_expr => "`if`",
        Rule::kw_then => "`then`",
        Rule::kw_else => "`else`",
        Rule::kw_repeat | Rule::repeat_stmt => "`repeat`",
        Rule::kw_break | Rule::break_stmt => "`break`",
        Rule::assign_stmt => "an assignment",
        Rule::kw_connect | Rule::connect_decl => "`connect`",
        Rule::kw_static | Rule::static_block => "`static`",
        Rule::kw_dynamic | Rule::dynamic_block => "`dynamic`",
        Rule::instance_decl => "an instance",
        Rule::kw_from => "`from`",
        Rule::kw_to => "`to`",
        Rule::kw_in => "`in`",
        Rule::kw_on => "`on`",
        Rule::kw_off => "`off`",
        Rule::kw_start => "`start`",
        Rule::sweep_item => "`sweep`",
        Rule::sweep_range => "`from`",
        Rule::sweep_list => "`over`",
        Rule::iterate_item => "`iterate`",
        Rule::tolerance_item => "`tolerance`",
        Rule::iterate_setting
        | Rule::iter_max
        | Rule::iter_adjust
        | Rule::iter_abs
        | Rule::iter_rel
        | Rule::iter_method => "an iteration setting (max, adjust, abs, rel, method)",
        Rule::record_item => "`record`",
        Rule::record_rate | Rule::record_every | Rule::record_each => "`every` or `each`",
        Rule::plot_item => "`plot`",
        Rule::summary_item => "`summary`",
        Rule::surface_item => "`surface`",
        Rule::sample_item => "`sample`",
        Rule::sweep_random => "`random`",
        Rule::stat => {
            "a statistic (`max`, `min`, `final`, `mean`, `rms`, `time_of_max`, `time_of_min`)"
        }
        Rule::method_item => "`method`",
        Rule::step_item => "`step`",
        Rule::until_item => "`until`",
        Rule::init_item => "`init`",
        Rule::args => "`(`",
        Rule::named_arg => "an argument `name = value`",
        Rule::list => "a list `[...]`",
        Rule::unit_ann => "`:`",
        Rule::init => "`=`",
        Rule::block => "`{`",
        Rule::rel_names => "a name list `(a, b)`",
        Rule::use_glob => "`.*`",
        Rule::split_start => "`start`",
        Rule::or
        | Rule::and
        | Rule::eq
        | Rule::ne
        | Rule::lt
        | Rule::le
        | Rule::gt
        | Rule::ge
        | Rule::add
        | Rule::sub
        | Rule::mul
        | Rule::div
        | Rule::pow => "an operator",
        Rule::neg | Rule::not | Rule::call => return None,
        Rule::doc | Rule::docs => "a doc comment",
        _ => return None,
    })
}

/// How deep expressions and blocks may nest, counting every operator on the way down (a sum of
/// n terms is n deep). Every later phase walks trees recursively; this bound keeps them within
/// the stack, far above what any model needs.
pub const MAX_NESTING: usize = 1000;

/// The longest name, in bytes (a name is ASCII: a letter or `_`, then letters, digits and `_`).
/// Flattening copies a name into every full name that goes through it (`line.t[3].Q1`) and
/// into messages, so a name of 10,000 letters given to an array of 10⁶, or to a connection
/// that a loop of 10⁷ repeats, is gigabytes; no name a person or a generator writes is near
/// this.
pub const MAX_NAME: usize = 255;

struct Cx<'s> {
    file: FileId,
    src: &'s str,
    diags: Vec<Diagnostic>,
    /// The nesting of the expression or block being read.
    depth: usize,
    reported_depth: bool,
}

impl Cx<'_> {
    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        Span::new(self.file, s.start(), s.end())
    }

    /// The span of a rule that ends in an optional or repeated part, without the blanks and
    /// comments that pest's implicit whitespace leaves at its end when that part is absent
    /// (`if c { }` followed by a comment, a unit followed by `// in Pa`).
    fn tight(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        Span::new(
            self.file,
            s.start(),
            content_end(self.src, s.start(), s.end()),
        )
    }

    fn file(&mut self, pair: Pair<'_, Rule>) -> SourceFile {
        let mut package = None;
        let mut items = Vec::new();
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::package_decl => {
                    let span = self.span(&p);
                    let mut inner = p.into_inner();
                    let docs = self.docs(inner.next());
                    inner.next(); // kw_package
                    let path = self.path(inner.next());
                    package = Some(PackageDecl { docs, path, span });
                }
                Rule::use_decl => items.push(Item::Use(self.use_decl(p))),
                Rule::use_file => {
                    let span = self.span(&p);
                    let mut inner = p.into_inner();
                    let docs = self.docs(inner.next());
                    inner.next(); // kw_use
                    let path = inner
                        .next()
                        .and_then(|s| s.into_inner().next())
                        .map(|s| unescape(s.as_str()))
                        .unwrap_or_default();
                    items.push(Item::File(UseFile { docs, path, span }));
                }
                Rule::class_decl => items.push(Item::Class(self.class_decl(p))),
                Rule::scheme_decl => items.push(Item::Scheme(self.scheme_decl(p))),
                _ => {}
            }
        }
        SourceFile { package, items }
    }

    fn docs(&mut self, pair: Option<Pair<'_, Rule>>) -> Vec<String> {
        let Some(pair) = pair else { return vec![] };
        pair.into_inner()
            .map(|d| {
                let text = d.into_inner().next().map_or("", |t| t.as_str());
                text.strip_prefix(' ')
                    .unwrap_or(text)
                    .trim_end()
                    .to_string()
            })
            .collect()
    }

    /// A name; a reserved word where a name stands is an error. The grammar takes any word as
    /// a name (checking every name against every keyword made a fifth of the parse), and every
    /// place that a keyword starts is tried before a name, so only a misplaced keyword gets here.
    fn name(&mut self, pair: &Pair<'_, Rule>) -> Ident {
        let name = pair.as_str();
        let span = self.span(pair);
        if is_reserved(name) {
            self.diags.push(
                Diagnostic::new(Code::Syntax, span, format!("`{name}` is a reserved word"))
                    .with_primary_label("a reserved word cannot be a name")
                    .with_note(format!("rename it, say `{name}_`")),
            );
        }
        let name = if name.len() > MAX_NAME {
            self.diags.push(
                Diagnostic::new(
                    Code::Syntax,
                    span,
                    format!("a name of {} characters", name.len()),
                )
                .with_primary_label(format!("a name has at most {MAX_NAME} characters")),
            );
            // What follows reads the name cut to the longest there may be (the error stands);
            // a name is ASCII, so any length is a character's end.
            name.get(..MAX_NAME).unwrap_or(name)
        } else {
            name
        };
        Ident {
            name: Name::from(name),
            span,
        }
    }

    fn ident(&mut self, pair: Option<Pair<'_, Rule>>) -> Ident {
        match pair {
            Some(p) => self.name(&p),
            None => Ident {
                name: Name::default(),
                span: Span::default(),
            },
        }
    }

    /// A `path` or a `ref_path` (whose segments may carry indices).
    fn path(&mut self, pair: Option<Pair<'_, Rule>>) -> Path {
        let Some(pair) = pair else {
            return Path::plain(&[], Span::default());
        };
        let span = self.span(&pair);
        let mut segments: Vec<Ident> = Vec::new();
        let mut indices: Vec<Option<Index>> = Vec::new();
        for p in pair.into_inner() {
            if p.as_rule() == Rule::index {
                let Some(i) = p.into_inner().next() else {
                    continue;
                };
                let index = match i.as_rule() {
                    Rule::index_all => Index::All,
                    Rule::index_range => {
                        let mut r = i.into_inner();
                        let a = self.expr(r.next());
                        let b = self.expr(r.next());
                        Index::Range(a, b)
                    }
                    _ => Index::One(self.expr(Some(i))),
                };
                indices.resize(segments.len(), None);
                if let Some(last) = indices.last_mut() {
                    *last = Some(index);
                }
            } else {
                segments.push(self.name(&p));
            }
        }
        let indices = (!indices.is_empty()).then(|| {
            indices.resize(segments.len(), None);
            indices.into_boxed_slice()
        });
        Path::new(&segments, indices, span)
    }

    fn integer(&mut self, pair: Option<Pair<'_, Rule>>) -> u32 {
        let Some(pair) = pair else { return 0 };
        match pair.as_str().parse::<u32>() {
            Ok(n) => n,
            Err(_) => {
                let span = self.span(&pair);
                self.diags.push(
                    Diagnostic::new(Code::BadNumber, span, "integer too large")
                        .with_primary_label(format!("at most {}", u32::MAX)),
                );
                // 1 is harmless wherever a count is used, so no second error follows.
                1
            }
        }
    }

    fn use_decl(&mut self, pair: Pair<'_, Rule>) -> UseDecl {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let docs = self.docs(inner.next());
        inner.next(); // kw_use
        let path = self.path(inner.next());
        let glob = inner.next().is_some();
        UseDecl {
            docs,
            path,
            glob,
            span,
        }
    }

    fn class_decl(&mut self, pair: Pair<'_, Rule>) -> ClassDecl {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let docs = self.docs(inner.next());
        inner.next(); // kw_class
        let name = self.ident(inner.next());
        let mut extends = Vec::new();
        let mut members = Vec::new();
        for p in inner {
            if p.as_rule() == Rule::extends {
                extends = p
                    .into_inner()
                    .filter(|q| q.as_rule() == Rule::path)
                    .map(|q| self.path(Some(q)))
                    .collect();
            } else {
                members.push(self.member(p));
            }
        }
        ClassDecl {
            docs,
            name,
            extends,
            members,
            span,
        }
    }

    fn member(&mut self, pair: Pair<'_, Rule>) -> Member {
        let span = self.span(&pair);
        let rule = pair.as_rule();
        let mut inner = pair.into_inner();
        let docs = self.docs(inner.next());
        let decl_kind = match rule {
            Rule::param_decl => Some(DeclKind::Param),
            Rule::pole_decl => Some(DeclKind::Pole),
            Rule::var_decl => Some(DeclKind::Var),
            Rule::input_decl => Some(DeclKind::Input),
            Rule::state_decl => Some(DeclKind::State),
            _ => None,
        };
        let kind = if let Some(kind) = decl_kind {
            let mut shared = false;
            if inner.next().is_some_and(|k| k.as_rule() == Rule::kw_shared) {
                shared = true;
                inner.next(); // kw_param
            }
            let name = self.ident(inner.next());
            let mut unit = None;
            let mut value = None;
            for p in inner {
                match p.as_rule() {
                    Rule::unit_ann => unit = Some(self.unit_ann(p)),
                    Rule::init => value = Some(self.expr(p.into_inner().next())),
                    _ => {}
                }
            }
            MemberKind::Decl(Decl {
                shared,
                kind,
                name,
                unit,
                value,
            })
        } else {
            match rule {
                Rule::der_decl => {
                    inner.next();
                    let name = self.ident(inner.next());
                    let rhs = self.expr(inner.next());
                    MemberKind::Der { name, rhs }
                }
                Rule::limit_decl => {
                    inner.next();
                    let name = self.ident(inner.next());
                    inner.next(); // kw_in
                    let lo = self.expr(inner.next());
                    let hi = self.expr(inner.next());
                    MemberKind::Limit { name, lo, hi }
                }
                Rule::split_decl => {
                    inner.next();
                    let name = self.ident(inner.next());
                    let mut unit = None;
                    let mut partner = None;
                    let mut start = None;
                    for p in inner {
                        match p.as_rule() {
                            Rule::unit_ann => unit = Some(self.unit_ann(p)),
                            Rule::ident => partner = Some(self.ident(Some(p))),
                            Rule::split_start => start = Some(self.expr(p.into_inner().nth(1))),
                            _ => {}
                        }
                    }
                    let partner = partner.unwrap_or_else(|| self.ident(None));
                    MemberKind::Split {
                        name,
                        unit,
                        partner,
                        start,
                    }
                }
                Rule::mode_decl => {
                    inner.next();
                    let name = self.ident(inner.next());
                    let initial = inner.next().is_some_and(|b| b.as_str() == "true");
                    inner.next(); // kw_on
                    let on = self.expr(inner.next());
                    inner.next(); // kw_off
                    let off = self.expr(inner.next());
                    MemberKind::Mode {
                        name,
                        initial,
                        on,
                        off,
                    }
                }
                Rule::rel_decl => {
                    inner.next();
                    let outputs = self.names(inner.next());
                    inner.next(); // kw_from
                    let inputs = self.names(inner.next());
                    let body = self.block(inner.next());
                    MemberKind::Rel(RelDecl {
                        outputs,
                        inputs,
                        body,
                    })
                }
                Rule::port_decl => {
                    inner.next(); // kw_port
                    let name = self.ident(inner.next());
                    let (members, list) = match inner.next() {
                        Some(l) if l.as_rule() == Rule::port_list => {
                            (l.into_inner().map(|m| self.port_member(m)).collect(), true)
                        }
                        Some(m) => (vec![self.port_member(m)], false),
                        None => (vec![], false),
                    };
                    MemberKind::Port(PortDecl {
                        name,
                        members,
                        list,
                    })
                }
                Rule::instance_decl => {
                    MemberKind::Instance(self.instance_decl(span, docs.clone(), inner))
                }
                Rule::connect_decl => {
                    MemberKind::Connect(self.connect_decl(span, docs.clone(), inner))
                }
                Rule::for_decl => MemberKind::For(self.for_decl(span, docs.clone(), inner)),
                Rule::modify_decl => {
                    MemberKind::Modify(self.modify_decl(span, docs.clone(), inner))
                }
                _ => {
                    // equation
                    let lhs = self.expr(inner.next());
                    let rhs = self.expr(inner.next());
                    MemberKind::Equation { lhs, rhs }
                }
            }
        };
        Member { docs, kind, span }
    }

    fn port_member(&mut self, pair: Pair<'_, Rule>) -> PortMember {
        let span = self.span(&pair);
        let mut flow = None;
        let mut path = None;
        for p in pair.into_inner() {
            if p.as_rule() == Rule::flow_mark {
                let out = p.into_inner().any(|q| q.as_rule() == Rule::flow_out);
                flow = Some(if out { FlowSign::Out } else { FlowSign::In });
            } else {
                path = Some(self.path(Some(p)));
            }
        }
        let path = path.unwrap_or_else(|| self.path(None));
        PortMember { path, flow, span }
    }

    /// The rest of an `instance_decl` after its docs.
    fn instance_decl(
        &mut self,
        span: Span,
        docs: Vec<String>,
        inner: Pairs<'_, Rule>,
    ) -> InstanceDecl {
        let mut inner = inner.peekable();
        let name = self.ident(inner.next());
        let class = self.path(inner.next());
        let mut size = None;
        let mut args = Vec::new();
        for p in inner {
            match p.as_rule() {
                Rule::array_size => size = Some(Box::new(self.expr(p.into_inner().next()))),
                _ => args = self.args(Some(p)),
            }
        }
        InstanceDecl {
            docs: docs.into(),
            name,
            class,
            size,
            args: args.into(),
            span,
        }
    }

    /// The rest of a `connect_decl` after its docs.
    fn connect_decl(
        &mut self,
        span: Span,
        docs: Vec<String>,
        mut inner: Pairs<'_, Rule>,
    ) -> ConnectDecl {
        inner.next(); // kw_connect
        let ends = inner.map(|p| self.path(Some(p))).collect();
        ConnectDecl::new(docs.into(), ends, span)
    }

    /// The rest of a `modify_decl` after its docs.
    fn modify_decl(
        &mut self,
        span: Span,
        docs: Vec<String>,
        mut inner: Pairs<'_, Rule>,
    ) -> ModifyDecl {
        let target = self.path(inner.next());
        let args = self.args(inner.next());
        ModifyDecl {
            docs,
            target,
            args,
            span,
        }
    }

    /// The rest of a `for_decl` after its docs.
    fn for_decl(&mut self, span: Span, docs: Vec<String>, mut inner: Pairs<'_, Rule>) -> ForDecl {
        inner.next(); // kw_for
        let var = self.ident(inner.next());
        inner.next(); // kw_in
        let from = self.expr(inner.next());
        let to = self.expr(inner.next());
        let mut body = Vec::new();
        let deep = self.too_deep(1, span);
        self.depth += 1;
        for p in inner.filter(|_| !deep) {
            let item_span = self.span(&p);
            let rule = p.as_rule();
            let mut q = p.into_inner();
            let item_docs = self.docs(q.next());
            body.push(match rule {
                Rule::connect_decl => ForItem::Connect(self.connect_decl(item_span, item_docs, q)),
                Rule::modify_decl => ForItem::Modify(self.modify_decl(item_span, item_docs, q)),
                _ => ForItem::For(self.for_decl(item_span, item_docs, q)),
            });
        }
        self.depth -= 1;
        ForDecl {
            docs,
            var,
            from,
            to,
            body,
            span,
        }
    }

    /// Variables as shown: each `ref_path` with the `display_unit` after it and the `stat`
    /// before it.
    fn shown(&mut self, pairs: Pairs<'_, Rule>) -> Vec<Shown> {
        let mut out: Vec<Shown> = Vec::new();
        let mut stat = None;
        for p in pairs {
            match p.as_rule() {
                Rule::stat => stat = Stat::from_word(p.as_str()),
                Rule::display_unit => {
                    if let Some(last) = out.last_mut() {
                        last.unit = Some(self.unit_ann(p));
                    }
                }
                Rule::ref_path => out.push(Shown {
                    path: self.path(Some(p)),
                    unit: None,
                    stat: stat.take(),
                }),
                _ => {}
            }
        }
        out
    }

    /// The unit of `unit_ann` (`: Pa`) or `display_unit` (`in MPa`).
    fn unit_ann(&mut self, pair: Pair<'_, Rule>) -> Unit {
        let unit = pair.into_inner().find(|p| p.as_rule() == Rule::unit);
        let span = unit.as_ref().map_or_else(Span::default, |u| self.tight(u));
        let mut text = String::new();
        if let Some(u) = unit {
            unit_text(u, &mut text);
        }
        Unit { text, span }
    }

    fn names(&mut self, pair: Option<Pair<'_, Rule>>) -> Vec<Ident> {
        let Some(pair) = pair else { return vec![] };
        pair.into_inner().map(|p| self.ident(Some(p))).collect()
    }

    fn block(&mut self, pair: Option<Pair<'_, Rule>>) -> Block {
        let Some(pair) = pair else {
            return Block {
                stmts: vec![],
                span: Span::default(),
            };
        };
        let span = self.span(&pair);
        if self.too_deep(1, span) {
            return Block {
                stmts: vec![],
                span,
            };
        }
        self.depth += 1;
        let stmts = pair.into_inner().map(|p| self.stmt(p)).collect();
        self.depth -= 1;
        Block { stmts, span }
    }

    fn stmt(&mut self, pair: Pair<'_, Rule>) -> Stmt {
        let span = self.tight(&pair);
        let rule = pair.as_rule();
        let mut inner = pair.into_inner();
        let kind = match rule {
            Rule::let_stmt => {
                inner.next();
                let name = self.ident(inner.next());
                let value = self.expr(inner.next());
                StmtKind::Let { name, value }
            }
            Rule::assign_stmt => {
                let name = self.ident(inner.next());
                let value = self.expr(inner.next());
                StmtKind::Assign { name, value }
            }
            Rule::if_stmt => {
                inner.next();
                let cond = self.expr(inner.next());
                let then = self.block(inner.next());
                let mut otherwise = None;
                if inner.next().is_some() {
                    // kw_else, then either an if_stmt or a block
                    if let Some(p) = inner.next() {
                        otherwise = Some(Box::new(if p.as_rule() == Rule::if_stmt {
                            Else::If(self.stmt(p))
                        } else {
                            Else::Block(self.block(Some(p)))
                        }));
                    }
                }
                StmtKind::If {
                    cond,
                    then,
                    otherwise,
                }
            }
            Rule::repeat_stmt => {
                inner.next();
                let count = self.integer(inner.next());
                let body = self.block(inner.next());
                StmtKind::Repeat { count, body }
            }
            _ => StmtKind::Break,
        };
        Stmt { kind, span }
    }

    /// Reports nesting beyond [`MAX_NESTING`] once; returns whether it is too deep.
    fn too_deep(&mut self, added: usize, span: Span) -> bool {
        if self.depth + added <= MAX_NESTING {
            return false;
        }
        if !self.reported_depth {
            self.reported_depth = true;
            self.diags.push(
                Diagnostic::new(Code::Syntax, span, "expression or block nested too deeply")
                    .with_primary_label(format!(
                        "more than {MAX_NESTING} levels of operators or blocks"
                    ))
                    .with_note("split it with `var` declarations or `let`s"),
            );
        }
        true
    }

    fn expr(&mut self, pair: Option<Pair<'_, Rule>>) -> Expr {
        let Some(pair) = pair else {
            return Expr {
                kind: ExprKind::Bool(false),
                span: Span::default(),
            };
        };
        let span = self.span(&pair);
        let tokens = pair.clone().into_inner().count();
        if self.too_deep(tokens, span) {
            return Expr {
                kind: ExprKind::Number {
                    value: 0.0,
                    text: "0".to_string(),
                    unit: None,
                },
                span,
            };
        }
        self.depth += tokens;
        let e = self.expr_inner(pair);
        self.depth -= tokens;
        e
    }

    fn expr_inner(&mut self, pair: Pair<'_, Rule>) -> Expr {
        let file = self.file;
        PRATT
            .map_primary(|p| self.primary(p))
            .map_prefix(|op, operand| {
                let s = op.as_span();
                let span = Span::new(file, s.start(), s.end()).to(operand.span);
                let op = if op.as_rule() == Rule::neg {
                    UnaryOp::Neg
                } else {
                    UnaryOp::Not
                };
                Expr {
                    kind: ExprKind::Unary {
                        op,
                        operand: Box::new(operand),
                    },
                    span,
                }
            })
            .map_infix(|lhs, op, rhs| {
                let op = match op.as_rule() {
                    Rule::or => BinaryOp::Or,
                    Rule::and => BinaryOp::And,
                    Rule::eq => BinaryOp::Eq,
                    Rule::ne => BinaryOp::Ne,
                    Rule::lt => BinaryOp::Lt,
                    Rule::le => BinaryOp::Le,
                    Rule::gt => BinaryOp::Gt,
                    Rule::ge => BinaryOp::Ge,
                    Rule::add => BinaryOp::Add,
                    Rule::sub => BinaryOp::Sub,
                    Rule::mul => BinaryOp::Mul,
                    Rule::div => BinaryOp::Div,
                    _ => BinaryOp::Pow,
                };
                let span = lhs.span.to(rhs.span);
                Expr {
                    kind: ExprKind::Binary {
                        op,
                        lhs: Box::new(lhs),
                        rhs: Box::new(rhs),
                    },
                    span,
                }
            })
            .parse(pair.into_inner())
    }

    fn exprs(&mut self, pairs: Pairs<'_, Rule>) -> Vec<Expr> {
        pairs
            .filter(|p| p.as_rule() == Rule::expr)
            .map(|p| self.expr(Some(p)))
            .collect()
    }

    fn primary(&mut self, pair: Pair<'_, Rule>) -> Expr {
        let span = self.tight(&pair);
        let kind = match pair.as_rule() {
            Rule::number => {
                let text = pair.as_str().to_string();
                let value: f64 = text.parse().unwrap_or(f64::NAN);
                if !value.is_finite() {
                    self.diags.push(
                        Diagnostic::new(Code::BadNumber, span, "number out of range")
                            .with_primary_label("this is not a finite number"),
                    );
                }
                ExprKind::Number {
                    value,
                    text,
                    unit: None,
                }
            }
            Rule::quantity => {
                let mut inner = pair.into_inner();
                let number = inner.next().map(|n| self.primary(n));
                let unit = inner.next().map(|u| {
                    let span = self.tight(&u);
                    let mut text = String::new();
                    unit_text(u, &mut text);
                    Box::new(Unit { text, span })
                });
                match number.map(|n| n.kind) {
                    Some(ExprKind::Number { value, text, .. }) => {
                        ExprKind::Number { value, text, unit }
                    }
                    _ => ExprKind::Bool(false),
                }
            }
            Rule::boolean => ExprKind::Bool(pair.as_str() == "true"),
            Rule::path => ExprKind::Path(self.path(Some(pair))),
            Rule::list => ExprKind::List(self.exprs(pair.into_inner())),
            Rule::call => {
                let mut inner = pair.into_inner();
                let func = self.ident(inner.next());
                ExprKind::Call {
                    func,
                    args: self.exprs(inner),
                }
            }
            Rule::if_expr => {
                let mut inner = pair.into_inner().filter(|p| p.as_rule() == Rule::expr);
                let cond = self.expr(inner.next());
                let then = self.expr(inner.next());
                let otherwise = self.expr(inner.next());
                ExprKind::If {
                    cond: Box::new(cond),
                    then: Box::new(then),
                    otherwise: Box::new(otherwise),
                }
            }
            // A parenthesised expression.
            _ => return self.expr(Some(pair)),
        };
        Expr { kind, span }
    }

    fn scheme_decl(&mut self, pair: Pair<'_, Rule>) -> SchemeDecl {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let docs = self.docs(inner.next());
        inner.next(); // kw_scheme
        let name = self.ident(inner.next());
        let mut base = None;
        let mut items = SchemeItems::with_capacity(span.file, 0, 0);
        for p in inner {
            if p.as_rule() == Rule::scheme_base {
                base = Some(self.path(p.into_inner().nth(1)));
            } else {
                items.push(self.scheme_item(p));
            }
        }
        SchemeDecl {
            docs,
            name,
            base,
            items,
            span,
        }
    }

    fn scheme_item(&mut self, pair: Pair<'_, Rule>) -> SchemeItem {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::use_decl => SchemeItem::Use(Box::new(self.use_decl(pair))),
            Rule::param_decl => SchemeItem::Param(Box::new(self.member(pair))),
            rule @ (Rule::instance_decl
            | Rule::connect_decl
            | Rule::for_decl
            | Rule::modify_decl) => {
                let mut inner = pair.into_inner();
                let docs = self.docs(inner.next());
                match rule {
                    Rule::instance_decl => {
                        SchemeItem::Instance(Box::new(self.instance_decl(span, docs, inner)))
                    }
                    Rule::connect_decl => {
                        SchemeItem::Connect(Box::new(self.connect_decl(span, docs, inner)))
                    }
                    Rule::for_decl => SchemeItem::For(Box::new(self.for_decl(span, docs, inner))),
                    _ => SchemeItem::Modify(Box::new(self.modify_decl(span, docs, inner))),
                }
            }
            rule => {
                let kind = if rule == Rule::static_block {
                    ProcessKind::Static
                } else {
                    ProcessKind::Dynamic
                };
                let mut inner = pair.into_inner().peekable();
                let docs = self.docs(inner.next());
                inner.next(); // keyword
                let amend = inner.next_if(|p| p.as_rule() == Rule::amend).is_some();
                let items = inner.map(|p| self.process_item(p)).collect();
                SchemeItem::Process(Box::new(ProcessBlock {
                    docs,
                    kind,
                    amend,
                    items,
                    span,
                }))
            }
        }
    }

    fn args(&mut self, pair: Option<Pair<'_, Rule>>) -> Vec<NamedArg> {
        let Some(pair) = pair else { return vec![] };
        pair.into_inner()
            .map(|a| {
                let span = self.tight(&a);
                let mut inner = a.into_inner();
                let name = self.ident(inner.next());
                let value = self.expr(inner.next());
                NamedArg { name, value, span }
            })
            .collect()
    }

    fn process_item(&mut self, pair: Pair<'_, Rule>) -> ProcessItem {
        let span = self.span(&pair);
        let rule = pair.as_rule();
        let mut inner = pair.into_inner();
        let docs = self.docs(inner.next());
        let kind = match rule {
            Rule::sweep_item => {
                let target = self.path(inner.next());
                let range = match inner.next() {
                    Some(r) if r.as_rule() == Rule::sweep_range => {
                        let mut r = r.into_inner();
                        r.next(); // kw_from
                        let from = self.expr(r.next());
                        r.next(); // kw_to
                        let to = self.expr(r.next());
                        let points = self.integer(r.next());
                        SweepRange::Points { from, to, points }
                    }
                    Some(r) if r.as_rule() == Rule::sweep_random => {
                        let mut r = r.into_inner();
                        let dist = self.ident(r.next());
                        let a = self.expr(r.next());
                        let b = self.expr(r.next());
                        let points = self.integer(r.next());
                        let seed = self.integer(r.next());
                        SweepRange::Random {
                            dist,
                            a,
                            b,
                            points,
                            seed,
                        }
                    }
                    Some(r) => {
                        let list = r.into_inner().next();
                        SweepRange::List(
                            list.map(|l| self.exprs(l.into_inner())).unwrap_or_default(),
                        )
                    }
                    None => SweepRange::List(vec![]),
                };
                ProcessItemKind::Sweep { target, range }
            }
            Rule::iterate_item | Rule::tolerance_item => {
                let tolerance = rule == Rule::tolerance_item;
                let settings = inner
                    .map(|s| {
                        let span = self.tight(&s);
                        let Some(setting) = s.into_inner().next() else {
                            return IterSetting {
                                kind: IterSettingKind::Max(0),
                                span,
                            };
                        };
                        let rule = setting.as_rule();
                        let mut v = setting.into_inner();
                        let kind = match rule {
                            Rule::iter_max => IterSettingKind::Max(self.integer(v.next())),
                            Rule::iter_adjust => IterSettingKind::Adjust(self.expr(v.next())),
                            Rule::iter_abs => IterSettingKind::Abs(self.expr(v.next())),
                            Rule::iter_rel => {
                                v.next(); // kw_rel
                                IterSettingKind::Rel(self.expr(v.next()))
                            }
                            _ => IterSettingKind::Method(self.ident(v.next())),
                        };
                        IterSetting { kind, span }
                    })
                    .collect();
                if tolerance {
                    ProcessItemKind::Tolerance(settings)
                } else {
                    ProcessItemKind::Iterate(settings)
                }
            }
            Rule::record_item => {
                let mut vars = Vec::new();
                let mut rate = None;
                for p in inner {
                    match p.as_rule() {
                        Rule::ref_path => vars.push(Shown {
                            path: self.path(Some(p)),
                            unit: None,
                            stat: None,
                        }),
                        Rule::display_unit => {
                            if let Some(last) = vars.last_mut() {
                                last.unit = Some(self.unit_ann(p));
                            }
                        }
                        _ => {
                            if let Some(r) = p.into_inner().next() {
                                rate = Some(if r.as_rule() == Rule::record_every {
                                    RecordRate::Every(self.expr(r.into_inner().next()))
                                } else {
                                    RecordRate::Each(self.integer(r.into_inner().next()))
                                });
                            }
                        }
                    }
                }
                ProcessItemKind::Record { vars, rate }
            }
            Rule::plot_item => {
                let title = inner
                    .next()
                    .and_then(|s| s.into_inner().next())
                    .map(|s| unescape(s.as_str()))
                    .unwrap_or_default();
                let mut paths = self.shown(inner);
                let x = paths.pop().unwrap_or_else(|| Shown {
                    path: self.path(None),
                    unit: None,
                    stat: None,
                });
                ProcessItemKind::Plot {
                    title,
                    ys: paths,
                    x,
                }
            }
            Rule::sample_item => {
                let method = self.ident(inner.next());
                let points = self.integer(inner.next());
                let seed = self.integer(inner.next());
                let vars = inner
                    .filter(|p| p.as_rule() == Rule::sample_var)
                    .map(|p| {
                        let span = self.tight(&p);
                        let mut v = p.into_inner();
                        let target = self.path(v.next());
                        v.next(); // kw_in
                        let lo = self.expr(v.next());
                        let hi = self.expr(v.next());
                        SampleVar {
                            target,
                            lo,
                            hi,
                            span,
                        }
                    })
                    .collect();
                ProcessItemKind::Sample {
                    method,
                    points,
                    seed,
                    vars,
                }
            }
            Rule::surface_item => {
                let title = inner
                    .next()
                    .and_then(|s| s.into_inner().next())
                    .map(|s| unescape(s.as_str()))
                    .unwrap_or_default();
                let mut axes = self.shown(inner).into_iter();
                let mut next = |p: &mut Self| {
                    axes.next().unwrap_or_else(|| Shown {
                        path: p.path(None),
                        unit: None,
                        stat: None,
                    })
                };
                let (z, time, x) = (next(self), next(self), next(self));
                ProcessItemKind::Surface { title, z, time, x }
            }
            Rule::summary_item => {
                let stats: Vec<Shown> = inner
                    .filter(|p| p.as_rule() == Rule::summary_stat)
                    .flat_map(|p| self.shown(p.into_inner()))
                    .collect();
                ProcessItemKind::Summary(stats)
            }
            Rule::method_item => ProcessItemKind::Method(self.ident(inner.next())),
            Rule::step_item => ProcessItemKind::Step(self.expr(inner.next())),
            Rule::until_item => ProcessItemKind::Until(self.expr(inner.next())),
            Rule::init_item => ProcessItemKind::Init(self.ident(inner.next())),
            _ => {
                inner.next(); // kw_input
                let target = self.path(inner.next());
                let source = self.ident(inner.next());
                let args = self.args(inner.next());
                ProcessItemKind::Input {
                    target,
                    source,
                    args,
                }
            }
        };
        ProcessItem { docs, kind, span }
    }
}

/// Where pest's implicit whitespace (`WHITESPACE* ~ (COMMENT ~ WHITESPACE*)*`) that starts at
/// `pos` ends: blanks, `/* */` comments and `//` comments, but not `///` doc comments (`////` is
/// a comment again); an unclosed `/*` is not skipped. Both parsers skip with this.
pub(crate) fn skip_blank(src: &str, mut pos: usize) -> usize {
    let b = src.as_bytes();
    loop {
        while let Some(b' ' | b'\t' | b'\r' | b'\n') = b.get(pos) {
            pos += 1;
        }
        let rest = &b[pos..];
        if rest.starts_with(b"/*") {
            match src[pos + 2..].find("*/") {
                Some(k) => pos += 2 + k + 2,
                None => return pos,
            }
        } else if rest.starts_with(b"//")
            && (rest.get(2) != Some(&b'/') || rest.starts_with(b"////"))
        {
            pos += src[pos..].find('\n').unwrap_or(src.len() - pos);
        } else {
            return pos;
        }
    }
}

/// The end of the text of `src[start..end]` without the blanks and comments at its end. The
/// rules trimmed with it (units, arguments, `if`s, statements, iteration settings) hold no
/// strings, so every `//` in them starts a comment.
fn content_end(src: &str, start: usize, end: usize) -> usize {
    let (mut i, mut last) = (start, start);
    while i < end {
        let next = skip_blank(src, i);
        if next > i {
            i = next;
        } else {
            i += 1;
            last = i;
        }
    }
    last
}

/// A unit's text as written without blanks or comments: `Pa * s / m3` is `Pa*s/m3`.
fn unit_text(unit: Pair<'_, Rule>, out: &mut String) {
    for p in unit.into_inner() {
        match p.as_rule() {
            Rule::unit_op => out.push_str(p.as_str()),
            _ => {
                for q in p.into_inner() {
                    if q.as_rule() == Rule::unit_exp {
                        out.push('^');
                        out.push_str(q.as_str());
                    } else if let Some(base) = q.into_inner().next() {
                        if base.as_rule() == Rule::unit {
                            out.push('(');
                            unit_text(base, out);
                            out.push(')');
                        } else {
                            out.push_str(base.as_str());
                        }
                    }
                }
            }
        }
    }
}

pub(crate) fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => out.push('\n'),
                Some(other) => out.push(other),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}
