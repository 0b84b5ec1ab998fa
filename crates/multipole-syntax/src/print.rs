//! The printer: a syntax tree back to canonical text. Parsing the output gives an equal tree.

use std::fmt::Write as _;

use crate::ast::*;

/// Prints a file in the canonical layout: four-space indents, one member per line.
pub fn print_file(file: &SourceFile) -> String {
    let mut p = Printer::default();
    if let Some(pkg) = &file.package {
        p.docs(&pkg.docs);
        p.line(&format!("package {};", pkg.path.dotted()));
        p.blank();
    }
    for (i, item) in file.items.iter().enumerate() {
        let is_use = |item: &Item| matches!(item, Item::Use(_) | Item::File(_));
        if i > 0 && !(is_use(&file.items[i - 1]) && is_use(item)) {
            p.blank();
        }
        match item {
            Item::Use(u) => p.use_decl(u),
            Item::File(u) => {
                p.docs(&u.docs);
                p.line(&format!("use {};", quote(&u.path)));
            }
            Item::Class(c) => p.class(c),
            Item::Scheme(s) => p.scheme(s),
        }
    }
    p.out
}

/// Prints one expression in canonical form, with the fewest parentheses that keep its meaning.
pub fn print_expr(expr: &Expr) -> String {
    let mut s = String::new();
    write_expr(&mut s, expr, 0);
    s
}

#[derive(Default)]
struct Printer {
    out: String,
    indent: usize,
}

impl Printer {
    fn line(&mut self, text: &str) {
        for _ in 0..self.indent {
            self.out.push_str("    ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    fn blank(&mut self) {
        self.out.push('\n');
    }

    fn docs(&mut self, docs: &[String]) {
        for d in docs {
            if d.is_empty() {
                self.line("///");
            } else {
                self.line(&format!("/// {d}"));
            }
        }
    }

    fn use_decl(&mut self, u: &UseDecl) {
        self.docs(&u.docs);
        let glob = if u.glob { ".*" } else { "" };
        self.line(&format!("use {}{glob};", u.path.dotted()));
    }

    fn class(&mut self, c: &ClassDecl) {
        self.docs(&c.docs);
        let mut head = format!("class {}", c.name.name);
        if !c.extends.is_empty() {
            let bases: Vec<String> = c.extends.iter().map(Path::dotted).collect();
            let _ = write!(head, " extends {}", bases.join(", "));
        }
        head.push_str(" {");
        self.line(&head);
        self.indent += 1;
        for m in &c.members {
            self.member(m);
        }
        self.indent -= 1;
        self.line("}");
    }

    fn member(&mut self, m: &Member) {
        self.docs(&m.docs);
        match &m.kind {
            MemberKind::Decl(d) => {
                let shared = if d.shared { "shared " } else { "" };
                let mut s = format!("{shared}{} {}", d.kind.keyword(), d.name.name);
                if let Some(u) = &d.unit {
                    let _ = write!(s, ": {}", u.text);
                }
                if let Some(v) = &d.value {
                    let _ = write!(s, " = {}", print_expr(v));
                }
                s.push(';');
                self.line(&s);
            }
            MemberKind::Der { name, rhs } => {
                self.line(&format!("der {} = {};", name.name, print_expr(rhs)));
            }
            MemberKind::Limit { name, lo, hi } => self.line(&format!(
                "limit {} in [{}, {}];",
                name.name,
                print_expr(lo),
                print_expr(hi)
            )),
            MemberKind::Split {
                name,
                unit,
                partner,
                start,
            } => {
                let mut s = format!("split {}", name.name);
                if let Some(u) = unit {
                    let _ = write!(s, ": {}", u.text);
                }
                let _ = write!(s, " = {}", partner.name);
                if let Some(e) = start {
                    let _ = write!(s, " start {}", print_expr(e));
                }
                s.push(';');
                self.line(&s);
            }
            MemberKind::Mode {
                name,
                initial,
                on,
                off,
            } => {
                self.line(&format!("mode {} = {initial} {{", name.name));
                self.indent += 1;
                self.line(&format!("on {};", print_expr(on)));
                self.line(&format!("off {};", print_expr(off)));
                self.indent -= 1;
                self.line("}");
            }
            MemberKind::Rel(r) => {
                let outs: Vec<&str> = r.outputs.iter().map(|i| i.name.as_str()).collect();
                let ins: Vec<&str> = r.inputs.iter().map(|i| i.name.as_str()).collect();
                self.line(&format!(
                    "rel ({}) from ({}) {{",
                    outs.join(", "),
                    ins.join(", ")
                ));
                self.block_body(&r.body);
                self.line("}");
            }
            MemberKind::Equation { lhs, rhs } => {
                self.line(&format!("{} = {};", print_expr(lhs), print_expr(rhs)));
            }
            MemberKind::Port(p) => {
                let members: Vec<String> = p
                    .members
                    .iter()
                    .map(|m| match m.flow {
                        None => m.path.dotted(),
                        Some(FlowSign::In) => format!("flow {}", m.path.dotted()),
                        Some(FlowSign::Out) => format!("flow -{}", m.path.dotted()),
                    })
                    .collect();
                if p.list {
                    self.line(&format!("port {} = ({});", p.name.name, members.join(", ")));
                } else {
                    self.line(&format!("port {} = {};", p.name.name, members.join(", ")));
                }
            }
            MemberKind::Instance(i) => self.instance(i),
            MemberKind::Connect(c) => self.connect(c),
            MemberKind::For(f) => self.for_decl(f),
            MemberKind::Modify(m) => self.modify(m),
        }
    }

    fn instance(&mut self, i: &InstanceDecl) {
        self.docs(&i.docs);
        let mut line = format!("{}: {}", i.name.name, i.class.dotted());
        if let Some(n) = &i.size {
            let _ = write!(line, "[{}]", print_expr(n));
        }
        if !i.args.is_empty() {
            let _ = write!(line, "({})", args(&i.args));
        }
        line.push(';');
        self.line(&line);
    }

    fn connect(&mut self, c: &ConnectDecl) {
        self.docs(&c.docs);
        let ends: Vec<String> = c.ends().iter().map(Path::dotted).collect();
        self.line(&format!("connect {};", ends.join(" = ")));
    }

    fn modify(&mut self, m: &ModifyDecl) {
        self.docs(&m.docs);
        self.line(&format!("{}({});", m.target.dotted(), args(&m.args)));
    }

    fn for_decl(&mut self, f: &ForDecl) {
        self.docs(&f.docs);
        self.line(&format!(
            "for {} in {}..{} {{",
            f.var.name,
            print_expr(&f.from),
            print_expr(&f.to)
        ));
        self.indent += 1;
        for item in &f.body {
            match item {
                ForItem::Connect(c) => self.connect(c),
                ForItem::Modify(m) => self.modify(m),
                ForItem::For(f) => self.for_decl(f),
            }
        }
        self.indent -= 1;
        self.line("}");
    }

    fn block_body(&mut self, b: &Block) {
        self.indent += 1;
        for s in &b.stmts {
            self.stmt(s, "");
        }
        self.indent -= 1;
    }

    fn stmt(&mut self, s: &Stmt, prefix: &str) {
        match &s.kind {
            StmtKind::Let { name, value } => {
                self.line(&format!("let {} = {};", name.name, print_expr(value)));
            }
            StmtKind::Assign { name, value } => {
                self.line(&format!("{} = {};", name.name, print_expr(value)));
            }
            StmtKind::Break => self.line("break;"),
            StmtKind::Repeat { count, body } => {
                self.line(&format!("repeat {count} {{"));
                self.block_body(body);
                self.line("}");
            }
            StmtKind::If {
                cond,
                then,
                otherwise,
            } => {
                // `prefix` is "} else " when this `if` continues an else chain: it goes on the
                // closing line of the previous branch.
                if prefix.is_empty() {
                    self.line(&format!("if {} {{", print_expr(cond)));
                } else {
                    self.replace_last_line(&format!("{prefix}if {} {{", print_expr(cond)));
                }
                self.block_body(then);
                self.line("}");
                match otherwise.as_deref() {
                    None => {}
                    Some(Else::If(next)) => self.stmt(next, "} else "),
                    Some(Else::Block(b)) => {
                        self.replace_last_line("} else {");
                        self.block_body(b);
                        self.line("}");
                    }
                }
            }
        }
    }

    /// Replaces the last line (a lone `}`) with `text` at the same indent.
    fn replace_last_line(&mut self, text: &str) {
        self.out.pop();
        let start = self.out.rfind('\n').map_or(0, |i| i + 1);
        self.out.truncate(start);
        self.line(text);
    }

    fn scheme(&mut self, s: &SchemeDecl) {
        self.docs(&s.docs);
        match &s.base {
            Some(b) => self.line(&format!("scheme {} extends {} {{", s.name.name, b.dotted())),
            None => self.line(&format!("scheme {} {{", s.name.name)),
        }
        self.indent += 1;
        for item in s.items.full() {
            match &*item {
                SchemeItem::Use(u) => self.use_decl(u),
                SchemeItem::Param(m) => self.member(m),
                SchemeItem::Instance(i) => self.instance(i),
                SchemeItem::Connect(c) => self.connect(c),
                SchemeItem::Process(p) => self.process(p),
                SchemeItem::For(f) => self.for_decl(f),
                SchemeItem::Modify(m) => self.modify(m),
            }
        }
        self.indent -= 1;
        self.line("}");
    }

    fn process(&mut self, p: &ProcessBlock) {
        self.docs(&p.docs);
        let amend = if p.amend { " extends" } else { "" };
        self.line(&format!("{}{amend} {{", p.kind.keyword()));
        self.indent += 1;
        for item in &p.items {
            self.docs(&item.docs);
            let text = match &item.kind {
                ProcessItemKind::Sweep { target, range } => match range {
                    SweepRange::Points { from, to, points } => format!(
                        "sweep {} from {} to {} points {points};",
                        target.dotted(),
                        print_expr(from),
                        print_expr(to)
                    ),
                    SweepRange::List(values) => {
                        format!("sweep {} over [{}];", target.dotted(), exprs(values))
                    }
                    SweepRange::Random {
                        dist,
                        a,
                        b,
                        points,
                        seed,
                    } => format!(
                        "sweep {} random {}({}, {}) points {points} seed {seed};",
                        target.dotted(),
                        dist.name,
                        print_expr(a),
                        print_expr(b)
                    ),
                },
                ProcessItemKind::Sample {
                    method,
                    points,
                    seed,
                    vars,
                } => {
                    let items: Vec<String> = vars
                        .iter()
                        .map(|v| {
                            format!(
                                "{} in [{}, {}];",
                                v.target.dotted(),
                                print_expr(&v.lo),
                                print_expr(&v.hi)
                            )
                        })
                        .collect();
                    format!(
                        "sample {} points {points} seed {seed} {{ {} }}",
                        method.name,
                        items.join(" ")
                    )
                }
                ProcessItemKind::Iterate(settings) | ProcessItemKind::Tolerance(settings) => {
                    let parts: Vec<String> = settings
                        .iter()
                        .map(|s| {
                            let value = match &s.kind {
                                IterSettingKind::Max(n) => n.to_string(),
                                IterSettingKind::Adjust(e)
                                | IterSettingKind::Abs(e)
                                | IterSettingKind::Rel(e) => print_expr(e),
                                IterSettingKind::Method(m) => m.name.to_string(),
                            };
                            format!("{} {value}", s.kind.keyword())
                        })
                        .collect();
                    let word = if matches!(item.kind, ProcessItemKind::Tolerance(_)) {
                        "tolerance"
                    } else {
                        "iterate"
                    };
                    format!("{word} {};", parts.join(" "))
                }
                ProcessItemKind::Record { vars, rate } => {
                    let names: Vec<String> = vars.iter().map(shown).collect();
                    let rate = match rate {
                        None => String::new(),
                        Some(RecordRate::Every(e)) => format!(" every {}", print_expr(e)),
                        Some(RecordRate::Each(n)) => format!(" each {n}"),
                    };
                    format!("record {}{rate};", names.join(", "))
                }
                ProcessItemKind::Surface { title, z, time, x } => format!(
                    "surface {} {} against {}, {};",
                    quote(title),
                    shown(z),
                    shown(time),
                    shown(x)
                ),
                ProcessItemKind::Summary(stats) => {
                    let items: Vec<String> = stats.iter().map(shown).collect();
                    format!("summary {};", items.join(", "))
                }
                ProcessItemKind::Plot { title, ys, x } => {
                    let names: Vec<String> = ys.iter().map(shown).collect();
                    format!(
                        "plot {} {} against {};",
                        quote(title),
                        names.join(", "),
                        shown(x)
                    )
                }
                ProcessItemKind::Method(m) => format!("method {};", m.name),
                ProcessItemKind::Step(e) => format!("step {};", print_expr(e)),
                ProcessItemKind::Until(e) => format!("until {};", print_expr(e)),
                ProcessItemKind::Init(i) => format!("init {};", i.name),
                ProcessItemKind::Input {
                    target,
                    source,
                    args: a,
                } => format!("input {} = {}({});", target.dotted(), source.name, args(a)),
            };
            self.line(&text);
        }
        self.indent -= 1;
        self.line("}");
    }
}

fn args(args: &[NamedArg]) -> String {
    let parts: Vec<String> = args
        .iter()
        .map(|a| format!("{} = {}", a.name.name, print_expr(&a.value)))
        .collect();
    parts.join(", ")
}

fn exprs(list: &[Expr]) -> String {
    let parts: Vec<String> = list.iter().map(print_expr).collect();
    parts.join(", ")
}

fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Precedence of an expression as an operand: `if` is loosest, atoms are tightest.
fn expr_precedence(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::If { .. } => 0,
        ExprKind::Binary { op, .. } => op.precedence(),
        ExprKind::Unary { .. } => UNARY_PRECEDENCE,
        _ => u8::MAX,
    }
}

/// Writes `e`, in parentheses when its precedence is below `min`.
fn write_expr(out: &mut String, e: &Expr, min: u8) {
    let parens = expr_precedence(e) < min;
    if parens {
        out.push('(');
    }
    match &e.kind {
        ExprKind::Number { text, unit, .. } => {
            out.push_str(text);
            if let Some(u) = unit {
                let _ = write!(out, " [{}]", u.text);
            }
        }
        ExprKind::Bool(b) => {
            let _ = write!(out, "{b}");
        }
        ExprKind::Path(p) => out.push_str(&p.dotted()),
        ExprKind::Call { func, args } => {
            let _ = write!(out, "{}({})", func.name, exprs(args));
        }
        ExprKind::List(items) => {
            let _ = write!(out, "[{}]", exprs(items));
        }
        ExprKind::Unary { op, operand } => {
            out.push(if *op == UnaryOp::Neg { '-' } else { '!' });
            // A unary operand binds tighter than any binary operator except `^`.
            write_expr(out, operand, UNARY_PRECEDENCE + 1);
        }
        ExprKind::Binary { op, lhs, rhs } => {
            let p = op.precedence();
            let (lmin, rmin) = if op.right_assoc() {
                (p + 1, p)
            } else {
                (p, p + 1)
            };
            write_expr(out, lhs, lmin);
            let _ = write!(out, " {} ", op.symbol());
            write_expr(out, rhs, rmin);
        }
        ExprKind::If {
            cond,
            then,
            otherwise,
        } => {
            let _ = write!(
                out,
                "if {} then {} else {}",
                print_expr(cond),
                print_expr(then),
                print_expr(otherwise)
            );
        }
    }
    if parens {
        out.push(')');
    }
}

/// `pv.p1`, `pv.p1 in MPa`, `max pv.p1 in MPa`.
fn shown(s: &Shown) -> String {
    let mut text = match s.stat {
        Some(stat) => format!("{} {}", stat.word(), s.path.dotted()),
        None => s.path.dotted(),
    };
    if let Some(u) = &s.unit {
        text = format!("{text} in {}", u.text);
    }
    text
}
