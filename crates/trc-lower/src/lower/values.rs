//! Lowering CONTRACT-2 §4's values: numeric expressions into numeric gates
//! (constants folded, gates hash-consed by the builder), and action
//! arguments into channels and action values.

use trc_diagnostics::{Diagnostic, Span, nearest_names, quote_list};
use trc_ir::*;
use trc_syntax::ast::*;

use super::{Builder, Env, Res};
use crate::resolve::{function_arity, signature};

/// A numeric value being lowered: folded constants and plain percepts stay
/// unmaterialised, so that `x < 3` still lowers to part 1's `Cmp` leaf and
/// `up(3, 0, 5)` to a constant, with no numeric gate left over.
#[derive(Debug, Clone, Copy)]
pub(super) enum Num {
    Const(f64),
    Input(InputId),
    Gate(NodeId),
}

/// What the names of an expression are bound to: a sequence's or
/// predicate's parameters (compile-time values), or a `num`'s (values).
#[derive(Clone, Copy)]
pub(super) enum Scope<'s, 'a> {
    Env(&'s Env<'a>),
    Num {
        params: &'a [Ident],
        values: &'s [Num],
        /// Where the outermost `num` was used, for error notes.
        outer: &'s Env<'a>,
    },
}

impl<'s, 'a> Scope<'s, 'a> {
    fn env(self) -> &'s Env<'a> {
        match self {
            Scope::Env(env) => env,
            Scope::Num { outer, .. } => outer,
        }
    }
}

impl<'a> Builder<'a> {
    /// The gate of a value, made now if it was a constant or a percept.
    pub(super) fn gate(&mut self, n: Num) -> NodeId {
        match n {
            Num::Const(c) => self.push(Node::Num(c)),
            Num::Input(i) => self.push(Node::Value(i)),
            Num::Gate(g) => g,
        }
    }

    /// `op a`, folded when `a` is a constant and the result finite (a
    /// non-finite result stays a gate, so that it is a fault where an action
    /// reads it, not an invalid constant).
    fn unary(&mut self, op: UnaryOp, a: Num) -> Num {
        if let Num::Const(c) = a {
            let v = op.apply(c);
            if v.is_finite() {
                return Num::Const(v);
            }
        }
        let a = self.gate(a);
        Num::Gate(self.push(Node::Unary(op, a)))
    }

    fn binary(&mut self, op: BinaryOp, a: Num, b: Num) -> Num {
        if let (Num::Const(x), Num::Const(y)) = (a, b) {
            let v = op.apply(x, y);
            if v.is_finite() {
                return Num::Const(v);
            }
        }
        let (a, b) = (self.gate(a), self.gate(b));
        Num::Gate(self.push(Node::Binary(op, a, b)))
    }

    /// An expression's value. Recursion follows parentheses, calls and
    /// `num`s only (operator chains are flat), bounded by [`super::MAX_DEPTH`].
    pub(super) fn expr(&mut self, e: &'a Expr, scope: Scope<'_, 'a>, depth: usize) -> Res<Num> {
        if depth > super::MAX_DEPTH {
            return Err(self.with_context(
                Diagnostic::error(format!(
                    "expression nested more than {} levels deep (parentheses, calls and `num`s)",
                    super::MAX_DEPTH
                ))
                .with_code("E0120")
                .with_primary(e.span.clone(), "too deep")
                .with_help("flatten the chain of `num`s"),
                scope.env(),
            ));
        }
        Ok(match &e.kind {
            ExprKind::Number(v) => Num::Const(*v),
            ExprKind::Now => Num::Gate(self.push(Node::Now)),
            ExprKind::Paren(inner) => self.expr(inner, scope, depth + 1)?,
            ExprKind::Neg(signs, inner) => {
                let mut x = self.expr(inner, scope, depth + 1)?;
                for _ in signs {
                    x = self.unary(UnaryOp::Neg, x);
                }
                x
            }
            ExprKind::Chain(head, rest) => {
                let mut acc = self.expr(head, scope, depth + 1)?;
                for (op, operand) in rest {
                    let b = self.expr(operand, scope, depth + 1)?;
                    let op = match op {
                        BinOp::Add => BinaryOp::Add,
                        BinOp::Sub => BinaryOp::Sub,
                        BinOp::Mul => BinaryOp::Mul,
                        BinOp::Div => BinaryOp::Div,
                    };
                    acc = self.binary(op, acc, b);
                }
                acc
            }
            ExprKind::Call(call) => self.named(&call.name, &call.args, &call.span, scope, depth)?,
        })
    }

    /// An argument in a number's place.
    pub(super) fn arg_num(&mut self, a: &'a Arg, scope: Scope<'_, 'a>, depth: usize) -> Res<Num> {
        match a {
            Arg::Number(v, _) => Ok(Num::Const(*v)),
            Arg::Name(id) => self.named(id, &[], &id.span, scope, depth),
            Arg::Expr(e) => self.expr(e, scope, depth + 1),
        }
    }

    /// A value in a comparison's or membership function's place.
    pub(super) fn value_num(&mut self, v: &'a Value, env: &Env<'a>, depth: usize) -> Res<Num> {
        match v {
            Value::Number(x, _) => Ok(Num::Const(*x)),
            Value::Call(call) => {
                self.named(&call.name, &call.args, &call.span, Scope::Env(env), depth)
            }
            Value::Expr(e) => self.expr(e, Scope::Env(env), depth + 1),
        }
    }

    /// A name in an expression: a parameter, else a function, a `num` or a
    /// numeric percept.
    fn named(
        &mut self,
        id: &'a Ident,
        args: &'a [Arg],
        span: &Span,
        scope: Scope<'_, 'a>,
        depth: usize,
    ) -> Res<Num> {
        match scope {
            Scope::Env(env) => {
                // A variable (CONTRACT-2 §6), unless a parameter shadows it.
                if args.is_empty()
                    && env.lookup(&id.name).is_none()
                    && let Some(v) = env.var(&id.name)
                {
                    if !matches!(v.ty, FieldType::Number) {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "variable `{}` holds {}, which is not a number",
                                id.name,
                                if matches!(v.ty, FieldType::Name) {
                                    "free text"
                                } else {
                                    "an enumerated value"
                                }
                            ))
                            .with_code("E0144")
                            .with_primary(span.clone(), "used as a number here")
                            .with_secondary(v.at.clone(), "bound here")
                            .with_help(
                                if matches!(v.ty, FieldType::Name) {
                                    // Free text selects no channel either (E0144
                                    // at an enumerated argument): only compared.
                                    "compare it with `==`/`!=`; to pass a thing on to an \
                                 action, identify it by a numeric field instead"
                                } else {
                                    "compare it with `==`/`!=`, or pass it to an action's \
                                 enumerated argument"
                                },
                            ),
                            env,
                        ));
                    }
                    return Ok(v.num);
                }
                if let Some(bound) = env.lookup(&id.name) {
                    return match &bound.value {
                        ArgValue::Number(v) => Ok(Num::Const(*v)),
                        // A parameter bound to a name reads what that name
                        // is, as in part 1 (`bar_distance(B)` with B = a).
                        ArgValue::Name(n) => {
                            let n = n.clone();
                            self.global(&n, &[], span, scope, depth)
                        }
                    };
                }
            }
            Scope::Num { params, values, .. } => {
                if let Some(i) = params.iter().position(|p| p.name == id.name) {
                    return Ok(values[i]);
                }
            }
        }
        self.global(&id.name, args, span, scope, depth)
    }

    fn global(
        &mut self,
        name: &str,
        args: &'a [Arg],
        span: &Span,
        scope: Scope<'_, 'a>,
        depth: usize,
    ) -> Res<Num> {
        if !args.is_empty()
            && let Some(arity) = function_arity(name)
        {
            let fits = match arity {
                Some(n) => args.len() == n,
                None => args.len() >= 2,
            };
            if !fits {
                let want = match arity {
                    Some(1) => "1 argument".to_string(),
                    Some(n) => format!("{n} arguments"),
                    None => "2 or more arguments".to_string(),
                };
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "function `{name}` takes {want}, but {} were given",
                        args.len()
                    ))
                    .with_code("E0127")
                    .with_primary(span.clone(), "wrong number of arguments")
                    .with_help(match name {
                        "clamp" => "write `clamp(x, lo, hi)`".to_string(),
                        "atan2" => "write `atan2(y, x)`".to_string(),
                        "hypot" => "write `hypot(x, y)`".to_string(),
                        "min" | "max" => format!("write `{name}(a, b, ...)`"),
                        _ => format!("write `{name}(x)`"),
                    }),
                    scope.env(),
                ));
            }
            let mut v = Vec::with_capacity(args.len());
            for a in args {
                v.push(self.arg_num(a, scope, depth + 1)?);
            }
            return Ok(match name {
                "abs" => self.unary(UnaryOp::Abs, v[0]),
                "sqrt" => self.unary(UnaryOp::Sqrt, v[0]),
                "sin" => self.unary(UnaryOp::Sin, v[0]),
                "cos" => self.unary(UnaryOp::Cos, v[0]),
                "atan2" => self.binary(BinaryOp::Atan2, v[0], v[1]),
                "hypot" => self.binary(BinaryOp::Hypot, v[0], v[1]),
                "clamp" => {
                    let low = self.binary(BinaryOp::Max, v[0], v[1]);
                    self.binary(BinaryOp::Min, low, v[2])
                }
                _ => {
                    let op = if name == "min" {
                        BinaryOp::Min
                    } else {
                        BinaryOp::Max
                    };
                    let mut acc = v[0];
                    for &x in &v[1..] {
                        acc = self.binary(op, acc, x);
                    }
                    acc
                }
            });
        }
        if let Some(def) = self.program.num(name) {
            if def.params.len() != args.len() {
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "numeric expression `{name}` takes {} arguments, but {} were given",
                        def.params.len(),
                        args.len()
                    ))
                    .with_code("E0103")
                    .with_primary(span.clone(), "wrong number of arguments")
                    .with_secondary(def.name.span.clone(), "defined here")
                    .with_help(format!(
                        "write `{name}{}`",
                        if def.params.is_empty() {
                            String::new()
                        } else {
                            let p: Vec<&str> = def.params.iter().map(|p| p.name.as_str()).collect();
                            format!("({})", p.join(", "))
                        }
                    )),
                    scope.env(),
                ));
            }
            let mut values = Vec::with_capacity(args.len());
            for a in args {
                values.push(self.arg_num(a, scope, depth + 1)?);
            }
            let inner = Scope::Num {
                params: &def.params,
                values: &values,
                outer: scope.env(),
            };
            return self.expr(&def.body, inner, depth + 1);
        }
        if let Some(&m) = self.memory_index.get(name) {
            if self.memory[m as usize].kind == InputKind::Truth {
                return Err(self.with_context(
                    Diagnostic::error(format!("truth memory `{name}` is used as a number"))
                        .with_code("E0108")
                        .with_primary(span.clone(), "expected a number")
                        .with_help(format!(
                            "a truth memory is a condition; for a counter declare `mem {name} = 0;`"
                        )),
                    scope.env(),
                ));
            }
            return Ok(Num::Gate(self.push(Node::MemValue(m))));
        }
        if self.program.items.contains_key(name) {
            return Err(self.with_context(
                Diagnostic::error(format!("`{name}` is a definition, not a number"))
                    .with_code("E0108")
                    .with_primary(span.clone(), "expected a number")
                    .with_help(
                        "expressions read numeric percepts, parameters and `num`s; \
                         membership functions and comparisons take them too",
                    ),
                scope.env(),
            ));
        }
        self.percept_name(name, args.len(), span, scope.env())?;
        let mut values = Vec::with_capacity(args.len());
        for a in args {
            values.push(self.literal(a, scope, depth)?);
        }
        Ok(Num::Input(self.input(name, values, InputKind::Number)))
    }

    /// A percept's argument: a number or a name, after substitution.
    fn literal(&mut self, a: &'a Arg, scope: Scope<'_, 'a>, depth: usize) -> Res<ArgValue> {
        match (a, scope) {
            (Arg::Name(_), Scope::Env(env)) => Ok(self.subst(a, env)?.value),
            (Arg::Name(id), Scope::Num { params, .. })
                if !params.iter().any(|p| p.name == id.name) =>
            {
                Ok(ArgValue::Name(id.name.clone()))
            }
            _ => match self.arg_num(a, scope, depth + 1)? {
                Num::Const(v) => Ok(ArgValue::Number(v)),
                _ => Err(self.with_context(
                    Diagnostic::error("a percept's arguments are numbers or names")
                        .with_code("E0125")
                        .with_primary(a.span(), "not known when the program is compiled")
                        .with_help("percepts are keyed by literal arguments: `bar_distance(a)`"),
                    scope.env(),
                )),
            },
        }
    }

    /// A comparison's right-hand side.
    pub(super) fn threshold(&mut self, a: &'a Arg, env: &Env<'a>, depth: usize) -> Res<Num> {
        match a {
            // A parameter bound to a name keeps part 1's error (E0117).
            Arg::Name(id) if env.lookup(&id.name).is_some() => {
                Ok(Num::Const(
                    self.number(a, env, || "a comparison's threshold".into())?,
                ))
            }
            _ => self.arg_num(a, Scope::Env(env), depth),
        }
    }

    /// A membership breakpoint: a constant.
    pub(super) fn breakpoint(
        &mut self,
        a: &'a Arg,
        env: &Env<'a>,
        depth: usize,
        what: impl FnOnce() -> String,
    ) -> Res<f64> {
        let Arg::Expr(e) = a else {
            if let Arg::Name(id) = a
                && let Some(v) = env.runtime_param(&id.name).and(env.var(&id.name))
            {
                // CONTRACT-2 §6: run-time values are not breakpoints.
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "{} is parameter `{}`, which is bound at run time",
                        what(),
                        id.name
                    ))
                    .with_code("E0143")
                    .with_primary(id.span.clone(), "a run-time value")
                    .with_secondary(v.at.clone(), "bound here")
                    .with_help(format!(
                        "breakpoints are constants; compare the parameter instead, e.g. `x < {}`",
                        id.name
                    )),
                    env,
                ));
            }
            return self.number(a, env, what);
        };
        match self.expr(e, Scope::Env(env), depth + 1)? {
            Num::Const(v) => Ok(v),
            _ => Err(self.with_context(
                Diagnostic::error(format!("{} must be a constant", what()))
                    .with_code("E0128")
                    .with_primary(e.span.clone(), "computed at run time")
                    .with_help("breakpoints are numbers, parameters or constant expressions"),
                env,
            )),
        }
    }

    /// One primitive action's channels and values: declared (CONTRACT-2 §4)
    /// or not (part 1, with name arguments selecting the channel).
    pub(super) fn primitive(
        &mut self,
        action: &'a Action,
        env: &Env<'a>,
        block: BlockId,
    ) -> Res<()> {
        match self.program.action(&action.name.name) {
            Some(decl) => self.declared(action, decl, env, block),
            None => self.undeclared(action, env, block),
        }
    }

    fn output(&mut self, block: BlockId, channel: ChannelId, value: Num, when: Option<NodeId>) {
        self.gate_output(self.actions.len(), when);
        let value = match value {
            Num::Const(v) => ActionValue::Const(v),
            other => ActionValue::Node(self.gate(other)),
        };
        self.actions.push(ActionOutput {
            block,
            channel,
            value,
            step: None,
            discrete: None,
        });
    }

    fn undeclared(&mut self, action: &'a Action, env: &Env<'a>, block: BlockId) -> Res<()> {
        let mut names = Vec::new();
        let mut value: Option<(Num, Span)> = None;
        for arg in &action.args {
            // An enumerated variable selects the channel (CONTRACT-2 §6).
            if let Some((choices, _)) = self.enum_choices(arg, env)? {
                names.push(Err(choices));
                continue;
            }
            let num = match arg {
                Arg::Number(v, _) => Num::Const(*v),
                Arg::Name(id) => match env.lookup(&id.name) {
                    Some(bound) => match &bound.value {
                        ArgValue::Number(v) => Num::Const(*v),
                        ArgValue::Name(n) => {
                            names.push(Ok(ArgValue::Name(n.clone())));
                            continue;
                        }
                    },
                    None if self.program.num(&id.name).is_some() || env.var(&id.name).is_some() => {
                        self.arg_num(arg, Scope::Env(env), 0)?
                    }
                    // A literal name selects the channel (CONTRACT-2 §10.1).
                    None => {
                        names.push(Ok(ArgValue::Name(id.name.clone())));
                        continue;
                    }
                },
                Arg::Expr(e) => self.expr(e, Scope::Env(env), 1)?,
            };
            if let Some((_, first)) = &value {
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "primitive action `{}` gets more than one number",
                        action.name.name
                    ))
                    .with_code("E0119")
                    .with_primary(arg.span(), "a second number")
                    .with_secondary(first.clone(), "the first")
                    .with_help(format!(
                        "an undeclared action takes one number, its value; declare it with \
                         several: `action {}(a: -1..1, b: -1..1);`",
                        action.name.name
                    )),
                    env,
                ));
            }
            value = Some((num, arg.span()));
        }
        let v = value.map_or(Num::Const(1.0), |(v, _)| v);
        for (names, when) in self.selections(names, action, env)? {
            let key = key(&action.name.name, &names);
            let channel = self.channel_with(key, Channel::undeclared);
            self.output(block, channel, v, when);
        }
        Ok(())
    }

    fn declared(
        &mut self,
        action: &'a Action,
        decl: &'a ActionDecl,
        env: &Env<'a>,
        block: BlockId,
    ) -> Res<()> {
        let mut names = Vec::new();
        let mut numbers: Vec<(&'a str, Num, f64, f64)> = Vec::new();
        for (i, ad) in decl.args.iter().enumerate() {
            let Some(arg) = action.args.get(i).or(ad.default.as_ref()) else {
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "action `{}` needs its argument `{}`",
                        decl.name.name, ad.name.name
                    ))
                    .with_code("E0124")
                    .with_primary(action.span.clone(), "missing an argument")
                    .with_secondary(ad.span.clone(), "declared without a default")
                    .with_help(format!("write `{}`", signature(decl))),
                    env,
                ));
            };
            match &ad.ty {
                ArgType::Enum(values) => {
                    if let Some((choices, at)) = self.enum_choices(arg, env)? {
                        // CONTRACT-2 §6: the variable's enumeration must be
                        // a subset of the argument's.
                        if let Some((missing, _)) = choices
                            .iter()
                            .find(|(n, _)| !values.iter().any(|v| v.name == *n))
                        {
                            let valid: Vec<&str> = values.iter().map(|v| v.name.as_str()).collect();
                            return Err(self.with_context(
                                Diagnostic::error(format!(
                                    "the values of variable `{}` are not all values of argument \
                                     `{}` of `{}`",
                                    match arg {
                                        Arg::Name(id) => id.name.as_str(),
                                        _ => "",
                                    },
                                    ad.name.name,
                                    decl.name.name
                                ))
                                .with_code("E0146")
                                .with_primary(arg.span(), format!("it may be `{missing}`"))
                                .with_secondary(at, "bound here")
                                .with_secondary(ad.span.clone(), "declared here")
                                .with_help(format!(
                                    "the argument takes {}; add `{missing}` to it, or bind the \
                                     variable from a field whose values it takes",
                                    quote_list(&valid)
                                )),
                                env,
                            ));
                        }
                        names.push(Err(choices));
                        continue;
                    }
                    let (given, span) = match arg {
                        Arg::Name(id) => match env.lookup(&id.name) {
                            Some(bound) => match &bound.value {
                                ArgValue::Name(n) => (Some(n.clone()), bound.span.clone()),
                                ArgValue::Number(_) => (None, bound.span.clone()),
                            },
                            None => (Some(id.name.clone()), id.span.clone()),
                        },
                        other => (None, other.span()),
                    };
                    let valid: Vec<&str> = values.iter().map(|v| v.name.as_str()).collect();
                    match given {
                        Some(n) if valid.contains(&n.as_str()) => names.push(Ok(ArgValue::Name(n))),
                        given => {
                            let near = given
                                .as_deref()
                                .map(|n| nearest_names(n, valid.iter().copied()))
                                .unwrap_or_default();
                            let help = if near.is_empty() {
                                format!("write one of {}", quote_list(&valid))
                            } else {
                                format!("did you mean {}?", quote_list(&near))
                            };
                            let mut d = Diagnostic::error(format!(
                                "argument `{}` of `{}` is one of {}",
                                ad.name.name,
                                decl.name.name,
                                quote_list(&valid)
                            ))
                            .with_code("E0129")
                            .with_primary(arg.span(), "not one of its values");
                            if span != arg.span() {
                                d = d.with_secondary(span, "bound here");
                            }
                            let d = d
                                .with_secondary(ad.span.clone(), "declared here")
                                .with_help(help);
                            return Err(self.with_context(d, env));
                        }
                    }
                }
                ty => {
                    let (lo, hi) = match ty {
                        ArgType::Range(lo, hi, _) => (*lo, *hi),
                        _ => (-f64::MAX, f64::MAX),
                    };
                    let v = self.arg_num(arg, Scope::Env(env), 0)?;
                    if let Num::Const(c) = v
                        && !(lo..=hi).contains(&c)
                    {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "{c} is outside the range {lo}..{hi} of argument `{}` of `{}`",
                                ad.name.name, decl.name.name
                            ))
                            .with_code("E0130")
                            .with_primary(arg.span(), "out of range")
                            .with_secondary(ad.span.clone(), "declared here")
                            .with_help(format!("give a value in {lo}..{hi}")),
                            env,
                        ));
                    }
                    numbers.push((ad.name.name.as_str(), v, lo, hi));
                }
            }
        }
        let declared = |key: String, lo: f64, hi: f64| {
            move |_: String| Channel {
                key,
                lo,
                hi,
                declared: true,
            }
        };
        for (names, when) in self.selections(names, action, env)? {
            let base = key(&decl.name.name, &names);
            match numbers.as_slice() {
                [] => {
                    let c = self.channel_with(base.clone(), declared(base, -1.0, 1.0));
                    self.output(block, c, Num::Const(1.0), when);
                }
                [(_, v, lo, hi)] => {
                    let c = self.channel_with(base.clone(), declared(base, *lo, *hi));
                    self.output(block, c, *v, when);
                }
                several => {
                    for &(arg, v, lo, hi) in several {
                        let k = format!("{base}.{arg}");
                        let c = self.channel_with(k.clone(), declared(k, lo, hi));
                        self.output(block, c, v, when);
                    }
                }
            }
        }
        Ok(())
    }
}
