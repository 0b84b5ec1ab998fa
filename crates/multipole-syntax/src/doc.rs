//! The reference of a component library as Markdown, from its files: per package its classes,
//! each with its doc comment, bases, members (kind, unit, default, meaning) and relations.
//! `docs/components.md` is this text, so the reference cannot drift from the library.

use crate::ast::{ClassDecl, DeclKind, FlowSign, Item, MemberKind, SourceFile};
use crate::print::print_expr;

/// One Markdown section per file (in the order given): the package, then each class.
pub fn library_markdown(files: &[(String, SourceFile)]) -> String {
    let mut out = String::new();
    for (path, file) in files {
        let package = file
            .package
            .as_ref()
            .map(|p| p.path.dotted())
            .unwrap_or_else(|| "(root)".to_string());
        out.push_str(&format!("\n## `{package}` (`{path}`)\n\n"));
        if let Some(p) = &file.package {
            push_docs(&mut out, &p.docs);
        }
        for item in &file.items {
            if let Item::Class(c) = item {
                class(&mut out, c);
            }
        }
    }
    out
}

fn push_docs(out: &mut String, docs: &[String]) {
    if docs.is_empty() {
        return;
    }
    for line in docs {
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out.push('\n');
}

/// An expression as code for a table cell; one longer than a cell takes (a viscosity table)
/// as its start and a pointer to the source.
fn shortened(text: &str) -> String {
    const MOST: usize = 400;
    if text.chars().count() <= MOST {
        return format!("`{}`", cell(text));
    }
    let start: String = text.chars().take(80).collect();
    format!(
        "`{} …` (shortened; the whole expression is in the class's source)",
        cell(&start)
    )
}

/// Table cells cannot hold a bare `|`.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

fn class(out: &mut String, c: &ClassDecl) {
    out.push_str(&format!("### `{}`\n\n", c.name.name));
    if !c.extends.is_empty() {
        let bases: Vec<String> = c
            .extends
            .iter()
            .map(|b| format!("`{}`", b.dotted()))
            .collect();
        out.push_str(&format!("Extends {}.\n\n", bases.join(", ")));
    }
    push_docs(out, &c.docs);
    let mut rows = Vec::new();
    let mut relations = Vec::new();
    for m in &c.members {
        let doc = m.docs.join(" ").trim().to_string();
        match &m.kind {
            MemberKind::Decl(d) => {
                let kind = match d.kind {
                    DeclKind::Param => "parameter",
                    DeclKind::Pole => "pole",
                    DeclKind::Var => "variable",
                    DeclKind::Input => "input",
                    DeclKind::State => "state",
                };
                let value = d.value.as_ref().map(print_expr).unwrap_or_default();
                let value = match (d.kind, value.is_empty()) {
                    (_, true) => String::new(),
                    (DeclKind::Var, false) => format!("= {}", shortened(&value)),
                    _ => shortened(&value),
                };
                rows.push((d.name.name.clone(), kind, unit(&d.unit), value, doc));
            }
            MemberKind::Split {
                name,
                unit: u,
                partner,
                start,
            } => {
                let value = match start {
                    Some(s) => format!("of `{}`, start `{}`", partner.name, print_expr(s)),
                    None => format!("of `{}`", partner.name),
                };
                rows.push((name.name.clone(), "split", unit(u), value, doc));
            }
            MemberKind::Mode {
                name,
                initial,
                on,
                off,
            } => {
                let value = format!(
                    "`{initial}`; on `{}`, off `{}`",
                    cell(&print_expr(on)),
                    cell(&print_expr(off))
                );
                rows.push((name.name.clone(), "mode", String::new(), value, doc));
            }
            MemberKind::Der { name, rhs } => {
                relations.push(format!("der {} = {}", name.name, print_expr(rhs)));
            }
            MemberKind::Limit { name, lo, hi } => {
                relations.push(format!(
                    "limit {} in [{}, {}]",
                    name.name,
                    print_expr(lo),
                    print_expr(hi)
                ));
            }
            MemberKind::Equation { lhs, rhs } => {
                relations.push(format!("{} = {}", print_expr(lhs), print_expr(rhs)));
            }
            MemberKind::Port(p) => {
                let members: Vec<String> = p
                    .members
                    .iter()
                    .map(|m| match m.flow {
                        None => format!("`{}`", m.path.dotted()),
                        Some(FlowSign::In) => format!("`{}` (flow in)", m.path.dotted()),
                        Some(FlowSign::Out) => format!("`{}` (flow out)", m.path.dotted()),
                    })
                    .collect();
                rows.push((
                    p.name.name.clone(),
                    "port",
                    String::new(),
                    members.join(", "),
                    doc,
                ));
            }
            MemberKind::Instance(i) => {
                let size = i
                    .size
                    .as_ref()
                    .map(|n| format!("[{}]", print_expr(n)))
                    .unwrap_or_default();
                rows.push((
                    i.name.name.clone(),
                    "instance",
                    String::new(),
                    format!("`{}{size}`", i.class.dotted()),
                    doc,
                ));
            }
            MemberKind::Connect(_) | MemberKind::For(_) | MemberKind::Modify(_) => {}
            MemberKind::Rel(r) => {
                let names = |v: &[crate::ast::Ident]| {
                    v.iter()
                        .map(|i| i.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                relations.push(format!(
                    "rel ({}) from ({}) {{ ... }}",
                    names(&r.outputs),
                    names(&r.inputs)
                ));
            }
        }
    }
    if !rows.is_empty() {
        out.push_str("| member | kind | unit | value | meaning |\n|---|---|---|---|---|\n");
        for (name, kind, unit, value, doc) in rows {
            out.push_str(&format!(
                "| `{name}` | {kind} | {unit} | {value} | {} |\n",
                cell(&doc)
            ));
        }
        out.push('\n');
    }
    if !relations.is_empty() {
        out.push_str("```\n");
        for r in relations {
            out.push_str(&r);
            out.push('\n');
        }
        out.push_str("```\n\n");
    }
}

fn unit(u: &Option<crate::ast::Unit>) -> String {
    u.as_ref()
        .map(|u| format!("`{}`", cell(&u.text)))
        .unwrap_or_default()
}
