//! The typed syntax tree of a `.tr` file.
//!
//! Every node carries the byte span of its source text. Operator chains are
//! stored flat (`Or(Vec<Cond>)`, a prefix-operator list) rather than as nested
//! binary nodes, so the tree's depth is bounded by the parenthesis depth and
//! no pass over it (including `Drop`) can overflow the stack on long inputs.

pub use trc_diagnostics::Span;

#[derive(Debug, Clone, PartialEq)]
pub struct File {
    pub items: Vec<Item>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Pred(PredDef),
    Seq(SeqDef),
}

impl Item {
    pub fn name(&self) -> &Ident {
        match self {
            Item::Pred(p) => &p.name,
            Item::Seq(s) => &s.name,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// `pred NAME(params) = cond;`
#[derive(Debug, Clone, PartialEq)]
pub struct PredDef {
    pub name: Ident,
    pub params: Vec<Ident>,
    pub body: Cond,
    pub span: Span,
}

/// `main? seq NAME(params) { rules }`
#[derive(Debug, Clone, PartialEq)]
pub struct SeqDef {
    /// The span of the `main` keyword, when the sequence is marked as the entry.
    pub main: Option<Span>,
    pub name: Ident,
    pub params: Vec<Ident>,
    pub rules: Vec<Rule>,
    pub span: Span,
}

/// `cond -> actions;`
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    pub cond: Cond,
    pub actions: Actions,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Actions {
    /// `nil`: the null action (normally the goal rule's).
    Nil(Span),
    /// One action, or two or more: an action set, executed in parallel.
    List(Vec<Action>),
}

/// A primitive action of the world, or a call of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    pub name: Ident,
    pub args: Vec<Arg>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Arg {
    Number(f64, Span),
    /// A name: a parameter of the enclosing item, or a literal name such as a bar's.
    Name(Ident),
}

impl Arg {
    pub fn span(&self) -> Span {
        match self {
            Arg::Number(_, span) => span.clone(),
            Arg::Name(id) => id.span.clone(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Cond {
    pub kind: CondKind,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PrefixOp {
    /// `!x` or `not x`: 1 − x.
    Not,
    /// `very x`: x².
    Very,
    /// `somewhat x`: √x.
    Somewhat,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MfKind {
    Up,
    Down,
    Tri,
    Trap,
}

impl MfKind {
    /// How many breakpoints the function takes after its value.
    pub fn arity(self) -> usize {
        match self {
            MfKind::Up | MfKind::Down => 2,
            MfKind::Tri => 3,
            MfKind::Trap => 4,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            MfKind::Up => "up",
            MfKind::Down => "down",
            MfKind::Tri => "tri",
            MfKind::Trap => "trap",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }

    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
        }
    }
}

/// A numeric operand of a membership function or comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Number(f64, Span),
    /// A numeric percept (or a parameter bound to a number).
    Call(Call),
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Number(_, span) => span.clone(),
            Value::Call(call) => call.span.clone(),
        }
    }
}

/// `NAME` or `NAME(args)`: a percept, a predicate call or a parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    pub name: Ident,
    pub args: Vec<Arg>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CondKind {
    /// Two or more operands joined by `|`/`or`.
    Or(Vec<Cond>),
    /// Two or more operands joined by `&`/`and`.
    And(Vec<Cond>),
    /// Prefix operators, outermost first, applied to the operand.
    Prefix {
        ops: Vec<(PrefixOp, Span)>,
        operand: Box<Cond>,
    },
    /// A parenthesised condition; kept so spans and printed text stay faithful.
    Paren(Box<Cond>),
    True,
    False,
    /// A fuzzy constant in [0, 1].
    Constant(f64),
    /// `up(x, a, b)`, `down(x, a, b)`, `tri(x, a, b, c)`, `trap(x, a, b, c, d)`.
    Membership {
        kind: MfKind,
        value: Value,
        params: Vec<Arg>,
    },
    /// `value < threshold` and friends: 0 or 1.
    Compare {
        value: Value,
        op: CmpOp,
        threshold: Arg,
    },
    /// A percept or a predicate call.
    Call(Call),
}
