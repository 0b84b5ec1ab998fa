//! The stable diagnostic codes. Every code is listed, with an example, in `docs/diagnostics.md`;
//! a test checks that the two agree.

use serde::Serialize;

use crate::Severity;

macro_rules! codes {
    ($($(#[doc = $doc:literal])* $variant:ident = $code:literal, $name:literal, $sev:ident;)*) => {
        /// A stable diagnostic code such as `E0101 unknown-class`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
        pub enum Code {
            $($(#[doc = $doc])* $variant,)*
        }

        impl Code {
            /// Every code, in numeric order.
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            /// The code as written in messages and test files, such as `E0101`.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$variant => $code,)* }
            }

            /// The short name, such as `unknown-class`.
            pub fn name(self) -> &'static str {
                match self { $(Code::$variant => $name,)* }
            }

            /// What the code means, from its documentation.
            pub fn description(self) -> &'static str {
                match self { $(Code::$variant => concat!($($doc),*),)* }
            }

            pub fn severity(self) -> Severity {
                match self { $(Code::$variant => Severity::$sev,)* }
            }

            /// The code with this text (`E0101`), if there is one.
            pub fn from_code(text: &str) -> Option<Code> {
                match text { $($code => Some(Code::$variant),)* _ => None }
            }
        }
    };
}

codes! {
    /// The text does not follow the grammar.
    Syntax = "E0001", "syntax-error", Error;
    /// A number does not fit where it is used (an integer count too large, say).
    BadNumber = "E0002", "bad-number", Error;
    /// A class named in `extends` or in an instance is not known.
    UnknownClass = "E0101", "unknown-class", Error;
    /// A `use` names a package or class that no file declares.
    UnknownImport = "E0102", "unknown-import", Error;
    /// Two classes or schemes with the same name in one package.
    DuplicateClass = "E0103", "duplicate-class", Error;
    /// A class extends itself, directly or through others.
    CyclicInheritance = "E0104", "cyclic-inheritance", Error;
    /// Two members of a class (its own or inherited) have the same name.
    DuplicateMember = "E0105", "duplicate-member", Error;
    /// An expression names something that is not a member, local or constant.
    UnknownName = "E0106", "unknown-name", Error;
    /// A call of a function that does not exist.
    UnknownFunction = "E0107", "unknown-function", Error;
    /// A function or source called with the wrong number or kind of arguments.
    WrongArguments = "E0108", "wrong-arguments", Error;
    /// `der x` or `limit x` where `x` is not a state.
    NotAState = "E0109", "not-a-state", Error;
    /// A `split` whose partner is not a member of the class.
    SplitWithoutPartner = "E0110", "split-without-partner", Error;
    /// A state with no `der`, or with more than one.
    StateDerivative = "E0111", "state-derivative", Error;
    /// A relation block reads a name that is not among its inputs or its `let`s, or assigns one
    /// that is not among its outputs.
    RelScope = "E0112", "relation-scope", Error;
    /// A relation block does not assign one of its outputs on every path.
    RelOutputUnassigned = "E0113", "relation-output-unassigned", Error;
    /// `break` outside `repeat`.
    BreakOutsideRepeat = "E0114", "break-outside-repeat", Error;
    /// A list `[..]` where a number is expected, or a number where a list is expected.
    ListMisuse = "E0115", "list-misuse", Error;
    /// A parameter value that cannot be computed before the run: it depends on itself, or on
    /// something that is not a parameter.
    BadParameter = "E0116", "bad-parameter", Error;
    /// A unit name that the compiler does not know; the unit is kept as written.
    UnknownUnit = "W0117", "unknown-unit", Warning;
    /// A name used as a class where it is a scheme, or the other way round.
    NotAClass = "E0118", "not-a-class", Error;
    /// A class contains an instance of itself, directly or through the classes it contains; or
    /// composition nests more than 100 levels deep.
    CyclicComposition = "E0119", "cyclic-composition", Error;
    /// A scheme instance or connection names an instance that does not exist.
    UnknownInstance = "E0120", "unknown-instance", Error;
    /// A path names a member that the instance's class does not have.
    UnknownMember = "E0121", "unknown-member", Error;
    /// An instance argument that is not a parameter, input, state or split of the class.
    BadOverride = "E0122", "bad-override", Error;
    /// Two instances with the same name, or the same argument given twice.
    DuplicateInstance = "E0123", "duplicate-instance", Error;
    /// A connection of a pole to itself.
    SelfConnection = "E0124", "self-connection", Error;
    /// A connection of something that is not a pole, a state or a split.
    NotAPole = "E0125", "not-a-pole", Error;
    /// Connections that bind two things that cannot be one: two states, or poles of different units.
    ConflictingConnection = "E0126", "conflicting-connection", Error;
    /// The same two poles connected twice.
    DuplicateConnection = "W0127", "duplicate-connection", Warning;
    /// Ports that cannot be connected member by member: different numbers of members, a flow
    /// against a member that is not a flow, a port against a single pole, a flow twice at one
    /// node.
    PortMismatch = "E0128", "port-mismatch", Error;
    /// An array size or index that is not a whole number in range: a negative or fractional
    /// size, an index past the end, a size or index that reads something not known before the
    /// run, an array used without an index.
    BadIndex = "E0129", "bad-index", Error;
    /// A sweep or input source over something that is not a parameter or input.
    SweepTarget = "E0130", "sweep-target", Error;
    /// A source that does not exist.
    UnknownSource = "E0131", "unknown-source", Error;
    /// A process setting given twice, two processes of the same kind, or an unknown setting value.
    ProcessSetting = "E0132", "process-setting", Error;
    /// The scheme asked for does not exist in the file.
    UnknownScheme = "E0133", "unknown-scheme", Error;
    /// A `for` loop whose range is empty (its end before its start): it makes nothing.
    EmptyLoop = "W0134", "empty-loop", Warning;
    /// A `shared` parameter that no instance inside reads: no instance has a parameter of its
    /// name (a misspelt medium parameter, say).
    UnusedShared = "E0135", "unused-shared", Error;
    /// Two units of different dimensions where they must agree: the sides of an equation, the
    /// terms of a sum, a comparison, the arguments of `min`, `max` or `clamp`, the branches of
    /// `if`; or a dimensioned argument to `exp`, `ln`, `sin`, ..., a fractional power of a
    /// unit. A warning, since an empirical formula may be right in the units it was fitted in:
    /// give its constants their units (`0.02 [1/K]`) and it checks.
    UnitMismatch = "W0136", "unit-mismatch", Warning;
    /// Two units of the same dimension at different scales or offsets where they must agree
    /// (`bar` and `Pa`, `rpm` and `rad/s`, `degC` and `K`, an angle in `deg` given to `sin`):
    /// values are kept in their declared units, so the equation would be wrong by the factor.
    UnitScale = "E0137", "unit-scale", Error;
    /// A `record` or `plot` that shows a variable in a unit it cannot be converted to: of
    /// another dimension, with unknown names, for a variable without a unit, or a second unit
    /// for a variable already shown in one.
    DisplayUnit = "E0138", "display-unit", Error;
    /// A `use "other.spec";` whose file cannot be read: the path is relative to the folder of
    /// the file that writes it.
    FileNotFound = "E0139", "file-not-found", Error;
    /// A variable the goal needs that no relation can compute: the model has fewer equations than
    /// unknowns there (under-determined).
    NotComputable = "E0201", "not-computable", Error;
    /// A relation left over once every unknown has its relation: the model has more equations
    /// than unknowns there (over-determined), or two relations compute the same variable.
    LeftOver = "E0202", "left-over-relation", Error;
    /// A loop that the chosen method cannot iterate: the relaxed fixed point needs every tear
    /// variable's relation to be solvable for it.
    Untearable = "E0203", "untearable-loop", Error;
    /// A relation needed in a direction that cannot be inverted (the variable sits under `abs`,
    /// `min`, `if`, ...).
    NotInvertible = "E0204", "not-invertible", Error;
    /// A goal given on the command line names no variable of the scheme.
    UnknownGoal = "E0205", "unknown-goal", Error;
    /// `iterate` settings in a process whose plan has no algebraic loop: they change nothing.
    IterateWithoutLoop = "W0206", "iterate-without-loop", Warning;
    /// A value computed during a run is infinite or not a number: the equation that computed
    /// it is shown, with the time or sweep point.
    NotFiniteValue = "E0301", "value-not-finite", Error;
    /// An algebraic loop did not converge during a run: its equations are shown, with the
    /// tears' last values and residuals.
    LoopNotConverged = "E0302", "loop-not-converged", Error;
    /// The integration method could not go on (its step fell below what it can take).
    IntegratorFailed = "E0303", "integrator-failed", Error;
    /// A run cannot start as asked: a process missing, a setting out of range.
    RunSetup = "E0304", "run-setup", Error;
    /// A result file cannot be written.
    CannotWrite = "E0305", "cannot-write", Error;
}
