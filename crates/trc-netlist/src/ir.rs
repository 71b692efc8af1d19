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
/// Bumped whenever the layout changes incompatibly.
pub const VERSION: u32 = 1;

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
    /// The entry sequence's first condition (Nilsson's goal, K1).
    pub goal: NodeId,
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
}

impl Compare {
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Compare::Lt => a < b,
            Compare::Le => a <= b,
            Compare::Gt => a > b,
            Compare::Ge => a >= b,
        }
    }
}

/// One gate. Leaves (`Const`, `Percept`, `Member`) are the truth values
/// "entering the circuit" that crisp mode cuts; `Cmp` is already 0 or 1.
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
}

impl Node {
    /// The gates this one reads.
    pub fn operands(&self) -> impl Iterator<Item = NodeId> {
        let (a, b) = match *self {
            Node::Not(a) | Node::Very(a) | Node::Somewhat(a) => (Some(a), None),
            Node::And(a, b) | Node::Or(a, b) => (Some(a), Some(b)),
            Node::Const(_) | Node::Percept(_) | Node::Member(..) | Node::Cmp(..) => (None, None),
        };
        a.into_iter().chain(b)
    }

    fn input(&self) -> Option<InputId> {
        match *self {
            Node::Percept(i) | Node::Member(i, _) | Node::Cmp(i, _, _) => Some(i),
            _ => None,
        }
    }
}

/// One call site of a sequence: the entry, or a sub-sequence under a rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// The prefix of its rules' ids: empty for the entry, else `caller_id/`.
    pub prefix: String,
    pub seq: String,
    /// The arguments bound to the sequence's parameters.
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
    /// `SEQ.N`, prefixed by the caller's id and `/` inside sub-sequences.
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// The primitive action's name: `move`, `grab`.
    pub key: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionOutput {
    pub block: BlockId,
    pub channel: ChannelId,
    /// The action's numeric argument (default 1); the contribution is `A·value`.
    pub value: f64,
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
    pub fn from_text(text: &str) -> Result<Netlist, NetlistError> {
        let trimmed = text.trim_start();
        let netlist: Netlist = if trimmed.starts_with('{') {
            serde_json::from_str(text).map_err(|e| NetlistError {
                line: e.line(),
                column: e.column(),
                message: e.to_string(),
            })?
        } else {
            ron::from_str(text).map_err(|e| NetlistError {
                line: e.span.start.line,
                column: e.span.start.col,
                message: e.code.to_string(),
            })?
        };
        netlist.validate().map_err(|message| NetlistError {
            line: 1,
            column: 1,
            message,
        })?;
        Ok(netlist)
    }

    /// Checks the structural invariants every evaluator relies on.
    pub fn validate(&self) -> Result<(), String> {
        if self.format != FORMAT {
            return Err(format!("not a trc netlist (format `{}`)", self.format));
        }
        if self.version != VERSION {
            return Err(format!(
                "netlist version {} is not supported (this trc reads version {VERSION}); \
                 recompile the program",
                self.version
            ));
        }
        let n = self.nodes.len() as u64;
        for (i, node) in self.nodes.iter().enumerate() {
            if let Some(op) = node.operands().find(|&op| op as usize >= i) {
                return Err(format!(
                    "node {i} reads node {op}, which does not come before it"
                ));
            }
            if let Some(input) = node.input()
                && input as usize >= self.inputs.len()
            {
                return Err(format!(
                    "node {i} reads input {input}, which does not exist"
                ));
            }
            let finite = match *node {
                Node::Const(v) => (0.0..=1.0).contains(&v),
                Node::Cmp(_, _, t) => t.is_finite(),
                Node::Member(_, m) => match m {
                    Membership::Up(a, b) | Membership::Down(a, b) => ordered(&[a, b]),
                    Membership::Tri(a, b, c) => ordered(&[a, b, c]),
                    Membership::Trap(a, b, c, d) => ordered(&[a, b, c, d]),
                },
                _ => true,
            };
            if !finite {
                return Err(format!("node {i} has an invalid constant"));
            }
        }
        let in_range = |id: NodeId| (id as u64) < n;
        if !in_range(self.goal) {
            return Err("the goal gate does not exist".into());
        }
        for (i, b) in self.blocks.iter().enumerate() {
            if ![b.enable, b.input, b.quelch, b.activate]
                .into_iter()
                .all(in_range)
                || b.instance as usize >= self.instances.len()
            {
                return Err(format!("block {i} (`{}`) refers to a missing gate", b.id));
            }
        }
        for (i, inst) in self.instances.iter().enumerate() {
            if !in_range(inst.enable)
                || inst.blocks.is_empty()
                || inst.blocks.iter().any(|&b| b as usize >= self.blocks.len())
                || inst.caller.is_some_and(|c| c as usize >= self.blocks.len())
            {
                return Err(format!("instance {i} (`{}`) is malformed", inst.seq));
            }
        }
        if self.instances.is_empty() {
            return Err("the netlist has no entry instance".into());
        }
        for (i, a) in self.actions.iter().enumerate() {
            if a.block as usize >= self.blocks.len()
                || a.channel as usize >= self.channels.len()
                || !a.value.is_finite()
            {
                return Err(format!("action output {i} is malformed"));
            }
        }
        Ok(())
    }

    /// Counts gates that compute something (leaves that only read an input or
    /// a constant are wires, not gates).
    pub fn gate_count(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| !matches!(n, Node::Const(_) | Node::Percept(_)))
            .count()
    }
}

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
