//! The flat EISA netlist: what a T-R program compiles to.
//!
//! A netlist is a list of gates ([`Node`]) in topological order (every
//! operand index is smaller than the gate's own), the percept inputs that feed
//! it, one [`EisaBlock`] per rule of every sub-sequence instance, and the
//! action outputs that connect blocks' activations to channels. It knows no
//! world and no syntax: a netlist file is self-contained and can be evaluated
//! by any host. See `docs/netlist.md` for the format with a worked example.

use serde::{Deserialize, Serialize};

/// Index of a gate in [`Netlist::nodes`].
pub type NodeId = u32;
/// Index of an input in [`Netlist::inputs`].
pub type InputId = u32;
/// Index of a block in [`Netlist::blocks`].
pub type BlockId = u32;
/// Index of a channel in [`Netlist::channels`].
pub type ChannelId = u32;

/// The format tag written at the top of every netlist file.
pub const FORMAT: &str = "trc-netlist";
/// Bumped whenever the layout changes incompatibly. Version 2 stores each
/// block's local id (`SEQ.N`) instead of its full path, and drops
/// `Instance::prefix`: the full ids of a deep chain of sub-sequences grew
/// quadratically with its depth. Version 3 adds numeric gates
/// (CONTRACT-2 §4), action values computed by gates, and channel ranges.
/// Version 4 adds CONTRACT-2 §5's state: registers, memory, memory writes,
/// the gates that read them, and timed and discrete action outputs.
/// Version 5 adds CONTRACT-2 §6's tables: their slots' inputs, row chains
/// and selectors ([`Tables`], [`Node::Chain`], [`Node::Select`]); a
/// register's optional `fresh` gate ([`Register::fresh`]) came later in
/// version 5, absent from every netlist that does not need it, so files
/// written before it still read.
pub const VERSION: u32 = 5;

/// Index of a register in [`Netlist::registers`].
pub type RegisterId = u32;
/// Index of a memory register in [`Netlist::memory`].
pub type MemoryId = u32;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Netlist {
    pub format: String,
    pub version: u32,
    /// The entry sequence's name.
    pub entry: String,
    /// Percepts the circuit reads, keyed as `trc eval` keys them: `facing_bar(a)`.
    pub inputs: Vec<Input>,
    /// Gates in topological order.
    pub nodes: Vec<Node>,
    /// One per call site of a sequence, the entry first, in depth-first order.
    pub instances: Vec<Instance>,
    /// One per rule of every instance, in depth-first rule order.
    pub blocks: Vec<EisaBlock>,
    /// Primitive action channels, in order of first use.
    pub channels: Vec<Channel>,
    /// Which block drives which channel with which value, in rule order.
    pub actions: Vec<ActionOutput>,
    /// The entry sequence's first rule as chosen (Nilsson's goal, K1; its
    /// activation when persistence can keep another rule chosen).
    pub goal: NodeId,
    /// CONTRACT-2 §5: one register per rule that keeps state, in the order
    /// lowering made them. Absent (empty) for a stateless program.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub registers: Vec<Register>,
    /// The `mem` declarations, in source order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub memory: Vec<Memory>,
    /// `remember`, `forget` and `set`, in rule order: applied after the
    /// tick's outputs, in this order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub writes: Vec<MemoryWrite>,
    /// CONTRACT-2 §6: the tables the program reads, and the row chains and
    /// selectors of its rules with variables. Absent (empty) without tables.
    #[serde(default, skip_serializing_if = "Tables::is_empty")]
    pub tables: Tables,
}

/// Index of a row chain in [`Tables::chains`].
pub type ChainId = u32;
/// Index of a selector in [`Tables::selectors`].
pub type SelectorId = u32;

/// The most slot combinations one row chain may range over (CONTRACT-2 §6:
/// the product of the `max`es of the atoms that bind new variables).
pub const MAX_COMBINATIONS: usize = 4096;
/// The most rows a table may hold.
pub const MAX_TABLE_ROWS: u32 = 256;

/// CONTRACT-2 §6's elements: tables as fixed-capacity inputs, and the row
/// chains and selectors that pick a rule's binding among their slots.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tables {
    /// The declared tables the circuit reads, in source order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tables: Vec<Table>,
    /// The literal names the program compares `name` fields with: the text
    /// of name `i` has code `i`. A frame's other texts get the codes after
    /// these, in order of first appearance (see [`NameCodes`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub names: Vec<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub chains: Vec<RowChain>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub selectors: Vec<Selector>,
    /// Outputs that act only while a truth gate holds: the channels an
    /// enumerated variable selects among.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gated: Vec<GatedOutput>,
    /// The bound values a rule with persistence keeps from tick to tick
    /// (read by [`Node::Bound`]), one state slot each.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held: Vec<HeldValue>,
}

/// A variable's value that a rule with persistence holds (CONTRACT-2
/// §5.3): at the end of every tick on which the register's block is chosen
/// (activation ≥ 0.5), the slot takes the value of gate `value`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldValue {
    pub register: RegisterId,
    pub value: NodeId,
}

impl Tables {
    pub fn is_empty(&self) -> bool {
        self.tables.is_empty()
            && self.names.is_empty()
            && self.chains.is_empty()
            && self.selectors.is_empty()
            && self.gated.is_empty()
            && self.held.is_empty()
    }
}

/// A `table` declaration as inputs: per slot a presence truth (1 when the
/// frame gives the slot a row) and one number per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub name: String,
    pub fields: Vec<Field>,
    pub max: u32,
    /// Per slot, its presence input (a `Truth` input).
    pub present: Vec<InputId>,
    /// Per slot and field, slot-major, the field's input (a `Number` input).
    pub values: Vec<InputId>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Field {
    pub name: String,
    pub kind: FieldKind,
}

/// How a field's value is a number: itself, the index of its enumerated
/// value, or the code of its text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FieldKind {
    Number,
    Enum(Vec<String>),
    Name,
}

/// The EISA chain over the slot combinations of one condition's atoms that
/// bind new variables, in lexicographic order (the first atom outermost):
/// its [`Node::Chain`] is the maximum of `conds`, and the first combination
/// that reaches it quelches the later ones, which is the pick its
/// selectors read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RowChain {
    /// The table of each binding atom, outermost first; the combination
    /// count is the product of their `max`es. Empty for the choice between
    /// a held binding (first) and a fresh one.
    pub atoms: Vec<u32>,
    /// The condition under each combination.
    pub conds: Vec<NodeId>,
}

/// A bound value: `values[c]` for the combination `c` its chain picked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selector {
    /// The variable it binds, as the program names it (for diagrams).
    pub name: String,
    pub chain: ChainId,
    pub values: Vec<NodeId>,
}

/// An action output that contributes only while `when` (a truth gate, 0
/// or 1) is 1: an enumerated variable selecting the output's channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatedOutput {
    pub output: u32,
    pub when: NodeId,
}

/// The codes of a frame's free text (`name` fields, CONTRACT-2 §6): the
/// program's literal names are `0..names.len()`, any other text gets the
/// next code on its first appearance, and keeps it for the whole run, so
/// that equal texts are equal numbers on every tick and a literal compares
/// equal only to its own text.
#[derive(Debug, Clone, Default)]
pub struct NameCodes {
    others: std::collections::HashMap<String, u32>,
}

impl NameCodes {
    /// The code of `text`. Allocates only when `text` is new to the run
    /// (a text seen before is looked up, not copied), so a host that reads
    /// the same texts every tick allocates nothing after the first.
    pub fn code(&mut self, tables: &Tables, text: &str) -> f64 {
        if let Some(i) = tables.names.iter().position(|n| n == text) {
            return i as f64;
        }
        if let Some(&code) = self.others.get(text) {
            return f64::from(code);
        }
        let next = (tables.names.len() + self.others.len()) as u32;
        self.others.insert(text.to_string(), next);
        f64::from(next)
    }

    /// The text that has `code`, if any: for showing a `name` field's value
    /// as its text. Allocates nothing.
    pub fn text<'a>(&'a self, tables: &'a Tables, code: f64) -> Option<&'a str> {
        if let Some(name) = tables.names.get(code as usize).filter(|_| code >= 0.0) {
            return Some(name);
        }
        self.others
            .iter()
            .find(|&(_, &c)| f64::from(c) == code)
            .map(|(t, _)| t.as_str())
    }
}

/// One cell of a table row as a host gives it: a number, or a text (an
/// enumerated value's name, or a `name` field's free text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<'a> {
    Number(f64),
    Text(&'a str),
}

impl Field {
    /// The number the circuit reads for `cell` in this field: the number
    /// itself, the index of an enumerated value, or a free text's code.
    /// `None` when the cell does not fit: a text in a numeric field, a
    /// number in another, a value not in the enumeration, a number that is
    /// not finite. Shared by every host (`trc eval`'s frames, `trc run`'s
    /// world) so that they code rows alike.
    pub fn code(&self, cell: Cell<'_>, tables: &Tables, names: &mut NameCodes) -> Option<f64> {
        match (&self.kind, cell) {
            (FieldKind::Number, Cell::Number(x)) => Some(x).filter(|x| x.is_finite()),
            (FieldKind::Enum(values), Cell::Text(s)) => {
                values.iter().position(|v| v == s).map(|i| i as f64)
            }
            (FieldKind::Name, Cell::Text(s)) => Some(names.code(tables, s)),
            _ => None,
        }
    }
}

impl Table {
    /// The input of field `field` in slot `slot`.
    pub fn field_input(&self, slot: usize, field: usize) -> usize {
        self.values[slot * self.fields.len() + field] as usize
    }

    /// Empties slot `slot` of `values` (one per netlist input): presence 0
    /// and every field 0, as CONTRACT-2 §6 reads a slot with no row.
    pub fn clear_slot(&self, slot: usize, values: &mut [f64]) {
        values[self.present[slot] as usize] = 0.0;
        for f in 0..self.fields.len() {
            values[self.field_input(slot, f)] = 0.0;
        }
    }
}

/// What one rule keeps from tick to tick (CONTRACT-2 §5): its activation on
/// the previous tick (`p`, read by [`Node::Held`]), the time its current
/// stretch of `p ≥ 0.5` began (read as an age by [`Node::Age`]), and for a
/// timed action sequence the current step and the time it began (read by
/// the outputs and writes of each step). Updated at the end of every tick from the block's
/// activation; see `docs/netlist.md` for the order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Register {
    pub block: BlockId,
    /// The gates of a timed sequence's step durations (seconds), in step
    /// order; `None` for a last step that persists. Empty for a rule
    /// without a sequence.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub steps: Vec<Option<NodeId>>,
    /// CONTRACT-2 §5 with §6: in an instance called with numeric or `name`
    /// run-time arguments, a truth gate (0 or 1) that is 1 on a tick whose
    /// arguments differ from those of the last tick that chose the calling
    /// rule. The instance is then a new one: the register starts the tick
    /// as an inactive instance's (its `p` read as `Held ∧ ¬fresh`, and
    /// steps 2 to 7 run on it reset). `None` elsewhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fresh: Option<NodeId>,
}

/// A `mem` declaration: a register that lasts for the whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Memory {
    pub name: String,
    /// `Truth` (read by [`Node::Mem`]) or `Number` (read by [`Node::MemValue`]).
    pub kind: InputKind,
    /// The value before the first tick: 0 or 1 for a truth register.
    pub init: f64,
}

/// `remember(m)` (value 1), `forget(m)` (0) or `set(m, expr)`: written once,
/// on the tick its rule becomes chosen or its step starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryWrite {
    /// The register of the writing rule.
    pub register: RegisterId,
    /// The step of its sequence it belongs to, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<u32>,
    pub memory: MemoryId,
    /// The value written; a non-finite one leaves the memory as it was.
    pub value: ActionValue,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum InputKind {
    /// A truth value in [0, 1]; cut in crisp mode.
    Truth,
    /// Any finite number, read by membership functions and comparisons.
    Number,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    /// Name and arguments after parameter substitution, without spaces.
    pub key: String,
    pub name: String,
    pub args: Vec<ArgValue>,
    pub kind: InputKind,
}

/// A literal argument after substitution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ArgValue {
    Number(f64),
    Name(String),
}

impl std::fmt::Display for ArgValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArgValue::Number(v) => write!(f, "{v}"),
            ArgValue::Name(n) => f.write_str(n),
        }
    }
}

/// `name` or `name(a,b)`: how percepts and channels are keyed.
pub fn key(name: &str, args: &[ArgValue]) -> String {
    if args.is_empty() {
        return name.to_string();
    }
    let parts: Vec<String> = args.iter().map(ToString::to_string).collect();
    format!("{name}({})", parts.join(","))
}

/// A membership function with its breakpoints (non-decreasing).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Membership {
    Up(f64, f64),
    Down(f64, f64),
    Tri(f64, f64, f64),
    Trap(f64, f64, f64, f64),
}

impl Membership {
    /// The breakpoints, in order, padded with zeros, and how many there are.
    pub fn breakpoints(self) -> ([f64; 4], usize) {
        match self {
            Membership::Up(a, b) | Membership::Down(a, b) => ([a, b, 0.0, 0.0], 2),
            Membership::Tri(a, b, c) => ([a, b, c, 0.0], 3),
            Membership::Trap(a, b, c, d) => ([a, b, c, d], 4),
        }
    }

    /// Two neighbouring breakpoints whose difference overflows to infinity,
    /// if any. [`Self::eval`] divides by these differences: with one
    /// infinite, `(x - a) / (b - a)` can be ∞/∞, NaN. With all of them
    /// finite, `0 <= x - a <= b - a` holds after rounding too, so every
    /// degree is in [0, 1].
    pub fn too_far_apart(self) -> Option<(f64, f64)> {
        let (p, n) = self.breakpoints();
        p[..n]
            .windows(2)
            .find(|w| (w[1] - w[0]).is_infinite())
            .map(|w| (w[0], w[1]))
    }

    /// The degree of membership of `x`, in [0, 1].
    #[inline]
    pub fn eval(self, x: f64) -> f64 {
        fn rise(x: f64, a: f64, b: f64) -> f64 {
            if x <= a {
                0.0
            } else if x >= b {
                1.0
            } else {
                (x - a) / (b - a)
            }
        }
        match self {
            Membership::Up(a, b) => rise(x, a, b),
            Membership::Down(a, b) => 1.0 - rise(x, a, b),
            Membership::Tri(a, b, c) => {
                if x == b {
                    1.0
                } else if x < b {
                    rise(x, a, b)
                } else {
                    1.0 - rise(x, b, c)
                }
            }
            Membership::Trap(a, b, c, d) => {
                if (b..=c).contains(&x) {
                    1.0
                } else if x < b {
                    rise(x, a, b)
                } else {
                    1.0 - rise(x, c, d)
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Compare {
    Lt,
    Le,
    Gt,
    Ge,
    /// `==`; only in [`Node::Compare`].
    Eq,
    /// `!=`; only in [`Node::Compare`]. False when either side is NaN, like
    /// every comparison (CONTRACT-2 §4), unlike IEEE's `!=`.
    Ne,
}

impl Compare {
    /// Whether `a op b` holds; false whenever either is NaN.
    #[inline]
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Compare::Lt => a < b,
            Compare::Le => a <= b,
            Compare::Gt => a > b,
            Compare::Ge => a >= b,
            Compare::Eq => a == b,
            // Not `a != b`, which is true when either is NaN.
            #[allow(clippy::double_comparisons)]
            Compare::Ne => a < b || a > b,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Compare::Lt => "<",
            Compare::Le => "<=",
            Compare::Gt => ">",
            Compare::Ge => ">=",
            Compare::Eq => "==",
            Compare::Ne => "!=",
        }
    }
}

/// A numeric operation of one operand (CONTRACT-2 §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum UnaryOp {
    Neg,
    Abs,
    Sqrt,
    Sin,
    Cos,
}

/// A numeric operation of two operands (CONTRACT-2 §4). `min` of more than
/// two operands is a chain of `Min`s, left to right, as `clamp` is a `Max`
/// then a `Min`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
    Atan2,
    Hypot,
}

/// The arithmetic of the numeric gates, the one definition every engine and
/// the compiler's constant folding share, so that all of them produce the
/// same bits: IEEE double, each operation rounded once (no fused
/// multiply-add), `sin`, `cos`, `atan2` and `hypot` from the `libm` crate
/// (not the platform's C library, which differs between machines), `min` and
/// `max` as IEEE 754-2019 `minimum`/`maximum` (NaN if either operand is NaN,
/// and −0 < +0), which is also Cranelift's `fmin`/`fmax`.
impl UnaryOp {
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            UnaryOp::Neg => -x,
            UnaryOp::Abs => x.abs(),
            UnaryOp::Sqrt => x.sqrt(),
            UnaryOp::Sin => libm::sin(x),
            UnaryOp::Cos => libm::cos(x),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            UnaryOp::Neg => "-",
            UnaryOp::Abs => "abs",
            UnaryOp::Sqrt => "sqrt",
            UnaryOp::Sin => "sin",
            UnaryOp::Cos => "cos",
        }
    }
}

impl BinaryOp {
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinaryOp::Add => a + b,
            BinaryOp::Sub => a - b,
            BinaryOp::Mul => a * b,
            BinaryOp::Div => a / b,
            BinaryOp::Min => minimum(a, b),
            BinaryOp::Max => maximum(a, b),
            BinaryOp::Atan2 => libm::atan2(a, b),
            BinaryOp::Hypot => libm::hypot(a, b),
        }
    }

    /// The operator (`+`) or function name (`min`).
    pub fn name(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Min => "min",
            BinaryOp::Max => "max",
            BinaryOp::Atan2 => "atan2",
            BinaryOp::Hypot => "hypot",
        }
    }

    /// Written between its operands (`a + b`), not as a call (`min(a, b)`).
    pub fn infix(self) -> bool {
        matches!(
            self,
            BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div
        )
    }
}

/// IEEE 754-2019 `minimum`: NaN if either is NaN, else the smaller, −0
/// below +0. (`f64::min` returns the other operand on NaN.)
#[inline]
pub fn minimum(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else if b < a {
        b
    } else if a == b {
        // Equal: ±0 against each other, or the same number.
        if a.is_sign_negative() { a } else { b }
    } else {
        f64::NAN
    }
}

/// IEEE 754-2019 `maximum`: NaN if either is NaN, else the larger, +0 above −0.
#[inline]
pub fn maximum(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else if b > a {
        b
    } else if a == b {
        if a.is_sign_negative() { b } else { a }
    } else {
        f64::NAN
    }
}

/// Whether a gate computes a truth value in [0, 1] or a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeKind {
    Truth,
    Number,
}

/// One gate. Leaves (`Const`, `Percept`, `Member`, `MemberOf`) are the truth
/// values "entering the circuit" that crisp mode cuts; `Cmp` and `Compare`
/// are already 0 or 1. The numeric gates (`Num`, `Value`, `Now`, `Unary`,
/// `Binary`) compute numbers, never cut, which only `Compare`, `MemberOf` and
/// action values read. [`Node::kind`] says which a gate computes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Node {
    /// A fuzzy constant strictly between 0 and 1, or 0/1 when nothing folds it.
    Const(f64),
    /// A truth percept.
    Percept(InputId),
    /// A membership function of a numeric percept.
    Member(InputId, Membership),
    /// A comparison of a numeric percept with a threshold.
    Cmp(InputId, Compare, f64),
    /// Zadeh negation, 1 − x.
    Not(NodeId),
    /// `very x` = x².
    Very(NodeId),
    /// `somewhat x` = √x.
    Somewhat(NodeId),
    /// The T-norm of two gates.
    And(NodeId, NodeId),
    /// The S-norm of two gates.
    Or(NodeId, NodeId),
    /// A numeric constant (finite; −0 is kept, it is a different number's sign).
    Num(f64),
    /// The value of a percept as a number, uncut.
    Value(InputId),
    /// The tick's time in seconds (`now`).
    Now,
    /// A numeric operation of one numeric gate.
    Unary(UnaryOp, NodeId),
    /// A numeric operation of two numeric gates.
    Binary(BinaryOp, NodeId, NodeId),
    /// A comparison of two numeric gates: 1 or 0 (0 when either is NaN).
    Compare(NodeId, Compare, NodeId),
    /// A membership function of a numeric gate (0 for NaN); cut in crisp
    /// mode like `Member`.
    MemberOf(NodeId, Membership),
    /// A register's `p`: its block's activation on the previous tick.
    Held(RegisterId),
    /// `now − start` of a register's current stretch; NaN outside one, so
    /// that `age < D` is false.
    Age(RegisterId),
    /// A truth memory register, as read this tick.
    Mem(MemoryId),
    /// A numeric memory register, as read this tick.
    MemValue(MemoryId),
    /// CONTRACT-2 §6: the maximum of a row chain's conditions, which also
    /// picks the first combination that reaches it (see [`RowChain`]).
    Chain(ChainId),
    /// CONTRACT-2 §6: the value a selector's chain picked.
    Select(SelectorId),
    /// CONTRACT-2 §5 with §6: a held binding's value, as the last tick that
    /// chose its rule left it (NaN before that).
    Bound(u32),
}

impl Node {
    /// The gates this one reads.
    pub fn operands(&self) -> impl Iterator<Item = NodeId> {
        let (a, b) = match *self {
            Node::Not(a)
            | Node::Very(a)
            | Node::Somewhat(a)
            | Node::Unary(_, a)
            | Node::MemberOf(a, _) => (Some(a), None),
            Node::And(a, b) | Node::Or(a, b) | Node::Binary(_, a, b) | Node::Compare(a, _, b) => {
                (Some(a), Some(b))
            }
            Node::Const(_)
            | Node::Percept(_)
            | Node::Member(..)
            | Node::Cmp(..)
            | Node::Num(_)
            | Node::Value(_)
            | Node::Now
            | Node::Held(_)
            | Node::Age(_)
            | Node::Mem(_)
            | Node::MemValue(_)
            | Node::Chain(_)
            | Node::Select(_)
            | Node::Bound(_) => (None, None),
        };
        a.into_iter().chain(b)
    }

    /// Whether the gate computes a truth value or a number.
    pub fn kind(&self) -> NodeKind {
        match self {
            Node::Num(_)
            | Node::Value(_)
            | Node::Now
            | Node::Unary(..)
            | Node::Binary(..)
            | Node::Age(_)
            | Node::MemValue(_)
            | Node::Select(_)
            | Node::Bound(_) => NodeKind::Number,
            _ => NodeKind::Truth,
        }
    }

    /// Whether the gate reads CONTRACT-2 §5's state.
    pub fn is_stateful(&self) -> bool {
        matches!(
            self,
            Node::Held(_) | Node::Age(_) | Node::Mem(_) | Node::MemValue(_) | Node::Bound(_)
        )
    }

    /// The kind each operand must have.
    fn operand_kind(&self) -> NodeKind {
        match self {
            Node::Unary(..) | Node::Binary(..) | Node::Compare(..) | Node::MemberOf(..) => {
                NodeKind::Number
            }
            _ => NodeKind::Truth,
        }
    }

    /// Whether the gate is numeric, or reads a numeric gate: what a netlist
    /// without CONTRACT-2 §4's expressions never holds.
    pub fn is_arithmetic(&self) -> bool {
        self.kind() == NodeKind::Number || self.operand_kind() == NodeKind::Number
    }

    fn input(&self) -> Option<InputId> {
        match *self {
            Node::Percept(i) | Node::Member(i, _) | Node::Cmp(i, _, _) | Node::Value(i) => Some(i),
            _ => None,
        }
    }
}

/// One call site of a sequence: the entry, or a sub-sequence under a rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    pub seq: String,
    /// The arguments bound to the sequence's parameters: for a numeric or
    /// `name` run-time argument (CONTRACT-2 §6), the caller's variable's
    /// name, whose value the instance's gates read through its selector.
    pub args: Vec<ArgValue>,
    /// The block whose activation enables this instance; `None` for the entry.
    pub caller: Option<BlockId>,
    /// `Enable_1`: the caller's activation, or the constant 1.
    pub enable: NodeId,
    /// Its blocks, one per rule, in rule order.
    pub blocks: Vec<BlockId>,
}

/// One rule as an EISA block: Enable, Input -> Quelch, Activate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EisaBlock {
    /// The rule's id within its instance: `SEQ.N`, or `SEQ#K.N` for the K-th
    /// call of one sequence by the same rule. The contract's id prefixes it
    /// with the caller's id and `/`: see [`Netlist::block_id`].
    pub id: String,
    pub instance: u32,
    /// The gate carrying `Enable_i` (the previous block's Quelch).
    pub enable: NodeId,
    /// The rule's condition K_i.
    pub input: NodeId,
    /// `T(Enable_i, !K_i)`, which enables the next block.
    pub quelch: NodeId,
    /// `T(Enable_i, K_i)`, which drives the rule's actions.
    pub activate: NodeId,
    /// The rule's condition and action as written, for diagrams and traces.
    pub condition: String,
    pub action: String,
    /// Byte range of the rule in the source, `[start, end)`.
    pub span: (usize, usize),
    /// The rule's register, when it keeps state (CONTRACT-2 §5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub register: Option<RegisterId>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// The channel's key (CONTRACT-2 §4): the action's name, its enumerated
    /// or literal name arguments in parentheses, and `.ARG` when it has more
    /// than one numeric argument: `move`, `turn(left)`, `drive.left`.
    pub key: String,
    /// The range the blended command is clamped to: [−1, 1] for an
    /// undeclared action (by the `sum` blend only, as in part 1), the
    /// declared range for a declared argument (by every blend), ±`f64::MAX`
    /// for a declared argument without one.
    pub lo: f64,
    pub hi: f64,
    /// Declared by an `action` declaration.
    pub declared: bool,
}

impl Channel {
    /// An undeclared action's channel: part 1's [−1, 1] under `sum`.
    pub fn undeclared(key: String) -> Channel {
        Channel {
            key,
            lo: -1.0,
            hi: 1.0,
            declared: false,
        }
    }
}

/// What an action output multiplies its block's activation by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ActionValue {
    /// A literal (or folded) value, finite.
    Const(f64),
    /// A numeric gate's value this tick. NaN or ±∞ from an active rule is a
    /// fault: the rule contributes 0 (CONTRACT-2 §4).
    Node(NodeId),
}

impl ActionValue {
    /// The literal value; `None` for a computed one.
    pub fn constant(self) -> Option<f64> {
        match self {
            ActionValue::Const(v) => Some(v),
            ActionValue::Node(_) => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionOutput {
    pub block: BlockId,
    pub channel: ChannelId,
    /// The action's numeric argument (default 1); the contribution is `A·value`.
    pub value: ActionValue,
    /// A step of a timed sequence: the output acts only while its block's
    /// register is at this step (CONTRACT-2 §5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<u32>,
    /// A discrete action's output: the index of the first output of the
    /// same action call (the outputs of one call fire together). It
    /// contributes its value unscaled, on the tick its rule becomes chosen
    /// or its step starts, or its call's values change; else nothing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discrete: Option<u32>,
}

impl Netlist {
    pub fn to_ron(&self) -> String {
        let mut out = Vec::new();
        self.write_ron(&mut out).expect("a netlist serialises");
        String::from_utf8(out).expect("RON is UTF-8")
    }

    pub fn to_json(&self) -> String {
        let mut out = Vec::new();
        self.write_json(&mut out).expect("a netlist serialises");
        String::from_utf8(out).expect("JSON is UTF-8")
    }

    /// Writes [`Self::to_ron`]'s text to `out` as it is produced: a
    /// 100 000-rule netlist is ~50 MB of text, not worth holding.
    pub fn write_ron(&self, out: impl std::io::Write) -> std::io::Result<()> {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(2)
            .struct_names(false)
            .separate_tuple_members(false)
            .compact_arrays(false);
        let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
        ron::Options::default()
            .to_io_writer_pretty(&mut out, self, config)
            .map_err(std::io::Error::other)?;
        std::io::Write::write_all(&mut out, b"\n")?;
        std::io::Write::flush(&mut out)
    }

    /// Writes [`Self::to_json`]'s text to `out` as it is produced.
    pub fn write_json(&self, out: impl std::io::Write) -> std::io::Result<()> {
        let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
        serde_json::to_writer_pretty(&mut out, self).map_err(std::io::Error::other)?;
        std::io::Write::write_all(&mut out, b"\n")?;
        std::io::Write::flush(&mut out)
    }

    /// Reads a netlist written by `trc compile` in either format, and checks
    /// that it is well formed (a hand-edited file must not crash the evaluator).
    /// A file that does not validate is located at the element that fails.
    pub fn from_text(text: &str) -> Result<Netlist, NetlistError> {
        let trimmed = text.trim_start();
        let json = trimmed.starts_with('{');
        let parsed: Result<Netlist, NetlistError> = if json {
            serde_json::from_str(text).map_err(|e| NetlistError {
                line: e.line(),
                column: e.column(),
                message: e.to_string(),
            })
        } else {
            ron::from_str(text).map_err(|e| NetlistError {
                line: e.span.start.line,
                column: e.span.start.col,
                message: e.code.to_string(),
            })
        };
        let located = |invalid: Invalid| {
            let (line, column) = crate::locate::line_col(text, &invalid.at).unwrap_or((1, 1));
            NetlistError {
                line,
                column,
                message: invalid.message,
            }
        };
        let netlist = match parsed {
            Ok(netlist) => netlist,
            // A netlist of another format or version has other fields, so it
            // fails to parse; its header says why, which is the useful error.
            Err(e) => {
                return Err(match Header::read(text, json).map(|h| h.check()) {
                    Some(Err(invalid)) => located(invalid),
                    _ => e,
                });
            }
        };
        netlist.validate().map_err(located)?;
        Ok(netlist)
    }

    /// Checks the structural invariants every evaluator relies on, and names
    /// the element that breaks one.
    pub fn validate(&self) -> Result<(), Invalid> {
        Header {
            format: self.format.clone(),
            version: self.version,
        }
        .check()?;
        let n = self.nodes.len() as u64;
        for (i, node) in self.nodes.iter().enumerate() {
            let bad = |message: String| {
                Err(Invalid::new(
                    message,
                    &[Step::Field("nodes"), Step::Index(i)],
                ))
            };
            if let Some(op) = node.operands().find(|&op| op as usize >= i) {
                return bad(format!(
                    "node {i} reads node {op}, which does not come before it"
                ));
            }
            let want = node.operand_kind();
            if let Some(op) = node
                .operands()
                .find(|&op| self.nodes[op as usize].kind() != want)
            {
                let what = match want {
                    NodeKind::Truth => "a truth value",
                    NodeKind::Number => "a number",
                };
                return bad(format!(
                    "node {i} reads node {op} as {what}, which it does not compute"
                ));
            }
            if let Some(input) = node.input() {
                let Some(read) = self.inputs.get(input as usize) else {
                    return bad(format!(
                        "node {i} reads input {input}, which does not exist"
                    ));
                };
                // A truth percept must be given in [0, 1]; a `Number` input
                // may be any finite number, which no gate may take as a
                // truth value. (Membership functions and comparisons read
                // either kind: a percept read both ways is one `Truth` input.)
                if matches!(node, Node::Percept(_)) && read.kind != InputKind::Truth {
                    return bad(format!(
                        "node {i} reads input {input} (`{}`) as a truth value, but it is a \
                         `{:?}` input",
                        read.key, read.kind
                    ));
                }
            }
            let invalid = match *node {
                Node::Const(v) if !(0.0..=1.0).contains(&v) => {
                    Some(format!("is the constant {v}, which is not in [0, 1]"))
                }
                // The compiler never writes −0, and the engines may fold a
                // constant 0 to +0 where the reference would carry the sign
                // through `T(E, −0)`; one spelling keeps them equal to the bit.
                Node::Const(v) if v == 0.0 && v.is_sign_negative() => {
                    Some("is the constant -0.0; write 0.0".into())
                }
                Node::Cmp(_, _, t) if !t.is_finite() => {
                    Some(format!("compares with {t}, which is not a finite number"))
                }
                Node::Cmp(_, Compare::Eq | Compare::Ne, _) => {
                    Some("compares a percept with `==` or `!=`, which only `Compare` does".into())
                }
                Node::Member(_, m) | Node::MemberOf(_, m)
                    if !ordered(&m.breakpoints().0[..m.breakpoints().1]) =>
                {
                    Some("has membership breakpoints that are not finite or that decrease".into())
                }
                Node::Num(v) if !v.is_finite() => {
                    Some(format!("is the number {v}, which is not finite"))
                }
                _ => None,
            };
            if let Some(why) = invalid {
                return bad(format!("node {i} {why}"));
            }
            let state = match *node {
                Node::Held(r) | Node::Age(r) => {
                    (r as usize >= self.registers.len()).then(|| format!("register {r}"))
                }
                Node::Mem(m) | Node::MemValue(m) => match self.memory.get(m as usize) {
                    None => Some(format!("memory {m}")),
                    Some(mem) if (mem.kind == InputKind::Truth) != matches!(node, Node::Mem(_)) => {
                        return bad(format!(
                            "node {i} reads memory {m} (`{}`) as the wrong kind",
                            mem.name
                        ));
                    }
                    Some(_) => None,
                },
                _ => None,
            };
            if let Some(what) = state {
                return bad(format!("node {i} reads {what}, which does not exist"));
            }
            if let Node::Member(_, m) | Node::MemberOf(_, m) = *node
                && let Some((a, b)) = m.too_far_apart()
            {
                return bad(format!(
                    "node {i} has membership breakpoints {a:e} and {b:e}, whose difference \
                     overflows a 64-bit float"
                ));
            }
        }
        let in_range = |id: NodeId| (id as u64) < n;
        if !in_range(self.goal) {
            return Err(Invalid::new(
                "the goal gate does not exist".into(),
                &[Step::Field("goal")],
            ));
        }
        if self.nodes[self.goal as usize].kind() != NodeKind::Truth {
            return Err(Invalid::new(
                format!("the goal gate {} is a number, not a truth value", self.goal),
                &[Step::Field("goal")],
            ));
        }
        for (i, b) in self.blocks.iter().enumerate() {
            let gates = [
                ("enable", b.enable),
                ("input", b.input),
                ("quelch", b.quelch),
                ("activate", b.activate),
            ];
            let missing = gates
                .into_iter()
                .find(|&(_, g)| !in_range(g))
                .map(|(f, _)| f);
            let missing = missing
                .or((b.instance as usize >= self.instances.len()).then_some("instance"))
                .or(b
                    .register
                    .is_some_and(|r| {
                        self.registers
                            .get(r as usize)
                            .is_none_or(|r| r.block as usize != i)
                    })
                    .then_some("register"));
            if let Some(field) = missing {
                return Err(Invalid::new(
                    format!("block {i} (`{}`) refers to a missing {field}", b.id),
                    &[Step::Field("blocks"), Step::Index(i), Step::Field(field)],
                ));
            }
            // A block's gates are truth values: a hand-edited netlist whose
            // activation reads a numeric gate would give the reference an
            // activation outside [0, 1] (found by fuzz_pipeline_netlists).
            let numeric = gates
                .into_iter()
                .find(|&(_, g)| self.nodes[g as usize].kind() != NodeKind::Truth);
            if let Some((field, g)) = numeric {
                return Err(Invalid::new(
                    format!(
                        "block {i} (`{}`) takes its {field} from node {g}, which is a number, \
                         not a truth value",
                        b.id
                    ),
                    &[Step::Field("blocks"), Step::Index(i), Step::Field(field)],
                ));
            }
        }
        if self.instances.is_empty() {
            return Err(Invalid::new(
                "the netlist has no entry instance".into(),
                &[Step::Field("instances")],
            ));
        }
        for (i, inst) in self.instances.iter().enumerate() {
            let bad = |field: &'static str, why: &str| {
                Err(Invalid::new(
                    format!("instance {i} (`{}`) is malformed: {why}", inst.seq),
                    &[Step::Field("instances"), Step::Index(i), Step::Field(field)],
                ))
            };
            if !in_range(inst.enable) {
                return bad("enable", "its enable gate does not exist");
            }
            if inst.blocks.is_empty() {
                return bad("blocks", "it has no blocks");
            }
            if inst.blocks.iter().any(|&b| b as usize >= self.blocks.len()) {
                return bad("blocks", "it lists a block that does not exist");
            }
            // Instances come callers first (the entry, instance 0, has no
            // caller): walking up the callers, as block ids do, then ends.
            match inst.caller {
                None if i == 0 => {}
                None => return bad("caller", "only the entry, instance 0, has no caller"),
                Some(c) => match self.blocks.get(c as usize) {
                    None => return bad("caller", "its caller block does not exist"),
                    Some(caller) if caller.instance as usize >= i => {
                        return bad("caller", "its caller block is not in an earlier instance");
                    }
                    Some(_) => {}
                },
            }
        }
        for (i, c) in self.channels.iter().enumerate() {
            if !(c.lo.is_finite() && c.hi.is_finite() && c.lo <= c.hi) {
                return Err(Invalid::new(
                    format!(
                        "channel {i} (`{}`) has the range [{}, {}]; a range is two finite \
                         numbers, the first not above the second",
                        c.key, c.lo, c.hi
                    ),
                    &[Step::Field("channels"), Step::Index(i)],
                ));
            }
        }
        self.validate_state()?;
        self.validate_tables()?;
        for (i, a) in self.actions.iter().enumerate() {
            let steps = self
                .register_of(a.block)
                .map_or(0, |r| self.registers[r as usize].steps.len());
            let field = if a.block as usize >= self.blocks.len() {
                "block"
            } else if a.channel as usize >= self.channels.len() {
                "channel"
            } else if a.step.is_some_and(|k| k as usize >= steps) {
                "step"
            } else if a.discrete.is_some_and(|d| {
                d as usize > i
                    || self.actions[d as usize].block != a.block
                    || self.register_of(a.block).is_none()
            }) {
                "discrete"
            } else {
                match a.value {
                    ActionValue::Const(v) if !v.is_finite() => "value",
                    ActionValue::Node(g)
                        if self
                            .nodes
                            .get(g as usize)
                            .is_none_or(|n| n.kind() != NodeKind::Number) =>
                    {
                        "value"
                    }
                    _ => continue,
                }
            };
            return Err(Invalid::new(
                format!("action output {i} is malformed: its {field} is out of range"),
                &[Step::Field("actions"), Step::Index(i), Step::Field(field)],
            ));
        }
        Ok(())
    }

    /// CONTRACT-2 §5's elements: registers and blocks that name each other,
    /// one per block at most; memory values of their kind; writes that name
    /// existing registers, steps and memory.
    fn validate_state(&self) -> Result<(), Invalid> {
        for (i, r) in self.registers.iter().enumerate() {
            let why = if r.block as usize >= self.blocks.len() {
                Some("its block does not exist".to_string())
            } else if self.blocks[r.block as usize].register != Some(i as RegisterId) {
                Some("its block does not name it as its register".into())
            } else if r.steps.iter().flatten().any(|&d| {
                self.nodes
                    .get(d as usize)
                    .is_none_or(|g| g.kind() != NodeKind::Number)
            }) {
                Some("a step duration is not a numeric gate".into())
            } else if r.steps[..r.steps.len().saturating_sub(1)]
                .iter()
                .any(Option::is_none)
            {
                Some("only the last step may go without a duration".into())
            } else if r.fresh.is_some_and(|f| {
                self.nodes
                    .get(f as usize)
                    .is_none_or(|g| g.kind() != NodeKind::Truth)
            }) {
                Some("its `fresh` is not a truth gate".into())
            } else {
                None
            };
            if let Some(why) = why {
                return Err(Invalid::new(
                    format!("register {i} is malformed: {why}"),
                    &[Step::Field("registers"), Step::Index(i)],
                ));
            }
        }
        for (i, m) in self.memory.iter().enumerate() {
            let ok = match m.kind {
                InputKind::Truth => m.init == 0.0 || m.init == 1.0,
                InputKind::Number => m.init.is_finite(),
            };
            if !ok {
                return Err(Invalid::new(
                    format!(
                        "memory {i} (`{}`) starts at {}, which is not a {:?} value",
                        m.name, m.init, m.kind
                    ),
                    &[Step::Field("memory"), Step::Index(i)],
                ));
            }
        }
        for (i, w) in self.writes.iter().enumerate() {
            let field = match self.registers.get(w.register as usize) {
                None => Some("register"),
                Some(r) if w.step.is_some_and(|k| k as usize >= r.steps.len()) => Some("step"),
                Some(_) => match self.memory.get(w.memory as usize) {
                    None => Some("memory"),
                    Some(m) => match w.value {
                        ActionValue::Const(v)
                            if !v.is_finite()
                                || (m.kind == InputKind::Truth && v != 0.0 && v != 1.0) =>
                        {
                            Some("value")
                        }
                        ActionValue::Node(g)
                            if m.kind == InputKind::Truth
                                || self
                                    .nodes
                                    .get(g as usize)
                                    .is_none_or(|n| n.kind() != NodeKind::Number) =>
                        {
                            Some("value")
                        }
                        _ => None,
                    },
                },
            };
            if let Some(field) = field {
                return Err(Invalid::new(
                    format!("memory write {i} is malformed: its {field} is out of range"),
                    &[Step::Field("writes"), Step::Index(i), Step::Field(field)],
                ));
            }
        }
        Ok(())
    }

    /// CONTRACT-2 §6's elements: tables whose slots are inputs of the
    /// right kinds; chains over existing tables with one condition per
    /// combination, each a truth gate before the chain's node; selectors
    /// with one numeric gate per combination, before their node, whose
    /// chain is evaluated before them; gated outputs that exist.
    fn validate_tables(&self) -> Result<(), Invalid> {
        let t = &self.tables;
        let at = |field: &'static str, i: usize| {
            move |message: String| {
                Err(Invalid::new(
                    message,
                    &[Step::Field("tables"), Step::Field(field), Step::Index(i)],
                ))
            }
        };
        let input_is = |id: InputId, kind: InputKind| {
            self.inputs.get(id as usize).is_some_and(|i| i.kind == kind)
        };
        for (i, table) in t.tables.iter().enumerate() {
            let bad = at("tables", i);
            let max = table.max as usize;
            if !(1..=MAX_TABLE_ROWS).contains(&table.max) {
                return bad(format!(
                    "table {i} (`{}`) has max {max}, not 1..=256",
                    table.name
                ));
            }
            if table.fields.is_empty()
                || table
                    .fields
                    .iter()
                    .any(|f| matches!(&f.kind, FieldKind::Enum(v) if v.is_empty()))
            {
                return bad(format!(
                    "table {i} (`{}`) has a field without values",
                    table.name
                ));
            }
            if table.present.len() != max
                || table.values.len() != max * table.fields.len()
                || !table.present.iter().all(|&p| input_is(p, InputKind::Truth))
                || !table.values.iter().all(|&v| input_is(v, InputKind::Number))
            {
                return bad(format!(
                    "table {i} (`{}`) does not have a truth input per slot and a numeric \
                     input per slot and field",
                    table.name
                ));
            }
        }
        // The first node that evaluates each chain: selectors read its pick.
        let mut chain_node = vec![usize::MAX; t.chains.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            let bad = |message: String| {
                Err(Invalid::new(
                    message,
                    &[Step::Field("nodes"), Step::Index(i)],
                ))
            };
            match *node {
                Node::Chain(c) => {
                    let Some(chain) = t.chains.get(c as usize) else {
                        return bad(format!("node {i} reads chain {c}, which does not exist"));
                    };
                    if chain.conds.iter().any(|&g| {
                        g as usize >= i || self.nodes[g as usize].kind() != NodeKind::Truth
                    }) {
                        return bad(format!(
                            "node {i} evaluates chain {c}, whose conditions are not truth \
                             gates before it"
                        ));
                    }
                    chain_node[c as usize] = chain_node[c as usize].min(i);
                }
                Node::Bound(b) if b as usize >= t.held.len() => {
                    return bad(format!(
                        "node {i} reads held value {b}, which does not exist"
                    ));
                }
                Node::Select(s) => {
                    let Some(sel) = t.selectors.get(s as usize) else {
                        return bad(format!("node {i} reads selector {s}, which does not exist"));
                    };
                    let before = chain_node.get(sel.chain as usize).is_some_and(|&n| n < i);
                    if !before
                        || sel.values.iter().any(|&g| {
                            g as usize >= i || self.nodes[g as usize].kind() != NodeKind::Number
                        })
                    {
                        return bad(format!(
                            "node {i} reads selector {s}, whose chain or values do not come \
                             before it"
                        ));
                    }
                }
                _ => {}
            }
        }
        for (i, chain) in t.chains.iter().enumerate() {
            let bad = at("chains", i);
            let mut count: usize = 1;
            for &a in &chain.atoms {
                let Some(table) = t.tables.get(a as usize) else {
                    return bad(format!(
                        "chain {i} ranges over table {a}, which does not exist"
                    ));
                };
                count = count.saturating_mul(table.max as usize);
            }
            // Without atoms: the choice between a held and a fresh binding.
            let count = if chain.atoms.is_empty() { 2 } else { count };
            if count > MAX_COMBINATIONS || chain.conds.len() != count {
                return bad(format!(
                    "chain {i} has {} conditions for {count} slot combinations (at most \
                     {MAX_COMBINATIONS})",
                    chain.conds.len()
                ));
            }
        }
        for (i, sel) in t.selectors.iter().enumerate() {
            let fits = t
                .chains
                .get(sel.chain as usize)
                .is_some_and(|c| c.conds.len() == sel.values.len());
            if !fits {
                return at("selectors", i)(format!(
                    "selector {i} does not have one value per combination of its chain"
                ));
            }
        }
        for (i, h) in t.held.iter().enumerate() {
            let fine = (h.register as usize) < self.registers.len()
                && self
                    .nodes
                    .get(h.value as usize)
                    .is_some_and(|n| n.kind() == NodeKind::Number);
            if !fine {
                return at("held", i)(format!(
                    "held value {i} refers to a missing register or gate"
                ));
            }
        }
        for (i, g) in t.gated.iter().enumerate() {
            let fine = (g.output as usize) < self.actions.len()
                && self
                    .nodes
                    .get(g.when as usize)
                    .is_some_and(|n| n.kind() == NodeKind::Truth);
            if !fine {
                return at("gated", i)(format!(
                    "gated output {i} refers to a missing output or gate"
                ));
            }
        }
        Ok(())
    }

    /// Whether the netlist reads tables (CONTRACT-2 §6): engines other than
    /// the reference decline these.
    pub fn has_tables(&self) -> bool {
        !self.tables.is_empty()
    }

    /// The gates `node` reads: its operands, and for a row chain its
    /// conditions, for a selector its values and its chain's node. For
    /// passes over the graph (drawings, counts), not per tick: it allocates.
    pub fn reads(&self, node: &Node) -> Vec<NodeId> {
        match *node {
            Node::Chain(c) => self
                .tables
                .chains
                .get(c as usize)
                .map_or_else(Vec::new, |ch| ch.conds.clone()),
            Node::Select(s) => {
                let Some(sel) = self.tables.selectors.get(s as usize) else {
                    return Vec::new();
                };
                let mut out = sel.values.clone();
                out.extend(self.chain_node(sel.chain));
                out
            }
            ref other => other.operands().collect(),
        }
    }

    /// The first node that evaluates chain `c`.
    pub fn chain_node(&self, c: ChainId) -> Option<NodeId> {
        self.nodes
            .iter()
            .position(|n| *n == Node::Chain(c))
            .map(|i| i as NodeId)
    }

    /// The contract's id of `block`: its caller's id, `/` and its own, down
    /// from the entry (`approach.3/guarded_move.2`). Ids are not stored whole,
    /// because a chain of sub-sequences N deep would hold N² bytes of them.
    pub fn block_id<'a>(&'a self, block: &'a EisaBlock) -> BlockPath<'a> {
        BlockPath {
            netlist: self,
            block,
        }
    }

    /// Writes [`Self::block_id`] of `block` to `out`.
    pub fn write_block_id(
        &self,
        block: &EisaBlock,
        out: &mut impl std::fmt::Write,
    ) -> std::fmt::Result {
        write_block_path(&self.instances, &self.blocks, block, out)
    }

    /// Counts gates that compute something (leaves that only read an input or
    /// a constant are wires, not gates).
    pub fn gate_count(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| {
                !matches!(
                    n,
                    Node::Const(_) | Node::Percept(_) | Node::Num(_) | Node::Value(_) | Node::Now
                )
            })
            .count()
    }

    /// Whether the netlist carries CONTRACT-2 §5's state: registers or
    /// memory. A stateless netlist's [`State`](crate) is empty.
    pub fn is_stateful(&self) -> bool {
        !self.registers.is_empty() || !self.memory.is_empty()
    }

    /// The register of `block`, if it keeps one.
    pub fn register_of(&self, block: BlockId) -> Option<RegisterId> {
        self.blocks.get(block as usize).and_then(|b| b.register)
    }

    /// Whether any gate is numeric (CONTRACT-2 §4) or any action value is
    /// computed: engines that do not compile arithmetic decline these.
    pub fn has_arithmetic(&self) -> bool {
        self.nodes.iter().any(Node::is_arithmetic)
            || self
                .actions
                .iter()
                .any(|a| matches!(a.value, ActionValue::Node(_)))
    }
}

/// Writes the full id of `block` from the netlist's (or a netlist being
/// built's) instances and blocks: see [`Netlist::block_id`].
pub fn write_block_path(
    instances: &[Instance],
    blocks: &[EisaBlock],
    block: &EisaBlock,
    out: &mut impl std::fmt::Write,
) -> std::fmt::Result {
    // The chain from the block up to the entry. Each step moves to a
    // strictly earlier instance (validation guarantees it; the walk stops
    // otherwise), so it ends even on an unvalidated netlist.
    let mut chain = vec![block];
    let mut at = block;
    while let Some(caller) = instances
        .get(at.instance as usize)
        .and_then(|inst| inst.caller)
        .and_then(|c| blocks.get(c as usize))
        .filter(|c| c.instance < at.instance)
    {
        chain.push(caller);
        at = caller;
    }
    for (k, b) in chain.iter().rev().enumerate() {
        if k > 0 {
            out.write_char('/')?;
        }
        out.write_str(&b.id)?;
    }
    Ok(())
}

/// A block's full id, written on demand: see [`Netlist::block_id`].
#[derive(Clone, Copy)]
pub struct BlockPath<'a> {
    netlist: &'a Netlist,
    block: &'a EisaBlock,
}

impl std::fmt::Display for BlockPath<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.netlist.write_block_id(self.block, f)
    }
}

/// The two fields every netlist starts with, read alone when the whole file
/// does not parse (an older layout) to say why.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}

impl Header {
    fn read(text: &str, json: bool) -> Option<Header> {
        if json {
            serde_json::from_str(text).ok()
        } else {
            ron::from_str(text).ok()
        }
    }

    fn check(&self) -> Result<(), Invalid> {
        if self.format != FORMAT {
            return Err(Invalid::new(
                format!("not a trc netlist (format `{}`)", self.format),
                &[Step::Field("format")],
            ));
        }
        if self.version != VERSION {
            return Err(Invalid::new(
                format!(
                    "netlist version {} is not supported (this trc reads version {VERSION}); \
                     recompile the program",
                    self.version
                ),
                &[Step::Field("version")],
            ));
        }
        Ok(())
    }
}

/// A netlist that breaks an invariant, and the element that breaks it.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub message: String,
    /// The failing element, as a path from the top of the file:
    /// `blocks`, `3`, `enable` is the `enable` field of the fourth block.
    pub at: Vec<Step>,
}

// `Step` is defined beside the code that follows paths through the text, so
// that `locate` needs nothing from this module.
pub use crate::locate::Step;

impl Invalid {
    fn new(message: String, at: &[Step]) -> Invalid {
        Invalid {
            message,
            at: at.to_vec(),
        }
    }
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Invalid {}

fn ordered(points: &[f64]) -> bool {
    points.iter().all(|p| p.is_finite()) && points.windows(2).all(|w| w[0] <= w[1])
}

/// Why a netlist file could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct NetlistError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}
