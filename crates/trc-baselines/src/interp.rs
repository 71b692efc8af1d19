//! The two baselines `trc bench` measures the netlist against, over a
//! pre-resolved expression tree (no strings or hashing per tick):
//!
//! - [`Interpreter`]: how T-R systems run programs today. Crisp: rules
//!   top-down, the first true rule wins, its sub-sequences recursively.
//!   Fuzzy: rules top-down carrying the running enable
//!   (`A_i = T(E_i, K_i)`, `E_{i+1} = T(E_i, !K_i)`), every rule of every
//!   instance. Conditions are walked as trees, with `&` stopping at 0 and `|`
//!   at 1 (exact for every T-norm).
//! - [`NaiveCircuit`]: the semantic circuit of Katz's figure 2b: every
//!   condition once, then for each rule its own n-ary conjunction
//!   `T(Enable, !K_1, ..., !K_{i-1}, K_i)`: O(n²) per instance.
//!
//! Both are built per instance of the netlist (same instances, same block
//! numbering) from the syntax tree with parameters substituted (by the test
//! oracle's `naive::subst`), sharing nothing with lowering's gates. Predicates are resolved once per argument
//! list and walked at every use, as an interpreter calls a function.
//!
//! CONTRACT-2 §5's persistence (`or_while`, `min_time`) is carried by the
//! [`Interpreter`] as lowering carries it: a rule's condition becomes
//! `K ∨ (p ∧ (C ∨ [age < D]))`, walked as a tree, with `p` and `age` read
//! from a [`State`] the interpreter keeps, appended to the frame as two
//! extra inputs per register; at the end of a tick the state is updated by
//! the engines' own code (`trc_eval::state::Persist`), which for
//! persistence alone only stores each register's activation and stretch
//! start, so the comparison stays one of walking trees against compiled
//! code. `commit_while`, timed sequences, discrete actions and memory are
//! not interpreted: [`Tree::new`] declines them. The [`NaiveCircuit`]
//! carries persistence the same way.
//!
//! Numeric expressions (CONTRACT-2 §4) are trees too, walked where they are
//! used, with nothing folded: a `num` is expanded at each call with its
//! arguments' trees shared (each walked wherever its parameter is read),
//! and an action value is computed only for a rule that is active.

use std::collections::HashMap;

use trc_syntax::ast::{self, *};

use crate::naive::{Env, Source, drives, is_function, lookup, subst};
use trc_eval::fast::{Blender, LukasiewiczNorm, MinNorm, Norm, ProductNorm, dispatch};
use trc_eval::state::{Persist, held_and_age};
use trc_eval::{EvalOptions, Mode, State, TNorm};
use trc_ir::{ArgValue, BinaryOp, Compare, EisaBlock, Membership, Netlist, UnaryOp, key};
use trc_lower::lower::MAX_DEPTH;
use trc_lower::resolve::Program;

/// One node of a condition tree. `And`/`Or` are n-ary: `(start, len)` into
/// [`Tree::kids`].
#[derive(Debug, Clone, Copy)]
enum Cond {
    /// A constant before the crisp cut.
    Const(f64),
    Percept(u32),
    Member(u32, Membership),
    Cmp(u32, Compare, f64),
    /// Two numeric trees compared ([`Tree::nums`]).
    Compare(u32, Compare, u32),
    /// A membership function of a numeric tree.
    MemberOf(u32, Membership),
    Not(u32),
    Very(u32),
    Somewhat(u32),
    And(u32, u32),
    Or(u32, u32),
}

/// One node of a numeric expression tree (CONTRACT-2 §4).
#[derive(Debug, Clone, Copy)]
enum Num {
    Const(f64),
    Input(u32),
    Now,
    Unary(UnaryOp, u32),
    Binary(BinaryOp, u32, u32),
}

/// A numeric operand while building: constants and plain percepts stay
/// leaves of the condition (`x < 3` is part 1's `Cmp`), anything else is a
/// tree in [`Tree::nums`].
#[derive(Debug, Clone, Copy)]
enum Operand {
    Const(f64),
    Input(u32),
    Node(u32),
}

/// No computed value: the output's value is its constant.
const CONST: u32 = u32::MAX;

#[derive(Debug, Clone)]
struct TreeRule {
    cond: u32,
    block: u32,
    /// Instances this rule calls, `children[..]`, in block order.
    children: (u32, u32),
}

/// A program as condition trees per instance, resolved against a netlist's
/// inputs and numbering.
#[derive(Debug, Clone)]
pub struct Tree<'n> {
    netlist: &'n Netlist,
    exprs: Vec<Cond>,
    kids: Vec<u32>,
    nums: Vec<Num>,
    /// Each block's outputs, `outs[out_start[b]..out_start[b + 1]]`:
    /// channel, constant value, and the tree computing it (or [`CONST`]).
    outs: Vec<(u32, f64, u32)>,
    out_start: Vec<u32>,
    rules: Vec<TreeRule>,
    /// Each instance's rules, `rules[inst[i].0..inst[i].1]`.
    inst: Vec<(u32, u32)>,
    children: Vec<u32>,
    entry: u32,
    max_rules: usize,
}

/// Register `r`'s `p` and age, as frame inputs after the netlist's own.
fn held_input(netlist: &Netlist, r: u32) -> u32 {
    netlist.inputs.len() as u32 + 2 * r
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum MemoArg {
    Number(u64),
    Name(String),
}

struct Build<'a, 'p> {
    program: &'p Program<'a>,
    inputs: HashMap<&'p str, u32>,
    exprs: Vec<Cond>,
    kids: Vec<u32>,
    nums: Vec<Num>,
    memo: HashMap<(&'a str, Vec<MemoArg>), u32>,
}

/// What an expression's names are bound to while building: a sequence's or
/// predicate's parameters, or an expanded `num`'s arguments.
#[derive(Clone, Copy)]
enum Scope<'s> {
    Env(&'s Env),
    Num(&'s [Ident], &'s [Operand]),
}

impl<'n> Tree<'n> {
    /// Builds the trees for `netlist`, which must be `program` lowered.
    pub fn new(program: &Program<'_>, netlist: &'n Netlist) -> Result<Self, String> {
        if !netlist.memory.is_empty()
            || netlist
                .actions
                .iter()
                .any(|a| a.step.is_some() || a.discrete.is_some())
        {
            return Err(
                "the interpreter carries persistence only, not timed sequences, discrete \
                 actions or memory"
                    .into(),
            );
        }
        // Tables (CONTRACT-2 §6), and with them the registers reset when a
        // run-time argument changes, are the netlist's engines' alone.
        if netlist.has_tables() {
            return Err("the interpreter does not read tables".into());
        }
        let channels: HashMap<&str, u32> = netlist
            .channels
            .iter()
            .enumerate()
            .map(|(i, c)| (c.key.as_str(), i as u32))
            .collect();
        let mut outs_of: Vec<Vec<(u32, f64, u32)>> = vec![Vec::new(); netlist.blocks.len()];
        let mut b = Build {
            program,
            inputs: netlist
                .inputs
                .iter()
                .enumerate()
                .map(|(i, input)| (input.key.as_str(), i as u32))
                .collect(),
            exprs: Vec::new(),
            kids: Vec::new(),
            nums: Vec::new(),
            memo: HashMap::new(),
        };
        let mut by_caller: Vec<(u32, u32, u32)> = netlist
            .instances
            .iter()
            .enumerate()
            .filter_map(|(i, inst)| Some((inst.caller?, *inst.blocks.first()?, i as u32)))
            .collect();
        by_caller.sort_unstable();
        let mut children = Vec::with_capacity(by_caller.len());
        let mut child_range = vec![(0u32, 0u32); netlist.blocks.len()];
        let mut at = 0;
        for (blk, range) in child_range.iter_mut().enumerate() {
            let start = children.len() as u32;
            while at < by_caller.len() && by_caller[at].0 == blk as u32 {
                children.push(by_caller[at].2);
                at += 1;
            }
            *range = (start, children.len() as u32);
        }
        let mut rules = Vec::with_capacity(netlist.blocks.len());
        let mut inst = Vec::with_capacity(netlist.instances.len());
        let mut max_rules = 0;
        for instance in &netlist.instances {
            let seq = program
                .seq(&instance.seq)
                .ok_or_else(|| format!("sequence `{}` is not in the program", instance.seq))?;
            if seq.rules.len() != instance.blocks.len() || seq.params.len() != instance.args.len() {
                return Err(format!("instance of `{}` does not match", instance.seq));
            }
            let env: Env = seq
                .params
                .iter()
                .map(|p| p.name.clone())
                .zip(instance.args.iter().cloned())
                .collect();
            let start = rules.len() as u32;
            for (rule, &block) in seq.rules.iter().zip(&instance.blocks) {
                let mut cond = b.cond(&rule.cond, &env, 0)?;
                if let Some(p) = &rule.persistence {
                    let r = netlist.blocks[block as usize]
                        .register
                        .ok_or("a rule with persistence keeps a register")?;
                    cond = b.persistence(cond, p, &env, held_input(netlist, r))?;
                }
                let Actions::List(actions) = &rule.actions else {
                    rules.push(TreeRule {
                        cond,
                        block,
                        children: child_range[block as usize],
                    });
                    continue;
                };
                for action in actions
                    .iter()
                    .filter(|a| program.seq(&a.name.name).is_none())
                {
                    for drive in drives(program, action, &env)? {
                        let channel = *channels.get(drive.key.as_str()).ok_or_else(|| {
                            format!("channel `{}` is not in the netlist", drive.key)
                        })?;
                        let out = match drive.value {
                            Source::Const(v) => (channel, v, CONST),
                            Source::Arg(arg) => match b.arg_num(arg, Scope::Env(&env), 0)? {
                                Operand::Const(v) => (channel, v, CONST),
                                other => (channel, 0.0, b.node(other)),
                            },
                        };
                        outs_of[block as usize].push(out);
                    }
                }
                rules.push(TreeRule {
                    cond,
                    block,
                    children: child_range[block as usize],
                });
            }
            max_rules = max_rules.max(seq.rules.len());
            inst.push((start, rules.len() as u32));
        }
        let entry = netlist
            .instances
            .iter()
            .position(|i| i.caller.is_none())
            .ok_or("no entry instance")? as u32;
        let mut out_start = Vec::with_capacity(outs_of.len() + 1);
        let mut outs = Vec::new();
        for o in outs_of {
            out_start.push(outs.len() as u32);
            outs.extend(o);
        }
        out_start.push(outs.len() as u32);
        Ok(Tree {
            netlist,
            exprs: b.exprs,
            kids: b.kids,
            nums: b.nums,
            outs,
            out_start,
            rules,
            inst,
            children,
            entry,
            max_rules,
        })
    }

    /// A condition's value: plain, and for a root `!x` also `x` itself, so
    /// that `!K` is exactly the gate lowering keeps for it (`!!x` = `x`).
    #[inline(always)]
    fn cond_and_not<N: Norm, const CRISP: bool>(
        &self,
        e: u32,
        inputs: &[f64],
        time: f64,
        cut: f64,
    ) -> (f64, f64) {
        if let Cond::Not(x) = self.exprs[e as usize] {
            let v = self.eval::<N, CRISP>(x, inputs, time, cut);
            (1.0 - v, v)
        } else {
            let v = self.eval::<N, CRISP>(e, inputs, time, cut);
            (v, 1.0 - v)
        }
    }

    fn eval<N: Norm, const CRISP: bool>(&self, e: u32, inputs: &[f64], time: f64, cut: f64) -> f64 {
        let c = |v: f64| {
            if CRISP {
                if v >= cut { 1.0 } else { 0.0 }
            } else {
                v
            }
        };
        match self.exprs[e as usize] {
            Cond::Const(v) => c(v),
            Cond::Percept(i) => c(inputs[i as usize]),
            Cond::Member(i, mf) => c(mf.eval(inputs[i as usize])),
            Cond::Cmp(i, op, t) => {
                if op.holds(inputs[i as usize], t) {
                    1.0
                } else {
                    0.0
                }
            }
            Cond::Compare(a, op, b) => {
                if op.holds(self.num(a, inputs, time), self.num(b, inputs, time)) {
                    1.0
                } else {
                    0.0
                }
            }
            Cond::MemberOf(a, mf) => {
                let x = self.num(a, inputs, time);
                // A membership function of NaN is 0 (CONTRACT-2 §4).
                c(if x.is_nan() { 0.0 } else { mf.eval(x) })
            }
            Cond::Not(x) => 1.0 - self.eval::<N, CRISP>(x, inputs, time, cut),
            Cond::Very(x) => {
                let v = self.eval::<N, CRISP>(x, inputs, time, cut);
                v * v
            }
            Cond::Somewhat(x) => self.eval::<N, CRISP>(x, inputs, time, cut).sqrt(),
            Cond::And(s, l) => {
                let kids = &self.kids[s as usize..(s + l) as usize];
                let mut acc = self.eval::<N, CRISP>(kids[0], inputs, time, cut);
                for &k in &kids[1..] {
                    if acc == 0.0 {
                        break; // T(0, x) = 0 exactly
                    }
                    acc = N::and(acc, self.eval::<N, CRISP>(k, inputs, time, cut));
                }
                acc
            }
            Cond::Or(s, l) => {
                let kids = &self.kids[s as usize..(s + l) as usize];
                let mut acc = self.eval::<N, CRISP>(kids[0], inputs, time, cut);
                for &k in &kids[1..] {
                    if acc == 1.0 {
                        break; // S(1, x) = 1 exactly
                    }
                    acc = N::or(acc, self.eval::<N, CRISP>(k, inputs, time, cut));
                }
                acc
            }
        }
    }
}

impl Tree<'_> {
    /// A numeric tree's value, walked as written.
    fn num(&self, n: u32, inputs: &[f64], time: f64) -> f64 {
        match self.nums[n as usize] {
            Num::Const(v) => v,
            Num::Input(i) => inputs[i as usize],
            Num::Now => time,
            Num::Unary(op, a) => op.apply(self.num(a, inputs, time)),
            Num::Binary(op, a, b) => {
                let x = self.num(a, inputs, time);
                op.apply(x, self.num(b, inputs, time))
            }
        }
    }

    /// Block `b`'s outputs as `(channel, value)`, a computed value walked
    /// now and made 0 if it is not finite (a fault contributes 0).
    #[inline]
    fn outputs_of<'s>(
        &'s self,
        b: u32,
        inputs: &'s [f64],
        time: f64,
    ) -> impl Iterator<Item = (u32, f64)> + 's {
        let (s, e) = (
            self.out_start[b as usize] as usize,
            self.out_start[b as usize + 1] as usize,
        );
        self.outs[s..e].iter().map(move |&(channel, v, n)| {
            if n == CONST {
                (channel, v)
            } else {
                let v = self.num(n, inputs, time);
                (channel, if v.is_finite() { v } else { 0.0 })
            }
        })
    }
}

impl<'a> Build<'a, '_> {
    /// `K ∨ (p ∧ (C ∨ [age < D]))`, a missing part left out, with `p` and
    /// the age at frame inputs `held` and `held + 1`.
    fn persistence(
        &mut self,
        k: u32,
        p: &'a Persistence,
        env: &Env,
        held: u32,
    ) -> Result<u32, String> {
        let mut hold = Vec::new();
        if let Some(h) = &p.hold {
            if h.commit {
                return Err("the interpreter does not carry `commit_while`".into());
            }
            hold.push(self.cond(&h.cond, env, 0)?);
        }
        if let Some(d) = &p.min_time {
            let d = self.expr(d, Scope::Env(env), 0)?;
            let d = self.node(d);
            let age = self.num_node(Num::Input(held + 1));
            hold.push(self.push(Cond::Compare(age, Compare::Lt, d)));
        }
        let h = self.nary(hold, false);
        let p = self.push(Cond::Percept(held));
        let kept = self.nary(vec![p, h], true);
        Ok(self.nary(vec![k, kept], false))
    }

    /// The conjunction (`and`) or disjunction of `ids`, one or more.
    fn nary(&mut self, ids: Vec<u32>, and: bool) -> u32 {
        if let [one] = ids[..] {
            return one;
        }
        let start = self.kids.len() as u32;
        self.kids.extend(&ids);
        let len = ids.len() as u32;
        self.push(if and {
            Cond::And(start, len)
        } else {
            Cond::Or(start, len)
        })
    }

    fn push(&mut self, e: Cond) -> u32 {
        // Lowering keeps `!!x` as `x`; so must we, or `somewhat` near 0
        // magnifies the rounding of 1 − (1 − x) past the tolerance.
        if let Cond::Not(x) = e
            && let Cond::Not(inner) = self.exprs[x as usize]
        {
            return inner;
        }
        self.exprs.push(e);
        (self.exprs.len() - 1) as u32
    }

    fn input(&self, k: &str) -> Result<u32, String> {
        self.inputs
            .get(k)
            .copied()
            .ok_or_else(|| format!("percept `{k}` is not a netlist input"))
    }

    fn cond(&mut self, c: &'a ast::Cond, env: &Env, depth: usize) -> Result<u32, String> {
        if depth > MAX_DEPTH {
            return Err("condition nested too deep".into());
        }
        Ok(match &c.kind {
            CondKind::Or(cs) | CondKind::And(cs) => {
                let ids = cs
                    .iter()
                    .map(|x| self.cond(x, env, depth))
                    .collect::<Result<Vec<_>, _>>()?;
                let start = self.kids.len() as u32;
                self.kids.extend(&ids);
                let len = ids.len() as u32;
                self.push(if matches!(c.kind, CondKind::Or(_)) {
                    Cond::Or(start, len)
                } else {
                    Cond::And(start, len)
                })
            }
            CondKind::Prefix { ops, operand } => {
                let mut x = self.cond(operand, env, depth)?;
                for (op, _) in ops.iter().rev() {
                    x = self.push(match op {
                        PrefixOp::Not => Cond::Not(x),
                        PrefixOp::Very => Cond::Very(x),
                        PrefixOp::Somewhat => Cond::Somewhat(x),
                    });
                }
                x
            }
            CondKind::Paren(inner) => self.cond(inner, env, depth + 1)?,
            CondKind::True => self.push(Cond::Const(1.0)),
            CondKind::False => self.push(Cond::Const(0.0)),
            CondKind::Constant(v) => self.push(Cond::Const(*v)),
            CondKind::Membership {
                kind,
                value,
                params,
            } => {
                let p = params
                    .iter()
                    .map(|a| match self.arg_num(a, Scope::Env(env), depth)? {
                        Operand::Const(v) => Ok(v),
                        _ => Err("a breakpoint that is not a constant".to_string()),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let mf = match kind {
                    MfKind::Up => Membership::Up(p[0], p[1]),
                    MfKind::Down => Membership::Down(p[0], p[1]),
                    MfKind::Tri => Membership::Tri(p[0], p[1], p[2]),
                    MfKind::Trap => Membership::Trap(p[0], p[1], p[2], p[3]),
                };
                match self.value(value, env, depth)? {
                    Operand::Const(x) => self.push(Cond::Const(mf.eval(x))),
                    Operand::Input(i) => self.push(Cond::Member(i, mf)),
                    Operand::Node(n) => self.push(Cond::MemberOf(n, mf)),
                }
            }
            CondKind::Compare {
                value,
                op,
                threshold,
            } => {
                let left = self.value(value, env, depth)?;
                let right = self.arg_num(threshold, Scope::Env(env), depth)?;
                let op = match op {
                    CmpOp::Lt => Compare::Lt,
                    CmpOp::Le => Compare::Le,
                    CmpOp::Gt => Compare::Gt,
                    CmpOp::Ge => Compare::Ge,
                    CmpOp::Eq => Compare::Eq,
                    CmpOp::Ne => Compare::Ne,
                };
                match (left, right) {
                    (Operand::Const(x), Operand::Const(t)) => {
                        self.push(Cond::Const(if op.holds(x, t) { 1.0 } else { 0.0 }))
                    }
                    (Operand::Input(i), Operand::Const(t)) => self.push(Cond::Cmp(i, op, t)),
                    (l, r) => {
                        let (a, b) = (self.node(l), self.node(r));
                        self.push(Cond::Compare(a, op, b))
                    }
                }
            }
            CondKind::Call(call) => {
                let (name, args) = match lookup(env, &call.name.name) {
                    Some(ArgValue::Number(x)) => return Ok(self.push(Cond::Const(*x))),
                    Some(ArgValue::Name(n)) => (n.clone(), Vec::new()),
                    None => (
                        call.name.name.clone(),
                        call.args.iter().map(|a| subst(a, env)).collect(),
                    ),
                };
                match self.program.pred(&name) {
                    Some(pred) => {
                        let memo_key: Vec<MemoArg> = args
                            .iter()
                            .map(|v| match v {
                                ArgValue::Number(x) => MemoArg::Number(x.to_bits()),
                                ArgValue::Name(n) => MemoArg::Name(n.clone()),
                            })
                            .collect();
                        let memo_key = (pred.name.name.as_str(), memo_key);
                        if let Some(&id) = self.memo.get(&memo_key) {
                            return Ok(id);
                        }
                        let inner: Env = pred
                            .params
                            .iter()
                            .map(|p| p.name.clone())
                            .zip(args)
                            .collect();
                        let id = self.cond(&pred.body, &inner, depth + 1)?;
                        self.memo.insert(memo_key, id);
                        id
                    }
                    None => {
                        let i = self.input(&key(&name, &args))?;
                        self.push(Cond::Percept(i))
                    }
                }
            }
        })
    }

    /// A value in a comparison's or membership function's place.
    fn value(&mut self, v: &'a Value, env: &Env, depth: usize) -> Result<Operand, String> {
        match v {
            Value::Number(x, _) => Ok(Operand::Const(*x)),
            Value::Call(call) => self.named(&call.name.name, &call.args, Scope::Env(env), depth),
            Value::Expr(e) => self.expr(e, Scope::Env(env), depth + 1),
        }
    }

    /// A tree node for `o`, made now if it is a leaf.
    fn node(&mut self, o: Operand) -> u32 {
        match o {
            Operand::Node(n) => n,
            Operand::Const(v) => self.num_node(Num::Const(v)),
            Operand::Input(i) => self.num_node(Num::Input(i)),
        }
    }

    fn num_node(&mut self, n: Num) -> u32 {
        self.nums.push(n);
        (self.nums.len() - 1) as u32
    }

    fn unary(&mut self, op: UnaryOp, a: Operand) -> Operand {
        let a = self.node(a);
        Operand::Node(self.num_node(Num::Unary(op, a)))
    }

    fn binary(&mut self, op: BinaryOp, a: Operand, b: Operand) -> Operand {
        let (a, b) = (self.node(a), self.node(b));
        Operand::Node(self.num_node(Num::Binary(op, a, b)))
    }

    fn expr(&mut self, e: &'a Expr, scope: Scope<'_>, depth: usize) -> Result<Operand, String> {
        if depth > MAX_DEPTH {
            return Err("expression nested too deep".into());
        }
        Ok(match &e.kind {
            ExprKind::Number(v) => Operand::Const(*v),
            ExprKind::Now => Operand::Node(self.num_node(Num::Now)),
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
            ExprKind::Call(call) => self.named(&call.name.name, &call.args, scope, depth)?,
        })
    }

    fn arg_num(&mut self, a: &'a Arg, scope: Scope<'_>, depth: usize) -> Result<Operand, String> {
        match a {
            Arg::Number(v, _) => Ok(Operand::Const(*v)),
            Arg::Name(id) => self.named(&id.name, &[], scope, depth),
            Arg::Expr(e) => self.expr(e, scope, depth + 1),
        }
    }

    /// A name in a number's place: a parameter, else a function, a `num` or
    /// a numeric percept.
    fn named(
        &mut self,
        name: &str,
        args: &'a [Arg],
        scope: Scope<'_>,
        depth: usize,
    ) -> Result<Operand, String> {
        match scope {
            Scope::Env(env) => match lookup(env, name) {
                Some(ArgValue::Number(v)) => return Ok(Operand::Const(*v)),
                Some(ArgValue::Name(n)) => {
                    let n = n.clone();
                    return self.global(&n, &[], scope, depth);
                }
                None => {}
            },
            Scope::Num(params, values) => {
                if let Some(i) = params.iter().position(|p| p.name == name) {
                    return Ok(values[i]);
                }
            }
        }
        self.global(name, args, scope, depth)
    }

    fn global(
        &mut self,
        name: &str,
        args: &'a [Arg],
        scope: Scope<'_>,
        depth: usize,
    ) -> Result<Operand, String> {
        if depth > MAX_DEPTH {
            return Err("expression nested too deep".into());
        }
        if !args.is_empty() && is_function(name) {
            let mut v = Vec::with_capacity(args.len());
            for a in args {
                v.push(self.arg_num(a, scope, depth + 1)?);
            }
            let unary = |op| (op, 1);
            let (op, arity) = match name {
                "abs" => unary(UnaryOp::Abs),
                "sqrt" => unary(UnaryOp::Sqrt),
                "sin" => unary(UnaryOp::Sin),
                "cos" => unary(UnaryOp::Cos),
                _ => (UnaryOp::Neg, 0),
            };
            if arity == 1 {
                return match v.as_slice() {
                    [x] => Ok(self.unary(op, *x)),
                    _ => Err(format!("`{name}` takes one argument")),
                };
            }
            return Ok(match (name, v.as_slice()) {
                ("atan2", [y, x]) => self.binary(BinaryOp::Atan2, *y, *x),
                ("hypot", [x, y]) => self.binary(BinaryOp::Hypot, *x, *y),
                ("clamp", [x, lo, hi]) => {
                    let low = self.binary(BinaryOp::Max, *x, *lo);
                    self.binary(BinaryOp::Min, low, *hi)
                }
                ("min" | "max", [first, rest @ ..]) if !rest.is_empty() => {
                    let op = if name == "min" {
                        BinaryOp::Min
                    } else {
                        BinaryOp::Max
                    };
                    let rest = rest.to_vec();
                    rest.into_iter()
                        .fold(*first, |acc, x| self.binary(op, acc, x))
                }
                _ => return Err(format!("bad call of `{name}`")),
            });
        }
        if let Some(def) = self.program.num(name) {
            if def.params.len() != args.len() {
                return Err(format!("`{name}` takes {} arguments", def.params.len()));
            }
            let mut values = Vec::with_capacity(args.len());
            for a in args {
                values.push(self.arg_num(a, scope, depth + 1)?);
            }
            return self.expr(&def.body, Scope::Num(&def.params, &values), depth + 1);
        }
        if self.program.items.contains_key(name) {
            return Err(format!("`{name}` is a definition, not a number"));
        }
        let mut literal = Vec::with_capacity(args.len());
        for a in args {
            literal.push(match (a, scope) {
                (Arg::Name(_), Scope::Env(env)) => subst(a, env),
                (Arg::Name(id), Scope::Num(params, _))
                    if !params.iter().any(|p| p.name == id.name) =>
                {
                    ArgValue::Name(id.name.clone())
                }
                _ => match self.arg_num(a, scope, depth + 1)? {
                    Operand::Const(v) => ArgValue::Number(v),
                    _ => return Err("a percept's arguments are numbers or names".into()),
                },
            });
        }
        Ok(Operand::Input(self.input(&key(name, &literal))?))
    }
}

/// Per-tick outputs shared by both baselines: activation per block, the
/// blocks with activation > 0 in block order, blended commands.
#[derive(Debug, Clone)]
struct Outputs {
    act: Vec<f64>,
    active: Vec<u32>,
    blender: Blender,
}

impl Outputs {
    fn new(netlist: &Netlist, options: &EvalOptions) -> Self {
        Outputs {
            act: vec![0.0; netlist.blocks.len()],
            active: Vec::with_capacity(netlist.blocks.len()),
            blender: Blender::new(options.blend, &netlist.channels),
        }
    }

    fn reset_sparse(&mut self) {
        for &b in &self.active {
            self.act[b as usize] = 0.0;
        }
        self.active.clear();
    }

    fn blend(&mut self, tree: &Tree<'_>, inputs: &[f64], time: f64) {
        self.blender.start();
        for &b in &self.active {
            let a = self.act[b as usize];
            for (channel, value) in tree.outputs_of(b, inputs, time) {
                self.blender.add(channel as usize, a, value);
            }
        }
        self.blender.finish();
    }
}

/// The tree-walking T-R interpreter (see the module docs).
#[derive(Debug, Clone)]
pub struct Interpreter<'t, 'n> {
    tree: &'t Tree<'n>,
    options: EvalOptions,
    out: Outputs,
    /// Instances being walked: (instance, next rule, running enable).
    stack: Vec<(u32, u32, f64)>,
    /// CONTRACT-2 §5's persistence, for a program that has it.
    carried: Option<Carried>,
}

/// The state an interpreter keeps for persistence, and the frame with each
/// register's `p` and age appended.
#[derive(Debug, Clone)]
struct Carried {
    state: State,
    persist: Persist,
    frame: Vec<f64>,
}

impl Carried {
    fn new(netlist: &Netlist) -> Option<Carried> {
        netlist.is_stateful().then(|| Carried {
            state: State::new(netlist),
            persist: Persist::new(netlist),
            frame: vec![0.0; netlist.inputs.len() + 2 * netlist.registers.len()],
        })
    }

    /// The tick's frame: `inputs`, then each register's `p` and age.
    fn frame(&mut self, netlist: &Netlist, inputs: &[f64], time: f64) {
        let n = netlist.inputs.len();
        self.frame[..n].copy_from_slice(&inputs[..n]);
        for r in 0..netlist.registers.len() {
            let (p, age) = held_and_age(&self.state, r as u32, time);
            self.frame[n + 2 * r] = p;
            self.frame[n + 2 * r + 1] = age;
        }
    }

    /// The end of the tick, from the blocks' activations `act`. Nothing
    /// reads a gate: [`Tree::new`] declines the constructs whose gates the
    /// update reads (step durations, discrete and written values).
    fn update(&mut self, netlist: &Netlist, time: f64, act: &[f64]) {
        let none = |_| f64::NAN;
        let act = |b: u32| act[b as usize];
        self.persist
            .select(netlist, time, &mut self.state, none, act);
        self.persist
            .update(netlist, time, &mut self.state, none, act);
    }
}

impl<'t, 'n> Interpreter<'t, 'n> {
    pub fn new(tree: &'t Tree<'n>, options: EvalOptions) -> Self {
        Interpreter {
            tree,
            options,
            out: Outputs::new(tree.netlist, &options),
            stack: Vec::with_capacity(tree.inst.len() + 1),
            carried: Carried::new(tree.netlist),
        }
    }

    /// One tick at time 0.
    pub fn eval(&mut self, inputs: &[f64]) {
        self.eval_at(inputs, 0.0);
    }

    /// One tick at `time` (what `now` reads and the timers count in),
    /// carrying the program's persistence from the previous tick.
    pub fn eval_at(&mut self, inputs: &[f64], time: f64) {
        let opts = self.options;
        if let Some(mut carried) = self.carried.take() {
            let netlist = self.tree.netlist;
            carried.frame(netlist, inputs, time);
            let frame = &carried.frame;
            dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(frame, time));
            self.out.blend(self.tree, frame, time);
            carried.update(netlist, time, &self.out.act);
            self.carried = Some(carried);
            return;
        }
        dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(inputs, time));
        self.out.blend(self.tree, inputs, time);
    }

    fn run<N: Norm, const CRISP: bool>(&mut self, inputs: &[f64], time: f64) {
        let tree = self.tree;
        let cut = self.options.cut;
        self.out.reset_sparse();
        self.stack.clear();
        self.stack.push((tree.entry, 0, 1.0));
        // Sub-sequences are walked right after the rule that calls them and
        // before the rest of its instance, so active blocks stay in order.
        while let Some(top) = self.stack.last_mut() {
            let (s, e) = tree.inst[top.0 as usize];
            if CRISP {
                // The first true rule wins; its sub-sequences run next.
                self.stack.pop();
                for rule in &tree.rules[s as usize..e as usize] {
                    if tree.eval::<N, CRISP>(rule.cond, inputs, time, cut) != 0.0 {
                        self.out.act[rule.block as usize] = 1.0;
                        self.out.active.push(rule.block);
                        let kids =
                            &tree.children[rule.children.0 as usize..rule.children.1 as usize];
                        self.stack.extend(kids.iter().rev().map(|&c| (c, 0, 1.0)));
                        break;
                    }
                }
                continue;
            }
            // Fuzzy: every rule, carrying the running enable.
            if top.1 == e - s {
                self.stack.pop();
                continue;
            }
            let rule = &tree.rules[(s + top.1) as usize];
            top.1 += 1;
            let (k, nk) = tree.cond_and_not::<N, CRISP>(rule.cond, inputs, time, cut);
            let a = N::and(top.2, k);
            top.2 = N::and(top.2, nk);
            self.out.act[rule.block as usize] = a;
            if a > 0.0 {
                self.out.active.push(rule.block);
            }
            let kids = &tree.children[rule.children.0 as usize..rule.children.1 as usize];
            self.stack.extend(kids.iter().rev().map(|&c| (c, 0, a)));
        }
    }

    pub fn activation(&self, block: u32) -> f64 {
        self.out.act[block as usize]
    }

    /// Every block with activation > 0, in rule order.
    pub fn active(&self) -> impl Iterator<Item = (&'n EisaBlock, f64)> + '_ {
        let blocks = &self.tree.netlist.blocks;
        self.out
            .active
            .iter()
            .map(move |&b| (&blocks[b as usize], self.out.act[b as usize]))
    }

    pub fn commands(&self) -> &[f64] {
        self.out.blender.commands()
    }
}

/// The naive circuit of figure 2b (see the module docs).
#[derive(Debug, Clone)]
pub struct NaiveCircuit<'t, 'n> {
    tree: &'t Tree<'n>,
    options: EvalOptions,
    out: Outputs,
    stack: Vec<(u32, f64)>,
    ks: Vec<f64>,
    nks: Vec<f64>,
    /// Persistence, carried as the [`Interpreter`] carries it.
    carried: Option<Carried>,
}

impl<'t, 'n> NaiveCircuit<'t, 'n> {
    pub fn new(tree: &'t Tree<'n>, options: EvalOptions) -> Self {
        NaiveCircuit {
            tree,
            options,
            out: Outputs::new(tree.netlist, &options),
            stack: Vec::with_capacity(tree.inst.len() + 1),
            ks: vec![0.0; tree.max_rules],
            nks: vec![0.0; tree.max_rules],
            carried: Carried::new(tree.netlist),
        }
    }

    /// One tick at time 0.
    pub fn eval(&mut self, inputs: &[f64]) {
        self.eval_at(inputs, 0.0);
    }

    /// One tick at `time` (what `now` reads).
    pub fn eval_at(&mut self, inputs: &[f64], time: f64) {
        let opts = self.options;
        if let Some(mut carried) = self.carried.take() {
            let netlist = self.tree.netlist;
            carried.frame(netlist, inputs, time);
            let frame = &carried.frame;
            dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(frame, time));
            self.out.active.sort_unstable();
            self.out.blend(self.tree, frame, time);
            carried.update(netlist, time, &self.out.act);
            self.carried = Some(carried);
            return;
        }
        dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(inputs, time));
        self.out.active.sort_unstable();
        self.out.blend(self.tree, inputs, time);
    }

    fn run<N: Norm, const CRISP: bool>(&mut self, inputs: &[f64], time: f64) {
        let tree = self.tree;
        let cut = self.options.cut;
        self.out.reset_sparse();
        self.stack.clear();
        self.stack.push((tree.entry, 1.0));
        while let Some((inst, enable)) = self.stack.pop() {
            let (s, e) = tree.inst[inst as usize];
            let rules = &tree.rules[s as usize..e as usize];
            for (i, rule) in rules.iter().enumerate() {
                (self.ks[i], self.nks[i]) =
                    tree.cond_and_not::<N, CRISP>(rule.cond, inputs, time, cut);
            }
            for (i, rule) in rules.iter().enumerate() {
                let mut a = enable;
                for &nk in &self.nks[..i] {
                    a = N::and(a, nk);
                }
                a = N::and(a, self.ks[i]);
                self.out.act[rule.block as usize] = a;
                if a > 0.0 {
                    self.out.active.push(rule.block);
                }
                let kids = &tree.children[rule.children.0 as usize..rule.children.1 as usize];
                self.stack.extend(kids.iter().map(|&c| (c, a)));
            }
        }
    }

    pub fn activation(&self, block: u32) -> f64 {
        self.out.act[block as usize]
    }

    pub fn commands(&self) -> &[f64] {
        self.out.blender.commands()
    }
}
