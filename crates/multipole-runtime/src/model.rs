//! What a run reads of a scheme: its variables (names, kinds, units, given values, the
//! parameters' definitions), the states' stops, the modes' switching conditions and the
//! processes' settings. The front end makes it from the flat model; a standalone solver holds
//! it as data. Nothing here knows of relations or plans.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::expr::{Expr, VarId, VarKind};
use crate::process::{DynamicProcess, StaticProcess};
use crate::program::Program;

/// A unit as written (`Pa`, `m3/s`), shared and one word wide: a flat model holds one for each
/// of its millions of variables, where an `Arc<str>` would take two words. It reads as the
/// `str` it holds, and is printed and serialised as that text.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Unit(Arc<Box<str>>);

impl std::ops::Deref for Unit {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl From<&str> for Unit {
    fn from(s: &str) -> Unit {
        Unit(Arc::new(s.into()))
    }
}

impl From<String> for Unit {
    fn from(s: String) -> Unit {
        Unit(Arc::new(s.into_boxed_str()))
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self)
    }
}

impl std::fmt::Debug for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&**self, f)
    }
}

impl Serialize for Unit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self)
    }
}

impl<'de> Deserialize<'de> for Unit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Unit, D::Error> {
        String::deserialize(d).map(Unit::from)
    }
}

/// A variable as a run sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Var {
    /// Dotted name: `pv.Q1`.
    pub name: String,
    pub kind: VarKind,
    /// The unit as written, if any.
    pub unit: Option<Unit>,
    /// For a parameter: its value; for an input: its default; for a state: its initial value;
    /// for a split: its start value; for a mode: 0 or 1.
    pub value: Option<f64>,
    /// For a parameter defined by other parameters: the definition (the setup computes it).
    pub definition: Option<Expr>,
}

/// A state's rules that the run applies: its hard stops `[lo, hi]` (over parameters), and its
/// derivative, which tells when a stop holds a variable's rate too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub var: VarId,
    pub der: Expr,
    pub limit: Option<(Expr, Expr)>,
}

/// A discrete switch with hysteresis: it turns on when `on` holds and off when `off` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    pub var: VarId,
    pub on: Expr,
    pub off: Expr,
}

/// A scheme as a run reads it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Model {
    /// Qualified scheme name.
    pub name: String,
    pub vars: Vec<Var>,
    pub states: Vec<State>,
    pub modes: Vec<Mode>,
    pub static_process: Option<StaticProcess>,
    pub dynamic_process: Option<DynamicProcess>,
    /// The parameters the structure was made from (array sizes, loop ranges): never set.
    /// Sorted.
    pub structural: Vec<VarId>,
    /// For a dynamic process that starts `init steady`: the program of the same scheme's
    /// steady state (every variable computed), or why there is none.
    pub steady: Option<Result<Box<Program>, String>>,
}

impl Model {
    pub fn var(&self, id: VarId) -> &Var {
        &self.vars[id.index()]
    }

    /// The variable with this dotted name (a linear search: for a caller's few names).
    pub fn var_by_name(&self, name: &str) -> Option<VarId> {
        self.vars
            .iter()
            .position(|v| v.name == name)
            .map(|i| VarId(i as u32))
    }

    /// Gives `name` a value, as `multipole run --set` does, for a program already compiled:
    /// only what the program reads as given (a parameter not defined by others, an input's
    /// default, a state's initial value, a split's start), and a finite value. A parameter
    /// defined by others is computed by the program's setup from its definition: set what it
    /// is defined from. An unknown name is an error naming what its instance can be given.
    pub fn set_given(&mut self, name: &str, value: f64) -> Result<(), String> {
        let Some(id) = self.var_by_name(name) else {
            let vars = self.vars.iter().filter(|v| v.definition.is_none());
            return Err(unknown_name(
                &self.name,
                name,
                vars.map(|v| (v.name.as_str(), v.kind)),
            ));
        };
        let var = &mut self.vars[id.index()];
        check_set(
            name,
            value,
            var.kind,
            self.structural.binary_search(&id).is_ok(),
        )?;
        if var.definition.is_some() {
            return Err(format!(
                "`{name}` is defined by other parameters and computed from them; set those \
                 (or give `{name}` a value in the file)"
            ));
        }
        var.value = Some(value);
        Ok(())
    }
}

/// What `--set name=value` checks of a variable the model has, of kind `kind`: a finite
/// value, a variable that does not fix the structure (`structural`), and one that is given
/// rather than computed. The front end's `FlatModel::set` and a solver's `Model::set_given`
/// both check it.
pub fn check_set(name: &str, value: f64, kind: VarKind, structural: bool) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!("`{name}` cannot be set to {value}"));
    }
    if structural {
        return Err(format!(
            "`{name}` fixes an array's size or a loop's range, which are made when the \
             scheme is flattened; change it in the file"
        ));
    }
    if !kind.settable() {
        return Err(format!(
            "`{name}` is a {} and is computed; only a param, an input, a state or a split can be set",
            kind.keyword()
        ));
    }
    Ok(())
}

/// What setting a name a model does not have says: that it has no such variable and, when
/// the name's instance has some, which of its variables (of `vars`, by name and kind) can be
/// given. The front end's `FlatModel::set` and a solver's `Model::set_given` both say it.
pub fn unknown_name<'a>(
    model: &str,
    name: &str,
    vars: impl Iterator<Item = (&'a str, VarKind)>,
) -> String {
    let instance = name.split('.').next().unwrap_or(name);
    let known: Vec<&str> = vars
        .filter(|(v, kind)| v.split('.').next() == Some(instance) && kind.settable())
        .map(|(v, _)| v)
        .collect();
    if known.is_empty() {
        format!("`{model}` has no variable `{name}`")
    } else {
        format!(
            "`{model}` has no variable `{name}`; `{instance}` can be given: {}",
            known.join(", ")
        )
    }
}
