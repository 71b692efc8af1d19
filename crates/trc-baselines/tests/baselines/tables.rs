//! CONTRACT-2 §6's tables across engines and modes (issue 15 point 3:
//! "evaluated by every engine to the same bits"): random programs with 1–3
//! `table` declarations (numeric, enumerated and `name` fields, random
//! `max`), rules whose conditions bind variables with one or two table
//! atoms, test rows with literals, `_` and bound variables, negate atoms
//! (negation as failure), compare bound numbers and names, mixed with
//! percepts under `&`, `|` and `not`; actions with bound numbers and
//! arithmetic on them, channels selected by enumerated variables, memory
//! writes, persistence that holds bindings, calls of sub-sequences (one per
//! value of an enumerated variable, which may be a literal in a table atom
//! there; one for a numeric or `name` variable, stateless). On random frames with 0 to `max` rows
//! per table (ties and repeated rows, crisp and fuzzy percepts) and random
//! time steps, every engine is compared with the reference tick by tick
//! and bit for bit. The reference is also checked against §6 and §5.3
//! computed here directly, for rules in a simple form (one or two binding
//! atoms, then tests that bind nothing): their condition is the maximum
//! over the combinations of slots, their variables the first maximising
//! combination's values, a `sub` they call with an enumerated variable
//! enables the instance of its value (crisp); and (crisp, §5.3) with
//! `or_while`, `commit_while` and `min_time` a held binding is kept while
//! the condition or the hold holds under it. And on crisp frames, fuzzy
//! mode gives crisp mode's bits.
//!
//! The fast engines are compared on every generated program, stateful
//! ones included, and must take each of them
//! ([`the_fast_engines_take_every_table_program`]); `table_engines.rs`
//! compares them on hand-written programs of each construct.
//!
//! The generators draw from a stream of random numbers (0 is always the
//! simplest choice), so that shrinking a failure simplifies its program.

use proptest::prelude::*;

use crate::common::any_options;
use trc_eval::{ChainEngine, Engine, EvalOptions, Evaluator, JitEngine, Mode, State, engine};
use trc_ir::{Cell, InputKind, NameCodes, Netlist, Node};

/// Cases per property; `PROPTEST_CASES` overrides (for a long local run).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(default)
}

/// The random choices a program or a frame sequence is built from: each
/// `pick` takes the next one; past the end, every choice is 0.
struct Choices<'a> {
    raw: &'a [u32],
    at: usize,
}

impl<'a> Choices<'a> {
    fn new(raw: &'a [u32]) -> Self {
        Choices { raw, at: 0 }
    }

    /// A choice in `0..n`.
    fn pick(&mut self, n: usize) -> usize {
        let v = self.raw.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        v as usize % n
    }

    /// True one time in `n` (never past the end).
    fn one_in(&mut self, n: usize) -> bool {
        self.pick(n) == n - 1
    }

    fn of<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.pick(items.len())]
    }
}

/// The enumerations of the enumerated fields: every one a subset of the
/// declared action `steer`'s `side`.
const SIDES: [&[&str]; 2] = [&["l", "r"], &["l", "m", "r"]];
/// The texts of `name` fields; the programs compare with the first three.
const TEXTS: [&str; 4] = ["bob", "amy", "zed", "kim"];
/// Numbers of numeric fields, literals and `px`: few, so that rows tie;
/// −0 (equal to 0, another sign), and one whose sums overflow (faults).
const NUMBERS: [f64; 8] = [0.0, 0.5, 1.0, 2.0, -1.0, 0.25, -0.0, 1e308];
const TABLE_NAMES: [&str; 3] = ["ta", "tb", "tc"];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Num,
    Side(usize),
    Name,
}

impl Kind {
    /// Whether a variable of this kind may stand in a field of `other`: an
    /// equality test (two enumerations compare by the names they share).
    fn fits(self, other: Kind) -> bool {
        matches!(
            (self, other),
            (Kind::Num, Kind::Num) | (Kind::Name, Kind::Name) | (Kind::Side(_), Kind::Side(_))
        )
    }
}

#[derive(Debug, Clone)]
struct TableDef {
    fields: Vec<Kind>,
    max: usize,
}

/// A value in a row, or a literal argument.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Val {
    Num(f64),
    Sym(&'static str),
}

impl std::fmt::Display for Val {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Val::Num(x) => write!(f, "{x}"),
            Val::Sym(s) => f.write_str(s),
        }
    }
}

/// A literal of a field's kind (for a `name` field, one of the texts the
/// program compares with, `zed` among them, which rows also hold).
fn literal(ch: &mut Choices, kind: Kind) -> Val {
    match kind {
        Kind::Num => Val::Num(ch.of(&NUMBERS)),
        Kind::Side(s) => Val::Sym(ch.of(SIDES[s])),
        Kind::Name => Val::Sym(ch.of(&TEXTS[..3])),
    }
}

/// A variable of a rule: its name and kind, its binding atom (the rule's
/// `binder`-th) and the field that binds it.
#[derive(Debug, Clone)]
struct Var {
    name: String,
    kind: Kind,
    binder: usize,
    field: usize,
}

#[derive(Debug, Clone)]
enum Arg {
    /// Binds variable `i` of the rule.
    New(usize),
    /// Tests equality with bound variable `i`.
    Bound(usize),
    Any,
    Lit(Val),
}

#[derive(Debug, Clone)]
struct Atom {
    table: usize,
    args: Vec<Arg>,
}

impl Atom {
    fn text(&self, vars: &[Var]) -> String {
        let args: Vec<String> = self
            .args
            .iter()
            .map(|a| match a {
                Arg::New(v) | Arg::Bound(v) => vars[*v].name.clone(),
                Arg::Any => "_".to_string(),
                Arg::Lit(l) => l.to_string(),
            })
            .collect();
        format!("{}({})", TABLE_NAMES[self.table], args.join(", "))
    }
}

/// The rule builder's scope: the program's tables and the rule's
/// variables so far.
struct Scope<'t> {
    tables: &'t [TableDef],
    /// Whether the rule may keep state: persistence, memory, a timed
    /// sequence (a stateless program is one the fast engines may take
    /// without carrying state).
    stateful: bool,
    /// Whether conditions may take membership degrees of bound numbers
    /// (fuzzy truths on crisp frames).
    degrees: bool,
    vars: Vec<Var>,
    /// The binding atoms so far.
    binders: usize,
}

impl Scope<'_> {
    fn bound(&self, pred: impl Fn(Kind) -> bool) -> Vec<usize> {
        (0..self.vars.len())
            .filter(|&v| pred(self.vars[v].kind))
            .collect()
    }

    fn new_var(&mut self, kind: Kind, field: usize) -> usize {
        let prefix = match kind {
            Kind::Num => "D",
            Kind::Side(_) => "S",
            Kind::Name => "N",
        };
        let name = format!("{prefix}{}", self.vars.len());
        self.vars.push(Var {
            name,
            kind,
            binder: self.binders,
            field,
        });
        self.vars.len() - 1
    }

    /// An atom of a random table; with `bind`, binding one new variable at
    /// least (and the scope's variables are extended), else binding none.
    fn atom(&mut self, ch: &mut Choices, bind: bool) -> Atom {
        let table = ch.pick(self.tables.len());
        let fields = self.tables[table].fields.clone();
        let mut args = Vec::new();
        for (f, &kind) in fields.iter().enumerate() {
            let fitting = self.bound(|k| k.fits(kind));
            let arg = match ch.pick(6) {
                0 | 1 if bind => Arg::New(self.new_var(kind, f)),
                2 if !fitting.is_empty() => Arg::Bound(ch.of(&fitting)),
                3 => Arg::Lit(literal(ch, kind)),
                _ => Arg::Any,
            };
            args.push(arg);
        }
        if bind && !args.iter().any(|a| matches!(a, Arg::New(_))) {
            let f = ch.pick(fields.len());
            args[f] = Arg::New(self.new_var(fields[f], f));
        }
        if bind {
            self.binders += 1;
        }
        Atom { table, args }
    }

    /// A numeric expression of the bound numbers (`px` when there are none).
    fn number(&self, ch: &mut Choices) -> String {
        let nums = self.bound(|k| k == Kind::Num);
        if nums.is_empty() {
            return "px".to_string();
        }
        let d = &self.vars[ch.of(&nums)].name;
        let e = &self.vars[ch.of(&nums)].name;
        match ch.pick(7) {
            0 | 1 => d.clone(),
            2 => format!("{d} * 0.5 - 1"),
            3 => format!("{d} + {e}"),
            4 => format!("{d} / {e}"),
            5 => format!("abs({d} - px)"),
            _ if self.stateful => format!("min({d}, n)"),
            _ => format!("max({d}, px)"),
        }
    }

    /// A condition that binds nothing: percepts, memory, atoms testing rows
    /// (with bound variables, literals, `_`), negated ones, comparisons of
    /// bound variables, under `&`, `|`, `not`.
    fn test(&mut self, ch: &mut Choices, depth: usize) -> String {
        let nums = self.bound(|k| k == Kind::Num);
        let names = self.bound(|k| k == Kind::Name);
        let sides = self.bound(|k| matches!(k, Kind::Side(_)));
        loop {
            let got = match ch.pick(12) {
                0 => Some(ch.of(&["pa", "!pb", "pc", "px > 0.5"]).to_string()),
                1 => Some(self.atom(ch, false).text(&self.vars)),
                2 => Some(format!("not {}", self.atom(ch, false).text(&self.vars))),
                3 | 4 if !nums.is_empty() => {
                    let d = &self.vars[ch.of(&nums)].name;
                    let op = ch.of(&["<", "<=", ">", ">=", "==", "!="]);
                    Some(match ch.pick(3) {
                        0 => format!("{d} {op} {}", ch.of(&NUMBERS)),
                        1 => format!("{d} {op} {}", self.vars[ch.of(&nums)].name),
                        _ => format!("{d} + 1 {op} px"),
                    })
                }
                5 if !names.is_empty() => {
                    let n = &self.vars[ch.of(&names)].name;
                    let op = ch.of(&["==", "!="]);
                    Some(if ch.one_in(2) {
                        format!("{n} {op} {}", self.vars[ch.of(&names)].name)
                    } else {
                        format!("{n} {op} {}", ch.of(&TEXTS[..3]))
                    })
                }
                6 if !sides.is_empty() => {
                    let s = &self.vars[ch.of(&sides)].name;
                    let op = ch.of(&["==", "!="]);
                    Some(if ch.one_in(2) {
                        format!("{s} {op} {}", self.vars[ch.of(&sides)].name)
                    } else {
                        format!("{s} {op} {}", ch.of(&["l", "r"]))
                    })
                }
                7 if depth < 2 => Some(format!(
                    "({} | {})",
                    self.test(ch, depth + 1),
                    self.test(ch, depth + 1)
                )),
                8 if depth < 2 => Some(format!(
                    "not ({} & {})",
                    self.test(ch, depth + 1),
                    self.test(ch, depth + 1)
                )),
                9 if self.stateful => Some("n > 1".to_string()),
                10 if self.degrees && !nums.is_empty() => {
                    let d = &self.vars[ch.of(&nums)].name;
                    Some(match ch.pick(3) {
                        0 => format!("up({d}, 0, 2)"),
                        1 => format!("down({d}, -1, 1)"),
                        _ => format!("tri({d}, -1, 0.5, 2)"),
                    })
                }
                11 => Some(ch.of(&["pa", "pb", "pc"]).to_string()),
                _ => None,
            };
            if let Some(got) = got {
                return got;
            }
        }
    }

    /// A condition: 1 to 4 conjuncts, of which 0 to 2 bind variables.
    fn condition(&mut self, ch: &mut Choices) -> String {
        let conjuncts = 1 + ch.pick(4);
        let mut binders = ch.pick(3).min(conjuncts);
        let mut parts = Vec::new();
        for i in 0..conjuncts {
            if binders > 0 && (binders == conjuncts - i || !ch.one_in(3)) {
                binders -= 1;
                let atom = self.atom(ch, true);
                parts.push(atom.text(&self.vars));
            } else {
                parts.push(self.test(ch, 0));
            }
        }
        parts.join(" & ")
    }

    /// The rule's persistence, reading its variables.
    fn persistence(&mut self, ch: &mut Choices) -> String {
        let nums = self.bound(|k| k == Kind::Num);
        if !self.stateful {
            return String::new();
        }
        match ch.pick(9) {
            0..=2 => String::new(),
            3 | 4 => format!(" or_while {}", self.test(ch, 0)),
            5 => format!(" min_time {}", ch.of(&[0.2, 0.5, 1.0])),
            6 if !nums.is_empty() => format!(" min_time {}", self.vars[ch.of(&nums)].name),
            7 => format!(" or_while {} min_time 0.3", self.test(ch, 0)),
            _ => format!(" commit_while {}", self.test(ch, 0)),
        }
    }

    /// The rule's actions: plain ones, bound numbers and arithmetic on them,
    /// enumerated variables selecting channels (undeclared and declared
    /// actions), memory writes, a timed sequence, sub-sequence calls.
    fn actions(&mut self, ch: &mut Choices, rule: &str, calls: bool) -> String {
        let sides = self.bound(|k| matches!(k, Kind::Side(_)));
        let nums = self.bound(|k| k == Kind::Num);
        let names = self.bound(|k| k == Kind::Name);
        loop {
            let got = match ch.pick(13) {
                0 => Some(rule.to_string()),
                1 | 2 => Some(format!("{rule}({})", self.number(ch))),
                3 if !sides.is_empty() => {
                    let s = &self.vars[ch.of(&sides)].name;
                    Some(format!("turn({s})"))
                }
                4 if !sides.is_empty() => {
                    let s = self.vars[ch.of(&sides)].name.clone();
                    Some(format!("steer({s}, {})", self.number(ch)))
                }
                5 if self.stateful => Some(format!(
                    "go({}), set(n, {})",
                    self.number(ch),
                    self.number(ch)
                )),
                6 if self.stateful => Some(format!("[{rule}({}): 0.3, stop]", self.number(ch))),
                7 | 8 if calls && !sides.is_empty() => {
                    let s = ch.of(&sides);
                    // `sub3` reads its parameter in a table atom: only
                    // `l | r` fits every enumerated field.
                    Some(if self.vars[s].kind == Kind::Side(0) && !ch.one_in(4) {
                        format!("sub3({})", self.vars[s].name)
                    } else {
                        format!("sub({})", self.vars[s].name)
                    })
                }
                9 if calls => Some("sub2".to_string()),
                10 => Some(format!("{rule}, go({})", self.number(ch))),
                // A numeric or `name` variable passed to a stateless
                // sequence: one instance, reading the caller's value.
                11 if calls && !nums.is_empty() => {
                    Some(format!("subd({})", self.vars[ch.of(&nums)].name))
                }
                12 if calls && !names.is_empty() => {
                    Some(format!("subw({})", self.vars[ch.of(&names)].name))
                }
                _ => None,
            };
            if let Some(got) = got {
                return got;
            }
        }
    }
}

/// A rule: `cond persistence -> actions;`.
fn rule(
    ch: &mut Choices,
    tables: &[TableDef],
    (stateful, degrees): (bool, bool),
    name: &str,
    calls: bool,
) -> String {
    let mut scope = Scope {
        tables,
        stateful,
        degrees,
        vars: Vec::new(),
        binders: 0,
    };
    let cond = scope.condition(ch);
    let persistence = scope.persistence(ch);
    let actions = scope.actions(ch, name, calls);
    format!("    {cond}{persistence} -> {actions};\n")
}

/// A part of a rule in the simple form, which the oracle computes.
#[derive(Debug, Clone)]
enum Part {
    Test(Atom),
    NotAtom(Atom),
    /// A bound number compared with a literal.
    Cmp(usize, &'static str, f64),
    /// A bound enumerated or `name` variable `==` (true) or `!=` a name.
    Eq(usize, bool, &'static str),
    /// Two bound numbers compared.
    CmpVars(usize, &'static str, usize),
    /// Two bound variables, both `name` or both enumerated (by the names
    /// their enumerations share), `==` (true) or `!=`.
    EqVars(usize, bool, usize),
    /// `down(D, a, b)` (true) or `up(D, a, b)` of a bound number: a truth
    /// that differs from slot to slot.
    Member(usize, bool, (f64, f64)),
    /// The truth percept `pa`.
    Percept,
}

/// A rule in a form §6 gives directly: one or two binding atoms
/// (the second may test the first's variables), then tests that bind
/// nothing, no persistence, an action.
#[derive(Debug, Clone)]
struct Simple {
    binders: Vec<Atom>,
    parts: Vec<Part>,
    /// An `or_while` of these parts, when not empty.
    hold: Vec<Part>,
    /// A `min_time`: a literal, or a bound number (the held value).
    min_time: Option<MinTime>,
    /// `commit_while` instead of `or_while` (with a non-empty `hold`).
    commit: bool,
    vars: Vec<Var>,
    /// Whether the action calls `sub` with the first enumerated variable
    /// (when there is one) instead of driving `o{r}`.
    call: bool,
}

#[derive(Debug, Clone, Copy)]
enum MinTime {
    Lit(f64),
    Var(usize),
}

/// A rule in the simple form; with `hold`, with an `or_while`, a
/// `min_time` or both.
fn simple(ch: &mut Choices, tables: &[TableDef], degrees: bool, hold: bool) -> Simple {
    let mut scope = Scope {
        tables,
        stateful: false,
        degrees,
        vars: Vec::new(),
        binders: 0,
    };
    let mut binders = vec![scope.atom(ch, true)];
    if ch.one_in(3) {
        binders.push(scope.atom(ch, true));
    }
    let n = ch.pick(4);
    let parts = simple_parts(ch, &mut scope, n);
    let (hold, min_time) = if hold {
        let nums = scope.bound(|k| k == Kind::Num);
        let min_time = match ch.pick(4) {
            1 => Some(MinTime::Lit(ch.of(&[0.2, 0.5, 1.0]))),
            2 if !nums.is_empty() => Some(MinTime::Var(ch.of(&nums))),
            _ => None,
        };
        let n = if min_time.is_some() {
            ch.pick(3)
        } else {
            1 + ch.pick(2)
        };
        (simple_parts(ch, &mut scope, n), min_time)
    } else {
        (Vec::new(), None)
    };
    Simple {
        binders,
        commit: !hold.is_empty() && ch.one_in(2),
        parts,
        hold,
        min_time,
        vars: scope.vars,
        call: ch.one_in(3),
    }
}

/// `n` parts that bind nothing, for [`simple`].
fn simple_parts(ch: &mut Choices, scope: &mut Scope, n: usize) -> Vec<Part> {
    let mut parts = Vec::new();
    for _ in 0..n {
        let nums = scope.bound(|k| k == Kind::Num);
        let syms = scope.bound(|k| k != Kind::Num);
        // Mostly parts that differ from slot to slot; the percept once.
        let part = loop {
            let got = match ch.pick(11) {
                0 => Some(Part::Test(scope.atom(ch, false))),
                1 => Some(Part::NotAtom(scope.atom(ch, false))),
                2 | 3 if scope.degrees && !nums.is_empty() => Some(Part::Member(
                    ch.of(&nums),
                    ch.one_in(2),
                    ch.of(&[(-1.0, 1.0), (0.0, 2.0), (0.0, 0.5), (0.25, 1.0)]),
                )),
                4 | 5 if !nums.is_empty() => Some(Part::Cmp(
                    ch.of(&nums),
                    ch.of(&["<", "<=", ">", ">=", "==", "!="]),
                    ch.of(&NUMBERS),
                )),
                6 | 7 if !syms.is_empty() => {
                    let v = ch.of(&syms);
                    let lit = match literal(ch, scope.vars[v].kind) {
                        Val::Sym(s) => s,
                        Val::Num(_) => unreachable!("a name"),
                    };
                    Some(Part::Eq(v, ch.one_in(2), lit))
                }
                8 if !parts.iter().any(|p| matches!(p, Part::Percept)) => Some(Part::Percept),
                9 if !nums.is_empty() => Some(Part::CmpVars(
                    ch.of(&nums),
                    ch.of(&["<", "<=", ">", ">=", "==", "!="]),
                    ch.of(&nums),
                )),
                10 if !syms.is_empty() => {
                    let v = ch.of(&syms);
                    let same: Vec<usize> = syms
                        .iter()
                        .copied()
                        .filter(|&w| scope.vars[w].kind.fits(scope.vars[v].kind))
                        .collect();
                    Some(Part::EqVars(v, ch.one_in(2), ch.of(&same)))
                }
                _ => None,
            };
            if let Some(got) = got {
                break got;
            }
        };
        parts.push(part);
    }
    parts
}

impl Simple {
    fn part_text(&self, p: &Part) -> String {
        match p {
            Part::Test(a) => a.text(&self.vars),
            Part::NotAtom(a) => format!("not {}", a.text(&self.vars)),
            Part::Cmp(v, op, c) => format!("{} {op} {c}", self.vars[*v].name),
            Part::CmpVars(v, op, w) => {
                format!("{} {op} {}", self.vars[*v].name, self.vars[*w].name)
            }
            Part::EqVars(v, eq, w) => {
                let op = if *eq { "==" } else { "!=" };
                format!("{} {op} {}", self.vars[*v].name, self.vars[*w].name)
            }
            Part::Eq(v, eq, s) => {
                let op = if *eq { "==" } else { "!=" };
                format!("{} {op} {s}", self.vars[*v].name)
            }
            Part::Member(v, down, (a, b)) => format!(
                "{}({}, {a}, {b})",
                if *down { "down" } else { "up" },
                self.vars[*v].name
            ),
            Part::Percept => "pa".to_string(),
        }
    }

    /// The rule's text, as rule `r` of its sequence (its action `o{r}`).
    fn text(&self, r: usize) -> String {
        let mut parts: Vec<String> = self.binders.iter().map(|a| a.text(&self.vars)).collect();
        parts.extend(self.parts.iter().map(|p| self.part_text(p)));
        let hold = if self.hold.is_empty() {
            String::new()
        } else {
            let hold: Vec<String> = self.hold.iter().map(|p| self.part_text(p)).collect();
            let kind = if self.commit {
                "commit_while"
            } else {
                "or_while"
            };
            format!(" {kind} {}", hold.join(" & "))
        };
        let hold = match self.min_time {
            None => hold,
            Some(MinTime::Lit(d)) => format!("{hold} min_time {d}"),
            Some(MinTime::Var(v)) => format!("{hold} min_time {}", self.vars[v].name),
        };
        let nums: Vec<&Var> = self.vars.iter().filter(|v| v.kind == Kind::Num).collect();
        let action = match (nums.first(), self.called()) {
            (_, Some(v)) => format!("sub({})", self.vars[v].name),
            (Some(v), None) => format!("o{r}({})", v.name),
            (None, None) => format!("o{r}"),
        };
        format!("    {}{hold} -> {action};\n", parts.join(" & "))
    }

    /// The variable the action passes to `sub`, if it calls it.
    fn called(&self) -> Option<usize> {
        let side = self
            .vars
            .iter()
            .position(|v| matches!(v.kind, Kind::Side(_)));
        side.filter(|_| self.call)
    }

    /// The truth of a part under the values `bound`.
    fn part_truth(
        &self,
        p: &Part,
        rows: &[Vec<Vec<Val>>],
        bound: &[Option<Val>],
        pa: f64,
        options: EvalOptions,
    ) -> f64 {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let any = |atom: &Atom| {
            rows[atom.table]
                .iter()
                .any(|row| matches(atom, row, bound, false))
        };
        let number = |v: usize| match bound[v] {
            Some(Val::Num(x)) => x,
            _ => unreachable!("a bound number"),
        };
        let compare = |x: f64, op: &str, y: f64| {
            b(match op {
                "<" => x < y,
                "<=" => x <= y,
                ">" => x > y,
                ">=" => x >= y,
                "==" => x == y,
                _ => x != y,
            })
        };
        match p {
            Part::Test(a) => b(any(a)),
            Part::NotAtom(a) => 1.0 - b(any(a)),
            Part::Cmp(v, op, c) => compare(number(*v), op, *c),
            Part::CmpVars(v, op, w) => compare(number(*v), op, number(*w)),
            Part::EqVars(v, eq, w) => b((bound[*v] == bound[*w]) == *eq),
            Part::Eq(v, eq, s) => b((bound[*v] == Some(Val::Sym(s))) == *eq),
            Part::Member(v, down, (lo, hi)) => {
                let x = number(*v);
                let up = if x <= *lo {
                    0.0
                } else if x >= *hi {
                    1.0
                } else {
                    (x - lo) / (hi - lo)
                };
                options.cut(if *down { 1.0 - up } else { up })
            }
            Part::Percept => options.cut(pa),
        }
    }

    /// Crisp §5.3: the condition and the hold under the values `held`
    /// (every binding atom then binds nothing: some row matches them).
    fn held(
        &self,
        rows: &[Vec<Vec<Val>>],
        held: &[Option<Val>],
        pa: f64,
        options: EvalOptions,
    ) -> (bool, bool) {
        let k = self
            .binders
            .iter()
            .all(|a| rows[a.table].iter().any(|row| matches(a, row, held, true)))
            && self
                .parts
                .iter()
                .all(|p| self.part_truth(p, rows, held, pa, options) == 1.0);
        let h = self
            .hold
            .iter()
            .all(|p| self.part_truth(p, rows, held, pa, options) == 1.0);
        (k, h && !self.hold.is_empty())
    }

    /// §6 on one frame: the truth of the condition, the maximum over the
    /// combinations of the binding atoms' slots (`maxes`), and the first
    /// combination that reaches it, the first atom outermost.
    fn oracle(
        &self,
        rows: &[Vec<Vec<Val>>],
        maxes: &[usize],
        pa: f64,
        options: EvalOptions,
    ) -> (f64, Vec<usize>) {
        let t = options.tnorm;
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let mut best: Option<(f64, Vec<usize>)> = None;
        let combinations: usize = maxes.iter().product();
        for c in 0..combinations {
            let mut slots = vec![0; maxes.len()];
            let mut rest = c;
            for (j, m) in maxes.iter().enumerate().rev() {
                slots[j] = rest % m;
                rest /= m;
            }
            // A slot without a row makes its atom, so the condition, 0.
            let found: Option<Vec<&Vec<Val>>> = self
                .binders
                .iter()
                .zip(&slots)
                .map(|(a, &k)| rows[a.table].get(k))
                .collect();
            let k_truth = match found {
                None => 0.0,
                Some(found) => {
                    let mut bound = vec![None; self.vars.len()];
                    let mut acc = 1.0;
                    for (j, (atom, row)) in self.binders.iter().zip(found).enumerate() {
                        // Bound first: a variable named twice in the atom
                        // tests its own row's fields for equality.
                        for (arg, &cell) in atom.args.iter().zip(row) {
                            if let Arg::New(v) = arg {
                                bound[*v] = Some(cell);
                            }
                        }
                        let x = b(matches(atom, row, &bound, false));
                        acc = if j == 0 { x } else { t.and(acc, x) };
                    }
                    for p in &self.parts {
                        let x = self.part_truth(p, rows, &bound, pa, options);
                        acc = t.and(acc, x);
                    }
                    acc
                }
            };
            if best.as_ref().is_none_or(|(v, _)| k_truth > *v) {
                best = Some((k_truth, slots));
            }
        }
        best.expect("a table has a slot")
    }
}

/// Whether `row` matches `atom` under the values `bound`; with `fixed`, the
/// variables it would bind are fixed too (a held binding).
fn matches(atom: &Atom, row: &[Val], bound: &[Option<Val>], fixed: bool) -> bool {
    atom.args.iter().zip(row).all(|(arg, &cell)| match arg {
        Arg::New(v) if fixed => bound[*v] == Some(cell),
        Arg::New(_) | Arg::Any => true,
        Arg::Bound(v) => bound[*v] == Some(cell),
        Arg::Lit(l) => *l == cell,
    })
}

/// A random program: its tables, its text, and its rules in the oracle's
/// simple form.
#[derive(Clone)]
struct Program {
    tables: Vec<TableDef>,
    text: String,
    /// The main sequence's rules in the simple form, by index.
    simple: Vec<(usize, Simple)>,
}

/// A failing case shows the program's text.
impl std::fmt::Debug for Program {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "\n{}", self.text)
    }
}

/// A program from the random choices `raw`; with `degrees`, its
/// conditions may take membership degrees of bound numbers; with `held`,
/// only a first rule in its simple form with an `or_while`, then two
/// rules without tables.
fn program_from(raw: &[u32], degrees: bool, held: bool) -> Program {
    let mut ch = Choices::new(raw);
    let tables: Vec<TableDef> = (0..1 + ch.pick(3))
        .map(|_| TableDef {
            fields: (0..1 + ch.pick(3))
                .map(|_| match ch.pick(4) {
                    0 => Kind::Num,
                    1 => Kind::Side(0),
                    2 => Kind::Side(1),
                    _ => Kind::Name,
                })
                .collect(),
            max: 1 + ch.pick(8),
        })
        .collect();
    // A third of the programs keep no state.
    let stateful = !ch.one_in(3);
    let mut text = String::from("action steer(side: l | m | r, rate);\naction go(v: -2..2);\n");
    if stateful {
        text.push_str("mem n = 0;\n");
    }
    for (t, def) in tables.iter().enumerate() {
        let fields: Vec<String> = def
            .fields
            .iter()
            .enumerate()
            .map(|(f, kind)| match kind {
                Kind::Num => format!("f{f}"),
                Kind::Side(s) => format!("f{f}: {}", SIDES[*s].join(" | ")),
                Kind::Name => format!("f{f}: name"),
            })
            .collect();
        text.push_str(&format!(
            "table {}({}) max {};\n",
            TABLE_NAMES[t],
            fields.join(", "),
            def.max
        ));
    }
    if held {
        let simple = simple(&mut ch, &tables, degrees, true);
        // First, or after a rule without tables.
        let r = ch.pick(2);
        let above = if r == 1 { "    pb -> r0;\n" } else { "" };
        text.push_str(&format!(
            "main seq s {{\n{above}{}    pc -> r2;\n    true -> idle;\n}}\n",
            simple.text(r)
        ));
        return Program {
            tables,
            text,
            simple: vec![(r, simple)],
        };
    }
    // Rules in the simple form, whose K and bound values are computed here
    // (the first rule half the time, the others a third), among the others.
    let mut simples = Vec::new();
    text.push_str("main seq s {\n");
    for r in 0..2 + ch.pick(5) {
        if ch.one_in(if r == 0 { 2 } else { 3 }) {
            let s = simple(&mut ch, &tables, degrees, false);
            text.push_str(&s.text(r));
            simples.push((r, s));
        } else {
            text.push_str(&rule(
                &mut ch,
                &tables,
                (stateful, degrees),
                &format!("r{r}"),
                true,
            ));
        }
    }
    text.push_str("    true -> idle;\n}\n");
    let (hold, min_time) = if stateful {
        (" or_while pa", " min_time 0.2")
    } else {
        ("", "")
    };
    text.push_str(&format!(
        "seq sub(s) {{\n    near(s) -> push(s);\n    pb{hold} -> go(px);\n    true -> wait(s);\n}}\n"
    ));
    // A sequence whose parameter (a value of `l | r`) is a literal in a
    // table atom of its instance, beside a variable that atom binds.
    let side = tables.iter().enumerate().find_map(|(t, def)| {
        let f = def.fields.iter().position(|k| matches!(k, Kind::Side(_)))?;
        Some((t, f))
    });
    let sub3 = match side {
        Some((t, f)) => {
            let args: Vec<String> = tables[t]
                .fields
                .iter()
                .enumerate()
                .map(|(g, k)| match (g == f, k) {
                    (true, _) => "s".to_string(),
                    (false, Kind::Num) => format!("D{g}"),
                    (false, _) => "_".to_string(),
                })
                .collect();
            let number = (0..args.len())
                .find(|&g| args[g].starts_with('D'))
                .map_or("1".to_string(), |g| format!("D{g}"));
            format!(
                "    {}({}) -> push3(s, {number});\n",
                TABLE_NAMES[t],
                args.join(", ")
            )
        }
        None => String::new(),
    };
    text.push_str(&format!(
        "seq sub3(s) {{\n{sub3}    true -> wait3(s);\n}}\n"
    ));
    // Stateless sequences of a numeric and a `name` parameter, which a
    // table atom reads as a value its field must equal.
    let atom_with = |kind: Kind, param: &str| {
        tables.iter().enumerate().find_map(|(t, def)| {
            let f = def.fields.iter().position(|&k| k == kind)?;
            let args: Vec<&str> = (0..def.fields.len())
                .map(|g| if g == f { param } else { "_" })
                .collect();
            Some(format!("{}({})", TABLE_NAMES[t], args.join(", ")))
        })
    };
    let hit = |kind, param, action: &str| {
        atom_with(kind, param).map_or(String::new(), |a| format!("    {a} -> {action};\n"))
    };
    // In a stateful program the two keep state of their own, so that a
    // changed argument makes a new instance (CONTRACT-2 §5, registers with
    // a `fresh` gate).
    let (keep_d, keep_w) = if stateful {
        (" min_time 0.3", " or_while pb")
    } else {
        ("", "")
    };
    text.push_str(&format!(
        "seq subd(v) {{\n    px > v{keep_d} -> pushd(v * 2);\n{}    true -> idled(v + px);\n}}\n",
        hit(Kind::Num, "v", "hitd(v)")
    ));
    text.push_str(&format!(
        "seq subw(w) {{\n    w == bob & pa{keep_w} -> namew;\n{}    w != amy -> otherw;\n    true -> idlew;\n}}\n",
        hit(Kind::Name, "w", "hitw")
    ));
    text.push_str("seq sub2 {\n");
    for r in 0..ch.pick(3) {
        text.push_str(&rule(
            &mut ch,
            &tables,
            (stateful, degrees),
            &format!("q{r}"),
            false,
        ));
    }
    text.push_str(&format!(
        "    pa{min_time} -> go(1);\n    true -> idle;\n}}\n"
    ));
    Program {
        tables,
        text,
        simple: simples,
    }
}

fn any_program() -> impl Strategy<Value = Program> {
    prop::collection::vec(any::<u32>(), 0..300).prop_map(|raw| program_from(&raw, true, false))
}

/// One tick: each table's rows (by declaration), the input vector, time.
#[derive(Debug, Clone)]
struct Tick {
    rows: Vec<Vec<Vec<Val>>>,
    inputs: Vec<f64>,
    time: f64,
}

/// A frame sequence for `net` from the random choices `raw`: each table 0
/// to `max` rows (often a repeat of the row before, for ties), coded as
/// every host codes them (`Field::code`, one `NameCodes` for the run);
/// every other truth input crisp or, in a fuzzy run (never with `crisp`),
/// fuzzy; `px` a number;
/// time steps of 0 to 0.5 s, now and then 3 s.
fn ticks(net: &Netlist, tables: &[TableDef], raw: &[u32], crisp: bool) -> Vec<Tick> {
    let mut ch = Choices::new(raw);
    let fuzzy = ch.one_in(2) && !crisp;
    let mut in_table = vec![false; net.inputs.len()];
    for t in &net.tables.tables {
        for &i in t.present.iter().chain(&t.values) {
            in_table[i as usize] = true;
        }
    }
    let mut names = NameCodes::default();
    let mut time = 0.0;
    (0..1 + ch.pick(16))
        .map(|_| {
            time += ch.of(&[0.1, 0.0, 0.2, 0.5, 3.0]);
            let mut inputs = vec![0.0; net.inputs.len()];
            for (i, input) in net.inputs.iter().enumerate() {
                if in_table[i] {
                    continue;
                }
                inputs[i] = match input.kind {
                    InputKind::Number => ch.of(&NUMBERS),
                    InputKind::Truth if fuzzy => ch.of(&[0.0, 1.0, 0.3, 0.5, 0.8]),
                    InputKind::Truth => ch.of(&[0.0, 1.0]),
                };
            }
            let mut rows = Vec::new();
            for (t, def) in tables.iter().enumerate() {
                let mut table: Vec<Vec<Val>> = Vec::new();
                for _ in 0..ch.pick(def.max + 1) {
                    let row = match table.last() {
                        Some(last) if ch.one_in(3) => last.clone(),
                        _ => def
                            .fields
                            .iter()
                            .map(|&kind| match kind {
                                Kind::Num => Val::Num(ch.of(&NUMBERS)),
                                Kind::Side(s) => Val::Sym(ch.of(SIDES[s])),
                                Kind::Name => Val::Sym(ch.of(&TEXTS)),
                            })
                            .collect(),
                    };
                    table.push(row);
                }
                // A table the program never reads is not in the netlist.
                if let Some(nt) = net.tables.tables.iter().find(|x| x.name == TABLE_NAMES[t]) {
                    for slot in 0..def.max {
                        nt.clear_slot(slot, &mut inputs);
                    }
                    for (slot, row) in table.iter().enumerate() {
                        inputs[nt.present[slot] as usize] = 1.0;
                        for (f, (field, cell)) in nt.fields.iter().zip(row).enumerate() {
                            let cell = match cell {
                                Val::Num(x) => Cell::Number(*x),
                                Val::Sym(s) => Cell::Text(s),
                            };
                            inputs[nt.field_input(slot, f)] = field
                                .code(cell, &net.tables, &mut names)
                                .expect("a row of the declared shape");
                        }
                    }
                }
                rows.push(table);
            }
            Tick { rows, inputs, time }
        })
        .collect()
}

fn any_ticks() -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(any::<u32>(), 0..4000)
}

fn compile(program: &Program) -> Netlist {
    trc_lower::compile(&program.text, None).unwrap_or_else(|e| {
        panic!(
            "a generated program must compile (a generator bug otherwise):\n{}\n{e:?}",
            program.text
        )
    })
}

/// Checks the reference's rule `r` of the main sequence against
/// [`Simple::oracle`]: its condition, and every variable's selected value
/// (the picked slot's).
fn check_oracle(
    (r, simple): &(usize, Simple),
    program: &Program,
    net: &Netlist,
    reference: &Evaluator,
    tick: &Tick,
    options: EvalOptions,
) -> Result<(), TestCaseError> {
    let block = &net.blocks[net.instances[0].blocks[*r] as usize];
    let Node::Chain(chain) = net.nodes[block.input as usize] else {
        return Err(TestCaseError::fail(format!(
            "rule {r}'s K is not a chain\n{}",
            program.text
        )));
    };
    let pa = net
        .inputs
        .iter()
        .position(|i| i.key == "pa")
        .map_or(0.0, |i| tick.inputs[i]);
    // The slots of the binding atoms' tables, rows or not.
    let maxes: Vec<usize> = simple
        .binders
        .iter()
        .map(|a| program.tables[a.table].max)
        .collect();
    let (k, pick) = simple.oracle(&tick.rows, &maxes, pa, options);
    let ctx = || format!("at {:.1} s ({options:?})\n{}", tick.time, program.text);
    // The rule's K (its activation also depends on the rules that commit).
    prop_assert_eq!(
        reference.value(block.input).to_bits(),
        k.to_bits(),
        "rule {}'s K: {} vs §6's {} (slots {:?}), {:?}: {}",
        r,
        reference.value(block.input),
        k,
        pick,
        tick.rows,
        ctx()
    );
    for v in &simple.vars {
        let table = net
            .tables
            .tables
            .iter()
            .find(|t| t.name == TABLE_NAMES[simple.binders[v.binder].table])
            .expect("the binding atom's table");
        let s = net
            .tables
            .selectors
            .iter()
            .position(|s| s.chain == chain && s.name == v.name);
        // A variable the rest of the rule never reads has no selector.
        let Some(s) = s else { continue };
        let node = net
            .nodes
            .iter()
            .position(|n| *n == Node::Select(s as u32))
            .expect("a selector's node");
        let want = tick.inputs[table.field_input(pick[v.binder], v.field)];
        prop_assert_eq!(
            reference.value(node as u32).to_bits(),
            want.to_bits(),
            "{} bound from slots {:?} of {:?}: {}",
            v.name,
            pick,
            tick.rows,
            ctx()
        );
    }
    // A call of `sub` with an enumerated variable, crisp: the instance of
    // the variable's value is enabled while the rule is chosen (one
    // instance per value), and its first rule `near(s) -> push(s)` reads
    // that value's key.
    if let (Some(v), Mode::Crisp) = (simple.called(), options.mode) {
        let var = &simple.vars[v];
        let row = tick.rows[simple.binders[var.binder].table].get(pick[var.binder]);
        let value = row.map(|row| row[var.field]);
        let caller = net.instances[0].blocks[*r];
        let chosen = reference.activation(caller) == 1.0;
        let mut called = 0;
        for instance in net.instances.iter().filter(|i| i.caller == Some(caller)) {
            let trc_ir::ArgValue::Name(name) = &instance.args[0] else {
                unreachable!("an enumerated value")
            };
            let near = net
                .inputs
                .iter()
                .position(|i| i.key == format!("near({name})"))
                .expect("the instance's percept");
            let enabled = chosen && matches!(value, Some(Val::Sym(s)) if s == name);
            called += usize::from(enabled);
            let want = enabled && options.cut(tick.inputs[near]) == 1.0;
            prop_assert_eq!(
                reference.activation(instance.blocks[0]),
                if want { 1.0 } else { 0.0 },
                "sub({}) called by rule {} with {} = {:?}: {}",
                name,
                r,
                var.name,
                value,
                ctx()
            );
        }
        prop_assert_eq!(called, usize::from(chosen), "{}", ctx());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(100), ..ProptestConfig::default() })]

    /// Issue 15 point 3: every engine evaluates tables to the reference's
    /// bits, tick by tick (activations, commands, goal, faults, memory);
    /// and the reference's rules in the simple form are §6's.
    #[test]
    fn every_engine_evaluates_tables_as_the_reference(
        program in any_program(),
        raw in any_ticks(),
        options in any_options(),
    ) {
        let net = compile(&program);
        let text = &program.text;
        // Every engine that takes the netlist: `trc_eval::engine`'s pick,
        // and the fast engines by name when they take it.
        let mut engines: Vec<Box<dyn Engine + '_>> = vec![engine(&net, options)];
        if let Some(chain) = ChainEngine::new(&net, options) {
            engines.push(Box::new(chain));
        }
        if let Some(jit) = JitEngine::new(&net, options) {
            engines.push(Box::new(jit));
        }
        let mut reference = Evaluator::new(&net, options);
        let mut want_state = State::new(&net);
        let mut states: Vec<State> = engines.iter().map(|e| e.state()).collect();
        for (tick, frame) in ticks(&net, &program.tables, &raw, false).iter().enumerate() {
            reference.step(&frame.inputs, frame.time, &mut want_state);
            for simple in &program.simple {
                check_oracle(simple, &program, &net, &reference, frame, options)?;
            }
            for (e, state) in engines.iter_mut().zip(&mut states) {
                e.step(&frame.inputs, frame.time, state);
                let ctx = || format!("{} at tick {tick} ({options:?}) rows {:?}\n{text}", e.name(), frame.rows);
                if let Err(why) = crate::common::same_tick(&net, &**e, state, &reference, &want_state) {
                    prop_assert!(false, "{}: {}", why, ctx());
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(100), ..ProptestConfig::default() })]

    /// The fast engines take every table program, so that the property
    /// above compares them (`trc_eval::engine` then picks one of them).
    #[test]
    fn the_fast_engines_take_every_table_program(
        program in any_program(),
        options in any_options(),
    ) {
        let net = compile(&program);
        prop_assert!(ChainEngine::new(&net, options).is_some(), "{}", program.text);
        prop_assert_ne!(engine(&net, options).name(), "reference", "{}", program.text);
    }
}

/// A stateful program with a table (a memory write of a bound number)
/// once made `ChainEngine::new`, `JitEngine::new` and `trc_eval::engine`
/// panic in `carry::split`, which built a tape of its `Chain`/`Select`/
/// `Bound` gates before `Shape::of` was asked; now the fast engines take it.
#[test]
fn a_stateful_table_program_runs_on_the_fast_engines() {
    let text = "table t(f) max 2;\nmem n = 0;\nmain seq s { t(D) -> set(n, D); true -> idle; }\n";
    let net = trc_lower::compile(text, None).expect("compiles");
    for mode in [Mode::Crisp, Mode::Fuzzy] {
        let options = EvalOptions {
            mode,
            ..EvalOptions::default()
        };
        assert!(ChainEngine::new(&net, options).is_some(), "{mode:?}");
        let _ = JitEngine::new(&net, options);
        assert_ne!(engine(&net, options).name(), "reference", "{mode:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(100), ..ProptestConfig::default() })]

    /// CONTRACT-2 §5 with §6: "with crisp inputs this is exactly the crisp
    /// rule", held bindings included (docs/language.md: the held term is
    /// `T(p, S(K, H))` so that it is): on crisp frames, and conditions
    /// without membership degrees, fuzzy mode gives crisp mode's bits.
    #[test]
    fn fuzzy_tables_on_crisp_frames_are_the_crisp_tables(
        program in prop::collection::vec(any::<u32>(), 0..300)
            .prop_map(|raw| program_from(&raw, false, false)),
        raw in any_ticks(),
        options in any_options(),
    ) {
        let net = compile(&program);
        let text = &program.text;
        let crisp = EvalOptions { mode: Mode::Crisp, ..options };
        let fuzzy = EvalOptions { mode: Mode::Fuzzy, ..options };
        let mut c = Evaluator::new(&net, crisp);
        let mut f = Evaluator::new(&net, fuzzy);
        let (mut sc, mut sf) = (State::new(&net), State::new(&net));
        for (tick, frame) in ticks(&net, &program.tables, &raw, true).iter().enumerate() {
            c.step(&frame.inputs, frame.time, &mut sc);
            f.step(&frame.inputs, frame.time, &mut sf);
            let ctx = || format!("tick {tick} ({options:?}) rows {:?}\n{text}", frame.rows);
            for b in 0..net.blocks.len() as u32 {
                prop_assert_eq!(
                    c.activation(b).to_bits(),
                    f.activation(b).to_bits(),
                    "block {}: {}", b, ctx()
                );
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(c.commands()), bits(f.commands()), "{}", ctx());
            prop_assert_eq!(bits(sc.memory()), bits(sf.memory()), "{}", ctx());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(100), ..ProptestConfig::default() })]

    /// CONTRACT-2 §5 with §6, crisp, computed here: a rule `K or_while C
    /// min_time D` (either part or both) that binds variables, chosen on
    /// the previous tick, first evaluates `K` and `H = C ∨ age < D` under
    /// the values it was bound to then, and keeps them if either holds;
    /// only otherwise is it bound afresh (§6's first solution), or not
    /// chosen. With `commit_while` it is chosen while `H` holds under them
    /// whatever the rule above it says (and else like the others with `K`).
    /// The stretch of being chosen (`age`) goes on through a fresh binding.
    #[test]
    fn a_held_rule_keeps_its_binding_while_its_condition_or_hold_holds_under_it(
        program in prop::collection::vec(any::<u32>(), 0..300)
            .prop_map(|raw| program_from(&raw, false, true)),
        raw in any_ticks(),
        options in any_options(),
    ) {
        let options = EvalOptions { mode: Mode::Crisp, ..options };
        let net = compile(&program);
        let (r, simple) = &program.simple[0];
        let block = net.instances[0].blocks[*r];
        // The choice between the held values and the fresh ones: the one
        // chain without atoms (no other rule binds).
        let chain = net
            .tables
            .chains
            .iter()
            .position(|c| c.atoms.is_empty())
            .expect("the held rule's choice") as u32;
        let maxes: Vec<usize> = simple.binders.iter().map(|a| program.tables[a.table].max).collect();
        let mut reference = Evaluator::new(&net, options);
        let mut state = State::new(&net);
        // The values (and their codes) the rule was bound to on the
        // previous tick, if it was chosen then.
        let mut prev: Option<Vec<(Val, f64)>> = None;
        // The first tick of the rule's current stretch of being chosen.
        let mut start = f64::NAN;
        for (tick, frame) in ticks(&net, &program.tables, &raw, true).iter().enumerate() {
            reference.step(&frame.inputs, frame.time, &mut state);
            let pa = net
                .inputs
                .iter()
                .position(|i| i.key == "pa")
                .map_or(0.0, |i| frame.inputs[i]);
            let (k, pick) = simple.oracle(&frame.rows, &maxes, pa, options);
            // Whether the rule `pb -> r0` above it (if any) holds.
            let pb = net
                .inputs
                .iter()
                .position(|i| i.key == "pb")
                .map_or(0.0, |i| frame.inputs[i]);
            let above = *r == 1 && pb == 1.0;
            // Under the held values: K, and H = C | age < D.
            let held = prev.as_ref().map(|held| {
                let held: Vec<Option<Val>> = held.iter().map(|&(v, _)| Some(v)).collect();
                let (k, h) = simple.held(&frame.rows, &held, pa, options);
                // `age < D`, one IEEE subtraction; D under the held values.
                let young = simple.min_time.is_some_and(|d| {
                    let d = match d {
                        MinTime::Lit(d) => d,
                        MinTime::Var(v) => match held[v] {
                            Some(Val::Num(x)) => x,
                            _ => unreachable!("a number"),
                        },
                    };
                    frame.time - start < d
                });
                (k, h || young)
            });
            // §5: committed while H holds under the held values, whatever
            // the rules above say; else after the rules above, kept while
            // K or (for `or_while`/`min_time`) H holds under them.
            let committed = simple.commit && held.is_some_and(|(_, h)| h);
            let kept = committed
                || (!above
                    && held.is_some_and(|(k, h)| k || (h && !simple.commit)));
            let chosen = kept || (!above && k == 1.0);
            let ctx = || format!(
                "tick {tick}: kept {kept}, fresh {k} at {pick:?}, held {prev:?}, rows {:?}\n{}",
                frame.rows, program.text
            );
            prop_assert_eq!(
                reference.activation(block),
                if chosen { 1.0 } else { 0.0 },
                "{}", ctx()
            );
            if !chosen {
                prev = None;
                continue;
            }
            if prev.is_none() {
                start = frame.time;
            }
            let values: Vec<(Val, f64)> = if kept {
                prev.clone().expect("kept")
            } else {
                simple
                    .vars
                    .iter()
                    .map(|v| {
                        let atom = &simple.binders[v.binder];
                        let table = net
                            .tables
                            .tables
                            .iter()
                            .find(|t| t.name == TABLE_NAMES[atom.table])
                            .expect("the binding atom's table");
                        let slot = pick[v.binder];
                        let row = &frame.rows[atom.table][slot];
                        (row[v.field], frame.inputs[table.field_input(slot, v.field)])
                    })
                    .collect()
            };
            for (v, &(_, code)) in simple.vars.iter().zip(&values) {
                let s = net
                    .tables
                    .selectors
                    .iter()
                    .position(|s| s.chain == chain && s.name == v.name);
                // A variable the rest of the rule never reads has no selector.
                let Some(s) = s else { continue };
                let node = net
                    .nodes
                    .iter()
                    .position(|n| *n == Node::Select(s as u32))
                    .expect("a selector's node");
                prop_assert_eq!(
                    reference.value(node as u32).to_bits(),
                    code.to_bits(),
                    "{} = {}: {}",
                    v.name,
                    reference.value(node as u32),
                    ctx()
                );
            }
            prev = Some(values);
        }
    }
}

/// Two enumerations compare by the names they share, not by index: `r`
/// is the second value of `l | r` and `m` the second of `l | m | r`.
#[test]
fn variables_of_two_enumerations_compare_by_name() {
    let text = "table ta(f0: l | r) max 1;\ntable tb(f0: l | m | r) max 1;\n\
                main seq s {\n    ta(S0) & tb(S1) & S0 == S1 -> same;\n    \
                ta(S0) & tb(S0) -> shared;\n    true -> idle;\n}\n";
    let net = trc_lower::compile(text, None).expect("compiles");
    let mut names = NameCodes::default();
    for (a, b, same) in [("r", "m", false), ("r", "r", true), ("l", "l", true)] {
        let mut inputs = vec![0.0; net.inputs.len()];
        for (t, cell) in net.tables.tables.iter().zip([a, b]) {
            inputs[t.present[0] as usize] = 1.0;
            inputs[t.field_input(0, 0)] = t.fields[0]
                .code(Cell::Text(cell), &net.tables, &mut names)
                .expect("a value");
        }
        for mode in [Mode::Crisp, Mode::Fuzzy] {
            let options = EvalOptions {
                mode,
                ..EvalOptions::default()
            };
            let mut reference = Evaluator::new(&net, options);
            let mut state = State::new(&net);
            reference.step(&inputs, 0.0, &mut state);
            // Both rules' K: `==`, and a later atom testing the variable.
            let want = if same { 1.0 } else { 0.0 };
            for block in &net.blocks[..2] {
                assert_eq!(reference.value(block.input), want, "{a}, {b}: {}", block.id);
            }
        }
    }
}
