//! CONTRACT-2 §6's variables: which table atoms of a rule bind which
//! variables, and the located errors of their misuse.
//!
//! An uppercase-initial name written as an argument of a table atom is a
//! variable (a parameter of the enclosing sequence keeps its meaning: a
//! value bound when the program is compiled, tested for equality). The
//! first atom that names it binds it, if that atom is neither under `|` or
//! `not` nor in a persistence condition; later atoms naming it test
//! equality, and the rest of the rule reads it. Resolution reports the
//! errors; lowering runs the same analysis again for the binding atoms.

use rustc_hash::FxHashMap;

use trc_diagnostics::{Diagnostic, Span, quote_list};
use trc_ir::MAX_COMBINATIONS;
use trc_syntax::ast::*;

use crate::items::ItemRef;

/// A variable: the binding atom (an index into [`RuleVars::atoms`]), the
/// field of its table it takes, and that field's type.
#[derive(Debug, Clone)]
pub struct Var<'a> {
    pub name: &'a str,
    pub atom: usize,
    pub field: usize,
    pub ty: &'a FieldType,
    pub span: Span,
}

/// A table atom that binds at least one new variable.
#[derive(Debug, Clone, Copy)]
pub struct Atom<'a> {
    pub call: &'a Call,
    pub table: &'a TableDecl,
}

#[derive(Debug, Clone, Default)]
pub struct RuleVars<'a> {
    /// In the order they are bound.
    pub vars: Vec<Var<'a>>,
    /// In source order, which is also the chain's order (the first atom
    /// outermost).
    pub atoms: Vec<Atom<'a>>,
}

impl<'a> RuleVars<'a> {
    pub fn var(&self, name: &str) -> Option<&Var<'a>> {
        self.vars.iter().find(|v| v.name == name)
    }
}

/// Whether `name`, as a table atom's argument, is a variable (when it is
/// not a parameter): uppercase-initial.
pub fn is_var_name(name: &str) -> bool {
    name.starts_with(|c: char| c.is_ascii_uppercase())
}

type Items<'a> = FxHashMap<&'a str, ItemRef<'a>>;

/// Where a table atom is: binding is allowed only in the rule's condition,
/// outside `|` and `not`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    Binding,
    Or,
    Not,
    Hold,
    Pred,
}

struct Walker<'a, 'i> {
    items: &'i Items<'a>,
    params: &'a [Ident],
    /// Every name the rule's table atoms take as a variable.
    candidates: Vec<&'a str>,
    out: RuleVars<'a>,
    errors: Vec<Diagnostic>,
}

/// The variables of `rule` and the errors of their use.
pub fn analyse<'a>(
    items: &Items<'a>,
    params: &'a [Ident],
    rule: &'a Rule,
) -> (RuleVars<'a>, Vec<Diagnostic>) {
    let mut w = Walker {
        items,
        params,
        candidates: Vec::new(),
        out: RuleVars::default(),
        errors: Vec::new(),
    };
    let hold = rule
        .persistence
        .as_ref()
        .and_then(|p| p.hold.as_ref())
        .map(|h| &h.cond);
    w.collect(&rule.cond);
    if let Some(h) = hold {
        w.collect(h);
    }
    if w.candidates.is_empty() && !w.any_table(&rule.cond) && hold.is_none_or(|h| !w.any_table(h)) {
        return (w.out, w.errors);
    }
    w.cond(&rule.cond, Place::Binding);
    if let Some(h) = hold {
        w.cond(h, Place::Hold);
    }
    if let Some(d) = rule.persistence.as_ref().and_then(|p| p.min_time.as_ref()) {
        w.expr(d);
    }
    if let Actions::Steps(steps) = &rule.actions {
        for d in steps.iter().filter_map(|s| s.duration.as_ref()) {
            w.expr(d);
        }
    }
    for a in rule.actions.calls() {
        w.action(a);
    }
    let count = w
        .out
        .atoms
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.table.max))
        .unwrap_or(usize::MAX);
    if count > MAX_COMBINATIONS {
        let maxes: Vec<String> = w
            .out
            .atoms
            .iter()
            .map(|a| a.table.max.to_string())
            .collect();
        let d = Diagnostic::error(format!(
            "the table atoms that bind variables range over {} slot combinations, more than \
             the limit of {MAX_COMBINATIONS}",
            if count == usize::MAX {
                "too many".to_string()
            } else {
                count.to_string()
            }
        ))
        .with_code("E0145")
        .with_primary(
            rule.cond.span.clone(),
            format!(
                "{} slots of the atoms that bind variables",
                maxes.join(" × ")
            ),
        );
        w.errors.push(d.with_help(
            "bind fewer variables per rule, or declare smaller tables; an atom whose \
             arguments are all bound or `_` does not count",
        ));
    }
    (w.out, w.errors)
}

/// A predicate's body: its table atoms may not bind variables.
pub fn check_pred<'a>(items: &Items<'a>, params: &'a [Ident], body: &'a Cond) -> Vec<Diagnostic> {
    let mut w = Walker {
        items,
        params,
        candidates: Vec::new(),
        out: RuleVars::default(),
        errors: Vec::new(),
    };
    w.collect(body);
    if w.candidates.is_empty() {
        return Vec::new();
    }
    w.cond(body, Place::Pred);
    w.errors
}

impl<'a> Walker<'a, '_> {
    fn table(&self, name: &str) -> Option<&'a TableDecl> {
        match self.items.get(name) {
            Some(ItemRef::Table(t)) => Some(t),
            _ => None,
        }
    }

    fn is_param(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    fn any_table(&self, cond: &'a Cond) -> bool {
        let mut found = false;
        visit_calls(cond, &mut |c| found |= self.table(&c.name.name).is_some());
        found
    }

    /// Every uppercase, non-parameter name that a table atom takes.
    fn collect(&mut self, cond: &'a Cond) {
        let mut names = Vec::new();
        visit_calls(cond, &mut |c| {
            if self.table(&c.name.name).is_some() {
                for a in &c.args {
                    if let Arg::Name(id) = a
                        && is_var_name(&id.name)
                        && !self.is_param(&id.name)
                    {
                        names.push(id.name.as_str());
                    }
                }
            }
        });
        for n in names {
            if !self.candidates.contains(&n) {
                self.candidates.push(n);
            }
        }
    }

    fn cond(&mut self, cond: &'a Cond, place: Place) {
        match &cond.kind {
            CondKind::Or(cs) => {
                let inner = if place == Place::Binding {
                    Place::Or
                } else {
                    place
                };
                for c in cs {
                    self.cond(c, inner);
                }
            }
            CondKind::And(cs) => {
                for c in cs {
                    self.cond(c, place);
                }
            }
            CondKind::Prefix { ops, operand } => {
                let negated = ops.iter().any(|(op, _)| *op == PrefixOp::Not);
                let inner = if negated && place == Place::Binding {
                    Place::Not
                } else {
                    place
                };
                self.cond(operand, inner);
            }
            CondKind::Paren(inner) => self.cond(inner, place),
            CondKind::True | CondKind::False | CondKind::Constant(_) => {}
            CondKind::Membership { value, params, .. } => {
                self.value(value);
                for p in params {
                    match p {
                        Arg::Name(id) if self.is_candidate(&id.name) => self.errors.push(
                            Diagnostic::error(format!(
                                "variable `{}` is a membership breakpoint",
                                id.name
                            ))
                            .with_code("E0143")
                            .with_primary(id.span.clone(), "a run-time value")
                            .with_help(
                                "breakpoints are constants; compare the variable instead, \
                                 e.g. `x < D`",
                            ),
                        ),
                        Arg::Expr(e) => self.breakpoint_expr(e),
                        _ => {}
                    }
                }
            }
            CondKind::Compare {
                value,
                op,
                threshold,
            } => {
                let equality = matches!(op, CmpOp::Eq | CmpOp::Ne);
                let left = match value {
                    Value::Call(c) if c.args.is_empty() => Some(&c.name),
                    _ => None,
                };
                let right = match threshold {
                    Arg::Name(id) => Some(id),
                    _ => None,
                };
                // `X == left`, `I != J`: names compared as names.
                let named = |w: &Self, id: Option<&Ident>| {
                    id.and_then(|id| w.out.var(&id.name))
                        .is_some_and(|v| !matches!(v.ty, FieldType::Number))
                };
                if equality && (named(self, left) || named(self, right)) {
                    for id in [left, right].into_iter().flatten() {
                        self.used(id, true);
                    }
                    let other = |a: Option<&Ident>| a.is_none();
                    if other(left) || other(right) {
                        let span = if left.is_none() {
                            value.span()
                        } else {
                            threshold.span()
                        };
                        self.errors.push(name_misuse(
                            span,
                            "an enumerated or `name` variable's value",
                        ));
                    }
                    return;
                }
                self.value(value);
                match threshold {
                    Arg::Name(id) => self.used(id, false),
                    Arg::Expr(e) => self.expr(e),
                    Arg::Number(..) => {}
                }
            }
            CondKind::Call(call) => self.call(call, place),
        }
    }

    fn breakpoint_expr(&mut self, e: &'a Expr) {
        let mut found = Vec::new();
        e.visit_names(|id, args| {
            if args.is_empty() && self.is_candidate(&id.name) {
                found.push(id);
            }
        });
        for id in found {
            self.errors.push(
                Diagnostic::error(format!(
                    "variable `{}` is in a membership breakpoint",
                    id.name
                ))
                .with_code("E0143")
                .with_primary(id.span.clone(), "a run-time value")
                .with_help("breakpoints are constants; compare the variable instead"),
            );
        }
    }

    fn is_candidate(&self, name: &str) -> bool {
        self.candidates.contains(&name)
    }

    /// A use of `id` outside a table atom: an error before its binding, or
    /// where a number is needed for a variable that is not one.
    fn used(&mut self, id: &'a Ident, as_name: bool) {
        if !self.is_candidate(&id.name) {
            return;
        }
        match self.out.var(&id.name) {
            None => self.errors.push(
                Diagnostic::error(format!("variable `{}` is used before it is bound", id.name))
                    .with_code("E0142")
                    .with_primary(id.span.clone(), "not bound yet")
                    .with_help(format!(
                        "write the table atom that binds `{}` before this use",
                        id.name
                    )),
            ),
            Some(v) if !as_name && !matches!(v.ty, FieldType::Number) => {
                let span = id.span.clone();
                let what = match v.ty {
                    FieldType::Name => "a `name` field's text",
                    _ => "an enumerated value",
                };
                self.errors.push(name_misuse(span, what));
            }
            Some(_) => {}
        }
    }

    fn value(&mut self, value: &'a Value) {
        match value {
            Value::Number(..) => {}
            Value::Call(c) if c.args.is_empty() => self.used(&c.name, false),
            Value::Call(c) => {
                for a in &c.args {
                    self.arg(a, false);
                }
            }
            Value::Expr(e) => self.expr(e),
        }
    }

    fn arg(&mut self, a: &'a Arg, as_name: bool) {
        match a {
            Arg::Name(id) => self.used(id, as_name),
            Arg::Expr(e) => self.expr(e),
            Arg::Number(..) => {}
        }
    }

    fn expr(&mut self, e: &'a Expr) {
        let mut names = Vec::new();
        e.visit_names(|id, args| {
            if args.is_empty() {
                names.push(id);
            }
        });
        for id in names {
            self.used(id, false);
        }
    }

    fn action(&mut self, a: &'a Action) {
        for arg in &a.args {
            // A bare variable may select a channel or be passed on; lowering
            // checks that the action takes it.
            self.arg(arg, true);
        }
    }

    fn call(&mut self, call: &'a Call, place: Place) {
        let Some(table) = self.table(&call.name.name) else {
            // A predicate or percept: its arguments are compile-time values.
            for a in &call.args {
                if let Arg::Name(id) = a
                    && self.is_candidate(&id.name)
                {
                    self.errors.push(
                        Diagnostic::error(format!(
                            "variable `{}` is passed to `{}`, which takes compile-time \
                             arguments",
                            id.name, call.name.name
                        ))
                        .with_code("E0147")
                        .with_primary(id.span.clone(), "a run-time value")
                        .with_help(
                            "predicates and percepts are keyed when the program is compiled; \
                             test the variable in the rule itself",
                        ),
                    );
                }
            }
            return;
        };
        if call.args.len() != table.fields.len() {
            let fields: Vec<&str> = table.fields.iter().map(|f| f.name.name.as_str()).collect();
            self.errors.push(
                Diagnostic::error(format!(
                    "table `{}` has {} field{}, but {} argument{} given",
                    table.name.name,
                    fields.len(),
                    if fields.len() == 1 { "" } else { "s" },
                    call.args.len(),
                    if call.args.len() == 1 {
                        " was"
                    } else {
                        "s were"
                    }
                ))
                .with_code("E0103")
                .with_primary(call.span.clone(), "wrong number of arguments")
                .with_secondary(table.name.span.clone(), "declared here")
                .with_help(format!(
                    "write `{}({})`, with `_` for a field that may be anything",
                    table.name.name,
                    fields.join(", ")
                )),
            );
            // Its variables are not bound, but their later uses are not
            // errors of their own.
            for a in &call.args {
                if let Arg::Name(id) = a {
                    self.candidates.retain(|c| *c != id.name);
                }
            }
            return;
        }
        let mut binds = false;
        for (f, (arg, field)) in call.args.iter().zip(&table.fields).enumerate() {
            match arg {
                Arg::Name(id) if id.name == "_" => {}
                Arg::Name(id) if is_var_name(&id.name) && !self.is_param(&id.name) => {
                    if let Some(v) = self.out.var(&id.name) {
                        if !comparable(v.ty, &field.ty) {
                            self.errors.push(
                                Diagnostic::error(format!(
                                    "variable `{}` holds {}, but field `{}` of `{}` holds {}",
                                    id.name,
                                    describe(v.ty),
                                    field.name.name,
                                    table.name.name,
                                    describe(&field.ty)
                                ))
                                .with_code("E0146")
                                .with_primary(id.span.clone(), "compared here")
                                .with_secondary(v.span.clone(), "bound here")
                                .with_help("use another variable, or `_`"),
                            );
                        }
                        continue;
                    }
                    if place != Place::Binding {
                        let (msg, help) = match place {
                            Place::Or => (
                                "under `|`",
                                "bind it in a table atom joined to the rest by `&`; \
                                 under `|` write `_`",
                            ),
                            Place::Not => (
                                "under `not`",
                                "`not` tests that no row matches: write `_` for a field \
                                 that may be anything",
                            ),
                            Place::Hold => (
                                "in a persistence condition",
                                "bind it in the rule's condition, before `or_while` or \
                                 `commit_while`",
                            ),
                            _ => (
                                "in a predicate",
                                "variables are bound in rules; in a predicate write `_`, \
                                 a literal or a parameter",
                            ),
                        };
                        self.errors.push(
                            Diagnostic::error(format!(
                                "variable `{}` is bound only {msg}",
                                id.name
                            ))
                            .with_code("E0141")
                            .with_primary(id.span.clone(), "bound here")
                            .with_help(help),
                        );
                        // Reported once: later uses are not "before binding".
                        self.candidates.retain(|c| *c != id.name);
                        continue;
                    }
                    binds = true;
                    self.out.vars.push(Var {
                        name: &id.name,
                        atom: self.out.atoms.len(),
                        field: f,
                        ty: &field.ty,
                        span: id.span.clone(),
                    });
                }
                Arg::Name(id) => {
                    if let FieldType::Enum(values) = &field.ty
                        && !self.is_param(&id.name)
                        && !values.iter().any(|v| v.name == id.name)
                    {
                        let valid: Vec<&str> = values.iter().map(|v| v.name.as_str()).collect();
                        self.errors.push(
                            Diagnostic::error(format!(
                                "field `{}` of `{}` is one of {}",
                                field.name.name,
                                table.name.name,
                                quote_list(&valid)
                            ))
                            .with_code("E0129")
                            .with_primary(id.span.clone(), "not one of its values")
                            .with_secondary(field.span.clone(), "declared here")
                            .with_help(format!("write one of {}, or `_`", quote_list(&valid))),
                        );
                    }
                }
                Arg::Number(_, span) if !matches!(field.ty, FieldType::Number) => {
                    self.errors.push(
                        Diagnostic::error(format!(
                            "field `{}` of `{}` holds {}, not a number",
                            field.name.name,
                            table.name.name,
                            describe(&field.ty)
                        ))
                        .with_code("E0146")
                        .with_primary(span.clone(), "a number")
                        .with_secondary(field.span.clone(), "declared here")
                        .with_help("write a name, a variable or `_`"),
                    );
                }
                Arg::Number(..) => {}
                Arg::Expr(e) => self.errors.push(
                    Diagnostic::error("a table atom's arguments are names, numbers or variables")
                        .with_code("E0125")
                        .with_primary(e.span.clone(), "an expression")
                        .with_help("bind a variable and compare it: `see(T, D, _) & D < x + 1`"),
                ),
            }
        }
        if binds {
            self.out.atoms.push(Atom { call, table });
        }
    }
}

/// Whether a variable of type `a` can be tested for equality with a field
/// of type `b`: numbers with numbers, names with names, enumerated values
/// with enumerated values (by name: the values they share).
fn comparable(a: &FieldType, b: &FieldType) -> bool {
    matches!(
        (a, b),
        (FieldType::Number, FieldType::Number)
            | (FieldType::Name, FieldType::Name)
            | (FieldType::Enum(_), FieldType::Enum(_))
    )
}

pub(crate) fn describe(t: &FieldType) -> String {
    match t {
        FieldType::Number => "a number".into(),
        FieldType::Name => "free text (`name`)".into(),
        FieldType::Enum(values) => {
            let v: Vec<&str> = values.iter().map(|v| v.name.as_str()).collect();
            format!("one of {}", quote_list(&v))
        }
    }
}

fn name_misuse(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(format!("{what} is not a number"))
        .with_code("E0144")
        .with_primary(span, "used as a number here")
        .with_help(
            "enumerated and `name` variables are compared with `==`/`!=` against names or \
             each other, and passed on as arguments",
        )
}

/// Calls `f` on every call in a condition (percepts, predicates, table
/// atoms), in source order.
fn visit_calls<'a>(cond: &'a Cond, f: &mut impl FnMut(&'a Call)) {
    match &cond.kind {
        CondKind::Or(cs) | CondKind::And(cs) => {
            for c in cs {
                visit_calls(c, f);
            }
        }
        CondKind::Prefix { operand, .. } => visit_calls(operand, f),
        CondKind::Paren(inner) => visit_calls(inner, f),
        CondKind::Call(c) => f(c),
        _ => {}
    }
}
