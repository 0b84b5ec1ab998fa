//! The flat model: a scheme with every instance expanded, every variable named by its dotted path,
//! and every equation and relation over typed variable ids.

use serde::{Deserialize, Serialize};

use multipole_syntax::Span;

pub use multipole_runtime::{Expr, Mode, Unit, VarId, VarKind};

/// A relation (equation or directed relation) of the flat model: an index into
/// [`FlatModel::relations`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RelId(pub u32);

/// An instance of the scheme: an index into [`FlatModel::instances`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct InstanceId(pub u32);

impl RelId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A statement of a directed relation block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Stmt {
    /// `local = expr` (both `let` and assignment).
    Set(u32, Expr),
    If(Expr, Vec<Stmt>, Vec<Stmt>),
    Repeat(u32, Vec<Stmt>),
    Break,
}

impl Stmt {
    /// Calls `f` on every variable the statement reads.
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId)) {
        match self {
            Stmt::Set(_, e) => e.visit_vars(f),
            Stmt::If(c, a, b) => {
                c.visit_vars(f);
                a.iter().for_each(|s| s.visit_vars(f));
                b.iter().for_each(|s| s.visit_vars(f));
            }
            Stmt::Repeat(_, body) => body.iter().for_each(|s| s.visit_vars(f)),
            Stmt::Break => {}
        }
    }

    pub fn map_vars(&mut self, f: &impl Fn(VarId) -> VarId) {
        match self {
            Stmt::Set(_, e) => e.map_vars(f),
            Stmt::If(c, a, b) => {
                c.map_vars(f);
                a.iter_mut().for_each(|s| s.map_vars(f));
                b.iter_mut().for_each(|s| s.map_vars(f));
            }
            Stmt::Repeat(_, body) => body.iter_mut().for_each(|s| s.map_vars(f)),
            Stmt::Break => {}
        }
    }
}

/// A variable of the flat model: 16 bytes (a 10⁶-volume mesh has 16 million). What every
/// instance of a class has alike (the member's name, unit and declaration) is its `Member`,
/// kept once per class; the variable's dotted name is its instance's and its member's
/// (`FlatModel::var_name`). Its kind and its member share one word: the kind in the top three
/// bits, the member in the other 29 (members are a class's, once for all its instances, so a
/// model has few; only a model read back from its text has one per variable).
#[derive(Clone, PartialEq)]
pub struct Var {
    kind_and_member: u32,
    pub instance: InstanceId,
    /// For a parameter: its value after overrides (already evaluated); for an input: its default;
    /// for a state: its initial value; for a split: its start value; for a mode: 0 or 1.
    pub value: MaybeF64,
}

impl Var {
    /// The most members a model can have: 2²⁹ (536 million) less one.
    pub const MAX_MEMBER: u32 = (1 << Self::KIND_SHIFT) - 1;
    const KIND_SHIFT: u32 = 29;

    /// A variable of `kind` declared by `member`, an index into [`FlatModel::members`] of at
    /// most [`Var::MAX_MEMBER`] (a model that large needs 8 GiB for its variables alone).
    pub fn new(kind: VarKind, instance: InstanceId, member: u32, value: MaybeF64) -> Var {
        assert!(member <= Self::MAX_MEMBER, "more than 2^29 members");
        let kind: u32 = match kind {
            VarKind::Param => 0,
            VarKind::Pole => 1,
            VarKind::Inner => 2,
            VarKind::Input => 3,
            VarKind::State => 4,
            VarKind::Split => 5,
            VarKind::Mode => 6,
        };
        Var {
            kind_and_member: (kind << Self::KIND_SHIFT) | member,
            instance,
            value,
        }
    }

    pub fn kind(&self) -> VarKind {
        match self.kind_and_member >> Self::KIND_SHIFT {
            0 => VarKind::Param,
            1 => VarKind::Pole,
            2 => VarKind::Inner,
            3 => VarKind::Input,
            4 => VarKind::State,
            5 => VarKind::Split,
            _ => VarKind::Mode,
        }
    }

    /// Its declaration: an index into [`FlatModel::members`].
    pub fn member(&self) -> u32 {
        self.kind_and_member & Self::MAX_MEMBER
    }
}

impl std::fmt::Debug for Var {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Var")
            .field("kind", &self.kind())
            .field("instance", &self.instance)
            .field("member", &self.member())
            .field("value", &self.value)
            .finish()
    }
}

/// A member as its class declares it, shared by the variables it makes in every instance of
/// the class.
#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    /// The member's name; a variable's dotted name is its instance's, a dot and this one
    /// (`pv.Q1`), or this alone where `bare` (a scheme's own parameter, named as written).
    pub name: multipole_syntax::ast::Name,
    pub bare: bool,
    /// The unit as written, if any.
    pub unit: Option<multipole_runtime::Unit>,
    /// The declaration in its class.
    pub span: Span,
}

/// A variable with its name, unit and declaration written out (`FlatModel::view`): what
/// messages read, and what a flat model's text shows of each variable (`multipole flat
/// --format ron`), as it was when each variable kept its own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Var")]
pub struct VarView {
    pub name: multipole_syntax::ast::Name,
    pub kind: VarKind,
    pub unit: Option<multipole_runtime::Unit>,
    pub instance: InstanceId,
    pub span: Span,
    pub value: MaybeF64,
}

/// An optional number in one word (an `Option<f64>` takes two): `None` is a signalling NaN of
/// a payload of its own, which no arithmetic makes (arithmetic quiets a NaN); every other
/// number, a NaN included, is itself. Compared, printed and serialised as the `Option<f64>`.
#[derive(Clone, Copy)]
pub struct MaybeF64(f64);

impl MaybeF64 {
    const NONE: u64 = 0x7ff4_6e6f_6e65_0000;

    pub const fn none() -> MaybeF64 {
        MaybeF64(f64::from_bits(Self::NONE))
    }

    pub fn get(self) -> Option<f64> {
        (self.0.to_bits() != Self::NONE).then_some(self.0)
    }
}

impl From<Option<f64>> for MaybeF64 {
    fn from(v: Option<f64>) -> MaybeF64 {
        v.map_or(MaybeF64::none(), MaybeF64)
    }
}

impl From<f64> for MaybeF64 {
    fn from(v: f64) -> MaybeF64 {
        MaybeF64(v)
    }
}

impl PartialEq for MaybeF64 {
    fn eq(&self, other: &MaybeF64) -> bool {
        self.get() == other.get()
    }
}

impl std::fmt::Debug for MaybeF64 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&self.get(), f)
    }
}

impl Serialize for MaybeF64 {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.get().serialize(s)
    }
}

impl<'de> Deserialize<'de> for MaybeF64 {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<MaybeF64, D::Error> {
        Option::<f64>::deserialize(d).map(MaybeF64::from)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RelKind {
    /// `lhs = rhs`, usable in any direction the planner can invert.
    Equation { lhs: Expr, rhs: Expr },
    /// A relation block with a fixed direction. The inputs are read as variables; the body works
    /// on `locals` locals, of which `outputs[i].1` holds the value of `outputs[i].0` at the end.
    Directed {
        inputs: Vec<VarId>,
        outputs: Vec<(VarId, u32)>,
        locals: u32,
        body: Vec<Stmt>,
    },
}

impl RelKind {
    /// Replaces every variable id by `f` of it.
    pub fn map_vars(&mut self, f: &impl Fn(VarId) -> VarId) {
        match self {
            RelKind::Equation { lhs, rhs } => {
                lhs.map_vars(f);
                rhs.map_vars(f);
            }
            RelKind::Directed {
                inputs,
                outputs,
                body,
                ..
            } => {
                inputs.iter_mut().for_each(|v| *v = f(*v));
                outputs.iter_mut().for_each(|o| o.0 = f(o.0));
                body.iter_mut().for_each(|s| s.map_vars(f));
            }
        }
    }
}

/// What every instance of a class has alike, kept once for them all: an expression or a
/// relation as the class states it, over the class's own variable ids, with the instance's
/// first variable beside it (`base`), which each of those ids is counted from. A million
/// instances of a class are a million bases and one tree, not a million trees (a model's
/// relations and derivatives were a third of the 10⁶ mesh's memory, `docs/performance.md`).
/// What the model makes itself (a flow node's sum) is its own shape, at base 0.
#[derive(Clone, Debug)]
pub struct Shaped<T> {
    shape: std::sync::Arc<T>,
    base: u32,
}

impl<T> Shaped<T> {
    /// `shape` over the model's own variable ids.
    pub fn own(shape: T) -> Shaped<T> {
        Shaped {
            shape: std::sync::Arc::new(shape),
            base: 0,
        }
    }

    /// A class's `shape`, for the instance whose first variable is `base`.
    pub fn of_class(shape: std::sync::Arc<T>, base: u32) -> Shaped<T> {
        Shaped { shape, base }
    }

    /// The shape and the base its variable ids count from: what a reader that maps every
    /// variable anyway (the planner) reads, adding the base as it maps.
    pub fn shape(&self) -> (&T, u32) {
        (&self.shape, self.base)
    }

    /// Where the shape is, when other instances (or the class) hold it too: what a reader that
    /// derives something from a class's shape once for all its instances keys it by. `None`
    /// for a shape of its own (a flow node's sum).
    pub fn shared_key(&self) -> Option<usize> {
        (std::sync::Arc::strong_count(&self.shape) > 1)
            .then_some(std::sync::Arc::as_ptr(&self.shape) as usize)
    }
}

/// What can be shifted to the model's own variable ids.
pub trait Shift: Clone {
    fn shift(&mut self, base: u32);
}

impl Shift for Expr {
    fn shift(&mut self, base: u32) {
        self.map_vars(&|v| VarId(v.0 + base));
    }
}

impl Shift for RelKind {
    fn shift(&mut self, base: u32) {
        self.map_vars(&|v| VarId(v.0 + base));
    }
}

impl<T: Shift> Shaped<T> {
    /// Over the model's variable ids: borrowed at base 0, a shifted copy otherwise.
    pub fn get(&self) -> std::borrow::Cow<'_, T> {
        if self.base == 0 {
            std::borrow::Cow::Borrowed(&self.shape)
        } else {
            let mut t = T::clone(&self.shape);
            t.shift(self.base);
            std::borrow::Cow::Owned(t)
        }
    }
}

impl Shaped<Expr> {
    /// Calls `f` on every variable the expression reads (the model's ids), in order, with
    /// repeats.
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId)) {
        let base = self.base;
        self.shape.visit_vars(&mut |v| f(VarId(v.0 + base)));
    }
}

/// Compared as what it stands for, over the model's variable ids.
impl<T: Shift + PartialEq> PartialEq for Shaped<T> {
    fn eq(&self, other: &Shaped<T>) -> bool {
        (self.base == other.base && std::sync::Arc::ptr_eq(&self.shape, &other.shape))
            || self.get() == other.get()
    }
}

/// Serialised as what it stands for, so a flat model's text does not show how it is kept.
impl<T: Shift + Serialize> Serialize for Shaped<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.get().serialize(s)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Shaped<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Shaped<T>, D::Error> {
        T::deserialize(d).map(Shaped::own)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Relation {
    /// Over the model's variable ids: `kind.get()`; kept once per class (`Shaped`).
    pub kind: Shaped<RelKind>,
    pub instance: InstanceId,
    pub span: Span,
}

impl Relation {
    /// The variables the relation mentions, sorted, without repeats.
    pub fn vars(&self) -> Vec<VarId> {
        let mut out = Vec::new();
        let (kind, base) = self.kind.shape();
        match kind {
            RelKind::Equation { lhs, rhs } => {
                lhs.visit_vars(&mut |v| out.push(v));
                rhs.visit_vars(&mut |v| out.push(v));
            }
            RelKind::Directed {
                inputs, outputs, ..
            } => {
                out.extend(inputs);
                out.extend(outputs.iter().map(|o| o.0));
            }
        }
        out.iter_mut().for_each(|v| v.0 += base);
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// A state variable's rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub var: VarId,
    /// Over the model's variable ids: `der.get()`; kept once per class (`Shaped`).
    pub der: Shaped<Expr>,
    pub der_span: Span,
    /// Hard stops `[lo, hi]`: boxed, for few states have them and a large model has millions.
    pub limit: Option<Box<(Expr, Expr)>>,
}

/// A split variable and the variable it stands in for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Split {
    pub var: VarId,
    pub partner: VarId,
}

/// Two connected variables, which are one value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Binding {
    pub a: VarId,
    pub b: VarId,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// Inline when short, as nearly every one is (a large scheme has millions).
    pub name: multipole_syntax::ast::Name,
    /// Qualified class name: `hydraulics.ResH` (shared by the class's instances).
    pub class: std::sync::Arc<str>,
    pub span: Span,
}

/// A scheme flattened.
/// Serialised, and compared, with each variable's name, unit and declaration written out
/// (`VarView`): two models are equal when they say the same, however their members
/// are shared.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(into = "FlatModelText", from = "FlatModelText")]
pub struct FlatModel {
    /// Qualified scheme name.
    pub name: String,
    pub instances: Vec<Instance>,
    pub vars: Vec<Var>,
    /// The members the variables are declared by: a class's once, whatever its instances.
    pub members: Vec<Member>,
    pub relations: Vec<Relation>,
    pub states: Vec<State>,
    pub splits: Vec<Split>,
    pub modes: Vec<Mode>,
    pub bindings: Vec<Binding>,
    /// The parameters defined by other parameters, with their definitions, so that a sweep of
    /// one parameter moves those defined by it. Sorted by variable; beside the variables, not
    /// in each, since few have one (a word in each is 61 MiB at the 10⁶ chain).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub definitions: Vec<(VarId, Shaped<Expr>)>,
    pub static_process: Option<crate::process::StaticProcess>,
    pub dynamic_process: Option<crate::process::DynamicProcess>,
    /// The parameters that array sizes, loop ranges and indices read (with those they are
    /// defined from): the structure is made from them when the scheme is flattened, so they
    /// cannot be set or swept afterwards. Sorted.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub structural: Vec<VarId>,
}

/// A flat model as its text shows it: every variable with its name, unit and declaration.
#[derive(Serialize, Deserialize)]
#[serde(rename = "FlatModel")]
struct FlatModelText {
    name: String,
    instances: Vec<Instance>,
    vars: Vec<VarView>,
    relations: Vec<Relation>,
    states: Vec<State>,
    splits: Vec<Split>,
    modes: Vec<Mode>,
    bindings: Vec<Binding>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    definitions: Vec<(VarId, Shaped<Expr>)>,
    static_process: Option<crate::process::StaticProcess>,
    dynamic_process: Option<crate::process::DynamicProcess>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    structural: Vec<VarId>,
}

impl PartialEq for FlatModel {
    fn eq(&self, other: &FlatModel) -> bool {
        self.name == other.name
            && self.instances == other.instances
            && self.vars.len() == other.vars.len()
            && (0..self.vars.len() as u32).all(|i| self.view(VarId(i)) == other.view(VarId(i)))
            && self.relations == other.relations
            && self.states == other.states
            && self.splits == other.splits
            && self.modes == other.modes
            && self.bindings == other.bindings
            && self.definitions == other.definitions
            && self.static_process == other.static_process
            && self.dynamic_process == other.dynamic_process
            && self.structural == other.structural
    }
}

impl From<FlatModel> for FlatModelText {
    fn from(m: FlatModel) -> FlatModelText {
        let vars = (0..m.vars.len() as u32).map(|i| m.view(VarId(i))).collect();
        FlatModelText {
            name: m.name,
            instances: m.instances,
            vars,
            relations: m.relations,
            states: m.states,
            splits: m.splits,
            modes: m.modes,
            bindings: m.bindings,
            definitions: m.definitions,
            static_process: m.static_process,
            dynamic_process: m.dynamic_process,
            structural: m.structural,
        }
    }
}

/// Each variable read back with a member of its own, named in full.
impl From<FlatModelText> for FlatModel {
    fn from(m: FlatModelText) -> FlatModel {
        let (vars, members) = m
            .vars
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                let var = Var::new(v.kind, v.instance, i as u32, v.value);
                let member = Member {
                    name: v.name,
                    bare: true,
                    unit: v.unit,
                    span: v.span,
                };
                (var, member)
            })
            .unzip();
        FlatModel {
            name: m.name,
            instances: m.instances,
            vars,
            members,
            relations: m.relations,
            states: m.states,
            splits: m.splits,
            modes: m.modes,
            bindings: m.bindings,
            definitions: m.definitions,
            static_process: m.static_process,
            dynamic_process: m.dynamic_process,
            structural: m.structural,
        }
    }
}

impl FlatModel {
    pub fn var(&self, id: VarId) -> &Var {
        &self.vars[id.index()]
    }

    /// The declaration of variable `id`, shared with its class's other instances.
    pub fn member(&self, id: VarId) -> &Member {
        &self.members[self.vars[id.index()].member() as usize]
    }

    /// The dotted name of variable `id`: `pv.Q1`, its instance's name and its member's.
    pub fn var_name(&self, id: VarId) -> multipole_syntax::ast::Name {
        let v = &self.vars[id.index()];
        let m = &self.members[v.member() as usize];
        if m.bare {
            return m.name.clone();
        }
        let instance = &self.instances[v.instance.0 as usize].name;
        let mut name =
            multipole_syntax::ast::Name::with_capacity(instance.len() + 1 + m.name.len());
        name.push_str(instance);
        name.push('.');
        name.push_str(&m.name);
        name
    }

    /// Whether variable `id` is named `name` (without making its name).
    pub fn var_is_named(&self, id: VarId, name: &str) -> bool {
        let v = &self.vars[id.index()];
        let m = &self.members[v.member() as usize];
        if m.bare {
            return m.name == name;
        }
        let instance = &self.instances[v.instance.0 as usize].name;
        name.len() == instance.len() + 1 + m.name.len()
            && name.starts_with(instance.as_str())
            && name.ends_with(m.name.as_str())
            && name.as_bytes()[instance.len()] == b'.'
    }

    /// Variable `id` with its name, unit and declaration written out: what messages read.
    pub fn view(&self, id: VarId) -> VarView {
        let v = &self.vars[id.index()];
        let m = self.member(id);
        VarView {
            name: self.var_name(id),
            kind: v.kind(),
            unit: m.unit.clone(),
            instance: v.instance,
            span: m.span,
            value: v.value,
        }
    }

    /// The unit variable `id` is declared in, as written.
    pub fn var_unit(&self, id: VarId) -> Option<&multipole_runtime::Unit> {
        self.member(id).unit.as_ref()
    }

    /// Where variable `id` is declared, in its class.
    pub fn var_span(&self, id: VarId) -> Span {
        self.member(id).span
    }

    /// Every variable's dotted name, in order.
    pub fn var_names(&self) -> impl Iterator<Item = multipole_syntax::ast::Name> + '_ {
        (0..self.vars.len() as u32).map(|i| self.var_name(VarId(i)))
    }

    /// The variable with this dotted name.
    pub fn var_by_name(&self, name: &str) -> Option<VarId> {
        (0..self.vars.len() as u32)
            .map(VarId)
            .find(|&v| self.var_is_named(v, name))
    }

    /// Where a process gives `name` its own values, so that a value set on the model does not
    /// reach that process: a static sweep, an input's source.
    pub fn overridden(&self, name: &str) -> Vec<String> {
        let Some(id) = self.var_by_name(name) else {
            return Vec::new();
        };
        let mut by = Vec::new();
        if let Some(p) = &self.static_process {
            if p.sweeps.iter().any(|s| s.var == id) {
                by.push("the static process sweeps it".to_string());
            }
            if p.inputs.iter().any(|i| i.var == id) {
                by.push("the static process drives it from a source".to_string());
            }
        }
        if let Some(p) = &self.dynamic_process
            && p.sweeps.iter().any(|s| s.var == id)
        {
            by.push("the dynamic process sweeps it".to_string());
        }
        if let Some(p) = &self.dynamic_process
            && p.inputs.iter().any(|i| i.var == id)
        {
            by.push("the dynamic process drives it from a source".to_string());
        }
        by
    }

    /// Gives a parameter a value (the parameters defined from it follow it), an input its
    /// default, a state its initial value or a split its start value, as an instance argument
    /// would (the command line's `--set name=value`). Any other variable, or a name the model
    /// does not have, is an error that says what went wrong.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let Some(id) = self.var_by_name(name) else {
            let names: Vec<_> = self.var_names().collect();
            let vars = names
                .iter()
                .zip(&self.vars)
                .map(|(n, v)| (n.as_str(), v.kind()));
            return Err(multipole_runtime::unknown_name(&self.name, name, vars));
        };
        let structural = self.structural.binary_search(&id).is_ok();
        let var = &mut self.vars[id.index()];
        multipole_runtime::check_set(name, value, var.kind(), structural)?;
        var.value = value.into();
        if let Ok(i) = self.definitions.binary_search_by_key(&id, |d| d.0) {
            self.definitions.remove(i);
        }
        Ok(())
    }

    /// The definition of parameter `v`, if it is defined by other parameters (over the model's
    /// ids: `get()`; its class's, shared by the instances, where it is the class's).
    pub fn definition(&self, v: VarId) -> Option<&Shaped<Expr>> {
        let i = self.definitions.binary_search_by_key(&v, |d| d.0).ok()?;
        Some(&self.definitions[i].1)
    }

    /// Each variable's definition, in the variables' order: one walk of the sorted list, for
    /// what goes through every variable (not a search for each).
    pub fn definition_of_each(&self) -> impl Iterator<Item = Option<&Shaped<Expr>>> + '_ {
        let mut defs = self.definitions.iter().peekable();
        (0..self.vars.len()).map(move |i| defs.next_if(|d| d.0.index() == i).map(|d| &d.1))
    }
}

// A flat model holds a variable for every member of every instance (16 million at the 10⁶-volume
// mesh): its size is the model's.
const _: () = assert!(std::mem::size_of::<Var>() <= 16);

#[cfg(test)]
mod tests {
    use super::{InstanceId, MaybeF64, RelKind, Shaped, Var};
    use multipole_runtime::{Expr, VarId, VarKind};
    use multipole_syntax::ast::BinaryOp;
    use std::sync::Arc;

    /// Every kind, with the least and the most members, is read back as it was made.
    #[test]
    fn a_variable_keeps_its_kind_and_member_in_one_word() {
        let kinds = [
            VarKind::Param,
            VarKind::Pole,
            VarKind::Inner,
            VarKind::Input,
            VarKind::State,
            VarKind::Split,
            VarKind::Mode,
        ];
        for kind in kinds {
            for member in [0, 1, 12_345, Var::MAX_MEMBER - 1, Var::MAX_MEMBER] {
                let v = Var::new(kind, InstanceId(7), member, MaybeF64::from(2.5));
                assert_eq!((v.kind(), v.member()), (kind, member));
                assert_eq!((v.instance, v.value.get()), (InstanceId(7), Some(2.5)));
            }
        }
    }

    fn sum(a: u32, b: u32) -> Expr {
        Expr::Binary(
            BinaryOp::Add,
            Box::new(Expr::Var(VarId(a))),
            Box::new(Expr::Binary(
                BinaryOp::Mul,
                Box::new(Expr::Num(2.0)),
                Box::new(Expr::Var(VarId(b))),
            )),
        )
    }

    #[test]
    fn a_class_shape_reads_as_its_instance_own_copy() {
        // One shape for three instances, at their bases, against the copies a flattener made
        // before: each shifted by hand.
        let shape = Arc::new(RelKind::Equation {
            lhs: Expr::Var(VarId(1)),
            rhs: sum(0, 2),
        });
        for base in [0, 3, 1_000_000] {
            let shared = Shaped::of_class(shape.clone(), base);
            let own = Shaped::own(RelKind::Equation {
                lhs: Expr::Var(VarId(base + 1)),
                rhs: sum(base, base + 2),
            });
            assert_eq!(*shared.get(), *own.get());
            assert_eq!(shared, own);
            assert_eq!(
                ron::to_string(&shared).unwrap(),
                ron::to_string(&own).unwrap()
            );
            let back: Shaped<RelKind> = ron::from_str(&ron::to_string(&shared).unwrap()).unwrap();
            assert_eq!(back, own);
            assert_eq!(back.shape().1, 0);
            let (kind, b) = shared.shape();
            assert_eq!((kind, b), (&*shape, base));
            let mut seen = vec![];
            Shaped::of_class(Arc::new(sum(0, 2)), base).visit_vars(&mut |v| seen.push(v.0));
            assert_eq!(seen, [base, base + 2]);
        }
        // Two instances of one class are two relations.
        assert_ne!(
            Shaped::of_class(shape.clone(), 3),
            Shaped::of_class(shape, 4)
        );
    }

    #[test]
    fn a_maybe_number_is_none_only_where_it_was_made_none() {
        let none = MaybeF64::none();
        assert_eq!(none.get(), None);
        assert_eq!(MaybeF64::from(None).get(), None);
        for x in [0.0, -0.0, 1.5e300, f64::INFINITY, f64::MIN_POSITIVE / 4.0] {
            assert_eq!(MaybeF64::from(x).get(), Some(x));
            assert_eq!(MaybeF64::from(Some(x)).get(), Some(x));
        }
        // A NaN is a number here: any arithmetic's NaN, the sentinel's own quieted by an
        // operation on it included.
        let zero = std::hint::black_box(0.0f64);
        for nan in [
            zero / zero,
            f64::NAN,
            -f64::NAN,
            none.0 + 1.0,
            none.0 * zero,
        ] {
            assert!(
                MaybeF64::from(nan).get().is_some_and(f64::is_nan),
                "{:x}",
                nan.to_bits()
            );
        }
        // Compared as the Option it stands for.
        assert_eq!(MaybeF64::from(2.0), MaybeF64::from(Some(2.0)));
        assert_ne!(MaybeF64::from(f64::NAN), MaybeF64::from(f64::NAN));
        assert_ne!(none, MaybeF64::from(0.0));
        assert_eq!(
            format!("{none:?} {:?}", MaybeF64::from(3.0)),
            "None Some(3.0)"
        );
    }
}
