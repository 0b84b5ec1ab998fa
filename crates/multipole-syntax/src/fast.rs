//! The fast path of [`crate::parse_file`]: a hand-written recursive-descent parser of the
//! language that `grammar.pest` defines, building the same tree with the same spans.
//!
//! pest stays the reference. This parser only ever answers "here is the tree pest would build"
//! or "ask pest": whenever the text is not plainly well formed (a syntax error, a reserved word
//! used as a name, a number out of range, nesting near the limit, one of the grammar's odd
//! corners such as a literal keyword glued to the next word, `record` followed by `v0.p`
//! without a space), it gives up and pest parses the text again, with its diagnostics.
//! So the tree and every diagnostic are pest's; what this parser adds is speed: pest builds a
//! queue of every token of the file before the tree is made, and its implicit whitespace rule
//! alone was a fifth of a large scheme's check (callgrind); the 10⁵ chain of
//! `docs/performance.md` parses in 0.23 s here against 1.7 s with pest.
//!
//! Invariant: when [`parse`] returns a tree, pest's parser accepts the same text without a
//! diagnostic and builds a tree equal to it, spans included. Tested on every spec file of the
//! repository and on random edits of them (`tests` below).
//!
//! How it mirrors the grammar: each function parses one rule from the first character of its
//! first token to the last character of its last token, and the caller skips blanks and comments
//! between tokens, where pest's implicit `WHITESPACE` and `COMMENT` apply; atomic rules (names,
//! paths, numbers, strings, doc comments) skip nothing inside. Choices are made on the first
//! word, in the grammar's order; the one place where the grammar backtracks over a whole
//! alternative (a modification or an equation in a class) backtracks here too.

use smallvec::SmallVec;

use crate::ast::*;
use crate::parse::{MAX_NAME, MAX_NESTING, is_reserved, skip_blank};
use crate::{FileId, Span};

/// Parses one file, or returns `None` for pest to parse it (see the module's documentation).
pub(crate) fn parse(file: FileId, src: &str) -> Option<SourceFile> {
    let mut p = P {
        src: src.as_bytes(),
        text: src,
        pos: 0,
        file,
        level: 0,
        guard: 0,
        semicolons: Semicolons::default(),
    };
    p.file().ok()
}

/// Why a rule did not parse: `Fail` where pest's rule would fail at the same place too (the
/// caller may try the grammar's next alternative), `Bail` where this parser gives the text to
/// pest (nothing more is tried).
#[derive(Debug)]
enum Stop {
    Fail,
    Bail,
}

type R<T> = Result<T, Stop>;

/// How deep this parser's own recursion may go before it leaves the text to pest (which
/// reports nesting beyond [`MAX_NESTING`]).
const MAX_GUARD: usize = 200;

struct P<'s> {
    src: &'s [u8],
    text: &'s str,
    pos: usize,
    file: FileId,
    /// Blocks and loops around the expression being read (pest's `Cx::depth` outside an
    /// expression).
    level: usize,
    /// The recursion of expressions, units and statements being read.
    guard: usize,
    semicolons: Semicolons,
}

/// How many `;` follow a place in the text: at most as many as a scheme's items from there,
/// which a scheme's list of items reserves at once. A large scheme has millions of items, and
/// a list grown by doubling touches twice their memory and copies them each time (at the 10⁶
/// mesh, a fifth of the parse's page faults). Counted forward only, so once over the text
/// however many schemes a file has.
#[derive(Default)]
struct Semicolons {
    /// In the whole text, once counted.
    total: Option<usize>,
    /// Counted up to here, and how many were before it.
    cursor: usize,
    before: usize,
}

impl Semicolons {
    fn after(&mut self, src: &[u8], pos: usize) -> usize {
        // By blocks whose counts fit a byte, which the compiler turns into vector compares
        // (six times the speed of counting byte by byte: 23 ms for the 10⁶ mesh's 364 MB).
        let count = |bytes: &[u8]| {
            let blocks = bytes.chunks_exact(64);
            let rest = blocks.remainder().iter().filter(|&&b| b == b';').count();
            blocks.fold(rest, |n, block| {
                n + block.iter().map(|&b| u8::from(b == b';')).sum::<u8>() as usize
            })
        };
        let total = *self.total.get_or_insert_with(|| count(src));
        if pos > self.cursor {
            self.before += count(&src[self.cursor..pos]);
            self.cursor = pos;
        }
        total - self.before
    }
}

fn ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

impl<'s> P<'s> {
    fn span(&self, start: usize) -> Span {
        Span::new(self.file, start, self.pos)
    }

    fn peek(&self) -> Option<u8> {
        self.src.get(self.pos).copied()
    }

    fn peek_at(&self, ahead: usize) -> Option<u8> {
        self.src.get(self.pos + ahead).copied()
    }

    fn at(&self, lit: &[u8]) -> bool {
        self.src[self.pos..].starts_with(lit)
    }

    /// Pest's implicit whitespace between tokens.
    fn skip(&mut self) {
        self.pos = skip_blank(self.text, self.pos);
    }

    /// Skips, then expects the punctuation `lit`.
    fn expect(&mut self, lit: &[u8]) -> R<()> {
        self.skip();
        if self.at(lit) {
            self.pos += lit.len();
            Ok(())
        } else {
            Err(Stop::Fail)
        }
    }

    /// The end of the word at `pos` (`ident`: a letter or `_`, then letters, digits and `_`).
    fn word_end(&self) -> Option<usize> {
        if !self.peek().is_some_and(ident_start) {
            return None;
        }
        let mut end = self.pos + 1;
        while self.src.get(end).copied().is_some_and(ident_char) {
            end += 1;
        }
        Some(end)
    }

    /// The word at `pos`, or "" where none starts.
    fn word(&self) -> &'s str {
        match self.word_end() {
            Some(end) => &self.text[self.pos..end],
            None => "",
        }
    }

    /// Skips, then expects the keyword `kw` as a whole word.
    fn keyword(&mut self, kw: &str) -> R<()> {
        self.skip();
        if self.word() == kw {
            self.pos += kw.len();
            Ok(())
        } else {
            Err(Stop::Fail)
        }
    }

    /// Whether the next token after the word at `pos` is `c` (looking past blanks and comments).
    fn word_then(&mut self, c: u8) -> bool {
        let Some(end) = self.word_end() else {
            return false;
        };
        let save = self.pos;
        self.pos = end;
        self.skip();
        let yes = self.peek() == Some(c);
        self.pos = save;
        yes
    }

    /// Runs `f`; where it fails as pest would, puts the position back.
    fn attempt<T>(&mut self, f: impl FnOnce(&mut Self) -> R<T>) -> R<Option<T>> {
        let (save, guard) = (self.pos, self.guard);
        match f(self) {
            Ok(t) => Ok(Some(t)),
            Err(Stop::Fail) => {
                self.pos = save;
                self.guard = guard;
                Ok(None)
            }
            Err(Stop::Bail) => Err(Stop::Bail),
        }
    }

    fn deeper(&mut self) -> R<()> {
        self.guard += 1;
        if self.guard > MAX_GUARD {
            return Err(Stop::Bail);
        }
        Ok(())
    }

    /// Items, each read by `item` from its first character, up to and including the `}` that
    /// closes them.
    fn until_close<T>(&mut self, mut item: impl FnMut(&mut Self) -> R<T>) -> R<Vec<T>> {
        let mut items = Vec::new();
        self.each_until_close(|p| {
            items.push(item(p)?);
            Ok(())
        })?;
        Ok(items)
    }

    /// [`Self::until_close`], each item read by `item` wherever it keeps it.
    fn each_until_close(&mut self, mut item: impl FnMut(&mut Self) -> R<()>) -> R<()> {
        loop {
            self.skip();
            if self.peek() == Some(b'}') {
                self.pos += 1;
                return Ok(());
            }
            item(self)?;
        }
    }

    /// `item ("," item)*`, or nothing, up to and including `close`, after the opening bracket.
    /// With `trailing`, a comma may stand before `close`, and alone (`(,)`), as in arguments
    /// and lists. Fails where pest's rule would.
    fn separated<T>(
        &mut self,
        close: u8,
        trailing: bool,
        mut item: impl FnMut(&mut Self) -> R<T>,
    ) -> R<Vec<T>> {
        let mut items = Vec::new();
        self.skip();
        if self.peek() == Some(close) {
            self.pos += 1;
            return Ok(items);
        }
        if trailing && self.peek() == Some(b',') {
            self.pos += 1;
            self.expect(&[close])?;
            return Ok(items);
        }
        loop {
            self.skip();
            items.push(item(self)?);
            self.skip();
            match self.peek() {
                Some(b',') => {
                    self.pos += 1;
                    self.skip();
                    if trailing && self.peek() == Some(close) {
                        self.pos += 1;
                        return Ok(items);
                    }
                }
                Some(c) if c == close => {
                    self.pos += 1;
                    return Ok(items);
                }
                _ => return Err(Stop::Fail),
            }
        }
    }

    // ------------------------------------------------------------------------ lexical

    /// A name (skipping first); a reserved word is left to pest, which reports it.
    fn name(&mut self) -> R<Ident> {
        self.skip();
        self.name_here()
    }

    fn name_here(&mut self) -> R<Ident> {
        let start = self.pos;
        let name = self.word_here()?;
        Ok(Ident {
            name: Name::from(name),
            span: self.span(start),
        })
    }

    /// The identifier at `pos` (not a reserved word), moving past it.
    fn word_here(&mut self) -> R<&'s str> {
        let end = self.word_end().ok_or(Stop::Fail)?;
        let word = &self.text[self.pos..end];
        // A reserved word, or a name too long, is pest's to report.
        if is_reserved(word) || word.len() > MAX_NAME {
            return Err(Stop::Bail);
        }
        self.pos = end;
        Ok(word)
    }

    /// `path = ${ ident ~ ("." ~ ident)* }` (skipping first).
    fn path(&mut self) -> R<Path> {
        self.skip();
        let start = self.pos;
        self.dotted_names(false)?;
        Ok(Path::written(&self.text[start..self.pos], self.span(start)))
    }

    /// A path's names from `pos`, a dot between each two, read as far as they go: whether an
    /// index follows a name (`[`, where it stops, when `indexed` allows one). A path of names
    /// alone (nearly every one) is then its text as written, without a name made for each
    /// segment and the names joined again: a large scheme's connections have millions.
    fn dotted_names(&mut self, indexed: bool) -> R<bool> {
        loop {
            self.word_here()?;
            if indexed && self.peek() == Some(b'[') {
                return Ok(true);
            }
            if self.peek() == Some(b'.') && self.peek_at(1).is_some_and(ident_start) {
                self.pos += 1;
            } else {
                return Ok(false);
            }
        }
    }

    /// `ref_path = ${ ident ~ index? ~ ("." ~ ident ~ index?)* }` (skipping first).
    fn ref_path(&mut self) -> R<Path> {
        self.skip();
        let start = self.pos;
        // A path with an index is read again, segment by segment.
        if self.dotted_names(true)? {
            self.pos = start;
            return self.indexed_path();
        }
        Ok(Path::written(&self.text[start..self.pos], self.span(start)))
    }

    /// A `ref_path` with an index, at its start.
    fn indexed_path(&mut self) -> R<Path> {
        let start = self.pos;
        let mut segments: SmallVec<[Ident; 4]> = SmallVec::new();
        let mut indices: Vec<Option<Index>> = Vec::new();
        loop {
            segments.push(self.name_here()?);
            if self.peek() == Some(b'[') {
                let index = self.index()?;
                indices.resize(segments.len(), None);
                if let Some(last) = indices.last_mut() {
                    *last = Some(index);
                }
            }
            if self.peek() == Some(b'.') && self.peek_at(1).is_some_and(ident_start) {
                self.pos += 1;
            } else {
                break;
            }
        }
        let indices = (!indices.is_empty()).then(|| {
            indices.resize(segments.len(), None);
            indices.into_boxed_slice()
        });
        Ok(Path::new(&segments, indices, self.span(start)))
    }

    /// `index = !{ "[" ~ (index_all | index_range | expr) ~ "]" }`, at its `[`.
    fn index(&mut self) -> R<Index> {
        self.pos += 1;
        self.skip();
        let index = if self.peek() == Some(b'*') {
            self.pos += 1;
            Index::All
        } else {
            let a = self.expr()?;
            let save = self.pos;
            self.skip();
            if self.at(b"..") {
                self.pos += 2;
                let b = self.expr()?;
                Index::Range(a, b)
            } else {
                self.pos = save;
                Index::One(a)
            }
        };
        // Any failure inside a path's index is a failure of the whole text.
        self.expect(b"]").map_err(|_| Stop::Bail)?;
        Ok(index)
    }

    /// `integer = @{ ASCII_DIGIT+ }` (skipping first); one too large for pest's parse is left
    /// to pest.
    fn integer(&mut self) -> R<u32> {
        self.skip();
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        if self.pos == start {
            return Err(Stop::Fail);
        }
        self.text[start..self.pos].parse().map_err(|_| Stop::Bail)
    }

    /// `number`, at its first character.
    fn number(&mut self) -> R<Expr> {
        let start = self.pos;
        let digits = |p: &mut Self| {
            let from = p.pos;
            while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                p.pos += 1;
            }
            p.pos > from
        };
        if self.peek().is_some_and(|c| c.is_ascii_digit()) {
            digits(self);
            if self.peek() == Some(b'.') && self.peek_at(1) != Some(b'.') {
                self.pos += 1;
                digits(self);
            }
        } else {
            self.pos += 1; // the `.` of `.5`
            if !digits(self) {
                return Err(Stop::Fail);
            }
        }
        if let Some(b'e' | b'E') = self.peek() {
            let save = self.pos;
            self.pos += 1;
            if let Some(b'+' | b'-') = self.peek() {
                self.pos += 1;
            }
            if !digits(self) {
                self.pos = save;
            }
        }
        let text = &self.text[start..self.pos];
        let value: f64 = text.parse().map_err(|_| Stop::Bail)?;
        if !value.is_finite() {
            return Err(Stop::Bail);
        }
        let text = text.to_string();
        // `quantity = { number ~ "[" ~ unit ~ "]" }`: a unit in brackets after the number.
        let save = self.pos;
        self.skip();
        let unit = if self.peek() == Some(b'[') {
            self.pos += 1;
            self.skip();
            let from = self.pos;
            let mut unit = String::new();
            self.unit(&mut unit).map_err(|_| Stop::Bail)?;
            let span = self.span(from);
            self.expect(b"]").map_err(|_| Stop::Bail)?;
            Some(Box::new(Unit { text: unit, span }))
        } else {
            self.pos = save;
            None
        };
        Ok(Expr {
            kind: ExprKind::Number { value, text, unit },
            span: self.span(start),
        })
    }

    /// `string`'s inner text, unescaped, at its opening quote.
    fn string(&mut self) -> R<String> {
        self.skip();
        if self.peek() != Some(b'"') {
            return Err(Stop::Fail);
        }
        self.pos += 1;
        let start = self.pos;
        loop {
            match self.peek() {
                Some(b'"') => break,
                Some(b'\\') if matches!(self.peek_at(1), Some(b'"' | b'\\' | b'n')) => {
                    self.pos += 2;
                }
                None | Some(b'\\' | b'\n') => return Err(Stop::Bail),
                Some(_) => self.pos += 1,
            }
        }
        let inner = &self.text[start..self.pos];
        self.pos += 1;
        Ok(crate::parse::unescape(inner))
    }

    /// `docs = { doc* }` (skipping first): the texts of the doc comments before an item.
    fn docs(&mut self) -> Vec<String> {
        let mut out = Vec::new();
        self.skip();
        // Skipping has eaten every `//` and `////` comment, so `///` here is a doc comment.
        while self.at(b"///") {
            self.pos += 3;
            let rest = &self.text[self.pos..];
            let len = rest.find('\n').unwrap_or(rest.len());
            let text = &rest[..len];
            out.push(
                text.strip_prefix(' ')
                    .unwrap_or(text)
                    .trim_end()
                    .to_string(),
            );
            self.pos += len;
            self.skip();
        }
        out
    }

    // ------------------------------------------------------------------------ files

    fn file(&mut self) -> R<SourceFile> {
        let mut package = None;
        let mut items = Vec::new();
        loop {
            self.skip();
            let start = self.pos;
            let docs = self.docs();
            match self.word() {
                "package" if package.is_none() && items.is_empty() => {
                    self.keyword("package")?;
                    let path = self.path()?;
                    self.expect(b";")?;
                    package = Some(PackageDecl {
                        docs,
                        path,
                        span: self.span(start),
                    });
                }
                "use" => {
                    let at = self.pos;
                    self.keyword("use")?;
                    self.skip();
                    if self.peek() == Some(b'"') {
                        let path = self.string()?;
                        self.expect(b";")?;
                        items.push(Item::File(UseFile {
                            docs,
                            path,
                            span: self.span(start),
                        }));
                    } else {
                        self.pos = at;
                        items.push(Item::Use(self.use_decl(start, docs)?));
                    }
                }
                "class" => items.push(Item::Class(self.class_decl(start, docs)?)),
                "scheme" => items.push(Item::Scheme(self.scheme_decl(start, docs)?)),
                _ if docs.is_empty() && self.pos == self.src.len() => break,
                _ => return Err(Stop::Fail),
            }
        }
        Ok(SourceFile { package, items })
    }

    fn use_decl(&mut self, start: usize, docs: Vec<String>) -> R<UseDecl> {
        self.keyword("use")?;
        let path = self.path()?;
        self.skip();
        let glob = self.peek() == Some(b'.');
        if glob {
            self.pos += 1;
            self.expect(b"*")?;
        }
        self.expect(b";")?;
        Ok(UseDecl {
            docs,
            path,
            glob,
            span: self.span(start),
        })
    }

    // ------------------------------------------------------------------------ classes

    fn class_decl(&mut self, start: usize, docs: Vec<String>) -> R<ClassDecl> {
        self.keyword("class")?;
        let name = self.name()?;
        self.skip();
        let mut extends = Vec::new();
        if self.word() == "extends" {
            self.keyword("extends")?;
            extends.push(self.path()?);
            loop {
                self.skip();
                if self.peek() != Some(b',') {
                    break;
                }
                self.pos += 1;
                extends.push(self.path()?);
            }
        }
        self.expect(b"{")?;
        let members = self.until_close(Self::member)?;
        Ok(ClassDecl {
            docs,
            name,
            extends,
            members,
            span: self.span(start),
        })
    }

    /// One `class_item`, chosen as pest's ordered choice would.
    fn member(&mut self) -> R<Member> {
        let start = self.pos;
        let docs = self.docs();
        let word = self.word();
        let kind = if self.word_then(b':') {
            // `x: C;` (a keyword before `:` is a reserved word that `name` leaves to pest).
            MemberKind::Instance(self.instance_decl(start, docs.clone())?)
        } else {
            match word {
                "shared" | "param" | "pole" | "var" | "input" | "state" => {
                    MemberKind::Decl(self.decl(word)?)
                }
                "der" => {
                    self.keyword("der")?;
                    let name = self.name()?;
                    self.expect(b"=")?;
                    let rhs = self.expr()?;
                    self.expect(b";")?;
                    MemberKind::Der { name, rhs }
                }
                "limit" => {
                    self.keyword("limit")?;
                    let name = self.name()?;
                    let (lo, hi) = self.bounds()?;
                    MemberKind::Limit { name, lo, hi }
                }
                "split" => {
                    self.keyword("split")?;
                    let name = self.name()?;
                    let unit = self.unit_ann()?;
                    self.expect(b"=")?;
                    let partner = self.name()?;
                    self.skip();
                    let start = if self.word() == "start" {
                        self.keyword("start")?;
                        Some(self.expr()?)
                    } else {
                        None
                    };
                    self.expect(b";")?;
                    MemberKind::Split {
                        name,
                        unit,
                        partner,
                        start,
                    }
                }
                "mode" => {
                    self.keyword("mode")?;
                    let name = self.name()?;
                    self.expect(b"=")?;
                    self.skip();
                    let initial = match self.word() {
                        "true" => true,
                        "false" => false,
                        _ => return Err(Stop::Bail),
                    };
                    self.pos += self.word().len();
                    self.expect(b"{")?;
                    self.keyword("on")?;
                    let on = self.expr()?;
                    self.expect(b";")?;
                    self.keyword("off")?;
                    let off = self.expr()?;
                    self.expect(b";")?;
                    self.expect(b"}")?;
                    MemberKind::Mode {
                        name,
                        initial,
                        on,
                        off,
                    }
                }
                "rel" => {
                    self.keyword("rel")?;
                    let outputs = self.rel_names()?;
                    self.keyword("from")?;
                    let inputs = self.rel_names()?;
                    let body = self.block()?;
                    MemberKind::Rel(RelDecl {
                        outputs,
                        inputs,
                        body,
                    })
                }
                "port" => MemberKind::Port(self.port_decl()?),
                "connect" => MemberKind::Connect(self.connect_decl(start, docs.clone())?),
                "for" => MemberKind::For(self.for_decl(start, docs.clone())?),
                _ => {
                    // A modification if it parses as one, else an equation.
                    let modify = if word.is_empty() {
                        None
                    } else {
                        self.attempt(|p| p.modify_decl(start, docs.clone()))?
                    };
                    match modify {
                        Some(m) => MemberKind::Modify(m),
                        None => {
                            let lhs = self.expr()?;
                            self.expect(b"=")?;
                            let rhs = self.expr()?;
                            self.expect(b";")?;
                            MemberKind::Equation { lhs, rhs }
                        }
                    }
                }
            }
        };
        // Every kind has consumed its closing `;` or `}`.
        Ok(Member {
            docs,
            kind,
            span: self.span(start),
        })
    }

    /// `param_decl`, `pole_decl`, `var_decl`, `input_decl`, `state_decl` after their docs.
    fn decl(&mut self, word: &str) -> R<Decl> {
        let shared = word == "shared";
        if shared {
            self.keyword("shared")?;
            self.keyword("param").map_err(|_| Stop::Bail)?;
        } else {
            self.keyword(word)?;
        }
        let kind = match word {
            "shared" | "param" => DeclKind::Param,
            "pole" => DeclKind::Pole,
            "var" => DeclKind::Var,
            "input" => DeclKind::Input,
            _ => DeclKind::State,
        };
        let name = self.name()?;
        let unit = self.unit_ann()?;
        self.skip();
        let value = if self.peek() == Some(b'=') && kind != DeclKind::Pole {
            self.pos += 1;
            Some(self.expr()?)
        } else {
            None
        };
        self.expect(b";")?;
        Ok(Decl {
            shared,
            kind,
            name,
            unit,
            value,
        })
    }

    /// `kw_in ~ "[" ~ expr ~ "," ~ expr ~ "]" ~ ";"`: a limit's or a sample's range.
    fn bounds(&mut self) -> R<(Expr, Expr)> {
        self.keyword("in")?;
        self.expect(b"[")?;
        let lo = self.expr()?;
        self.expect(b",")?;
        let hi = self.expr()?;
        self.expect(b"]")?;
        self.expect(b";")?;
        Ok((lo, hi))
    }

    /// `shown = _{ ref_path ~ display_unit? }`, `display_unit = { kw_in ~ unit }`.
    fn shown(&mut self) -> R<Shown> {
        let path = self.ref_path()?;
        let save = self.pos;
        self.skip();
        if self.word() != "in" {
            self.pos = save;
            return Ok(Shown {
                path,
                unit: None,
                stat: None,
            });
        }
        self.pos += 2;
        self.skip();
        let start = self.pos;
        let mut text = String::new();
        self.unit(&mut text).map_err(|_| Stop::Bail)?;
        let span = self.span(start);
        Ok(Shown {
            path,
            unit: Some(Unit { text, span }),
            stat: None,
        })
    }

    /// The statistic word at `pos`, if it is one (`stat = @{ ... ~ !(ident_char | ".") }`).
    fn stat_word(&self) -> Option<Stat> {
        let w = self.word();
        let stat = Stat::from_word(w)?;
        (self.peek_at(w.len()) != Some(b'.')).then_some(stat)
    }

    /// `plot_y = _{ (stat ~ !(kw_against | kw_in | "," | ";"))? ~ shown }`.
    fn plot_y(&mut self) -> R<Shown> {
        self.skip();
        let save = self.pos;
        if let Some(stat) = self.stat_word() {
            self.pos += stat.word().len();
            self.skip();
            let next = self.word();
            let blocked =
                next == "against" || next == "in" || matches!(self.peek(), Some(b',' | b';'));
            if !blocked {
                let mut shown = self.shown()?;
                shown.stat = Some(stat);
                return Ok(shown);
            }
            self.pos = save;
        }
        self.shown()
    }

    /// `unit_ann?`: `: unit`.
    fn unit_ann(&mut self) -> R<Option<Unit>> {
        self.skip();
        if self.peek() != Some(b':') {
            return Ok(None);
        }
        self.pos += 1;
        self.skip();
        let start = self.pos;
        let mut text = String::new();
        self.unit(&mut text)?;
        Ok(Some(Unit {
            text,
            span: self.span(start),
        }))
    }

    /// `unit = { unit_factor ~ (unit_op ~ unit_factor)* }`, at its first character.
    /// Writes the unit's text without blanks or comments into `out`.
    fn unit(&mut self, out: &mut String) -> R<()> {
        self.deeper()?;
        self.unit_factor(out)?;
        loop {
            let save = self.pos;
            self.skip();
            match self.peek() {
                Some(b'/') if matches!(self.peek_at(1), Some(b'/' | b'*')) => {
                    return Err(Stop::Bail);
                }
                Some(op @ (b'*' | b'/')) => {
                    out.push(char::from(op));
                    self.pos += 1;
                    self.skip();
                    self.unit_factor(out).map_err(|_| Stop::Bail)?;
                }
                _ => {
                    self.pos = save;
                    break;
                }
            }
        }
        self.guard -= 1;
        Ok(())
    }

    /// `unit_factor = { unit_base ~ ("^" ~ unit_exp)? }`, at its first character.
    fn unit_factor(&mut self, out: &mut String) -> R<()> {
        let start = self.pos;
        match self.peek() {
            Some(b'(') => {
                self.pos += 1;
                self.skip();
                out.push('(');
                self.unit(out)?;
                self.expect(b")")?;
                out.push(')');
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'%' => {
                self.pos += 1;
                while self.peek().is_some_and(|c| c.is_ascii_alphanumeric()) {
                    self.pos += 1;
                }
                out.push_str(&self.text[start..self.pos]);
            }
            Some(b'1') => {
                self.pos += 1;
                out.push('1');
            }
            _ => return Err(Stop::Fail),
        }
        let save = self.pos;
        self.skip();
        if self.peek() == Some(b'^') {
            self.pos += 1;
            self.skip();
            let exp = self.pos;
            if self.peek() == Some(b'-') {
                self.pos += 1;
            }
            let from = self.pos;
            while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                self.pos += 1;
            }
            if self.pos == from {
                return Err(Stop::Bail);
            }
            out.push('^');
            out.push_str(&self.text[exp..self.pos]);
        } else {
            self.pos = save;
        }
        Ok(())
    }

    /// `rel_names = { "(" ~ (ident ~ ("," ~ ident)*)? ~ ")" | ident }`.
    fn rel_names(&mut self) -> R<Vec<Ident>> {
        self.skip();
        if self.peek() != Some(b'(') {
            return Ok(vec![self.name()?]);
        }
        self.pos += 1;
        self.separated(b')', false, Self::name)
    }

    /// `port_decl` after its docs.
    fn port_decl(&mut self) -> R<PortDecl> {
        // A port that does not parse may be an instance or a member named `port`: pest's.
        let bail = |_| Stop::Bail;
        self.keyword("port")?;
        let name = self.name().map_err(bail)?;
        self.expect(b"=").map_err(bail)?;
        self.skip();
        let (members, list) = if self.peek() == Some(b'(') {
            self.pos += 1;
            let members = self
                .separated(b')', false, Self::port_member)
                .map_err(bail)?;
            if members.is_empty() {
                return Err(Stop::Bail);
            }
            (members, true)
        } else {
            (vec![self.port_member()?], false)
        };
        self.expect(b";").map_err(bail)?;
        Ok(PortDecl {
            name,
            members,
            list,
        })
    }

    /// `port_member = { flow_mark ~ ref_path | ref_path }`, `flow_mark = { kw_flow ~ flow_out? }`.
    fn port_member(&mut self) -> R<PortMember> {
        self.skip();
        let start = self.pos;
        if self.word() == "flow" {
            let flowed = self.attempt(|p| {
                p.keyword("flow")?;
                p.skip();
                let out = p.peek() == Some(b'-');
                if out {
                    p.pos += 1;
                }
                let path = p.ref_path()?;
                Ok((path, out))
            })?;
            if let Some((path, out)) = flowed {
                return Ok(PortMember {
                    path,
                    flow: Some(if out { FlowSign::Out } else { FlowSign::In }),
                    span: self.span(start),
                });
            }
        }
        let path = self.ref_path().map_err(|_| Stop::Bail)?;
        Ok(PortMember {
            path,
            flow: None,
            span: self.span(start),
        })
    }

    /// `instance_decl = { docs ~ ident ~ ":" ~ path ~ array_size? ~ args? ~ ";" }` after its docs.
    fn instance_decl(&mut self, start: usize, docs: Vec<String>) -> R<InstanceDecl> {
        let name = self.name()?;
        self.expect(b":")?;
        let class = self.path()?;
        self.skip();
        let size = if self.peek() == Some(b'[') {
            self.pos += 1;
            let e = self.expr()?;
            self.expect(b"]")?;
            Some(Box::new(e))
        } else {
            None
        };
        self.skip();
        let args = if self.peek() == Some(b'(') {
            self.args()?
        } else {
            Vec::new()
        };
        self.expect(b";")?;
        Ok(InstanceDecl {
            docs: docs.into(),
            name,
            class,
            size,
            args: args.into(),
            span: self.span(start),
        })
    }

    /// `args = { "(" ~ (named_arg ~ ("," ~ named_arg)*)? ~ ","? ~ ")" }`, at its `(`.
    fn args(&mut self) -> R<Vec<NamedArg>> {
        self.skip();
        if self.peek() != Some(b'(') {
            return Err(Stop::Fail);
        }
        self.pos += 1;
        self.separated(b')', true, |p| {
            let start = p.pos;
            let name = p.name()?;
            p.expect(b"=")?;
            let value = p.expr()?;
            Ok(NamedArg {
                name,
                value,
                span: p.span(start),
            })
        })
    }

    /// `connect_decl = { docs ~ kw_connect ~ ref_path ~ ("=" ~ ref_path)+ ~ ";" }` after its docs.
    fn connect_decl(&mut self, start: usize, docs: Vec<String>) -> R<ConnectDecl> {
        let (ends, span) = self.connect_ends(start)?;
        Ok(ConnectDecl::new(docs.into(), ends, span))
    }

    /// A connection's ends and span, after its docs.
    fn connect_ends(&mut self, start: usize) -> R<(SmallVec<[Path; 2]>, Span)> {
        self.keyword("connect")?;
        let mut ends: SmallVec<[Path; 2]> = SmallVec::new();
        ends.push(self.ref_path().map_err(|_| Stop::Bail)?);
        loop {
            self.skip();
            match self.peek() {
                Some(b'=') => {
                    self.pos += 1;
                    ends.push(self.ref_path().map_err(|_| Stop::Bail)?);
                }
                Some(b';') if ends.len() > 1 => {
                    self.pos += 1;
                    break;
                }
                _ => return Err(Stop::Bail),
            }
        }
        Ok((ends, self.span(start)))
    }

    /// `modify_decl = { docs ~ ref_path ~ args ~ ";" }` after its docs.
    fn modify_decl(&mut self, start: usize, docs: Vec<String>) -> R<ModifyDecl> {
        let target = self.ref_path()?;
        let args = self.args()?;
        self.expect(b";")?;
        Ok(ModifyDecl {
            docs,
            target,
            args,
            span: self.span(start),
        })
    }

    /// `for_decl` after its docs.
    fn for_decl(&mut self, start: usize, docs: Vec<String>) -> R<ForDecl> {
        let bail = |_| Stop::Bail;
        self.keyword("for")?;
        let var = self.name().map_err(bail)?;
        self.keyword("in").map_err(bail)?;
        let from = self.expr()?;
        self.expect(b"..").map_err(bail)?;
        let to = self.expr()?;
        self.expect(b"{").map_err(bail)?;
        if self.level + 1 > MAX_NESTING || self.level >= MAX_GUARD {
            return Err(Stop::Bail);
        }
        self.level += 1;
        let body = self.until_close(|p| {
            let item_start = p.pos;
            let item_docs = p.docs();
            Ok(match p.word() {
                "connect" => ForItem::Connect(p.connect_decl(item_start, item_docs)?),
                "for" => ForItem::For(p.for_decl(item_start, item_docs)?),
                _ => ForItem::Modify(p.modify_decl(item_start, item_docs).map_err(bail)?),
            })
        })?;
        self.level -= 1;
        Ok(ForDecl {
            docs,
            var,
            from,
            to,
            body,
            span: self.span(start),
        })
    }

    // ------------------------------------------------------------------------ statements

    /// `block = { "{" ~ stmt* ~ "}" }` (skipping first).
    fn block(&mut self) -> R<Block> {
        self.skip();
        let start = self.pos;
        if self.peek() != Some(b'{') {
            return Err(Stop::Fail);
        }
        if self.level + 1 > MAX_NESTING || self.level >= MAX_GUARD {
            return Err(Stop::Bail);
        }
        self.pos += 1;
        self.level += 1;
        let stmts = self.until_close(Self::stmt)?;
        self.level -= 1;
        Ok(Block {
            stmts,
            span: self.span(start),
        })
    }

    /// One `stmt`, at its first character; a keyword's statement that does not parse is left
    /// to pest.
    fn stmt(&mut self) -> R<Stmt> {
        let start = self.pos;
        let bail = |_| Stop::Bail;
        let kind = match self.word() {
            "let" => {
                self.keyword("let")?;
                let name = self.name().map_err(bail)?;
                self.expect(b"=").map_err(bail)?;
                let value = self.expr()?;
                self.expect(b";").map_err(bail)?;
                StmtKind::Let { name, value }
            }
            "if" => {
                self.keyword("if")?;
                let cond = self.expr()?;
                let then = self.block().map_err(bail)?;
                let save = self.pos;
                self.skip();
                let otherwise = if self.word() == "else" {
                    self.keyword("else")?;
                    self.skip();
                    Some(Box::new(if self.word() == "if" {
                        Else::If(self.stmt()?)
                    } else {
                        Else::Block(self.block().map_err(bail)?)
                    }))
                } else {
                    self.pos = save;
                    None
                };
                StmtKind::If {
                    cond,
                    then,
                    otherwise,
                }
            }
            "repeat" => {
                self.keyword("repeat")?;
                let count = self.integer().map_err(bail)?;
                let body = self.block().map_err(bail)?;
                StmtKind::Repeat { count, body }
            }
            "break" => {
                self.keyword("break")?;
                self.expect(b";").map_err(bail)?;
                StmtKind::Break
            }
            "" => return Err(Stop::Bail),
            _ => {
                let name = self.name()?;
                self.expect(b"=").map_err(bail)?;
                let value = self.expr()?;
                self.expect(b";").map_err(bail)?;
                StmtKind::Assign { name, value }
            }
        };
        Ok(Stmt {
            kind,
            span: self.span(start),
        })
    }

    // ------------------------------------------------------------------------ schemes

    fn scheme_decl(&mut self, start: usize, docs: Vec<String>) -> R<SchemeDecl> {
        self.keyword("scheme")?;
        let name = self.name()?;
        self.skip();
        let base = if self.word() == "extends" {
            self.keyword("extends")?;
            Some(self.path()?)
        } else {
            None
        };
        self.expect(b"{")?;
        // An item ends in a `;` of its own or holds some (a block, a loop): room for them
        // all. A list that outgrows it (empty blocks) grows as any list does. The plain items'
        // names are some of the text left.
        let room = self.semicolons.after(self.src, self.pos);
        let left = self.src.len() - self.pos;
        let mut items = SchemeItems::with_capacity(self.file, room, left);
        self.each_until_close(|p| p.scheme_item(&mut items))?;
        // The room beyond the items was never written (a scheme followed by classes in its
        // file): given back where it is most of the list.
        items.shrink_if_sparse();
        Ok(SchemeDecl {
            docs,
            name,
            base,
            items,
            span: self.span(start),
        })
    }

    /// One `scheme_item`, chosen as pest's ordered choice would; one that does not parse is
    /// left to pest.
    fn scheme_item(&mut self, items: &mut SchemeItems) -> R<()> {
        let start = self.pos;
        let docs = self.docs();
        let bail = |_| Stop::Bail;
        let word = self.word();
        if self.word_then(b':') {
            items.push_instance(self.instance_decl(start, docs).map_err(bail)?);
            return Ok(());
        }
        if word == "connect" {
            let (ends, span) = self.connect_ends(start)?;
            items.push_connect_ends(docs.into(), ends, span);
            return Ok(());
        }
        items.push(match word {
            "use" => SchemeItem::Use(Box::new(self.use_decl(start, docs).map_err(bail)?)),
            "shared" | "param" => {
                let kind = MemberKind::Decl(self.decl(word).map_err(bail)?);
                SchemeItem::Param(Box::new(Member {
                    docs,
                    kind,
                    span: self.span(start),
                }))
            }
            "static" | "dynamic" => SchemeItem::Process(Box::new(self.process_block(start, docs)?)),
            "for" => SchemeItem::For(Box::new(self.for_decl(start, docs)?)),
            _ => SchemeItem::Modify(Box::new(self.modify_decl(start, docs).map_err(bail)?)),
        });
        Ok(())
    }

    fn process_block(&mut self, start: usize, docs: Vec<String>) -> R<ProcessBlock> {
        let bail = |_| Stop::Bail;
        let kind = if self.word() == "static" {
            ProcessKind::Static
        } else {
            ProcessKind::Dynamic
        };
        self.keyword(kind.keyword())?;
        self.skip();
        let amend = self.word() == "extends";
        if amend {
            self.keyword("extends")?;
        }
        self.expect(b"{").map_err(bail)?;
        let items = self.until_close(|p| p.process_item().map_err(bail))?;
        Ok(ProcessBlock {
            docs,
            kind,
            amend,
            items,
            span: self.span(start),
        })
    }

    /// One `process_item`. Its words are literals in the grammar (`record` followed directly
    /// by a name is pest's to read), so only a whole word is taken here.
    fn process_item(&mut self) -> R<ProcessItem> {
        let start = self.pos;
        let docs = self.docs();
        let word = self.word();
        self.pos += word.len();
        let kind = match word {
            "sweep" => {
                let target = self.ref_path()?;
                self.skip();
                let range = match self.word() {
                    "from" => {
                        self.keyword("from")?;
                        let from = self.expr()?;
                        self.keyword("to")?;
                        let to = self.expr()?;
                        self.keyword("points")?;
                        let points = self.integer()?;
                        SweepRange::Points { from, to, points }
                    }
                    "over" => {
                        self.keyword("over")?;
                        self.skip();
                        SweepRange::List(self.list()?)
                    }
                    "random" => {
                        self.keyword("random")?;
                        let dist = self.name()?;
                        self.expect(b"(")?;
                        let a = self.expr()?;
                        self.expect(b",")?;
                        let b = self.expr()?;
                        self.expect(b")")?;
                        self.keyword("points")?;
                        let points = self.integer()?;
                        self.keyword("seed")?;
                        let seed = self.integer()?;
                        SweepRange::Random {
                            dist,
                            a,
                            b,
                            points,
                            seed,
                        }
                    }
                    _ => return Err(Stop::Fail),
                };
                ProcessItemKind::Sweep { target, range }
            }
            "sample" => {
                let method = self.name()?;
                self.keyword("points")?;
                let points = self.integer()?;
                self.keyword("seed")?;
                let seed = self.integer()?;
                self.expect(b"{")?;
                let mut vars = Vec::new();
                loop {
                    self.skip();
                    if self.peek() == Some(b'}') {
                        self.pos += 1;
                        break;
                    }
                    let start = self.pos;
                    let target = self.ref_path()?;
                    let (lo, hi) = self.bounds()?;
                    vars.push(SampleVar {
                        target,
                        lo,
                        hi,
                        span: self.span(start),
                    });
                }
                ProcessItemKind::Sample {
                    method,
                    points,
                    seed,
                    vars,
                }
            }
            "iterate" | "tolerance" => {
                let tolerance = word == "tolerance";
                let mut settings = Vec::new();
                loop {
                    self.skip();
                    let at = self.pos;
                    let w = self.word();
                    match w {
                        "abs" | "rel" => {}
                        "max" | "adjust" | "method" if !tolerance => {}
                        _ => break,
                    }
                    self.pos += w.len();
                    let kind = match w {
                        "max" => IterSettingKind::Max(self.integer()?),
                        "adjust" => IterSettingKind::Adjust(self.expr()?),
                        "abs" => IterSettingKind::Abs(self.expr()?),
                        "rel" => IterSettingKind::Rel(self.expr()?),
                        _ => IterSettingKind::Method(self.name()?),
                    };
                    settings.push(IterSetting {
                        kind,
                        span: self.span(at),
                    });
                }
                if settings.is_empty() {
                    return Err(Stop::Fail);
                }
                if tolerance {
                    ProcessItemKind::Tolerance(settings)
                } else {
                    ProcessItemKind::Iterate(settings)
                }
            }
            "record" => {
                let mut vars = vec![self.shown()?];
                let rate = loop {
                    self.skip();
                    match self.peek() {
                        Some(b',') => {
                            self.pos += 1;
                            vars.push(self.shown()?);
                        }
                        _ => match self.word() {
                            "every" => {
                                self.pos += 5;
                                break Some(RecordRate::Every(self.expr()?));
                            }
                            "each" => {
                                self.pos += 4;
                                break Some(RecordRate::Each(self.integer()?));
                            }
                            _ => break None,
                        },
                    }
                };
                ProcessItemKind::Record { vars, rate }
            }
            "plot" => {
                let title = self.string()?;
                let mut ys = vec![self.plot_y()?];
                loop {
                    self.skip();
                    if self.peek() != Some(b',') {
                        break;
                    }
                    self.pos += 1;
                    ys.push(self.plot_y()?);
                }
                self.keyword("against")?;
                let x = self.shown()?;
                ProcessItemKind::Plot { title, ys, x }
            }
            "surface" => {
                let title = self.string()?;
                let z = self.shown()?;
                self.keyword("against")?;
                let time = self.shown()?;
                self.expect(b",")?;
                let x = self.shown()?;
                ProcessItemKind::Surface { title, z, time, x }
            }
            "summary" => {
                let mut stats = Vec::new();
                loop {
                    self.skip();
                    let stat = self.stat_word().ok_or(Stop::Fail)?;
                    self.pos += stat.word().len();
                    let mut shown = self.shown()?;
                    shown.stat = Some(stat);
                    stats.push(shown);
                    self.skip();
                    if self.peek() != Some(b',') {
                        break;
                    }
                    self.pos += 1;
                }
                ProcessItemKind::Summary(stats)
            }
            "method" => ProcessItemKind::Method(self.name()?),
            "step" => ProcessItemKind::Step(self.expr()?),
            "until" => ProcessItemKind::Until(self.expr()?),
            "init" => ProcessItemKind::Init(self.name()?),
            "input" => {
                let target = self.ref_path()?;
                self.expect(b"=")?;
                let source = self.name()?;
                let args = self.args()?;
                ProcessItemKind::Input {
                    target,
                    source,
                    args,
                }
            }
            _ => return Err(Stop::Bail),
        };
        // Every item ends with `;` but a `sample` block, which ends with its `}`.
        if !matches!(kind, ProcessItemKind::Sample { .. }) {
            self.expect(b";")?;
        }
        Ok(ProcessItem {
            docs,
            kind,
            span: self.span(start),
        })
    }

    // ------------------------------------------------------------------------ expressions

    /// An expression where pest's tree builder starts counting its nesting afresh (a member's,
    /// an argument's, an index's): one nested too deeply is pest's to report.
    fn expr(&mut self) -> R<Expr> {
        self.skip();
        let (e, need) = self.expr_need()?;
        if self.level + need > MAX_NESTING {
            return Err(Stop::Bail);
        }
        Ok(e)
    }

    /// `expr = { prefix* ~ primary ~ (infix ~ prefix* ~ primary)* }` at its first character,
    /// with the nesting pest's builder counts for it: its own tokens plus the deepest of the
    /// expressions inside it.
    fn expr_need(&mut self) -> R<(Expr, usize)> {
        self.deeper()?;
        let mut toks: Vec<Tok> = Vec::new();
        let mut inner = 0;
        loop {
            loop {
                let op = match self.peek() {
                    Some(b'-') => UnaryOp::Neg,
                    Some(b'!') => UnaryOp::Not,
                    _ => break,
                };
                toks.push(Tok::Prefix(op, self.pos));
                self.pos += 1;
                self.skip();
            }
            // After an operator, pest would end the expression before it, and the text then
            // fails: pest's to report.
            let (p, need) = match self.primary() {
                Err(Stop::Fail) if !toks.is_empty() => return Err(Stop::Bail),
                other => other?,
            };
            inner = inner.max(need);
            toks.push(Tok::Primary(p));
            let save = self.pos;
            self.skip();
            match self.infix()? {
                Some(op) => {
                    toks.push(Tok::Infix(op));
                    self.skip();
                }
                None => {
                    self.pos = save;
                    break;
                }
            }
        }
        let need = toks.len() + inner;
        if need > MAX_NESTING {
            return Err(Stop::Bail);
        }
        let mut toks = toks.into_iter().peekable();
        let e = self.pratt(&mut toks, 0);
        self.guard -= 1;
        Ok((e, need))
    }

    /// An infix operator at `pos`, in the grammar's order (`<=` before `<`).
    fn infix(&mut self) -> R<Option<BinaryOp>> {
        let two = |a: u8, b: u8| Some(a) == self.peek() && Some(b) == self.peek_at(1);
        let (op, len) = if two(b'|', b'|') {
            (BinaryOp::Or, 2)
        } else if two(b'&', b'&') {
            (BinaryOp::And, 2)
        } else if two(b'=', b'=') {
            (BinaryOp::Eq, 2)
        } else if two(b'!', b'=') {
            (BinaryOp::Ne, 2)
        } else if two(b'<', b'=') {
            (BinaryOp::Le, 2)
        } else if two(b'>', b'=') {
            (BinaryOp::Ge, 2)
        } else {
            let op = match self.peek() {
                Some(b'<') => BinaryOp::Lt,
                Some(b'>') => BinaryOp::Gt,
                Some(b'+') => BinaryOp::Add,
                Some(b'-') => BinaryOp::Sub,
                Some(b'*') => BinaryOp::Mul,
                // `///` and an unclosed `/*` are not comments: pest reads a division there.
                Some(b'/') if matches!(self.peek_at(1), Some(b'/' | b'*')) => {
                    return Err(Stop::Bail);
                }
                Some(b'/') => BinaryOp::Div,
                Some(b'^') => BinaryOp::Pow,
                _ => return Ok(None),
            };
            (op, 1)
        };
        self.pos += len;
        Ok(Some(op))
    }

    /// Pest's Pratt parser over the flat tokens: `rbp` is the binding power to the left.
    fn pratt(&self, toks: &mut std::iter::Peekable<std::vec::IntoIter<Tok>>, rbp: u8) -> Expr {
        let mut lhs = match toks.next() {
            Some(Tok::Prefix(op, at)) => {
                let operand = self.pratt(toks, UNARY_PRECEDENCE * 10 - 1);
                Expr {
                    span: Span::new(self.file, at, at + 1).to(operand.span),
                    kind: ExprKind::Unary {
                        op,
                        operand: Box::new(operand),
                    },
                }
            }
            Some(Tok::Primary(e)) => e,
            // The tokens alternate, so an operator never comes first; this is unreachable.
            Some(Tok::Infix(_)) | None => Expr {
                kind: ExprKind::Bool(false),
                span: Span::default(),
            },
        };
        while let Some(Tok::Infix(op)) = toks.peek() {
            let op = *op;
            let lbp = op.precedence() * 10;
            if rbp >= lbp {
                break;
            }
            toks.next();
            let rhs = self.pratt(toks, if op.right_assoc() { lbp - 1 } else { lbp });
            lhs = Expr {
                span: lhs.span.to(rhs.span),
                kind: ExprKind::Binary {
                    op,
                    lhs: Box::new(lhs),
                    rhs: Box::new(rhs),
                },
            };
        }
        lhs
    }

    /// `primary = _{ if_expr | call | number | boolean | list | path | "(" ~ expr ~ ")" }` at its
    /// first character, with the nesting of the expressions inside it.
    fn primary(&mut self) -> R<(Expr, usize)> {
        let start = self.pos;
        match self.peek() {
            Some(c) if ident_start(c) => {
                let end = self.word_end().unwrap_or(self.pos);
                let word = &self.text[start..end];
                if word == "if" {
                    self.pos = end;
                    self.skip();
                    let (cond, a) = self.expr_need().map_err(|_| Stop::Bail)?;
                    self.keyword("then").map_err(|_| Stop::Bail)?;
                    self.skip();
                    let (then, b) = self.expr_need().map_err(|_| Stop::Bail)?;
                    self.keyword("else").map_err(|_| Stop::Bail)?;
                    self.skip();
                    let (otherwise, c) = self.expr_need().map_err(|_| Stop::Bail)?;
                    let e = Expr {
                        kind: ExprKind::If {
                            cond: Box::new(cond),
                            then: Box::new(then),
                            otherwise: Box::new(otherwise),
                        },
                        span: self.span(start),
                    };
                    return Ok((e, a.max(b).max(c)));
                }
                if self.word_then(b'(') {
                    // A call; one that does not parse is pest's to report.
                    let func = self.name_here()?;
                    self.expect(b"(")?;
                    let mut need = 0;
                    let args = self
                        .separated(b')', false, |p| {
                            let (a, n) = p.expr_need()?;
                            need = need.max(n);
                            Ok(a)
                        })
                        .map_err(|_| Stop::Bail)?;
                    let e = Expr {
                        kind: ExprKind::Call { func, args },
                        span: self.span(start),
                    };
                    return Ok((e, need));
                }
                if word == "true" || word == "false" {
                    self.pos = end;
                    let e = Expr {
                        kind: ExprKind::Bool(word == "true"),
                        span: self.span(start),
                    };
                    return Ok((e, 0));
                }
                let path = self.path()?;
                let span = path.span;
                Ok((
                    Expr {
                        kind: ExprKind::Path(path),
                        span,
                    },
                    0,
                ))
            }
            Some(c) if c.is_ascii_digit() => Ok((self.number()?, 0)),
            Some(b'.') if self.peek_at(1).is_some_and(|c| c.is_ascii_digit()) => {
                Ok((self.number()?, 0))
            }
            Some(b'[') => {
                let (items, need) = self.list_items()?;
                let e = Expr {
                    kind: ExprKind::List(items),
                    span: self.span(start),
                };
                Ok((e, need))
            }
            Some(b'(') => {
                self.pos += 1;
                self.skip();
                let (e, need) = self.expr_need().map_err(|_| Stop::Bail)?;
                self.expect(b")").map_err(|_| Stop::Bail)?;
                Ok((e, need))
            }
            _ => Err(Stop::Fail),
        }
    }

    /// The values of a sweep's list (`over [...]`), each counted as a top-level expression is
    /// (pest's builder reads them as expressions of their own).
    fn list(&mut self) -> R<Vec<Expr>> {
        if self.peek() != Some(b'[') {
            return Err(Stop::Fail);
        }
        let (items, need) = self.list_items()?;
        if self.level + need > MAX_NESTING {
            return Err(Stop::Bail);
        }
        Ok(items)
    }

    /// `list = { "[" ~ (expr ~ ("," ~ expr)*)? ~ ","? ~ "]" }` at its `[`: the items, and the
    /// deepest nesting among them.
    fn list_items(&mut self) -> R<(Vec<Expr>, usize)> {
        self.pos += 1;
        let mut need = 0;
        let items = self
            .separated(b']', true, |p| {
                let (e, n) = p.expr_need()?;
                need = need.max(n);
                Ok(e)
            })
            .map_err(|_| Stop::Bail)?;
        Ok((items, need))
    }
}

/// The flat tokens of an expression, before precedence is applied.
enum Tok {
    Prefix(UnaryOp, usize),
    Primary(Expr),
    Infix(BinaryOp),
}

#[cfg(test)]
mod tests {
    //! The fast parser against pest, the reference: on every spec file of the repository, on
    //! the grammar's odd corners, and on many random edits of those files. Trees are compared
    //! with their spans (through `Debug`, since `==` ignores spans).

    use std::path::{Path as FsPath, PathBuf};

    use crate::FileId;
    use crate::parse::parse_with_pest;

    /// Checks the invariant on one text; returns whether the fast parser took it.
    fn check(src: &str) -> bool {
        let fast = super::parse(FileId(0), src);
        let (tree, diags) = parse_with_pest(FileId(0), src);
        match fast {
            None => false,
            Some(fast) => {
                assert!(
                    diags.is_empty(),
                    "the fast parser took a text pest reports ({:?}):\n{src}",
                    diags.first().map(|d| &d.message)
                );
                let tree = tree.expect("pest parsed it without a diagnostic");
                let (a, b) = (format!("{fast:?}"), format!("{tree:?}"));
                if a != b {
                    let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
                    let from = at.saturating_sub(300);
                    panic!(
                        "the trees differ on:\n{src}\nfast: ...{}\npest: ...{}",
                        &a[from..(at + 100).min(a.len())],
                        &b[from..(at + 100).min(b.len())]
                    );
                }
                true
            }
        }
    }

    fn spec_files(dir: &FsPath, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() && !path.ends_with("target") && !path.ends_with(".git") {
                spec_files(&path, out);
            } else if path.extension().is_some_and(|x| x == "spec") {
                out.push(path);
            }
        }
    }

    fn corpus() -> Vec<(PathBuf, String)> {
        let root = FsPath::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut files = Vec::new();
        spec_files(&root, &mut files);
        files.sort();
        assert!(files.len() > 100, "the repository's spec files are found");
        files
            .into_iter()
            .map(|f| {
                let text = std::fs::read_to_string(&f).expect("a spec file reads");
                (f, text)
            })
            .collect()
    }

    #[test]
    fn every_spec_file_parses_as_pest_parses_it() {
        let mut taken = 0;
        let mut accepted = 0;
        for (path, text) in corpus() {
            let fast = check(&text);
            let (_, diags) = parse_with_pest(FileId(0), &text);
            if diags.is_empty() {
                accepted += 1;
                // Every well-formed file of the repository is the fast parser's (a file left
                // to pest is parsed correctly, only slower).
                assert!(fast, "left to pest: {}", path.display());
            }
            taken += usize::from(fast);
        }
        assert_eq!(taken, accepted);
    }

    #[test]
    fn the_grammars_odd_corners_are_pests() {
        let corners = [
            // Literal process words glued to what follows, which pest accepts.
            "scheme S { x: C; static { recordx.p; } }",
            "scheme S { x: C; static { record x.p every1e-4; } }",
            "scheme S { x: C; static { sweep x.a from 1 to 2 points5; } }",
            "scheme S { x: C; static { iterate max5 adjust 0.5; } }",
            "scheme S { x: C; static { steps; } }",
            // A doc comment where a division stands, and comments everywhere.
            "class C { pole a; pole b; a = 1 /// half\n / 2; }",
            "class C { pole a; a = /* one */ 1 // end\n; }",
            "class C { pole a: Pa /* c */ * s; a = 1; }",
            "class C { pole a; a = 1 /* open ; }",
            "//// a comment, not a doc\nclass C { }",
            "/// doc\n//// comment\n/// more\nclass C { }",
            "/// doc at the end",
            // Files to load.
            "use \"base.spec\";\nscheme S extends B { }",
            "/// the base\nuse \"dir/a b.spec\"; use x.*; use \"c\\\"q.spec\";",
            "use \"\";",
            "use\"a.spec\";",
            "use \"a.spec\"",
            "use \"a.spec\".*;",
            "use \"unterminated.spec;",
            "scheme S { use \"a.spec\"; }",
            // Random sweeps and samples.
            "scheme S { x: C; static { sweep x.a random normal(1, 0.1) points 100 seed 7; } }",
            "scheme S { x: C; static { sweep x.a random uniform(-1, 2 * 3) points 5 seed 0; } }",
            "scheme S { x: C; static { sample lhs points 10 seed 3 { x.a in [1, 2]; x.b in [0, 1e3]; } } }",
            "scheme S { x: C; static { sample lhs points 10 seed 3 { } } }",
            "scheme S { x: C; static { sample lhs points 10 seed 3 { x.a in [1, 2] } } }",
            "scheme S { x: C; static { sweep x.a random normal(1) points 100 seed 7; } }",
            "scheme S { x: C; static { sweep x.a random normal(1, 2) points 100 seed 99999999999; } }",
            // Surfaces.
            "scheme S { x: C; dynamic { surface \"p\" x.p in MPa against time, x.h in mm; } }",
            "scheme S { x: C; dynamic { surface \"p\" x.p against time x.h; } }",
            "scheme S { x: C; dynamic { surface p x.p against time, x.h; } }",
            // Summaries, and words that look like statistics.
            "scheme S { x: C; dynamic { summary max x.p, time_of_min x.q in ms, final x.r in MPa; } }",
            "scheme S { x: C; dynamic { plot \"a\" max x.p, min x.q in bar, x.r against x.s; } }",
            "scheme S { max: C; dynamic { plot \"a\" max.p, max against time; } }",
            "scheme S { x: C; dynamic { plot \"a\" max in bar, mean /* c */ x.p against time; } }",
            "scheme S { x: C; dynamic { plot \"a\" max; } }",
            "scheme S { x: C; dynamic { summary maxx.p; } }",
            "scheme S { x: C; dynamic { summary max x.p,; } }",
            "scheme S { x: C; dynamic { summary x.p; } }",
            "scheme S { x: C; dynamic { summarymax x.p; } }",
            // Display units, well and badly formed.
            "scheme S { x: C; dynamic { record x.p in MPa, x.q in l/min every 0.1; } }",
            "scheme S { x: C; dynamic { plot \"a\" x.p in bar, x.q against x.r in rpm; } }",
            "scheme S { x: C; dynamic { record x.p in; } }",
            "scheme S { x: C; dynamic { record x.p inMPa; } }",
            "scheme S { x: C; dynamic { record x.p in MPa in bar; } }",
            // Numbers with units, well and badly formed.
            "class C { pole a; a = 1.5e-9 [m3/(s*Pa)] * 2 [ kg ^ -2 ]; }",
            "class C { pole a; a = 1 [m] [s]; }",
            "class C { pole a; a = 1 []; }",
            "class C { pole a; a = 1 [m; }",
            "class C { pole a; a = 2^3 [1/s] + .5 [%] /* c */ [m]; }",
            "class C { pole a; a = interp(a, [1 [m], 2], [3, 4 [s]]); }",
            // Names that are contextual words.
            "scheme S { port: C; flow: C; shared: C; for: C; connect port.a = flow.b; }",
            "class C { pole port; port = 3; }",
            "class C { pole flow; port a = (flow, flow flow, flow -flow, flow - x.y); }",
            "class C { x: D; x(a = 1); f(x) = 2; g(a = 1) = 3; }",
            "class C { pole if; }",
            "class C { pole x; x = if(1); }",
            "class C { pole x; x = if (a) then (b) else -c; }",
            // Numbers and ranges.
            "class C { param a = 1.; param b = .5e3; param c = 1.e5; param d = 1e; }",
            "class C { param a = 1e999; }",
            "scheme S { t: T[3]; for i in 1..2 { connect t[i].b = t[i+1].a; } t[1..2](x = 1); }",
            "scheme S { t: T[3]; connect t[*].a = t[ 1 .. 2 ].b; connect t [1].a = b; }",
            // Operators, precedence and prefixes.
            "class C { pole x; x = -a ^ b ^ -c * d - !e <= f == g && h || i != j >= k < l > m; }",
            "class C { pole x; x = a - - b + ( - c ) ^ 2 / d; }",
            "class C { pole x; x = a ^ -b * c; x = [,]; x = [1,]; x = [1,,]; x = f(); x = f(1,); }",
            "class C { pole x; x = a.b.; }",
            "class C { pole x; x = a .b; }",
            // Lists, strings, units.
            "scheme S { static { sweep a.b over [1, 2,]; plot \"a \\\"b\\\" \\n\" a.x, b.y against against; } }",
            "scheme S { static { plot \"a \\q\" a.x against b; } }",
            "class C { pole a: (kg*m)/s^-2; pole b: 1/s; pole c: %; pole d: m ^ 2; pole e: 12; }",
            "class C { pole a: m^; }",
            // Statements.
            "class C { rel x from (a, b) { let y = a; if y > 0 { x = 1; } else if y < 0 { x = 2; } else { x = 3; } repeat 3 { break; } } }",
            "class C { rel (x, y) from () { } rel from from from { } }",
            "class C { rel x from a { repeat 99999999999 { } } }",
            "class C { rel x from a { x = 1 } }",
            // Declarations of every kind.
            "package a.b; use a.*; use b.C; class C extends A, B { shared param p: Pa = 1; param q; var v = 2; input u: m; state s = 0; der s = v; limit s in [0, 1]; split z: m = w start 3; mode m = true { on a > 1; off a < 0; } }",
            "class C { shared x = 1; shared param; pole x = 1; state q: = 1; }",
            "use a; package b;",
            "scheme S extends B { static extends { method rk4; step 1e-3; until 2; init warm; tolerance rel 1e-6 abs 1e-9; iterate max 50 adjust 0.5 abs 1 rel 2 method newton; record a.b, c each 3; input a.u = ramp(from = 0, to = 1,); } dynamic { } }",
        ];
        for text in corners {
            check(text);
        }
        // Deep nesting is pest's to report.
        let deep = format!(
            "class C {{ pole x; x = {}1{}; }}",
            "(".repeat(600),
            ")".repeat(600)
        );
        assert!(!check(&deep));
        let long = format!("class C {{ pole x; x = 1{}; }}", " + 1".repeat(600));
        assert!(!check(&long));
        let fine = format!("class C {{ pole x; x = 1{}; }}", " + 1".repeat(100));
        assert!(check(&fine));
    }

    #[test]
    fn the_quick_reserved_test_is_the_list() {
        for word in crate::parse::RESERVED {
            assert!(crate::parse::is_reserved(word), "{word}");
        }
        for word in [
            "x", "p1", "Param", "classes", "r12", "connects", "flow", "port", "in",
        ] {
            assert!(!crate::parse::is_reserved(word), "{word}");
        }
    }

    #[test]
    fn a_comment_after_a_unit_or_an_argument_is_not_part_of_it() {
        use crate::ast::{Item, MemberKind, SchemeItem};
        let src = "class C {\n    pole a: Pa * s // the unit\n    ;\n    pole b: m /* x */;\n}\nscheme S { c: C(p = 1 /* one */ , q = 2 // two\n); }\n";
        for tree in [
            super::parse(FileId(0), src).expect("the fast parser takes it"),
            parse_with_pest(FileId(0), src).0.expect("pest takes it"),
        ] {
            let Item::Class(class) = &tree.items[0] else {
                panic!("a class")
            };
            let units: Vec<(String, &str)> = class
                .members
                .iter()
                .filter_map(|m| match &m.kind {
                    MemberKind::Decl(d) => d.unit.as_ref(),
                    _ => None,
                })
                .map(|u| (u.text.clone(), &src[u.span.range()]))
                .collect();
            assert_eq!(
                units,
                [("Pa*s".to_string(), "Pa * s"), ("m".to_string(), "m")]
            );
            let Item::Scheme(scheme) = &tree.items[1] else {
                panic!("a scheme")
            };
            let first = scheme.items.full().next().expect("an item");
            let SchemeItem::Instance(c) = &*first else {
                panic!("an instance")
            };
            let args: Vec<&str> = c.args.iter().map(|a| &src[a.span.range()]).collect();
            assert_eq!(args, ["p = 1", "q = 2"]);
        }
    }

    /// A small deterministic generator (xorshift), so that every run edits the same way.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n.max(1) as u64) as usize
        }
    }

    #[test]
    fn random_edits_of_the_spec_files_parse_as_pest_parses_them() {
        const PIECES: &[&str] = &[
            " ", "\n", ";", ",", ".", "..", ":", "=", "==", "(", ")", "[", "]", "{", "}", "*", "/",
            "-", "+", "^", "!", "<", "<=", "&&", "||", "//", "///", "/*", "*/", "\"", "\\", "1",
            "1.", ".5", "1e", "e5", "x", "_", "if", "then", "else", "flow", "port", "for", "in",
            "shared", "param", "connect", "record", "every", "max", "points", "from", "to", "é",
            "true", "\t", "\r",
        ];
        let mut rng = Rng(0x5eed_cafe_f00d_d00d);
        let corpus = corpus();
        let mut taken = 0;
        let mut tried = 0;
        for (_, text) in &corpus {
            // Small files often, large ones a few times: every file is edited.
            let rounds = (20_000 / text.len().max(200)).clamp(3, 60);
            for _ in 0..rounds {
                let mut t = text.clone();
                for _ in 0..1 + rng.below(3) {
                    let mut at = rng.below(t.len() + 1);
                    while !t.is_char_boundary(at) {
                        at -= 1;
                    }
                    match rng.below(3) {
                        0 => t.insert_str(at, PIECES[rng.below(PIECES.len())]),
                        1 => {
                            let mut end = (at + 1 + rng.below(8)).min(t.len());
                            while !t.is_char_boundary(end) {
                                end += 1;
                            }
                            t.replace_range(at..end, "");
                        }
                        _ => {
                            let piece = PIECES[rng.below(PIECES.len())];
                            let mut end = (at + 1).min(t.len());
                            while !t.is_char_boundary(end) {
                                end += 1;
                            }
                            t.replace_range(at..end, piece);
                        }
                    }
                }
                tried += 1;
                taken += usize::from(check(&t));
            }
        }
        // The edits leave a fair share of texts well formed, and the fast parser takes them.
        assert!(taken * 10 > tried, "{taken} of {tried} taken");
    }
}
