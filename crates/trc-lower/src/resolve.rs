//! Name resolution: which names are predicates, sequences, parameters,
//! percepts and primitive actions; arity; recursion; the entry sequence.
//!
//! Everything that can be checked once per definition is checked here, so
//! that lowering (once per instance) only meets errors that depend on the
//! values bound to parameters.

use std::collections::HashMap;

// Every name of every rule is looked up here, and again in lowering; FxHash
// is several times faster than SipHash on short names (see `lower`).
use rustc_hash::FxHashMap;

use trc_diagnostics::{Diagnostic, nearest_names, quote_list};
use trc_syntax::ast::*;

pub use crate::items::ItemRef;

/// The functions of CONTRACT-2 §4 and how many arguments each takes
/// (`None`: two or more).
pub fn function_arity(name: &str) -> Option<Option<usize>> {
    Some(match name {
        "abs" | "sqrt" | "sin" | "cos" => Some(1),
        "atan2" | "hypot" => Some(2),
        "clamp" => Some(3),
        "min" | "max" => None,
        _ => return None,
    })
}

/// A parsed file whose names have been checked, with its entry sequence.
#[derive(Debug)]
pub struct Program<'a> {
    pub file: &'a File,
    pub items: FxHashMap<&'a str, ItemRef<'a>>,
    pub entry: &'a SeqDef,
}

impl<'a> Program<'a> {
    pub fn pred(&self, name: &str) -> Option<&'a PredDef> {
        match self.items.get(name) {
            Some(ItemRef::Pred(p)) => Some(p),
            _ => None,
        }
    }

    pub fn seq(&self, name: &str) -> Option<&'a SeqDef> {
        match self.items.get(name) {
            Some(ItemRef::Seq(s)) => Some(s),
            _ => None,
        }
    }

    pub fn action(&self, name: &str) -> Option<&'a ActionDecl> {
        match self.items.get(name) {
            Some(ItemRef::Action(a)) => Some(a),
            _ => None,
        }
    }

    pub fn mem(&self, name: &str) -> Option<&'a MemDecl> {
        match self.items.get(name) {
            Some(ItemRef::Mem(m)) => Some(m),
            _ => None,
        }
    }

    pub fn table(&self, name: &str) -> Option<&'a TableDecl> {
        match self.items.get(name) {
            Some(ItemRef::Table(t)) => Some(t),
            _ => None,
        }
    }

    pub fn num(&self, name: &str) -> Option<&'a NumDef> {
        match self.items.get(name) {
            Some(ItemRef::Num(n)) => Some(n),
            _ => None,
        }
    }
}

/// Resolves names and picks the entry: `entry` if given, else the `main`
/// sequence, else the only sequence.
pub fn resolve<'a>(file: &'a File, entry: Option<&str>) -> Result<Program<'a>, Vec<Diagnostic>> {
    let mut errors = Vec::new();
    let mut items: FxHashMap<&'a str, ItemRef<'a>> = FxHashMap::default();
    for item in &file.items {
        let r = match item {
            Item::Pred(p) => ItemRef::Pred(p),
            Item::Seq(s) => ItemRef::Seq(s),
            Item::Action(a) => ItemRef::Action(a),
            Item::Num(n) => ItemRef::Num(n),
            Item::Mem(m) => ItemRef::Mem(m),
            Item::Table(t) => ItemRef::Table(t),
        };
        let name = item.name();
        if let Some(prev) = items.get(name.name.as_str()) {
            let prev_name = prev.name();
            errors.push(
                Diagnostic::error(format!("`{}` is defined more than once", name.name))
                    .with_code("E0101")
                    .with_primary(name.span.clone(), "defined again here")
                    .with_secondary(prev_name.span.clone(), "first defined here")
                    .with_help("give each predicate, sequence, action and `num` its own name"),
            );
            continue;
        }
        items.insert(name.name.as_str(), r);
    }

    let mut checker = Checker {
        items: &items,
        errors: &mut errors,
        edges: Vec::new(),
    };
    // A duplicate definition is reported once, above; checking its body
    // against the other definition's name would only add confusing errors.
    let registered = |item: &Item| match (item, items.get(item.name().name.as_str())) {
        (Item::Pred(p), Some(ItemRef::Pred(q))) => std::ptr::eq(p, *q),
        (Item::Seq(s), Some(ItemRef::Seq(t))) => std::ptr::eq(s, *t),
        (Item::Action(a), Some(ItemRef::Action(b))) => std::ptr::eq(a, *b),
        (Item::Num(n), Some(ItemRef::Num(m))) => std::ptr::eq(n, *m),
        (Item::Mem(n), Some(ItemRef::Mem(m))) => std::ptr::eq(n, *m),
        (Item::Table(n), Some(ItemRef::Table(m))) => std::ptr::eq(n, *m),
        _ => false,
    };
    for item in file.items.iter().filter(|i| registered(i)) {
        checker.check_item(item);
    }
    let edges = std::mem::take(&mut checker.edges);
    find_cycles(file, &items, &edges, &mut errors);

    let entry = pick_entry(file, &items, entry, &mut errors);
    match entry {
        Some(entry) if errors.is_empty() => Ok(Program { file, items, entry }),
        _ => Err(errors),
    }
}

fn pick_entry<'a>(
    file: &'a File,
    items: &FxHashMap<&'a str, ItemRef<'a>>,
    entry: Option<&str>,
    errors: &mut Vec<Diagnostic>,
) -> Option<&'a SeqDef> {
    let seqs: Vec<&SeqDef> = file
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Seq(s) => Some(s),
            _ => None,
        })
        .collect();
    let chosen = if let Some(name) = entry {
        match items.get(name) {
            Some(ItemRef::Seq(s)) => Some(*s),
            _ => {
                let names: Vec<&str> = seqs.iter().map(|s| s.name.name.as_str()).collect();
                let near = nearest_names(name, names.iter().copied());
                let mut d = Diagnostic::error(format!("entry sequence `{name}` is not defined"))
                    .with_code("E0114")
                    .with_primary(0..0, "in this file");
                d = if near.is_empty() {
                    d.with_help(format!(
                        "the sequences here are {}",
                        quote_list(&names[..names.len().min(8)])
                    ))
                } else {
                    d.with_help(format!("did you mean {}?", quote_list(&near)))
                };
                errors.push(d);
                return None;
            }
        }
    } else {
        let mains: Vec<&SeqDef> = seqs.iter().copied().filter(|s| s.main.is_some()).collect();
        match (mains.len(), seqs.len()) {
            (1, _) => Some(mains[0]),
            (0, 1) => Some(seqs[0]),
            (0, 0) => {
                errors.push(
                    Diagnostic::error("the program has no sequence to run")
                        .with_code("E0111")
                        .with_primary(0..0, "no `seq` in this file")
                        .with_help("add `main seq NAME { condition -> action; ... }`"),
                );
                return None;
            }
            (0, _) => {
                let names: Vec<&str> = seqs.iter().map(|s| s.name.name.as_str()).collect();
                errors.push(
                    Diagnostic::error("several sequences and none is marked `main`")
                        .with_code("E0113")
                        .with_primary(seqs[0].name.span.clone(), "which one runs?")
                        .with_help(format!(
                            "mark one `main seq`, or pass `--entry NAME` (one of {})",
                            quote_list(&names[..names.len().min(8)])
                        )),
                );
                return None;
            }
            _ => {
                let mut d = Diagnostic::error("more than one sequence is marked `main`")
                    .with_code("E0112")
                    .with_primary(mains[1].main.clone().unwrap_or(0..0), "second `main`")
                    .with_help("keep `main` on one sequence; `--entry NAME` picks another");
                d = d.with_secondary(mains[0].main.clone().unwrap_or(0..0), "first `main`");
                errors.push(d);
                return None;
            }
        }
    };
    let seq = chosen?;
    if !seq.params.is_empty() {
        errors.push(
            Diagnostic::error(format!(
                "the entry sequence `{}` takes parameters, but nothing calls it to bind them",
                seq.name.name
            ))
            .with_code("E0115")
            .with_primary(seq.name.span.clone(), "entry sequence with parameters")
            .with_help("make a parameterless `main seq` that calls it with arguments"),
        );
        return None;
    }
    Some(seq)
}

/// A call from one definition to another, for the recursion check.
struct Edge<'a> {
    from: &'a str,
    to: &'a str,
    span: Span,
}

struct Checker<'a, 'e> {
    items: &'e FxHashMap<&'a str, ItemRef<'a>>,
    errors: &'e mut Vec<Diagnostic>,
    edges: Vec<Edge<'a>>,
}

impl<'a> Checker<'a, '_> {
    fn check_item(&mut self, item: &'a Item) {
        let (name, params) = match item {
            Item::Pred(p) => (&p.name, &p.params),
            Item::Seq(s) => (&s.name, &s.params),
            Item::Num(n) => (&n.name, &n.params),
            Item::Action(a) => {
                self.action_decl(a);
                return;
            }
            Item::Mem(_) => return,
            Item::Table(t) => {
                self.table_decl(t);
                return;
            }
        };
        for (i, p) in params.iter().enumerate() {
            if let Some(prev) = params[..i].iter().find(|q| q.name == p.name) {
                self.errors.push(
                    Diagnostic::error(format!("parameter `{}` is declared twice", p.name))
                        .with_code("E0102")
                        .with_primary(p.span.clone(), "declared again here")
                        .with_secondary(prev.span.clone(), "first declared here")
                        .with_help("give each parameter its own name"),
                );
            }
        }
        let mut scope = Scope {
            owner: name.name.as_str(),
            params,
            vars: Vec::new(),
        };
        match item {
            Item::Pred(p) => {
                self.errors
                    .extend(crate::vars::check_pred(self.items, params, &p.body));
                self.cond(&scope, &p.body)
            }
            Item::Num(n) => self.expr(&scope, &n.body),
            Item::Action(_) | Item::Mem(_) | Item::Table(_) => {}
            Item::Seq(s) => {
                for rule in &s.rules {
                    // CONTRACT-2 §6's variables: where they are bound and
                    // used. Their names are not percepts in the checks below.
                    let (vars, errors) = crate::vars::analyse(self.items, params, rule);
                    self.errors.extend(errors);
                    scope.vars = vars.vars.iter().map(|v| v.name).collect();
                    self.cond(&scope, &rule.cond);
                    if let Some(p) = &rule.persistence {
                        if let Some(h) = &p.hold {
                            self.cond(&scope, &h.cond);
                        }
                        if let Some(d) = &p.min_time {
                            self.expr(&scope, d);
                        }
                    }
                    if let Actions::Steps(steps) = &rule.actions {
                        for d in steps.iter().filter_map(|s| s.duration.as_ref()) {
                            self.expr(&scope, d);
                        }
                    }
                    for a in rule.actions.calls() {
                        self.action(&scope, a);
                    }
                }
            }
        }
    }

    fn arity(&mut self, target: ItemRef<'a>, name: &Ident, args: &[Arg], span: &Span) {
        let want = target.params().len();
        if args.len() != want {
            let decl = target.name();
            let names: Vec<&str> = target.params().iter().map(|p| p.name.as_str()).collect();
            self.errors.push(
                Diagnostic::error(format!(
                    "{} `{}` takes {} argument{}, but {} {} given",
                    target.kind(),
                    name.name,
                    want,
                    if want == 1 { "" } else { "s" },
                    args.len(),
                    if args.len() == 1 { "was" } else { "were" }
                ))
                .with_code("E0103")
                .with_primary(span.clone(), "wrong number of arguments")
                .with_secondary(decl.span.clone(), "defined here")
                .with_help(if want == 0 {
                    format!("write `{}` without arguments", name.name)
                } else {
                    format!("write `{}({})`", name.name, names.join(", "))
                }),
            );
        }
    }

    fn action(&mut self, scope: &Scope<'a, '_>, action: &'a Action) {
        let name = &action.name;
        if matches!(name.name.as_str(), "remember" | "forget" | "set") {
            return self.memory_write(scope, action);
        }
        if scope.is_param(&name.name) {
            self.errors.push(
                Diagnostic::error(format!("parameter `{}` is used as an action", name.name))
                    .with_code("E0105")
                    .with_primary(name.span.clone(), "a parameter, not an action")
                    .with_help("parameters pass values: use them as arguments, e.g. `move(speed)`"),
            );
            return;
        }
        match self.items.get(name.name.as_str()).copied() {
            Some(ItemRef::Pred(_)) => self.errors.push(
                Diagnostic::error(format!("predicate `{}` is used as an action", name.name))
                    .with_code("E0104")
                    .with_primary(name.span.clone(), "a predicate is a condition")
                    .with_help("conditions go left of `->`; actions are primitives or sequences"),
            ),
            Some(target @ ItemRef::Seq(_)) => {
                self.arity(target, name, &action.args, &action.span);
                self.literal_args(&action.args, "a sequence's");
                self.edges.push(Edge {
                    from: scope.owner,
                    to: self.name_of(target),
                    span: name.span.clone(),
                });
            }
            Some(ItemRef::Table(_)) => self.errors.push(
                Diagnostic::error(format!("table `{}` is used as an action", name.name))
                    .with_code("E0104")
                    .with_primary(name.span.clone(), "a table is a condition")
                    .with_help("table atoms go left of `->`: `see(T, D, _) -> grab(T);`"),
            ),
            Some(ItemRef::Mem(_)) => self.errors.push(
                Diagnostic::error(format!("memory `{}` is used as an action", name.name))
                    .with_code("E0104")
                    .with_primary(name.span.clone(), "a memory is a value")
                    .with_help(format!(
                        "write it with `remember({0})`, `forget({0})` or `set({0}, VALUE)`",
                        name.name
                    )),
            ),
            Some(ItemRef::Num(_)) => self.errors.push(
                Diagnostic::error(format!(
                    "numeric expression `{}` is used as an action",
                    name.name
                ))
                .with_code("E0104")
                .with_primary(name.span.clone(), "a `num` is a value")
                .with_help("pass it as an action's argument, e.g. `move(speed)`"),
            ),
            Some(ItemRef::Action(decl)) => {
                for a in &action.args {
                    self.arg_expr(scope, a);
                }
                if action.args.len() > decl.args.len() {
                    self.errors.push(
                        Diagnostic::error(format!(
                            "action `{}` takes {} argument{}, but {} were given",
                            name.name,
                            decl.args.len(),
                            if decl.args.len() == 1 { "" } else { "s" },
                            action.args.len()
                        ))
                        .with_code("E0124")
                        .with_primary(action.span.clone(), "too many arguments")
                        .with_secondary(decl.name.span.clone(), "declared here")
                        .with_help(format!("write `{}`", signature(decl))),
                    );
                }
            }
            None => {
                for a in &action.args {
                    self.arg_expr(scope, a);
                }
                let numbers = action
                    .args
                    .iter()
                    .filter(|a| matches!(a, Arg::Number(..)))
                    .count();
                if numbers > 1 {
                    self.errors.push(
                        Diagnostic::error(format!(
                            "primitive action `{}` has {numbers} numeric arguments",
                            name.name
                        ))
                        .with_code("E0119")
                        .with_primary(action.span.clone(), "at most one number")
                        .with_help(
                            "a primitive action takes one number (its value, default 1) \
                             and any names (which select its channel)",
                        ),
                    );
                }
            }
        }
    }

    /// `remember(m)`, `forget(m)` (a truth memory) or `set(m, expr)` (a
    /// numeric one).
    fn memory_write(&mut self, scope: &Scope<'a, '_>, action: &'a Action) {
        let op = action.name.name.as_str();
        let want = if op == "set" { 2 } else { 1 };
        let target = match action.args.first() {
            Some(Arg::Name(id)) if action.args.len() == want => id,
            _ => {
                let form = if op == "set" {
                    "set(NAME, VALUE)"
                } else {
                    &format!("{op}(NAME)")
                };
                self.errors.push(
                    Diagnostic::error(format!(
                        "`{op}` takes a memory's name{}",
                        if want == 2 { " and a value" } else { "" }
                    ))
                    .with_code("E0131")
                    .with_primary(action.span.clone(), "malformed memory write")
                    .with_help(format!("write `{form}` with a name declared by `mem`")),
                );
                return;
            }
        };
        let kind = match self.items.get(target.name.as_str()).copied() {
            Some(ItemRef::Mem(m)) => m.init,
            _ => {
                let mems: Vec<&str> = self
                    .items
                    .values()
                    .filter_map(|i| match i {
                        ItemRef::Mem(m) => Some(m.name.name.as_str()),
                        _ => None,
                    })
                    .collect();
                let near = nearest_names(&target.name, mems.iter().copied());
                let help = if near.is_empty() {
                    format!("declare it: `mem {};`", target.name)
                } else {
                    format!("did you mean {}?", quote_list(&near))
                };
                self.errors.push(
                    Diagnostic::error(format!("`{}` is not a declared memory", target.name))
                        .with_code("E0131")
                        .with_primary(target.span.clone(), "not declared by `mem`")
                        .with_help(help),
                );
                return;
            }
        };
        let numeric = matches!(kind, MemInit::Number(_));
        if numeric != (op == "set") {
            let (what, help) = if numeric {
                (
                    "a numeric memory",
                    format!("write `set({}, VALUE)`", target.name),
                )
            } else {
                (
                    "a truth memory",
                    format!("write `remember({0})` or `forget({0})`", target.name),
                )
            };
            self.errors.push(
                Diagnostic::error(format!("`{op}` cannot write {what}"))
                    .with_code("E0131")
                    .with_primary(action.span.clone(), format!("`{}` is {what}", target.name))
                    .with_help(help),
            );
            return;
        }
        if let Some(value) = action.args.get(1) {
            self.arg_expr(scope, value);
        }
    }

    fn name_of(&self, target: ItemRef<'a>) -> &'a str {
        target.name().name.as_str()
    }

    /// Arguments that must be literals or parameters (of sequences,
    /// predicates and percepts): compile-time values, not expressions.
    fn literal_args(&mut self, args: &[Arg], whose: &str) {
        for a in args {
            if let Arg::Expr(e) = a {
                self.errors.push(
                    Diagnostic::error(format!(
                        "{whose} arguments are numbers or names, not expressions"
                    ))
                    .with_code("E0125")
                    .with_primary(e.span.clone(), "an expression")
                    .with_help(
                        "parameters are bound when the program is compiled; compute the \
                         value inside, or declare a `num`",
                    ),
                );
            }
        }
    }

    /// A table's fields: names and enumerated values each given once.
    fn table_decl(&mut self, decl: &'a TableDecl) {
        for (i, f) in decl.fields.iter().enumerate() {
            if let Some(prev) = decl.fields[..i].iter().find(|g| g.name.name == f.name.name) {
                self.errors.push(
                    Diagnostic::error(format!("field `{}` is declared twice", f.name.name))
                        .with_code("E0102")
                        .with_primary(f.name.span.clone(), "declared again here")
                        .with_secondary(prev.name.span.clone(), "first declared here")
                        .with_help("give each field its own name"),
                );
            }
            if let FieldType::Enum(values) = &f.ty {
                for (k, v) in values.iter().enumerate() {
                    if let Some(prev) = values[..k].iter().find(|w| w.name == v.name) {
                        self.errors.push(
                            Diagnostic::error(format!(
                                "value `{}` of field `{}` is listed twice",
                                v.name, f.name.name
                            ))
                            .with_code("E0102")
                            .with_primary(v.span.clone(), "listed again here")
                            .with_secondary(prev.span.clone(), "first listed here")
                            .with_help("list each value once"),
                        );
                    }
                }
            }
        }
    }

    /// The checks of one declared action: its arguments' names, types and
    /// defaults.
    fn action_decl(&mut self, decl: &'a ActionDecl) {
        for (i, a) in decl.args.iter().enumerate() {
            if let Some(prev) = decl.args[..i].iter().find(|b| b.name.name == a.name.name) {
                self.errors.push(
                    Diagnostic::error(format!("argument `{}` is declared twice", a.name.name))
                        .with_code("E0102")
                        .with_primary(a.name.span.clone(), "declared again here")
                        .with_secondary(prev.name.span.clone(), "first declared here")
                        .with_help("give each argument its own name"),
                );
            }
            let bad = match (&a.ty, &a.default) {
                (ArgType::Enum(names), Some(Arg::Name(d)))
                    if !names.iter().any(|n| n.name == d.name) =>
                {
                    Some((
                        d.span.clone(),
                        format!("`{}` is not one of its values", d.name),
                    ))
                }
                (ArgType::Enum(_), Some(Arg::Number(_, span))) => Some((
                    span.clone(),
                    "a number for an enumerated argument".to_string(),
                )),
                (ArgType::Range(lo, hi, _), Some(Arg::Number(v, span)))
                    if !(*lo..=*hi).contains(v) =>
                {
                    Some((span.clone(), format!("{v} is outside {lo}..{hi}")))
                }
                (ArgType::Range(..) | ArgType::Number, Some(Arg::Name(d))) => {
                    Some((d.span.clone(), "a name for a numeric argument".to_string()))
                }
                _ => None,
            };
            if let Some((span, why)) = bad {
                self.errors.push(
                    Diagnostic::error(format!(
                        "the default of argument `{}` does not fit its type",
                        a.name.name
                    ))
                    .with_code("E0126")
                    .with_primary(span, why)
                    .with_help("a default is a value the argument could be given"),
                );
            }
        }
    }

    /// Names in an expression: `num`s are followed for the recursion
    /// check; predicates, sequences and actions are not numbers.
    fn expr(&mut self, scope: &Scope<'a, '_>, e: &'a Expr) {
        e.visit_names(|id, args| {
            if scope.is_param(&id.name) {
                return;
            }
            if !args.is_empty() && function_arity(&id.name).is_some() {
                return;
            }
            match self.items.get(id.name.as_str()).copied() {
                Some(target @ ItemRef::Num(_)) => self.edges.push(Edge {
                    from: scope.owner,
                    to: self.name_of(target),
                    span: id.span.clone(),
                }),
                Some(ItemRef::Mem(_)) => {}
                Some(target) => self.errors.push(
                    Diagnostic::error(format!(
                        "{} `{}` is used as a number",
                        target.kind(),
                        id.name
                    ))
                    .with_code("E0108")
                    .with_primary(id.span.clone(), "expected a number")
                    .with_help(
                        "expressions read numeric percepts such as `bar_distance`, \
                         parameters and `num`s",
                    ),
                ),
                None => {}
            }
        });
    }

    fn arg_expr(&mut self, scope: &Scope<'a, '_>, arg: &'a Arg) {
        if let Arg::Expr(e) = arg {
            self.expr(scope, e);
        }
    }

    /// A position that must hold a number: a literal or a parameter.
    /// `what` names it for the error (built only then).
    fn number_arg(&mut self, scope: &Scope<'a, '_>, arg: &Arg, what: impl FnOnce() -> String) {
        if let Arg::Name(id) = arg
            && !scope.is_param(&id.name)
            && !scope.is_var(&id.name)
        {
            self.errors.push(
                Diagnostic::error(format!(
                    "expected a number for {}, found `{}`",
                    what(),
                    id.name
                ))
                .with_code("E0109")
                .with_primary(id.span.clone(), "not a number or a parameter")
                .with_help(format!(
                    "write a number such as `1.5`, or declare `{}` as a parameter",
                    id.name
                )),
            );
        }
    }

    fn value(&mut self, scope: &Scope<'a, '_>, value: &'a Value) {
        let call = match value {
            Value::Number(..) => return,
            Value::Expr(e) => return self.expr(scope, e),
            Value::Call(call) => call,
        };
        if !call.args.is_empty() && function_arity(&call.name.name).is_some() {
            for a in &call.args {
                self.arg_expr(scope, a);
            }
            return;
        }
        if let Some(target @ ItemRef::Num(_)) = self.items.get(call.name.name.as_str()).copied() {
            self.edges.push(Edge {
                from: scope.owner,
                to: self.name_of(target),
                span: call.name.span.clone(),
            });
            return;
        }
        if scope.is_param(&call.name.name) {
            self.no_param_args(call);
            return;
        }
        if let Some(target) = self
            .items
            .get(call.name.name.as_str())
            .copied()
            .filter(|t| !matches!(t, ItemRef::Mem(_)))
        {
            self.errors.push(
                Diagnostic::error(format!(
                    "{} `{}` is used as a number",
                    target.kind(),
                    call.name.name
                ))
                .with_code("E0108")
                .with_primary(call.span.clone(), "expected a numeric percept")
                .with_help(
                    "membership functions and comparisons take numeric percepts such as \
                     `bar_distance`",
                ),
            );
        }
    }

    fn no_param_args(&mut self, call: &Call) {
        if !call.args.is_empty() {
            self.errors.push(
                Diagnostic::error(format!(
                    "parameter `{}` cannot take arguments",
                    call.name.name
                ))
                .with_code("E0107")
                .with_primary(call.span.clone(), "a parameter with arguments")
                .with_help("a parameter stands for one value; drop the arguments"),
            );
        }
    }

    fn cond(&mut self, scope: &Scope<'a, '_>, cond: &'a Cond) {
        match &cond.kind {
            CondKind::Or(cs) | CondKind::And(cs) => {
                for c in cs {
                    self.cond(scope, c);
                }
            }
            CondKind::Prefix { operand, .. } => self.cond(scope, operand),
            CondKind::Paren(inner) => self.cond(scope, inner),
            CondKind::True | CondKind::False | CondKind::Constant(_) => {}
            CondKind::Membership {
                value,
                params,
                kind,
            } => {
                self.value(scope, value);
                for p in params {
                    self.number_arg(scope, p, || format!("a breakpoint of `{}`", kind.name()));
                }
            }
            CondKind::Compare {
                value, threshold, ..
            } => {
                self.value(scope, value);
                match threshold {
                    Arg::Expr(e) => self.expr(scope, e),
                    Arg::Name(id) if !scope.is_param(&id.name) => {
                        if let Some(target) = self.items.get(id.name.as_str()).copied() {
                            match target {
                                ItemRef::Mem(_) => {}
                                ItemRef::Num(_) => self.edges.push(Edge {
                                    from: scope.owner,
                                    to: self.name_of(target),
                                    span: id.span.clone(),
                                }),
                                _ => self.errors.push(
                                    Diagnostic::error(format!(
                                        "{} `{}` is used as a number",
                                        target.kind(),
                                        id.name
                                    ))
                                    .with_code("E0108")
                                    .with_primary(id.span.clone(), "expected a number")
                                    .with_help(
                                        "comparisons take numbers, numeric percepts, \
                                         parameters and `num`s",
                                    ),
                                ),
                            }
                        }
                    }
                    _ => {}
                }
            }
            CondKind::Call(call) => {
                if scope.is_param(&call.name.name) {
                    self.no_param_args(call);
                    return;
                }
                match self.items.get(call.name.name.as_str()).copied() {
                    Some(ItemRef::Seq(_)) => self.errors.push(
                        Diagnostic::error(format!(
                            "sequence `{}` is used as a condition",
                            call.name.name
                        ))
                        .with_code("E0106")
                        .with_primary(call.span.clone(), "a sequence is an action")
                        .with_help(
                            "call sequences right of `->`; for a reusable condition write a \
                             `pred`",
                        ),
                    ),
                    Some(target @ (ItemRef::Action(_) | ItemRef::Num(_))) => self.errors.push(
                        Diagnostic::error(format!(
                            "{} `{}` is used as a condition",
                            target.kind(),
                            call.name.name
                        ))
                        .with_code("E0106")
                        .with_primary(call.span.clone(), "not a truth value")
                        .with_help("a condition is a percept, a `pred` or a comparison"),
                    ),
                    Some(ItemRef::Mem(_)) => self.no_param_args(call),
                    // Its arguments are checked with the rule's variables.
                    Some(ItemRef::Table(_)) => {}
                    Some(target @ ItemRef::Pred(_)) => {
                        self.literal_args(&call.args, "a predicate's");
                        self.arity(target, &call.name, &call.args, &call.span);
                        self.edges.push(Edge {
                            from: scope.owner,
                            to: self.name_of(target),
                            span: call.name.span.clone(),
                        });
                    }
                    None if function_arity(&call.name.name).is_some() && !call.args.is_empty() => {
                        self.errors.push(
                            Diagnostic::error(format!(
                                "function `{}` is used as a condition",
                                call.name.name
                            ))
                            .with_code("E0008")
                            .with_primary(call.span.clone(), "a number, not a truth value")
                            .with_help(format!("compare it: `{}(...) > 0`", call.name.name)),
                        )
                    }
                    None => self.literal_args(&call.args, "a percept's"),
                }
            }
        }
    }
}

/// `name(arg, ...)` as declared, for hints.
pub fn signature(decl: &ActionDecl) -> String {
    let args: Vec<&str> = decl.args.iter().map(|a| a.name.name.as_str()).collect();
    if args.is_empty() {
        decl.name.name.clone()
    } else {
        format!("{}({})", decl.name.name, args.join(", "))
    }
}

struct Scope<'a, 'p> {
    owner: &'a str,
    params: &'p [Ident],
    /// The rule's variables (CONTRACT-2 §6).
    vars: Vec<&'a str>,
}

impl Scope<'_, '_> {
    fn is_param(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    fn is_var(&self, name: &str) -> bool {
        self.vars.contains(&name)
    }
}

/// Reports each cycle of calls once, naming it, at the call that closes it.
/// Iterative depth-first search, so long call chains cannot overflow the stack.
fn find_cycles<'a>(
    file: &'a File,
    items: &FxHashMap<&'a str, ItemRef<'a>>,
    edges: &[Edge<'a>],
    errors: &mut Vec<Diagnostic>,
) {
    let mut out: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, e) in edges.iter().enumerate() {
        out.entry(e.from).or_default().push(i);
    }
    #[derive(Clone, Copy, PartialEq)]
    enum Color {
        White,
        Grey,
        Black,
    }
    let mut color: HashMap<&str, Color> = items.keys().map(|k| (*k, Color::White)).collect();
    for item in &file.items {
        let root = item.name().name.as_str();
        if color.get(root) != Some(&Color::White) {
            continue;
        }
        // Stack of (node, next edge index); `path` mirrors the grey nodes.
        let mut stack: Vec<(&str, usize)> = vec![(root, 0)];
        color.insert(root, Color::Grey);
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            let outs = out.get(node).map_or(&[][..], |v| v.as_slice());
            if *next >= outs.len() {
                color.insert(node, Color::Black);
                stack.pop();
                continue;
            }
            let edge = &edges[outs[*next]];
            *next += 1;
            match color.get(edge.to).copied().unwrap_or(Color::Black) {
                Color::White => {
                    color.insert(edge.to, Color::Grey);
                    stack.push((edge.to, 0));
                }
                Color::Grey => {
                    let start = stack.iter().position(|(n, _)| *n == edge.to).unwrap_or(0);
                    let mut names: Vec<&str> = stack[start..].iter().map(|(n, _)| *n).collect();
                    names.push(edge.to);
                    let cycle = names.join(" -> ");
                    let d = if names.len() == 2 {
                        Diagnostic::error(format!("`{}` calls itself: {cycle}", edge.to))
                    } else {
                        Diagnostic::error(format!("recursive definitions: {cycle}"))
                    };
                    errors.push(
                        d.with_code("E0110")
                            .with_primary(edge.span.clone(), "this call closes the cycle")
                            .with_note(
                                "every call site is compiled into its own circuit instance, \
                                 so a recursive program would be infinite",
                            )
                            .with_help(
                                "T-R programs recurse through the world instead: let a lower \
                                 rule's action make a higher rule's condition true",
                            ),
                    );
                }
                Color::Black => {}
            }
        }
    }
}
