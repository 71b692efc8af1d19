//! Lowering CONTRACT-2 §6's tables and variables.
//!
//! A table of `max` slots is fixed-capacity inputs: per slot a presence
//! truth (`see[2]`) and one number per field (`see[2].dist`); an enumerated
//! field holds its value's index, a `name` field its text's code (see
//! [`trc_ir::NameCodes`]). A rule whose condition binds variables is lowered
//! once per combination of the binding atoms' slots, in lexicographic order
//! (the first atom outermost), with each variable read from its slot's
//! field; the rule's K is the [`Node::Chain`] over those conditions (their
//! maximum, the first maximal one picked), and each variable the rest of
//! the rule reads is a [`Node::Select`] of the picked combination's field.
//! A table atom that binds nothing (under `not`, or with all arguments
//! literals, bound variables or `_`) is the `|` of its slots' truths: each
//! is 0 or 1, for which every S-norm is the maximum.

use std::rc::Rc;

use trc_diagnostics::{Diagnostic, Span, nearest_names, quote_list};
use trc_ir::*;
use trc_syntax::ast::*;

use super::values::{Num, Scope};
use super::{Builder, Env, Res};
use crate::vars::{self, is_var_name};

/// A variable as a lowering reads it: its value (a slot's field, or a
/// selector), its field's type, and the span of the argument that binds it.
#[derive(Debug, Clone)]
pub(super) struct VarValue<'a> {
    pub num: Num,
    pub ty: &'a FieldType,
    pub at: Span,
}

/// A rule's K, the environment the rest of the rule reads, and its hold
/// under its held binding when it holds one.
pub(super) type RuleCond<'a> = (NodeId, Rc<Env<'a>>, Option<NodeId>);

/// The names an enumerated variable may take, each with the gate that
/// holds while it takes it.
pub(super) type Choices = Vec<(String, NodeId)>;

/// A sequence call's bound arguments, its run-time parameters' values by
/// name, and the gate that enables it besides the calling rule.
pub(super) type SeqArgs<'a> = (
    Vec<super::Bound>,
    Vec<(&'a str, VarValue<'a>)>,
    Option<NodeId>,
);

/// The most channels one action call may select among with enumerated
/// variables (the product of their enumerations' sizes).
const MAX_SELECTED_CHANNELS: usize = 256;

impl<'a> Builder<'a> {
    /// The index of `decl` among the netlist's tables, made with its slots'
    /// inputs on first use.
    fn table_of(&mut self, decl: &'a TableDecl) -> u32 {
        if let Some(&t) = self.table_index.get(decl.name.name.as_str()) {
            return t;
        }
        let name = &decl.name.name;
        let mut present = Vec::with_capacity(decl.max);
        let mut values = Vec::with_capacity(decl.max * decl.fields.len());
        for slot in 0..decl.max {
            let args = vec![ArgValue::Number(slot as f64)];
            present.push(self.slot_input(format!("{name}[{slot}]"), name, args, InputKind::Truth));
            for f in &decl.fields {
                let args = vec![
                    ArgValue::Number(slot as f64),
                    ArgValue::Name(f.name.name.clone()),
                ];
                let key = format!("{name}[{slot}].{}", f.name.name);
                values.push(self.slot_input(key, name, args, InputKind::Number));
            }
        }
        let fields = decl
            .fields
            .iter()
            .map(|f| Field {
                name: f.name.name.clone(),
                kind: match &f.ty {
                    FieldType::Number => FieldKind::Number,
                    FieldType::Name => FieldKind::Name,
                    FieldType::Enum(v) => {
                        FieldKind::Enum(v.iter().map(|v| v.name.clone()).collect())
                    }
                },
            })
            .collect();
        let t = self.tables.tables.len() as u32;
        self.tables.tables.push(Table {
            name: name.clone(),
            fields,
            max: decl.max as u32,
            present,
            values,
        });
        self.table_index.insert(&decl.name.name, t);
        t
    }

    fn slot_input(
        &mut self,
        key: String,
        name: &str,
        args: Vec<ArgValue>,
        kind: InputKind,
    ) -> InputId {
        let id = self.inputs.len() as InputId;
        self.inputs.push(Input {
            key: key.clone(),
            name: name.to_string(),
            args,
            kind,
        });
        self.percepts.push(super::NO_NODE);
        self.input_index.insert(key, id);
        id
    }

    /// The code of a literal name compared with a `name` field.
    fn name_code(&mut self, text: &str) -> f64 {
        let names = &mut self.tables.names;
        match names.iter().position(|n| n == text) {
            Some(i) => i as f64,
            None => {
                names.push(text.to_string());
                (names.len() - 1) as f64
            }
        }
    }

    /// The input of field `field` of slot `slot` of netlist table `t`.
    fn field_input(&self, t: u32, slot: usize, field: usize) -> InputId {
        let table = &self.tables.tables[t as usize];
        table.values[slot * table.fields.len() + field]
    }

    /// A rule's condition K, and the environment the rest of the rule
    /// reads: with its variables as selectors when it binds any.
    ///
    /// A rule with persistence (its `register`) whose condition binds
    /// variables also holds its binding (CONTRACT-2 §5.3): its condition and
    /// hold are evaluated under the values of the last tick that chose it
    /// (`Bound` leaves), `c = T(p, S(K_held, H_held))`, and the values are
    /// the held ones when `c` is at least the fresh condition (a two-way
    /// chain: the held binding first, so it wins a tie), else the fresh
    /// ones. The rule's K' is then `S(K, c)` (for `commit_while`, K: it
    /// commits while its hold holds under the held binding), and the third
    /// result, the hold under the held binding, says that the persistence
    /// has been made here.
    pub(super) fn rule_cond(
        &mut self,
        rule: &'a trc_syntax::ast::Rule,
        env: &Rc<Env<'a>>,
        register: Option<RegisterId>,
    ) -> Res<RuleCond<'a>> {
        let (analysis, errors) = vars::analyse(&self.program.items, env.params, rule);
        if let Some(e) = errors.into_iter().next() {
            return Err(self.with_context(e, env));
        }
        if analysis.atoms.is_empty() {
            return Ok((self.cond(&rule.cond, env, 0)?, Rc::clone(env), None));
        }
        let maxes: Vec<usize> = analysis.atoms.iter().map(|a| a.table.max).collect();
        let total: usize = maxes.iter().product();
        let tables: Vec<u32> = analysis
            .atoms
            .iter()
            .map(|a| self.table_of(a.table))
            .collect();
        let slots_of = |c: usize| {
            let mut rest = c;
            let mut slots = vec![0; maxes.len()];
            for (j, m) in maxes.iter().enumerate().rev() {
                slots[j] = rest % m;
                rest /= m;
            }
            slots
        };
        let mut conds = Vec::with_capacity(total);
        for c in 0..total {
            let slots = slots_of(c);
            let mut e = (**env).clone();
            e.slots = analysis
                .atoms
                .iter()
                .zip(&slots)
                .map(|(a, &s)| (a.call, s as u32))
                .collect();
            for v in &analysis.vars {
                let input = self.field_input(tables[v.atom], slots[v.atom], v.field);
                e.vars.push((
                    v.name,
                    VarValue {
                        num: Num::Input(input),
                        ty: v.ty,
                        at: v.span.clone(),
                    },
                ));
            }
            conds.push(self.cond(&rule.cond, &e, 0)?);
        }
        let chain = self.tables.chains.len() as ChainId;
        self.tables.chains.push(RowChain {
            atoms: tables.clone(),
            conds,
        });
        let k = self.push(Node::Chain(chain));
        let mut bound = (**env).clone();
        for v in &analysis.vars {
            let values = (0..total)
                .map(|c| {
                    let input = self.field_input(tables[v.atom], slots_of(c)[v.atom], v.field);
                    self.push(Node::Value(input))
                })
                .collect();
            let s = self.tables.selectors.len() as SelectorId;
            self.tables.selectors.push(Selector {
                name: v.name.to_string(),
                chain,
                values,
            });
            let node = self.push(Node::Select(s));
            bound.vars.push((
                v.name,
                VarValue {
                    num: Num::Gate(node),
                    ty: v.ty,
                    at: v.span.clone(),
                },
            ));
        }
        let (Some(r), Some(p)) = (register, rule.persistence.as_ref()) else {
            return Ok((k, Rc::new(bound), None));
        };
        // The held binding: each variable's value of the last tick that
        // chose the rule.
        let first = self.tables.held.len() as u32;
        let mut held_env = (**env).clone();
        for (i, v) in analysis.vars.iter().enumerate() {
            self.tables.held.push(HeldValue {
                register: r,
                value: 0,
            });
            let node = self.push(Node::Bound(first + i as u32));
            held_env.vars.push((
                v.name,
                VarValue {
                    num: Num::Gate(node),
                    ty: v.ty,
                    at: v.span.clone(),
                },
            ));
        }
        let k_held = self.cond(&rule.cond, &held_env, 0)?;
        let h_held = self.hold(p, &held_env, r)?;
        let p_node = self.held(r);
        let either = self.mk(Node::Or(k_held, h_held));
        let kept = self.mk(Node::And(p_node, either));
        let choice = self.tables.chains.len() as ChainId;
        self.tables.chains.push(RowChain {
            atoms: Vec::new(),
            conds: vec![kept, k],
        });
        self.push(Node::Chain(choice));
        let mut chosen = (**env).clone();
        for (i, ((name, held), (_, fresh))) in held_env.vars[env.vars.len()..]
            .iter()
            .zip(&bound.vars[env.vars.len()..])
            .enumerate()
        {
            let values = vec![self.gate(held.num), self.gate(fresh.num)];
            let s = self.tables.selectors.len() as SelectorId;
            self.tables.selectors.push(Selector {
                name: name.to_string(),
                chain: choice,
                values,
            });
            let node = self.push(Node::Select(s));
            self.tables.held[first as usize + i].value = node;
            chosen.vars.push((
                name,
                VarValue {
                    num: Num::Gate(node),
                    ty: held.ty,
                    at: held.at.clone(),
                },
            ));
        }
        let commit = p.hold.as_ref().is_some_and(|h| h.commit);
        let k = if commit {
            k
        } else {
            self.mk(Node::Or(k, kept))
        };
        Ok((k, Rc::new(chosen), Some(h_held)))
    }

    /// A table atom's truth: at the slot the combination being lowered
    /// gives it when it binds variables, else the maximum over its slots.
    pub(super) fn table_atom(
        &mut self,
        call: &'a Call,
        decl: &'a TableDecl,
        env: &Env<'a>,
    ) -> Res<NodeId> {
        let t = self.table_of(decl);
        if call.args.len() != decl.fields.len() {
            // Resolution reports it; only a parameter could bring one here.
            return Err(self.with_context(
                Diagnostic::error(format!(
                    "table `{}` has {} fields, but {} arguments were given",
                    decl.name.name,
                    decl.fields.len(),
                    call.args.len()
                ))
                .with_code("E0103")
                .with_primary(call.span.clone(), "wrong number of arguments"),
                env,
            ));
        }
        if let Some(&(_, slot)) = env.slots.iter().find(|(c, _)| std::ptr::eq(*c, call)) {
            return self.slot_truth(call, decl, t, slot as usize, env);
        }
        let mut any = self.zero;
        for slot in 0..decl.max {
            let x = self.slot_truth(call, decl, t, slot, env)?;
            any = self.mk(Node::Or(any, x));
        }
        Ok(any)
    }

    /// Whether slot `slot` holds a row that matches the atom's arguments.
    fn slot_truth(
        &mut self,
        call: &'a Call,
        decl: &'a TableDecl,
        t: u32,
        slot: usize,
        env: &Env<'a>,
    ) -> Res<NodeId> {
        let present = self.tables.tables[t as usize].present[slot];
        let mut acc = self.mk(Node::Percept(present));
        for (f, (arg, field)) in call.args.iter().zip(&decl.fields).enumerate() {
            let here = Num::Input(self.field_input(t, slot, f));
            let test = match arg {
                Arg::Name(id) if id.name == "_" => continue,
                Arg::Name(id)
                    if env.lookup(&id.name).is_none()
                        && (is_var_name(&id.name) || env.runtime_param(&id.name).is_some()) =>
                {
                    let Some(v) = env.var(&id.name).cloned() else {
                        return Err(self.with_context(
                            Diagnostic::error(format!("variable `{}` is not bound here", id.name))
                                .with_code("E0142")
                                .with_primary(id.span.clone(), "not bound")
                                .with_help("bind it in a table atom of the rule's condition"),
                            env,
                        ));
                    };
                    // Its binding occurrence: no test.
                    if v.at == id.span && env.slots.iter().any(|(c, _)| std::ptr::eq(*c, call)) {
                        continue;
                    }
                    // The analysis checked the rule's variables; a run-time
                    // parameter is checked here.
                    if std::mem::discriminant(v.ty) != std::mem::discriminant(&field.ty) {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "parameter `{}` holds {}, but field `{}` of `{}` holds {}",
                                id.name,
                                vars::describe(v.ty),
                                field.name.name,
                                decl.name.name,
                                vars::describe(&field.ty)
                            ))
                            .with_code("E0146")
                            .with_primary(id.span.clone(), "compared here")
                            .with_secondary(v.at.clone(), "bound here")
                            .with_help("pass a value of the field's kind, or write `_`"),
                            env,
                        ));
                    }
                    self.equal(here, &field.ty, v.num, v.ty)
                }
                _ => {
                    let value = self.literal_field(arg, field, decl, env)?;
                    let (a, b) = (self.gate(here), self.gate(value));
                    self.mk(Node::Compare(a, Compare::Eq, b))
                }
            };
            acc = self.mk(Node::And(acc, test));
        }
        Ok(acc)
    }

    /// A literal argument (or a parameter) in a table atom, as the number
    /// its field holds for it.
    fn literal_field(
        &mut self,
        arg: &'a Arg,
        field: &'a FieldDecl,
        decl: &'a TableDecl,
        env: &Env<'a>,
    ) -> Res<Num> {
        if matches!(field.ty, FieldType::Number) {
            return self.arg_num(arg, Scope::Env(env), 0);
        }
        let bound = self.subst(arg, env)?;
        let ArgValue::Name(n) = &bound.value else {
            return Err(self.with_context(
                Diagnostic::error(format!(
                    "field `{}` of `{}` holds names, not numbers",
                    field.name.name, decl.name.name
                ))
                .with_code("E0146")
                .with_primary(arg.span(), "a number")
                .with_secondary(bound.span.clone(), "bound here")
                .with_help("pass a name"),
                env,
            ));
        };
        match &field.ty {
            FieldType::Enum(values) => match values.iter().position(|v| v.name == *n) {
                Some(i) => Ok(Num::Const(i as f64)),
                None => {
                    let valid: Vec<&str> = values.iter().map(|v| v.name.as_str()).collect();
                    Err(self.with_context(
                        Diagnostic::error(format!(
                            "field `{}` of `{}` is one of {}",
                            field.name.name,
                            decl.name.name,
                            quote_list(&valid)
                        ))
                        .with_code("E0129")
                        .with_primary(arg.span(), "not one of its values")
                        .with_secondary(bound.span.clone(), "bound here")
                        .with_help(format!("write one of {}", quote_list(&valid))),
                        env,
                    ))
                }
            },
            _ => Ok(Num::Const(self.name_code(n))),
        }
    }

    /// `a == b` for values of types `ta` and `tb`: enumerated values by
    /// name (the values both enumerations share), others as numbers.
    fn equal(&mut self, a: Num, ta: &FieldType, b: Num, tb: &FieldType) -> NodeId {
        if let (FieldType::Enum(va), FieldType::Enum(vb)) = (ta, tb)
            && va.iter().map(|v| &v.name).ne(vb.iter().map(|v| &v.name))
        {
            let (ga, gb) = (self.gate(a), self.gate(b));
            let mut any = self.zero;
            for (i, v) in va.iter().enumerate() {
                let Some(j) = vb.iter().position(|w| w.name == v.name) else {
                    continue;
                };
                let (ci, cj) = (
                    self.push(Node::Num(i as f64)),
                    self.push(Node::Num(j as f64)),
                );
                let x = self.mk(Node::Compare(ga, Compare::Eq, ci));
                let y = self.mk(Node::Compare(gb, Compare::Eq, cj));
                let both = self.mk(Node::And(x, y));
                any = self.mk(Node::Or(any, both));
            }
            return any;
        }
        let (ga, gb) = (self.gate(a), self.gate(b));
        self.mk(Node::Compare(ga, Compare::Eq, gb))
    }

    /// `X == left`, `I != J`, `I == a`: a comparison with an enumerated or
    /// `name` variable, as names; `None` when neither side is one.
    pub(super) fn var_compare(
        &mut self,
        value: &'a Value,
        op: CmpOp,
        threshold: &'a Arg,
        env: &Env<'a>,
    ) -> Res<Option<NodeId>> {
        let named = |id: &str| {
            env.var(id)
                .filter(|v| !matches!(v.ty, FieldType::Number))
                .cloned()
        };
        let left = match value {
            Value::Call(c) if c.args.is_empty() => named(&c.name.name).map(|v| (v, c.span.clone())),
            _ => None,
        };
        let right = match threshold {
            Arg::Name(id) => named(&id.name).map(|v| (v, id.span.clone())),
            _ => None,
        };
        let negate = match op {
            CmpOp::Eq => false,
            CmpOp::Ne => true,
            _ if left.is_none() && right.is_none() => return Ok(None),
            _ => {
                let span = left.as_ref().or(right.as_ref()).map(|(_, s)| s.clone());
                return Err(self.with_context(
                    Diagnostic::error(
                        "enumerated and `name` values are only compared with `==` and `!=`",
                    )
                    .with_code("E0144")
                    .with_primary(span.unwrap_or(value.span()), "not a number"),
                    env,
                ));
            }
        };
        let eq = match (left, right) {
            (None, None) => return Ok(None),
            (Some((a, _)), Some((b, _))) => {
                if std::mem::discriminant(a.ty) != std::mem::discriminant(b.ty) {
                    return Err(self.with_context(
                        Diagnostic::error("an enumerated value is compared with free text")
                            .with_code("E0146")
                            .with_primary(value.span().start..threshold.span().end, "different kinds")
                            .with_help("compare names with names, enumerated values with enumerated values"),
                        env,
                    ));
                }
                self.equal(a.num, a.ty, b.num, b.ty)
            }
            (Some((v, _)), None) => {
                let lit = self.literal_name(threshold, &v, env)?;
                self.equal(v.num, v.ty, lit, v.ty)
            }
            (None, Some((v, _))) => {
                let arg = match value {
                    Value::Call(c) if c.args.is_empty() => Arg::Name(c.name.clone()),
                    other => {
                        return Err(self.with_context(
                            Diagnostic::error(
                                "an enumerated or `name` variable is compared with a number",
                            )
                            .with_code("E0144")
                            .with_primary(other.span(), "a number"),
                            env,
                        ));
                    }
                };
                let lit = self.literal_name(&arg, &v, env)?;
                self.equal(lit, v.ty, v.num, v.ty)
            }
        };
        Ok(Some(if negate { self.mk(Node::Not(eq)) } else { eq }))
    }

    /// A name (or a parameter bound to one) compared with variable `v`: its
    /// index in `v`'s enumeration, or its code.
    fn literal_name(&mut self, arg: &Arg, v: &VarValue<'a>, env: &Env<'a>) -> Res<Num> {
        let bound = self.subst(arg, env)?;
        let ArgValue::Name(n) = &bound.value else {
            return Err(self.with_context(
                Diagnostic::error("an enumerated or `name` variable is compared with a number")
                    .with_code("E0144")
                    .with_primary(arg.span(), "a number")
                    .with_help("compare it with a name"),
                env,
            ));
        };
        match v.ty {
            FieldType::Enum(values) => match values.iter().position(|w| w.name == *n) {
                Some(i) => Ok(Num::Const(i as f64)),
                None => {
                    let valid: Vec<&str> = values.iter().map(|w| w.name.as_str()).collect();
                    let near = nearest_names(n, valid.iter().copied());
                    Err(self.with_context(
                        Diagnostic::error(format!("`{n}` is not one of {}", quote_list(&valid)))
                            .with_code("E0129")
                            .with_primary(arg.span(), "not one of the variable's values")
                            .with_secondary(v.at.clone(), "bound here")
                            .with_help(if near.is_empty() {
                                format!("write one of {}", quote_list(&valid))
                            } else {
                                format!("did you mean {}?", quote_list(&near))
                            }),
                        env,
                    ))
                }
            },
            _ => Ok(Num::Const(self.name_code(n))),
        }
    }

    /// An action argument that is an enumerated variable: the names it can
    /// take, each with the gate that holds while it takes it. `None` for
    /// any other argument.
    pub(super) fn enum_choices(
        &mut self,
        arg: &Arg,
        env: &Env<'a>,
    ) -> Res<Option<(Choices, Span)>> {
        let Arg::Name(id) = arg else {
            return Ok(None);
        };
        let Some(v) = env.var(&id.name).cloned() else {
            return Ok(None);
        };
        match v.ty {
            FieldType::Number => Ok(None),
            FieldType::Name => Err(self.with_context(
                Diagnostic::error(format!(
                    "{} `{}` holds free text, which cannot select a channel",
                    if env.runtime_param(&id.name).is_some() {
                        "parameter"
                    } else {
                        "variable"
                    },
                    id.name
                ))
                .with_code("E0144")
                .with_primary(id.span.clone(), "a `name` value")
                .with_secondary(v.at.clone(), "bound here")
                .with_help(
                    "channels are keyed by names known when the program is compiled; compare \
                     the text with `==` in the condition instead",
                ),
                env,
            )),
            FieldType::Enum(values) => {
                let g = self.gate(v.num);
                let mut out = Vec::with_capacity(values.len());
                for (i, name) in values.iter().enumerate() {
                    let c = self.push(Node::Num(i as f64));
                    out.push((name.name.clone(), self.mk(Node::Compare(g, Compare::Eq, c))));
                }
                Ok(Some((out, v.at)))
            }
        }
    }

    /// The channels an action call selects: per combination of its
    /// enumerated variables' values, the key's names and the gate that
    /// holds for it (`None` without variables). `names` holds, per name
    /// argument, either its fixed name or the variable's choices.
    pub(super) fn selections(
        &mut self,
        names: Vec<Result<ArgValue, Choices>>,
        action: &'a Action,
        env: &Env<'a>,
    ) -> Res<Vec<(Vec<ArgValue>, Option<NodeId>)>> {
        let mut out: Vec<(Vec<ArgValue>, Option<NodeId>)> = vec![(Vec::new(), None)];
        for n in names {
            match n {
                Ok(fixed) => {
                    for (key, _) in &mut out {
                        key.push(fixed.clone());
                    }
                }
                Err(choices) => {
                    if out.len() * choices.len() > MAX_SELECTED_CHANNELS {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "action `{}` selects among more than {MAX_SELECTED_CHANNELS} \
                                 channels",
                                action.name.name
                            ))
                            .with_code("E0145")
                            .with_primary(action.span.clone(), "too many channels")
                            .with_help("pass fewer enumerated variables to one action"),
                            env,
                        ));
                    }
                    let mut next = Vec::with_capacity(out.len() * choices.len());
                    for (key, gate) in &out {
                        for (name, g) in &choices {
                            let mut k = key.clone();
                            k.push(ArgValue::Name(name.clone()));
                            let both = match gate {
                                None => *g,
                                Some(h) => self.mk(Node::And(*h, *g)),
                            };
                            next.push((k, Some(both)));
                        }
                    }
                    out = next;
                }
            }
        }
        Ok(out)
    }

    /// Records that output `output` acts only while `when` holds.
    pub(super) fn gate_output(&mut self, output: usize, when: Option<NodeId>) {
        if let Some(when) = when {
            self.tables.gated.push(GatedOutput {
                output: output as u32,
                when,
            });
        }
    }

    /// A sequence call's bound arguments, once per combination of the
    /// values of its enumerated run-time arguments (CONTRACT-2 §6), each
    /// with the gate that holds while the variables have those values: a
    /// call with another value is another instance, so state does not carry
    /// over. A numeric or `name` run-time argument is one instance whose
    /// parameter reads the caller's value (a selector), returned with the
    /// parameter's name for the instance's [`Env::vars`].
    pub(super) fn seq_calls(
        &mut self,
        seq: &'a SeqDef,
        action: &'a Action,
        env: &Env<'a>,
    ) -> Res<Vec<SeqArgs<'a>>> {
        let mut out: Vec<SeqArgs<'a>> = vec![(Vec::new(), Vec::new(), None)];
        for (i, a) in action.args.iter().enumerate() {
            let var = match a {
                Arg::Name(id) if env.lookup(&id.name).is_none() => {
                    env.var(&id.name).cloned().map(|v| (id, v))
                }
                _ => None,
            };
            let Some((id, v)) = var else {
                let bound = self.subst(a, env)?;
                for (args, _, _) in &mut out {
                    args.push(bound.clone());
                }
                continue;
            };
            let FieldType::Enum(_) = v.ty else {
                // A call of a sequence that keeps state is a new instance
                // whenever these values change (CONTRACT-2 §5): its
                // registers' `fresh` gate, made where the call is expanded.
                let name = seq.params[i].name.as_str();
                for (args, vars, _) in &mut out {
                    args.push(super::Bound {
                        value: ArgValue::Name(id.name.clone()),
                        span: id.span.clone(),
                        runtime: true,
                    });
                    vars.push((name, v.clone()));
                }
                continue;
            };
            let Some((choices, _)) = self.enum_choices(a, env)? else {
                unreachable!("an enumerated variable has choices");
            };
            if out.len() * choices.len() > MAX_SELECTED_CHANNELS {
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "the call of `{}` selects among more than {MAX_SELECTED_CHANNELS} \
                         instances",
                        action.name.name
                    ))
                    .with_code("E0145")
                    .with_primary(action.span.clone(), "too many instances")
                    .with_help("pass fewer enumerated variables to one call"),
                    env,
                ));
            }
            let mut next = Vec::with_capacity(out.len() * choices.len());
            for (args, vars, gate) in &out {
                for (name, g) in &choices {
                    let mut args = args.clone();
                    args.push(super::Bound {
                        value: ArgValue::Name(name.clone()),
                        span: id.span.clone(),
                        runtime: false,
                    });
                    let both = match gate {
                        None => *g,
                        Some(h) => self.mk(Node::And(*h, *g)),
                    };
                    next.push((args, vars.clone(), Some(both)));
                }
            }
            out = next;
        }
        Ok(out)
    }
}

impl<'a> Builder<'a> {
    /// The first rule that keeps state (see [`super::keeps_state`]) in
    /// `seq` or a sequence it calls, directly or not.
    pub(super) fn state_within(&self, seq: &'a SeqDef) -> Option<Span> {
        let mut seen: Vec<&str> = vec![seq.name.name.as_str()];
        let mut stack = vec![seq];
        while let Some(s) = stack.pop() {
            for rule in &s.rules {
                if super::keeps_state(self.program, rule) {
                    return Some(rule.span.clone());
                }
                for a in rule.actions.calls() {
                    if let Some(callee) = self.program.seq(&a.name.name)
                        && !seen.contains(&callee.name.name.as_str())
                    {
                        seen.push(&callee.name.name);
                        stack.push(callee);
                    }
                }
            }
        }
        None
    }
}
