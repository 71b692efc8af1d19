//! Lowering: a resolved program -> a flat EISA netlist.
//!
//! Every call site of a sequence becomes its own instance with its parameters
//! substituted; predicates are inlined (memoised per argument list); each rule
//! becomes one EISA block `Activate = T(E, K)`, `Quelch = T(E, !K)` whose
//! Quelch enables the next block. Gates are hash-consed, so a sub-expression
//! is computed once however often it is written, and folded where the result
//! does not depend on the mode or T-norm (see [`Builder::mk`]).
//!
//! Instances are expanded with an explicit stack, not recursion, so a deep
//! chain of sub-sequences cannot overflow the stack; condition nesting is
//! bounded by [`MAX_DEPTH`].

use std::borrow::Cow;
use std::collections::HashMap;
use std::rc::Rc;

// Lowering hashes every gate it creates; FxHash is several times faster than
// the default SipHash here, and nothing hashed is chosen by an attacker who
// could profit from collisions (a program can only slow its own compile).
use rustc_hash::FxHashMap;

use trc_diagnostics::{Diagnostic, Span};
use trc_syntax::ast::*;

use crate::resolve::Program;

mod tables;
mod values;
use trc_ir::*;
use values::Num;

/// The most sub-sequence instances one program may flatten into.
pub const MAX_INSTANCES: usize = 100_000;
/// The most EISA blocks (rules over all instances) one program may flatten into.
pub const MAX_BLOCKS: usize = 2_000_000;
/// The deepest nesting of parentheses and predicate calls within one condition.
pub const MAX_DEPTH: usize = 1_000;

/// A sequence called by a rule: its arguments, the call, and the gate that
/// enables it besides the rule's activation (run-time arguments).
type SeqCall<'a> = (&'a SeqDef, tables::SeqArgs<'a>, &'a Action);

/// A value bound to a parameter, with the argument that bound it.
#[derive(Debug, Clone)]
struct Bound {
    value: ArgValue,
    span: Span,
    /// A run-time argument (CONTRACT-2 §6): a numeric or `name` variable of
    /// the caller, whose value the instance reads from [`Env::vars`] under
    /// the parameter's name; `value` is then the variable's name (what the
    /// netlist's [`Instance::args`] record).
    runtime: bool,
}

#[derive(Debug, Clone, Default)]
struct Env<'a> {
    params: &'a [Ident],
    values: Vec<Bound>,
    /// Where this instance or predicate call came from, for error notes.
    context: Option<Context<'a>>,
    /// CONTRACT-2 §6: the rule's variables as this lowering reads them
    /// (first the instance's run-time parameters, under their names), and
    /// the slot each binding atom takes in the combination lowered.
    vars: Vec<(&'a str, tables::VarValue<'a>)>,
    slots: Vec<(&'a Call, u32)>,
}

/// Where an instance or an inlined predicate came from. The note is written
/// only when an error needs it, not once per instance and predicate call.
#[derive(Debug, Clone, Copy)]
enum Context<'a> {
    /// An instance of `seq`, called by `action` of the rule of block `caller`.
    Seq {
        seq: &'a str,
        caller: BlockId,
        action: &'a Action,
    },
    /// A predicate inlined at `call`.
    Pred { pred: &'a str, call: &'a Call },
}

impl<'a> Env<'a> {
    fn var(&self, name: &str) -> Option<&tables::VarValue<'a>> {
        self.vars.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    /// A parameter's compile-time value; `None` for a run-time one, which
    /// reads as a variable ([`Env::var`]).
    fn lookup(&self, name: &str) -> Option<&Bound> {
        self.params
            .iter()
            .position(|p| p.name == name)
            .map(|i| &self.values[i])
            .filter(|b| !b.runtime)
    }

    /// The caller's variable a run-time parameter named `name` is bound to.
    fn runtime_param(&self, name: &str) -> Option<&Bound> {
        self.params
            .iter()
            .position(|p| p.name == name)
            .map(|i| &self.values[i])
            .filter(|b| b.runtime)
    }
}

/// The hashable identity of a leaf with constants (f64 fields by their bits).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Leaf {
    Const(u64),
    Member(InputId, u8, [u64; 4]),
    Cmp(InputId, Compare, u64),
    // The numeric gates of CONTRACT-2 §4, keyed by their bits.
    Num(u64),
    Value(InputId),
    Now,
    Unary(UnaryOp, NodeId),
    Binary(BinaryOp, NodeId, NodeId),
    Compare(NodeId, Compare, NodeId),
    MemberOf(NodeId, u8, [u64; 4]),
    // CONTRACT-2 §5's state.
    Held(RegisterId),
    Age(RegisterId),
    Mem(MemoryId),
    MemValue(MemoryId),
}

/// A membership function as a hashable tag and its breakpoints' bits.
fn mf_key(m: Membership) -> (u8, [u64; 4]) {
    let (tag, p) = match m {
        Membership::Up(a, b) => (0, [a, b, 0.0, 0.0]),
        Membership::Down(a, b) => (1, [a, b, 0.0, 0.0]),
        Membership::Tri(a, b, c) => (2, [a, b, c, 0.0]),
        Membership::Trap(a, b, c, d) => (3, [a, b, c, d]),
    };
    (tag, p.map(f64::to_bits))
}

/// The identity of an operator gate: the operator and its operands (0 for
/// the missing second one). Gates are most of the nodes, so their table
/// holds 16-byte entries: a large program's table outgrows the caches, and
/// every lookup of a new gate misses them.
type GateKey = (u8, NodeId, NodeId);

/// No node yet for this percept.
const NO_NODE: NodeId = NodeId::MAX;

/// One instance being expanded: the sequence, its bindings, the next rule.
struct Frame<'a> {
    seq: &'a SeqDef,
    /// Shared, because every rule of the instance reads it while the
    /// builder is borrowed mutably.
    env: Rc<Env<'a>>,
    instance: u32,
    /// The sequence's name, with `#K` for the K-th call by one rule: the
    /// stem of its blocks' local ids. (Only the local part: a stack of full
    /// ids down a deep chain would hold quadratically many bytes.)
    id_stem: String,
    next_rule: usize,
    enable: NodeId,
    /// `Enable_1` as the caller gives it, before `commit_while` gates it.
    first_enable: NodeId,
    /// The instance's `commit_while` rules: rule index, register, and
    /// `c = T(p, H)`, made before the first rule because every rule's
    /// chain is gated by them.
    commits: Vec<(usize, RegisterId, NodeId)>,
    /// The conditions of `commit_while` rules with tables, lowered with the
    /// commits: rule index, K, and the environment with their bindings.
    early: Vec<(usize, NodeId, Rc<Env<'a>>)>,
    /// CONTRACT-2 §5 with §6: the gate that is 1 when the numeric or `name`
    /// run-time arguments of this instance (or of one calling it) changed
    /// since the tick that last chose the calling rule; its registers'
    /// `fresh` ([`Register::fresh`]).
    fresh: Option<NodeId>,
}

struct Builder<'a> {
    program: &'a Program<'a>,
    text: &'a str,
    nodes: Vec<Node>,
    gates: FxHashMap<GateKey, NodeId>,
    leaves: FxHashMap<Leaf, NodeId>,
    /// The `Percept` node of each input, or [`NO_NODE`].
    percepts: Vec<NodeId>,
    inputs: Vec<Input>,
    input_index: FxHashMap<String, InputId>,
    channels: Vec<Channel>,
    channel_index: FxHashMap<String, ChannelId>,
    instances: Vec<Instance>,
    blocks: Vec<EisaBlock>,
    actions: Vec<ActionOutput>,
    pred_memo: FxHashMap<(&'a str, Vec<MemoArg>), NodeId>,
    registers: Vec<Register>,
    memory: Vec<Memory>,
    memory_index: FxHashMap<&'a str, MemoryId>,
    writes: Vec<MemoryWrite>,
    /// CONTRACT-2 §6: the netlist's tables, chains and selectors, and each
    /// declared table's index among them once a rule reads it.
    tables: Tables,
    table_index: FxHashMap<&'a str, u32>,
    /// Whether the program declares any table: without one, no rule has
    /// variables and none is analysed for them.
    has_tables: bool,
    /// The `fresh` gate of the instance being lowered (see [`Frame`]).
    fresh: Option<NodeId>,
    zero: NodeId,
    one: NodeId,
}

/// Lowers a resolved program; `text` is its source, for rule texts in the netlist.
pub fn lower(program: &Program<'_>, text: &str) -> Result<Netlist, Vec<Diagnostic>> {
    let Size {
        instances: count,
        blocks,
    } = size(program);
    if count > MAX_INSTANCES as u128 {
        let entry = &program.entry.name;
        let shown = if count == u128::MAX {
            "more than 10^38".to_string()
        } else {
            count.to_string()
        };
        return Err(vec![
            Diagnostic::error(format!(
                "the program flattens into {shown} sub-sequence instances, more than the \
                 limit of {MAX_INSTANCES}"
            ))
            .with_code("E0122")
            .with_primary(entry.span.clone(), "expanding from this entry")
            .with_note(
                "every call of a sequence is its own circuit instance, so a sequence called \
                 from two rules of a sequence that is itself called twice is expanded four times",
            )
            .with_help("call the deeply nested sequences from fewer places, or merge their rules"),
        ]);
    }
    // Sized up front: growing the tables and lists of a large program
    // rehashes and copies them, and touches fresh pages each time. A rule
    // makes about six gates (its condition's, `!K`, Quelch, Activate).
    let blocks = blocks.min(MAX_BLOCKS as u128) as usize;
    let mut b = Builder {
        program,
        text,
        nodes: Vec::with_capacity(6 * blocks),
        gates: FxHashMap::with_capacity_and_hasher(6 * blocks, Default::default()),
        leaves: FxHashMap::default(),
        percepts: Vec::new(),
        inputs: Vec::new(),
        input_index: FxHashMap::default(),
        channels: Vec::new(),
        channel_index: FxHashMap::default(),
        instances: Vec::with_capacity(count as usize),
        blocks: Vec::with_capacity(blocks),
        actions: Vec::with_capacity(blocks),
        pred_memo: FxHashMap::default(),
        registers: Vec::new(),
        memory: Vec::new(),
        memory_index: FxHashMap::default(),
        writes: Vec::new(),
        tables: Tables::default(),
        table_index: FxHashMap::default(),
        has_tables: program
            .file
            .items
            .iter()
            .any(|i| matches!(i, Item::Table(_))),
        fresh: None,
        zero: 0,
        one: 0,
    };
    for item in &program.file.items {
        if let Item::Mem(m) = item {
            let (kind, init) = match m.init {
                MemInit::Truth(v) => (InputKind::Truth, if v { 1.0 } else { 0.0 }),
                MemInit::Number(v) => (InputKind::Number, v),
            };
            b.memory_index
                .insert(m.name.name.as_str(), b.memory.len() as MemoryId);
            b.memory.push(Memory {
                name: m.name.name.clone(),
                kind,
                init,
            });
        }
    }
    b.zero = b.push(Node::Const(0.0));
    b.one = b.push(Node::Const(1.0));
    b.expand().map_err(|d| vec![*d])?;
    // The entry's first rule as chosen: its activation, which is K1 itself
    // (folded) unless persistence can keep another rule chosen.
    let goal = b.blocks[0].activate;
    Ok(Netlist {
        format: FORMAT.to_string(),
        version: VERSION,
        entry: program.entry.name.name.clone(),
        inputs: b.inputs,
        nodes: b.nodes,
        instances: b.instances,
        blocks: b.blocks,
        channels: b.channels,
        actions: b.actions,
        goal,
        registers: b.registers,
        memory: b.memory,
        writes: b.writes,
        tables: b.tables,
    })
}

type Res<T> = Result<T, Box<Diagnostic>>;

/// `s` with each run of whitespace made one space, and none at the ends.
fn collapse_ws(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for word in s.split_whitespace() {
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(word);
    }
    out
}

impl<'a> Builder<'a> {
    /// The node `node`, added unless an equal one exists.
    fn push(&mut self, node: Node) -> NodeId {
        let new = self.nodes.len() as NodeId;
        let mut gate = |op: u8, a: NodeId, b: NodeId| *self.gates.entry((op, a, b)).or_insert(new);
        let id = match node {
            Node::Not(a) => gate(0, a, 0),
            Node::Very(a) => gate(1, a, 0),
            Node::Somewhat(a) => gate(2, a, 0),
            Node::And(a, b) => gate(3, a, b),
            Node::Or(a, b) => gate(4, a, b),
            Node::Percept(i) => {
                let slot = &mut self.percepts[i as usize];
                if *slot == NO_NODE {
                    *slot = new;
                }
                *slot
            }
            Node::Const(v) => self.leaf(Leaf::Const(v.to_bits()), new),
            Node::Member(i, m) => {
                let (tag, p) = mf_key(m);
                self.leaf(Leaf::Member(i, tag, p), new)
            }
            Node::Cmp(i, op, t) => self.leaf(Leaf::Cmp(i, op, t.to_bits()), new),
            Node::Num(v) => self.leaf(Leaf::Num(v.to_bits()), new),
            Node::Value(i) => self.leaf(Leaf::Value(i), new),
            Node::Now => self.leaf(Leaf::Now, new),
            Node::Unary(op, a) => self.leaf(Leaf::Unary(op, a), new),
            Node::Binary(op, a, b) => self.leaf(Leaf::Binary(op, a, b), new),
            Node::Compare(a, op, b) => self.leaf(Leaf::Compare(a, op, b), new),
            Node::MemberOf(a, m) => {
                let (tag, p) = mf_key(m);
                self.leaf(Leaf::MemberOf(a, tag, p), new)
            }
            Node::Held(r) => self.leaf(Leaf::Held(r), new),
            Node::Age(r) => self.leaf(Leaf::Age(r), new),
            Node::Mem(m) => self.leaf(Leaf::Mem(m), new),
            Node::MemValue(m) => self.leaf(Leaf::MemValue(m), new),
            // Each chain and selector is its rule's own.
            Node::Chain(_) | Node::Select(_) | Node::Bound(_) => new,
        };
        if id == new {
            self.nodes.push(node);
        }
        id
    }

    fn leaf(&mut self, leaf: Leaf, new: NodeId) -> NodeId {
        *self.leaves.entry(leaf).or_insert(new)
    }

    fn constant(&self, id: NodeId) -> Option<f64> {
        match self.nodes[id as usize] {
            Node::Const(v) if v == 0.0 || v == 1.0 => Some(v),
            _ => None,
        }
    }

    /// Adds a gate, folding what holds in every mode and for every T-norm:
    /// 0 and 1 are fixed points of the crisp cut and identities or
    /// annihilators of every T-norm and S-norm, and `!!x = x`. Fractional
    /// constants are not folded, because crisp mode cuts them first.
    /// Commutative gates order their operands, so `a & b` and `b & a` share.
    fn mk(&mut self, node: Node) -> NodeId {
        match node {
            Node::Not(a) => {
                if let Some(v) = self.constant(a) {
                    return if v == 0.0 { self.one } else { self.zero };
                }
                if let Node::Not(inner) = self.nodes[a as usize] {
                    return inner;
                }
                self.push(node)
            }
            Node::Very(a) | Node::Somewhat(a) if self.constant(a).is_some() => a,
            Node::And(a, b) => match (self.constant(a), self.constant(b)) {
                (Some(0.0), _) | (_, Some(0.0)) => self.zero,
                (Some(_), _) => b,
                (_, Some(_)) => a,
                _ => self.push(Node::And(a.min(b), a.max(b))),
            },
            Node::Or(a, b) => match (self.constant(a), self.constant(b)) {
                (Some(1.0), _) | (_, Some(1.0)) => self.one,
                (Some(_), _) => b,
                (_, Some(_)) => a,
                _ => self.push(Node::Or(a.min(b), a.max(b))),
            },
            Node::Const(0.0) => self.zero,
            Node::Const(1.0) => self.one,
            other => self.push(other),
        }
    }

    /// E0133: a `trc eval` frame's `"time"` key is the tick's time
    /// (CONTRACT-2 §5), so a percept keyed `time` could never be given.
    /// (`time(x)` is keyed `time(x)` and is fine.)
    pub(crate) fn percept_name(
        &self,
        name: &str,
        args: usize,
        span: &Span,
        env: &Env<'_>,
    ) -> Res<()> {
        if name != "time" || args != 0 {
            return Ok(());
        }
        Err(self.with_context(
            Diagnostic::error("a percept may not be named `time`")
                .with_code("E0133")
                .with_primary(span.clone(), "a percept named `time`")
                .with_note(
                    "a `trc eval` frame's \"time\" is the tick's time in seconds \
                     (CONTRACT-2 §5), so no frame could give this percept",
                )
                .with_help(
                    "rename the percept; for the tick's time use `now` in an expression \
                     (`now > 5`)",
                ),
            env,
        ))
    }

    /// The input for a percept. One percept may be read both as a truth
    /// value and as a number (`x & x < 0.5`: the contract forbids neither);
    /// it is then a truth input, since a truth value is also a number and
    /// frames must give it in [0, 1].
    fn input(&mut self, name: &str, args: Vec<ArgValue>, kind: InputKind) -> InputId {
        // Without arguments the key is the name: no string to build for a lookup.
        let k = if args.is_empty() {
            Cow::Borrowed(name)
        } else {
            Cow::Owned(key(name, &args))
        };
        if let Some(&id) = self.input_index.get(k.as_ref()) {
            if kind == InputKind::Truth {
                self.inputs[id as usize].kind = InputKind::Truth;
            }
            return id;
        }
        let id = self.inputs.len() as InputId;
        let k = k.into_owned();
        self.inputs.push(Input {
            key: k.clone(),
            name: name.to_string(),
            args,
            kind,
        });
        self.percepts.push(NO_NODE);
        self.input_index.insert(k, id);
        id
    }

    /// The channel keyed `key`, made by `make` the first time.
    fn channel_with(&mut self, key: String, make: impl FnOnce(String) -> Channel) -> ChannelId {
        if let Some(&id) = self.channel_index.get(&key) {
            return id;
        }
        let id = self.channels.len() as ChannelId;
        self.channels.push(make(key.clone()));
        self.channel_index.insert(key, id);
        id
    }

    /// A compile-time argument (of a sequence, predicate or percept) after
    /// substitution. Resolution has rejected expressions there; one that a
    /// parameter smuggles in cannot exist (parameters bind values).
    fn subst(&self, arg: &Arg, env: &Env<'_>) -> Res<Bound> {
        Ok(match arg {
            Arg::Number(v, span) => Bound {
                value: ArgValue::Number(*v),
                span: span.clone(),
                runtime: false,
            },
            Arg::Name(id) => match env.lookup(&id.name) {
                Some(b) => b.clone(),
                None if env.runtime_param(&id.name).is_some() => {
                    return Err(self.runtime_misuse(id, env));
                }
                None => Bound {
                    value: ArgValue::Name(id.name.clone()),
                    span: id.span.clone(),
                    runtime: false,
                },
            },
            Arg::Expr(e) => {
                return Err(self.with_context(
                    Diagnostic::error("arguments here are numbers or names, not expressions")
                        .with_code("E0125")
                        .with_primary(e.span.clone(), "an expression")
                        .with_help(
                            "parameters are bound when the program is compiled; compute the \
                             value inside, or declare a `num`",
                        ),
                    env,
                ));
            }
        })
    }

    /// Run-time parameter `id` where a compile-time value is needed (a
    /// predicate's or percept's argument).
    fn runtime_misuse(&self, id: &Ident, env: &Env<'_>) -> Box<Diagnostic> {
        let mut d = Diagnostic::error(format!(
            "parameter `{}` is bound at run time, but a compile-time value is needed here",
            id.name
        ))
        .with_code("E0147")
        .with_primary(id.span.clone(), "a run-time value");
        if let Some(v) = env.var(&id.name) {
            d = d.with_secondary(v.at.clone(), "bound here");
        }
        self.with_context(
            d.with_help(
                "predicates and percepts are keyed when the program is compiled; test the \
                 value in the sequence's rules instead",
            ),
            env,
        )
    }

    fn with_context(&self, d: Diagnostic, env: &Env<'_>) -> Box<Diagnostic> {
        Box::new(match env.context {
            Some(Context::Seq {
                seq,
                caller,
                action,
            }) => d.with_note(format!(
                "in sequence `{seq}` called by rule `{}` ({})",
                self.block_id(caller),
                collapse_ws(&self.text[action.span.clone()])
            )),
            Some(Context::Pred { pred, call }) => d.with_note(format!(
                "in predicate `{pred}` used at {}",
                collapse_ws(&self.text[call.span.clone()])
            )),
            None => d,
        })
    }

    /// The full id of a block lowered so far (see [`Netlist::block_id`]).
    fn block_id(&self, block: BlockId) -> String {
        let mut id = String::new();
        let block = &self.blocks[block as usize];
        let _ = write_block_path(&self.instances, &self.blocks, block, &mut id);
        id
    }

    /// A numeric argument: a literal, or a parameter bound to a number.
    /// `what` names it for the error (built only then).
    fn number(&self, arg: &Arg, env: &Env<'_>, what: impl FnOnce() -> String) -> Res<f64> {
        let bound = self.subst(arg, env)?;
        match bound.value {
            ArgValue::Number(v) => Ok(v),
            ArgValue::Name(n) => Err(self.with_context(
                Diagnostic::error(format!(
                    "expected a number for {}, but it is bound to `{n}`",
                    what()
                ))
                .with_code("E0117")
                .with_primary(arg.span(), "needs a number")
                .with_secondary(bound.span, "bound here")
                .with_help("pass a number for this parameter"),
                env,
            )),
        }
    }

    fn expand(&mut self) -> Res<()> {
        let entry = self.program.entry;
        let mut stack = vec![self.new_frame(entry, Env::default(), None, entry.name.name.clone())];
        while let Some(frame) = stack.last_mut() {
            self.fresh = frame.fresh;
            if frame.next_rule == 0 {
                let (seq, env) = (frame.seq, Rc::clone(&frame.env));
                let mut enable = frame.enable;
                let mut commits = Vec::new();
                let mut early = Vec::new();
                for (i, rule) in seq.rules.iter().enumerate() {
                    let Some(p) = rule
                        .persistence
                        .as_ref()
                        .filter(|p| p.hold.as_ref().is_some_and(|h| h.commit))
                    else {
                        continue;
                    };
                    let r = self.register();
                    // A rule with variables holds under its own binding: its
                    // condition is lowered first, for the selectors.
                    // CONTRACT-2 §5.3: with a held binding, it commits
                    // while its hold holds under that binding.
                    let h = if self.has_tables {
                        let (k, rule_env, held) = self.rule_cond(rule, &env, Some(r))?;
                        early.push((i, k, Rc::clone(&rule_env)));
                        match held {
                            Some(h) => h,
                            None => self.hold(p, &rule_env, r)?,
                        }
                    } else {
                        self.hold(p, &env, r)?
                    };
                    let held = self.held(r);
                    let c = self.mk(Node::And(held, h));
                    let not_c = self.mk(Node::Not(c));
                    enable = self.mk(Node::And(enable, not_c));
                    commits.push((i, r, c));
                }
                let frame = stack.last_mut().expect("the frame");
                frame.enable = enable;
                frame.commits = commits;
                frame.early = early;
            }
            let frame = stack.last_mut().expect("the frame");
            let Some(rule) = frame.seq.rules.get(frame.next_rule) else {
                stack.pop();
                continue;
            };
            frame.next_rule += 1;
            let n = frame.next_rule;
            let enable = frame.enable;
            let instance = frame.instance;
            let id = format!("{}.{n}", frame.id_stem);
            let env = Rc::clone(&frame.env);

            let first_enable = frame.first_enable;
            let commit = frame.commits.iter().find(|c| c.0 == n - 1).copied();

            let early = frame
                .early
                .iter()
                .find(|e| e.0 == n - 1)
                .map(|e| (e.1, Rc::clone(&e.2), Some(e.1)));
            // A rule with persistence and variables holds its binding in
            // its register (CONTRACT-2 §5.3), which it needs before its
            // condition is lowered. (Without tables no register is made
            // before the condition, so other programs' numbering stays.)
            let early_register =
                (self.has_tables && commit.is_none() && rule.persistence.is_some())
                    .then(|| self.register());
            let (k, env, held) = match early {
                Some(done) => done,
                None if self.has_tables => self.rule_cond(rule, &env, early_register)?,
                None => (self.cond(&rule.cond, &env, 0)?, env, None),
            };
            let held = held.is_some();
            if self.blocks.len() >= MAX_BLOCKS {
                return Err(Box::new(limit_error("rules", MAX_BLOCKS, &rule.span)));
            }
            let block = self.blocks.len() as BlockId;
            let register = match commit {
                Some((_, r, _)) => Some(r),
                None if early_register.is_some() => early_register,
                None if keeps_state(self.program, rule) => Some(self.register()),
                None => None,
            };
            // CONTRACT-2 §5: `or_while`/`min_time` make the effective
            // condition K' = S(K, T(p, H)); `commit_while` keeps K and adds
            // T(Enable_1, c) to the activation (the chain is gated by ¬c).
            let k = match (&rule.persistence, register, commit) {
                // `rule_cond` made K' with the held binding.
                _ if held => k,
                (Some(p), Some(r), None) => {
                    let h = self.hold(p, &env, r)?;
                    let held = self.held(r);
                    let kept = self.mk(Node::And(held, h));
                    self.mk(Node::Or(k, kept))
                }
                _ => k,
            };
            let not_k = self.mk(Node::Not(k));
            let quelch = self.mk(Node::And(enable, not_k));
            let mut activate = self.mk(Node::And(enable, k));
            if let Some((_, _, c)) = commit {
                let committed = self.mk(Node::And(first_enable, c));
                activate = self.mk(Node::Or(activate, committed));
            }
            if let Some(top) = stack.last_mut() {
                top.enable = quelch;
            }
            if let Some(r) = register {
                self.registers[r as usize].block = block;
            }
            let (action_text, calls) = self.actions_of(rule, &env, block, register)?;
            self.blocks.push(EisaBlock {
                id,
                instance,
                enable,
                input: k,
                quelch,
                activate,
                // Left of `->` as written, persistence included
                // (`seen commit_while near`): a held rule's label and notes
                // show what holds it.
                condition: collapse_ws(
                    &self.text[rule.cond.span.start
                        ..rule
                            .persistence
                            .as_ref()
                            .map_or(rule.cond.span.end, |p| p.span.end)],
                ),
                action: action_text,
                span: (rule.span.start, rule.span.end),
                register,
            });
            self.instances[instance as usize].blocks.push(block);

            // Sub-sequence instances are expanded before the next rule, so
            // blocks come in depth-first rule order; pushed in reverse so the
            // first call is expanded first.
            let mut frames = Vec::with_capacity(calls.len());
            let mut seen: HashMap<&str, usize> = HashMap::new();
            let mut caller_register = register;
            for (seq, (args, vars, when), action) in calls {
                // CONTRACT-2 §5, "Instances": a call whose numeric or `name`
                // run-time arguments differ from the previous tick's is a
                // new instance. The calling rule holds each argument's value
                // of the last tick that chose it (a held value of its
                // register, made for this if it has none), and the callee's
                // registers are `fresh` when one differs (or when the
                // caller's own instance is).
                let fresh = if !vars.is_empty() && self.state_within(seq).is_some() {
                    let r = match caller_register {
                        Some(r) => r,
                        None => {
                            let r = self.register();
                            self.registers[r as usize].block = block;
                            self.blocks[block as usize].register = Some(r);
                            caller_register = Some(r);
                            r
                        }
                    };
                    let mut changed = self.fresh;
                    for (_, v) in &vars {
                        let value = self.gate(v.num);
                        let k = self.tables.held.len() as u32;
                        self.tables.held.push(HeldValue { register: r, value });
                        let before = self.push(Node::Bound(k));
                        let differs = self.mk(Node::Compare(value, Compare::Ne, before));
                        changed = Some(match changed {
                            Some(c) => self.mk(Node::Or(c, differs)),
                            None => differs,
                        });
                    }
                    changed
                } else {
                    self.fresh
                };
                let count = seen.entry(seq.name.name.as_str()).or_insert(0);
                *count += 1;
                let segment = if *count == 1 {
                    seq.name.name.clone()
                } else {
                    format!("{}#{count}", seq.name.name)
                };
                let child_env = Env {
                    params: &seq.params,
                    values: args,
                    context: Some(Context::Seq {
                        seq: &seq.name.name,
                        caller: block,
                        action,
                    }),
                    vars,
                    slots: Vec::new(),
                };
                // A call per value of its enumerated run-time arguments
                // (CONTRACT-2 §6) is enabled while they have those values.
                let enable = match when {
                    Some(g) => self.mk(Node::And(activate, g)),
                    None => activate,
                };
                frames.push((seq, child_env, block, segment, enable, fresh));
            }
            for (seq, env, block, stem, enable, fresh) in frames.into_iter().rev() {
                let mut f = self.new_frame(seq, env, Some((block, enable)), stem);
                f.fresh = fresh;
                stack.push(f);
            }
        }
        Ok(())
    }

    /// Starts an instance. (The instance limit was checked, with the exact
    /// count, before expansion began; see [`size`].)
    fn new_frame(
        &mut self,
        seq: &'a SeqDef,
        env: Env<'a>,
        caller: Option<(BlockId, NodeId)>,
        stem: String,
    ) -> Frame<'a> {
        let instance = self.instances.len() as u32;
        let enable = caller.map_or(self.one, |(_, a)| a);
        self.instances.push(Instance {
            seq: seq.name.name.clone(),
            args: env.values.iter().map(|b| b.value.clone()).collect(),
            caller: caller.map(|(b, _)| b),
            enable,
            blocks: Vec::new(),
        });
        Frame {
            seq,
            env: Rc::new(env),
            instance,
            id_stem: stem,
            next_rule: 0,
            enable,
            first_enable: enable,
            commits: Vec::new(),
            early: Vec::new(),
            fresh: self.fresh,
        }
    }

    /// A new register; its block is set when the block is made.
    fn register(&mut self) -> RegisterId {
        self.registers.push(Register {
            block: 0,
            steps: Vec::new(),
            fresh: self.fresh,
        });
        (self.registers.len() - 1) as RegisterId
    }

    /// Register `r`'s `p` as the rule's gates read it: `Held(r)`, or in an
    /// instance whose run-time arguments may change `Held(r) ∧ ¬fresh`, 0 on
    /// the tick they change (a new instance, CONTRACT-2 §5). `fresh` is 0 or
    /// 1, and `T(p, 1)` is `p` for `min` and the product; for Łukasiewicz
    /// it is `max(0, p + 1 − 1)`, which every engine computes alike.
    fn held(&mut self, r: RegisterId) -> NodeId {
        let held = self.mk(Node::Held(r));
        match self.registers[r as usize].fresh {
            Some(f) => {
                let stays = self.mk(Node::Not(f));
                self.mk(Node::And(held, stays))
            }
            None => held,
        }
    }

    /// `H = S(C, [age < D])` of a rule's persistence, a missing part false.
    fn hold(&mut self, p: &'a Persistence, env: &Env<'a>, r: RegisterId) -> Res<NodeId> {
        let c = match &p.hold {
            Some(h) => self.cond(&h.cond, env, 0)?,
            None => self.zero,
        };
        let timed = match &p.min_time {
            Some(d) => {
                let d = self.expr(d, values::Scope::Env(env), 0)?;
                let d = self.gate(d);
                let age = self.mk(Node::Age(r));
                self.mk(Node::Compare(age, Compare::Lt, d))
            }
            None => self.zero,
        };
        Ok(self.mk(Node::Or(c, timed)))
    }

    /// Records a rule's primitive outputs and memory writes and returns its
    /// action text and the sequences it calls, with their bound arguments.
    #[allow(clippy::type_complexity)]
    fn actions_of(
        &mut self,
        rule: &'a trc_syntax::ast::Rule,
        env: &Env<'a>,
        block: BlockId,
        register: Option<RegisterId>,
    ) -> Res<(String, Vec<SeqCall<'a>>)> {
        let steps: Vec<(Option<u32>, &'a [Action])> = match &rule.actions {
            Actions::Nil(_) => return Ok(("nil".to_string(), Vec::new())),
            Actions::List(list) => vec![(None, list.as_slice())],
            Actions::Steps(steps) => {
                let r = register.expect("a timed sequence keeps a register");
                let mut durations = Vec::with_capacity(steps.len());
                for step in steps {
                    durations.push(match &step.duration {
                        Some(d) => {
                            let d = self.expr(d, values::Scope::Env(env), 0)?;
                            Some(self.gate(d))
                        }
                        None => None,
                    });
                }
                self.registers[r as usize].steps = durations;
                steps
                    .iter()
                    .enumerate()
                    .map(|(k, s)| (Some(k as u32), s.actions.as_slice()))
                    .collect()
            }
        };
        let text = match &rule.actions {
            Actions::Steps(list) => {
                let first = list.first().map_or(0, |a| a.span.start);
                let last = list.last().map_or(0, |a| a.span.end);
                format!("[{}]", collapse_ws(&self.text[first..last]))
            }
            _ => {
                let all = rule.actions.calls();
                let first = all.first().map_or(0, |a| a.span.start);
                let last = all.last().map_or(0, |a| a.span.end);
                collapse_ws(&self.text[first..last])
            }
        };
        let mut calls = Vec::new();
        for (step, list) in steps {
            for action in list {
                if let Some(seq) = self.program.seq(&action.name.name) {
                    if step.is_some() {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "sequence `{}` is called in a step of a timed sequence",
                                action.name.name
                            ))
                            .with_code("E0132")
                            .with_primary(action.span.clone(), "a sequence call")
                            .with_note(
                                "a sub-sequence's rules are gates that its calling rule's \
                                 activation enables, while a step is chosen by the rule's \
                                 register after the gates are evaluated (docs/netlist.md, \
                                 \"State\"): no gate says which step is running, so none \
                                 could enable the call in its step only (TeleoR allows it; \
                                 trc does not yet)",
                            )
                            .with_help(
                                "a step's actions are primitive actions and memory writes; \
                                 call the sequence from a rule of its own",
                            ),
                            env,
                        ));
                    }
                    for call in self.seq_calls(seq, action, env)? {
                        calls.push((seq, call, action));
                    }
                    continue;
                }
                if let Some(m) = self.memory_target(action) {
                    let value = match action.name.name.as_str() {
                        "remember" => ActionValue::Const(1.0),
                        "forget" => ActionValue::Const(0.0),
                        _ => match self.arg_num(&action.args[1], values::Scope::Env(env), 0)? {
                            values::Num::Const(v) => ActionValue::Const(v),
                            other => ActionValue::Node(self.gate(other)),
                        },
                    };
                    self.writes.push(MemoryWrite {
                        register: register.expect("a memory write keeps a register"),
                        step,
                        memory: m,
                        value,
                    });
                    continue;
                }
                let from = self.actions.len();
                self.primitive(action, env, block)?;
                let discrete = self
                    .program
                    .action(&action.name.name)
                    .is_some_and(|d| d.discrete.is_some());
                for out in &mut self.actions[from..] {
                    out.step = step;
                    if discrete {
                        out.discrete = Some(from as u32);
                    }
                }
            }
        }
        Ok((text, calls))
    }

    /// The memory a `remember`, `forget` or `set` writes (resolution has
    /// checked its form), or `None` for another action.
    fn memory_target(&self, action: &Action) -> Option<MemoryId> {
        if !matches!(action.name.name.as_str(), "remember" | "forget" | "set") {
            return None;
        }
        match action.args.first() {
            Some(Arg::Name(id)) => self.memory_index.get(id.name.as_str()).copied(),
            _ => None,
        }
    }

    fn cond(&mut self, cond: &'a Cond, env: &Env<'a>, depth: usize) -> Res<NodeId> {
        if depth > MAX_DEPTH {
            return Err(self.with_context(
                Diagnostic::error(format!(
                    "condition nested more than {MAX_DEPTH} levels deep \
                     (parentheses and predicate calls)"
                ))
                .with_code("E0120")
                .with_primary(cond.span.clone(), "too deep")
                .with_help("flatten the chain of predicates"),
                env,
            ));
        }
        Ok(match &cond.kind {
            CondKind::Or(cs) | CondKind::And(cs) => {
                let is_or = matches!(cond.kind, CondKind::Or(_));
                let mut acc = self.cond(&cs[0], env, depth)?;
                for c in &cs[1..] {
                    let x = self.cond(c, env, depth)?;
                    acc = self.mk(if is_or {
                        Node::Or(acc, x)
                    } else {
                        Node::And(acc, x)
                    });
                }
                acc
            }
            CondKind::Prefix { ops, operand } => {
                let mut x = self.cond(operand, env, depth)?;
                for (op, _) in ops.iter().rev() {
                    x = self.mk(match op {
                        PrefixOp::Not => Node::Not(x),
                        PrefixOp::Very => Node::Very(x),
                        PrefixOp::Somewhat => Node::Somewhat(x),
                    });
                }
                x
            }
            CondKind::Paren(inner) => self.cond(inner, env, depth + 1)?,
            CondKind::True => self.one,
            CondKind::False => self.zero,
            CondKind::Constant(v) => self.mk(Node::Const(*v)),
            CondKind::Membership {
                kind,
                value,
                params,
            } => {
                let mut points = [0.0; 4];
                for (i, p) in params.iter().enumerate() {
                    points[i] = self.breakpoint(p, env, depth, || {
                        format!("a breakpoint of `{}`", kind.name())
                    })?;
                }
                let n = kind.arity();
                if points[..n].windows(2).any(|w| w[0] > w[1]) {
                    return Err(self.with_context(
                        Diagnostic::error(format!(
                            "the breakpoints of `{}` must not decrease",
                            kind.name()
                        ))
                        .with_code("E0121")
                        .with_primary(cond.span.clone(), "breakpoints out of order")
                        .with_help(format!(
                            "write them in increasing order; to fall instead of rise use `{}`",
                            if *kind == MfKind::Down { "up" } else { "down" }
                        )),
                        env,
                    ));
                }
                let [a, b, c, d] = points;
                let mf = match kind {
                    MfKind::Up => Membership::Up(a, b),
                    MfKind::Down => Membership::Down(a, b),
                    MfKind::Tri => Membership::Tri(a, b, c),
                    MfKind::Trap => Membership::Trap(a, b, c, d),
                };
                if let Some((lo, hi)) = mf.too_far_apart() {
                    return Err(self.with_context(
                        Diagnostic::error(format!(
                            "the breakpoints {lo:e} and {hi:e} of `{}` are too far apart: their \
                             difference overflows a 64-bit float",
                            kind.name()
                        ))
                        .with_code("E0123")
                        .with_primary(cond.span.clone(), "the degree would be ∞/∞, not a number")
                        .with_help(
                            "neighbouring breakpoints must differ by at most about 1.8e308; \
                             scale the percept down",
                        ),
                        env,
                    ));
                }
                match self.value_num(value, env, depth)? {
                    Num::Const(x) => self.mk(Node::Const(mf.eval(x))),
                    Num::Input(i) => self.mk(Node::Member(i, mf)),
                    Num::Gate(g) => self.mk(Node::MemberOf(g, mf)),
                }
            }
            CondKind::Compare {
                value,
                op,
                threshold,
            } => {
                // An enumerated or `name` variable is compared as a name.
                if let Some(n) = self.var_compare(value, *op, threshold, env)? {
                    return Ok(n);
                }
                let op = match op {
                    CmpOp::Lt => Compare::Lt,
                    CmpOp::Le => Compare::Le,
                    CmpOp::Gt => Compare::Gt,
                    CmpOp::Ge => Compare::Ge,
                    CmpOp::Eq => Compare::Eq,
                    CmpOp::Ne => Compare::Ne,
                };
                let left = self.value_num(value, env, depth)?;
                let right = self.threshold(threshold, env, depth)?;
                let ordered = !matches!(op, Compare::Eq | Compare::Ne);
                match (left, right) {
                    (Num::Const(x), Num::Const(t)) => {
                        if op.holds(x, t) {
                            self.one
                        } else {
                            self.zero
                        }
                    }
                    // Part 1's leaf, which the checker reasons about exactly.
                    (Num::Input(i), Num::Const(t)) if ordered => self.mk(Node::Cmp(i, op, t)),
                    (l, r) => {
                        let (a, b) = (self.gate(l), self.gate(r));
                        self.mk(Node::Compare(a, op, b))
                    }
                }
            }
            CondKind::Call(call) => self.call(call, env, depth)?,
        })
    }

    fn call(&mut self, call: &'a Call, env: &Env<'a>, depth: usize) -> Res<NodeId> {
        // A variable, or a run-time parameter, is a value, not a condition.
        if call.args.is_empty()
            && env.lookup(&call.name.name).is_none()
            && let Some(v) = env.var(&call.name.name)
        {
            let what = if env.runtime_param(&call.name.name).is_some() {
                "parameter"
            } else {
                "variable"
            };
            return Err(self.with_context(
                Diagnostic::error(format!(
                    "{what} `{}` holds a run-time value, which is not a condition",
                    call.name.name
                ))
                .with_code("E0144")
                .with_primary(call.span.clone(), "used as a condition here")
                .with_secondary(v.at.clone(), "bound here")
                .with_help(format!(
                    "compare it: `{} > 0.5`, or `== NAME` for a name",
                    call.name.name
                )),
                env,
            ));
        }
        if let Some(table) = self.program.table(&call.name.name)
            && env.lookup(&call.name.name).is_none()
        {
            return self.table_atom(call, table, env);
        }
        // A parameter stands for what it is bound to: a number is a fuzzy
        // constant, a name is a percept or predicate of that name.
        let (name, args, from_param) = match env.lookup(&call.name.name) {
            Some(bound) => match &bound.value {
                ArgValue::Number(v) => {
                    if !(0.0..=1.0).contains(v) {
                        return Err(self.with_context(
                            Diagnostic::error(format!(
                                "parameter `{}` is used as a truth value but is bound to {v}",
                                call.name.name
                            ))
                            .with_code("E0118")
                            .with_primary(call.span.clone(), "a truth value must be in [0, 1]")
                            .with_secondary(bound.span.clone(), "bound here")
                            .with_help("pass a number between 0 and 1, or a percept's name"),
                            env,
                        ));
                    }
                    return Ok(self.mk(Node::Const(*v)));
                }
                ArgValue::Name(n) => (n.as_str(), Vec::new(), Some(bound.span.clone())),
            },
            None => {
                let args = call
                    .args
                    .iter()
                    .map(|a| self.subst(a, env))
                    .collect::<Res<Vec<Bound>>>()?;
                (call.name.name.as_str(), args, None)
            }
        };
        if let Some(&m) = self.memory_index.get(name) {
            if self.memory[m as usize].kind == InputKind::Number {
                return Err(self.with_context(
                    Diagnostic::error(format!("numeric memory `{name}` is used as a condition"))
                        .with_code("E0108")
                        .with_primary(call.span.clone(), "a number, not a truth value")
                        .with_help(format!("compare it: `{name} > 0`")),
                    env,
                ));
            }
            return Ok(self.mk(Node::Mem(m)));
        }
        if let Some(pred) = self.program.pred(name) {
            if pred.params.len() != args.len() {
                // Only reachable through a parameter bound to a predicate's name.
                return Err(self.with_context(
                    Diagnostic::error(format!(
                        "predicate `{name}` takes {} arguments, but is used through a \
                         parameter without any",
                        pred.params.len()
                    ))
                    .with_code("E0103")
                    .with_primary(call.span.clone(), "no arguments here")
                    .with_secondary(from_param.unwrap_or(call.span.clone()), "bound here")
                    .with_help("pass a predicate without parameters, or a percept"),
                    env,
                ));
            }
            let memo_key: Vec<MemoArg> = args
                .iter()
                .map(|b| match &b.value {
                    ArgValue::Number(v) => MemoArg::Number(v.to_bits()),
                    ArgValue::Name(n) => MemoArg::Name(n.clone()),
                })
                .collect();
            let memo_key = (pred.name.name.as_str(), memo_key);
            if let Some(&id) = self.pred_memo.get(&memo_key) {
                return Ok(id);
            }
            let inner = Env {
                params: &pred.params,
                values: args,
                context: Some(Context::Pred {
                    pred: &pred.name.name,
                    call,
                }),
                vars: Vec::new(),
                slots: Vec::new(),
            };
            let id = self.cond(&pred.body, &inner, depth + 1)?;
            self.pred_memo.insert(memo_key, id);
            return Ok(id);
        }
        self.percept_name(name, args.len(), &call.span, env)?;
        let values: Vec<ArgValue> = args.into_iter().map(|b| b.value).collect();
        let input = self.input(name, values, InputKind::Truth);
        Ok(self.mk(Node::Percept(input)))
    }
}

/// Whether a rule needs a register: persistence, a timed sequence, a
/// discrete action or a memory write (both act when the rule becomes chosen).
fn keeps_state(program: &Program<'_>, rule: &trc_syntax::ast::Rule) -> bool {
    rule.persistence.is_some()
        || matches!(rule.actions, Actions::Steps(_))
        || rule.actions.calls().iter().any(|a| {
            matches!(a.name.name.as_str(), "remember" | "forget" | "set")
                || program
                    .action(&a.name.name)
                    .is_some_and(|d| d.discrete.is_some())
        })
}

/// A predicate's argument, as a memo key (numbers by their bits).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum MemoArg {
    Number(u64),
    Name(String),
}

/// How large the flattened program is: its instances and blocks.
#[derive(Debug, Clone, Copy)]
struct Size {
    instances: u128,
    blocks: u128,
}

/// How many instances and blocks the entry flattens into (saturating),
/// computed over the call graph without expanding it: `n(s) = 1 + Σ n(callee)`
/// and `b(s) = rules(s) + Σ b(callee)` over call sites.
fn size(program: &Program<'_>) -> Size {
    let mut memo: HashMap<&str, Size> = HashMap::new();
    fn calls<'p>(program: &Program<'p>, seq: &'p SeqDef) -> Vec<&'p str> {
        let mut out = Vec::new();
        for rule in &seq.rules {
            for a in rule.actions.calls() {
                if program.seq(&a.name.name).is_some() {
                    out.push(a.name.name.as_str());
                }
            }
        }
        out
    }
    // Iterative post-order: resolution has rejected cycles, so this ends.
    let mut stack = vec![program.entry.name.name.as_str()];
    while let Some(&name) = stack.last() {
        if memo.contains_key(name) {
            stack.pop();
            continue;
        }
        let Some(seq) = program.seq(name) else {
            stack.pop();
            continue;
        };
        let callees = calls(program, seq);
        let pending: Vec<&str> = callees
            .iter()
            .copied()
            .filter(|c| !memo.contains_key(c))
            .collect();
        if pending.is_empty() {
            let own = Size {
                instances: 1,
                blocks: seq.rules.len() as u128,
            };
            let total = callees.iter().fold(own, |acc, c| Size {
                instances: acc.instances.saturating_add(memo[c].instances),
                blocks: acc.blocks.saturating_add(memo[c].blocks),
            });
            memo.insert(name, total);
            stack.pop();
        } else {
            stack.extend(pending);
        }
    }
    memo.get(program.entry.name.name.as_str())
        .copied()
        .unwrap_or(Size {
            instances: 1,
            blocks: program.entry.rules.len() as u128,
        })
}

fn limit_error(what: &str, limit: usize, span: &Span) -> Diagnostic {
    Diagnostic::error(format!(
        "the program flattens into more than {limit} {what}"
    ))
    .with_code("E0122")
    .with_primary(span.clone(), "expanding here when the limit was reached")
    .with_note(
        "every call of a sequence is its own circuit instance, so a sequence called from \
         two rules of a sequence that is itself called twice is expanded four times",
    )
    .with_help("call the deeply nested sequences from fewer places, or merge their rules")
}
