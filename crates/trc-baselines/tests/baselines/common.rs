//! The random program generator and frames shared by the property tests.

use std::collections::HashMap;
use std::fmt::Write;

use trc_baselines::naive;
use trc_ir::InputKind;

/// SplitMix64: a tiny deterministic generator driven by proptest's seed.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A number with at most two decimals in [lo, hi].
    pub fn number(&mut self, lo: f64, hi: f64) -> f64 {
        ((lo + self.unit() * (hi - lo)) * 100.0).round() / 100.0
    }
}

#[derive(Clone, Copy, PartialEq)]
pub enum Param {
    /// Bound to a bar-like name, used as a percept argument.
    Name,
    /// Bound to a number in [0, 1], used as a value, threshold or constant.
    Number,
}

pub struct Def {
    pub name: String,
    pub params: Vec<(String, Param)>,
}

pub struct Gen {
    pub rng: Rng,
    pub preds: Vec<Def>,
    pub seqs: Vec<Def>,
    /// Whether programs use CONTRACT-2 §4: action declarations, `num`s,
    /// arithmetic in conditions and action values.
    pub arith: bool,
    /// The `num`s defined so far, with their parameter counts.
    pub nums: Vec<(String, usize)>,
}

/// The declarations of every arithmetic program: two numeric arguments
/// (channels `drive.left`, `drive.right`), an enumerated one with a default
/// (channels `turn(left)`, `turn(right)`), a range wider than [−1, 1], an
/// unbounded argument, and none.
const DECLARATIONS: &str = "action drive(left: -1..1, right: -0.5..1);
action turn(dir: left | right, rate: 0..1 = 1);
action thrust(power: -2..2);
action level(v);
action beep;
";

const TRUTH: [&str; 4] = ["p", "q", "r", "s"];
const NUMERIC: [&str; 2] = ["x", "y"];
const NAMES: [&str; 3] = ["a", "b", "c"];

impl Gen {
    pub fn new(seed: u64) -> Self {
        Gen {
            rng: Rng(seed),
            preds: Vec::new(),
            seqs: Vec::new(),
            arith: false,
            nums: Vec::new(),
        }
    }

    /// A generator of programs with arithmetic (CONTRACT-2 §4).
    pub fn arith(seed: u64) -> Self {
        Gen {
            arith: true,
            ..Gen::new(seed)
        }
    }

    /// A numeric expression. `locals` are the parameters of the `num` being
    /// defined (whose body sees no sequence parameters: `scope` is then
    /// empty); `nums_below` limits which `num`s it may call (no cycles).
    fn expr(
        &mut self,
        depth: usize,
        scope: &[(String, Param)],
        locals: &[String],
        nums_below: usize,
    ) -> String {
        if depth == 0 || self.rng.chance(35) {
            return match self.rng.below(10) {
                0 => ["0", "-0", "1", "1000000", "0.000001", "3"][self.rng.below(6)].to_string(),
                1 => format!("{}", self.rng.number(-3.0, 3.0)),
                2 | 3 => self.value(scope),
                4 => {
                    let numbers = self.params_of(Param::Number, scope);
                    if numbers.is_empty() {
                        "x".into()
                    } else {
                        numbers[self.rng.below(numbers.len())].clone()
                    }
                }
                5 if !locals.is_empty() => locals[self.rng.below(locals.len())].clone(),
                6 | 7 if nums_below > 0 => {
                    let (name, arity) = self.nums[self.rng.below(nums_below)].clone();
                    if arity == 0 {
                        name
                    } else {
                        let args: Vec<String> = (0..arity)
                            .map(|_| self.expr(depth.saturating_sub(1), scope, locals, nums_below))
                            .collect();
                        format!("{name}({})", args.join(", "))
                    }
                }
                8 => "now".into(),
                _ => NUMERIC[self.rng.below(NUMERIC.len())].to_string(),
            };
        }
        let d = depth - 1;
        let sub = |g: &mut Gen| g.expr(d, scope, locals, nums_below);
        match self.rng.below(9) {
            0..=2 => {
                let mut text = sub(self);
                for _ in 0..1 + self.rng.below(2) {
                    let op = ["+", "-", "*", "/"][self.rng.below(4)];
                    write!(text, " {op} {}", sub(self)).unwrap();
                }
                text
            }
            3 => {
                let a = sub(self);
                if a.starts_with('-') {
                    format!("-({a})")
                } else {
                    format!("-{a}")
                }
            }
            4 => format!(
                "{}({})",
                ["abs", "sqrt", "sin", "cos"][self.rng.below(4)],
                sub(self)
            ),
            5 => format!(
                "{}({}, {})",
                ["atan2", "hypot"][self.rng.below(2)],
                sub(self),
                sub(self)
            ),
            6 => {
                let f = ["min", "max"][self.rng.below(2)];
                let n = 2 + self.rng.below(2);
                let args: Vec<String> = (0..n).map(|_| sub(self)).collect();
                format!("{f}({})", args.join(", "))
            }
            7 => format!("clamp({}, {}, {})", sub(self), sub(self), sub(self)),
            _ => format!("({})", sub(self)),
        }
    }

    /// An expression that is never a bare name or number, so that it reads
    /// as an expression wherever it stands (a bare name is a literal name
    /// in an action, a bare number a fuzzy constant in a condition).
    fn compound(&mut self, depth: usize, scope: &[(String, Param)]) -> String {
        let e = self.expr(depth, scope, &[], self.nums.len());
        if e.chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '.')
        {
            format!("({e})")
        } else {
            e
        }
    }

    /// A declared numeric argument in `lo..hi`: a literal in range, or an
    /// expression that reads a percept (so it never folds to a constant,
    /// which would have to be in range); clamped to the range when blended.
    fn declared_arg(&mut self, scope: &[(String, Param)], lo: f64, hi: f64) -> String {
        if self.rng.chance(25) {
            format!("{}", self.rng.number(lo, hi))
        } else if self.rng.chance(20) {
            NUMERIC[self.rng.below(NUMERIC.len())].to_string()
        } else {
            format!("{} * {}", self.value(scope), self.compound(2, scope))
        }
    }

    fn params_of(&self, kind: Param, scope: &[(String, Param)]) -> Vec<String> {
        scope
            .iter()
            .filter(|(_, k)| *k == kind)
            .map(|(n, _)| n.clone())
            .collect()
    }

    fn name_arg(&mut self, scope: &[(String, Param)]) -> String {
        let params = self.params_of(Param::Name, scope);
        if !params.is_empty() && self.rng.chance(60) {
            params[self.rng.below(params.len())].clone()
        } else {
            NAMES[self.rng.below(NAMES.len())].to_string()
        }
    }

    fn number_arg(&mut self, scope: &[(String, Param)], lo: f64, hi: f64) -> String {
        let params = self.params_of(Param::Number, scope);
        if !params.is_empty() && self.rng.chance(50) {
            params[self.rng.below(params.len())].clone()
        } else {
            format!("{}", self.rng.number(lo, hi))
        }
    }

    fn value(&mut self, scope: &[(String, Param)]) -> String {
        let base = NUMERIC[self.rng.below(NUMERIC.len())];
        if self.rng.chance(30) {
            format!("{base}({})", self.name_arg(scope))
        } else {
            base.to_string()
        }
    }

    fn args_for(&mut self, params: &[(String, Param)], scope: &[(String, Param)]) -> String {
        if params.is_empty() {
            return String::new();
        }
        let args: Vec<String> = params
            .iter()
            .map(|(_, k)| match k {
                Param::Name => self.name_arg(scope),
                Param::Number => self.number_arg(scope, 0.0, 1.0),
            })
            .collect();
        format!("({})", args.join(", "))
    }

    /// A condition; `preds_below` limits which predicates it may call (no cycles).
    fn cond(&mut self, depth: usize, scope: &[(String, Param)], preds_below: usize) -> String {
        let leaf = depth == 0 || self.rng.chance(30);
        if leaf && self.arith && self.rng.chance(45) {
            let e = self.compound(2, scope);
            return if self.rng.chance(70) {
                let op = ["<", "<=", ">", ">=", "==", "!="][self.rng.below(6)];
                format!("{e} {op} {}", self.compound(2, scope))
            } else {
                match self.rng.below(3) {
                    0 => format!("up({e}, -0.5, 0.5)"),
                    1 => format!("tri({e}, -1, 0, 1.5)"),
                    _ => format!("trap({e}, -1.5, -0.5, 0.5, 1.5)"),
                }
            };
        }
        if leaf {
            return match self.rng.below(11) {
                0 => "true".into(),
                1 => "false".into(),
                2 => format!("{}", self.rng.number(0.0, 1.0)),
                3 => {
                    let v = self.value(scope);
                    match self.rng.below(4) {
                        0 => format!("up({v}, {}, {})", -0.5, 0.5),
                        1 => format!("down({v}, {}, {})", -1.0, 1.0),
                        2 => format!("tri({v}, -1, 0, 1.5)"),
                        _ => format!("trap({v}, -1.5, -0.5, 0.5, 1.5)"),
                    }
                }
                4 => {
                    let v = self.value(scope);
                    let op = ["<", "<=", ">", ">="][self.rng.below(4)];
                    format!("{v} {op} {}", self.number_arg(scope, -1.0, 1.0))
                }
                5 if preds_below > 0 => {
                    let i = self.rng.below(preds_below);
                    let (name, params) = (self.preds[i].name.clone(), self.preds[i].params.clone());
                    format!("{name}{}", self.args_for(&params, scope))
                }
                6 => {
                    let numbers = self.params_of(Param::Number, scope);
                    if numbers.is_empty() {
                        "p".into()
                    } else {
                        numbers[self.rng.below(numbers.len())].clone()
                    }
                }
                7 | 8 => format!("{}({})", TRUTH[self.rng.below(4)], self.name_arg(scope)),
                _ => TRUTH[self.rng.below(TRUTH.len())].to_string(),
            };
        }
        let d = depth - 1;
        match self.rng.below(6) {
            0 => format!(
                "{} & {}",
                self.cond(d, scope, preds_below),
                self.cond(d, scope, preds_below)
            ),
            1 => format!(
                "{} and ({})",
                self.cond(d, scope, preds_below),
                self.cond(d, scope, preds_below)
            ),
            2 => format!(
                "({} | {})",
                self.cond(d, scope, preds_below),
                self.cond(d, scope, preds_below)
            ),
            3 => format!("!{}", self.paren(d, scope, preds_below)),
            4 => format!("very {}", self.paren(d, scope, preds_below)),
            _ => format!("somewhat {}", self.paren(d, scope, preds_below)),
        }
    }

    fn paren(&mut self, depth: usize, scope: &[(String, Param)], preds_below: usize) -> String {
        format!("({})", self.cond(depth, scope, preds_below))
    }

    fn params(&mut self, prefix: &str) -> Vec<(String, Param)> {
        (0..self.rng.below(3))
            .map(|i| {
                let kind = if self.rng.chance(50) {
                    Param::Name
                } else {
                    Param::Number
                };
                (format!("{prefix}{i}"), kind)
            })
            .collect()
    }

    fn action(&mut self, seq: usize, scope: &[(String, Param)]) -> String {
        let callable = seq + 1..self.seqs.len();
        if !callable.is_empty() && self.rng.chance(35) {
            let i = callable.start + self.rng.below(callable.len());
            let (name, params) = (self.seqs[i].name.clone(), self.seqs[i].params.clone());
            return format!("{name}{}", self.args_for(&params, scope));
        }
        if self.arith && self.rng.chance(60) {
            return match self.rng.below(7) {
                0 => format!("move({})", self.compound(3, scope)),
                1 => format!(
                    "drive({}, {})",
                    self.declared_arg(scope, -1.0, 1.0),
                    self.declared_arg(scope, -0.5, 1.0)
                ),
                2 => {
                    let dir = ["left", "right"][self.rng.below(2)];
                    if self.rng.chance(50) {
                        format!("turn({dir})")
                    } else {
                        format!("turn({dir}, {})", self.declared_arg(scope, 0.0, 1.0))
                    }
                }
                3 => format!("thrust({})", self.declared_arg(scope, -2.0, 2.0)),
                4 => format!("level({})", self.compound(3, scope)),
                5 => "beep".into(),
                // A `num` without parameters as an undeclared action's value.
                _ => match self.nums.iter().find(|(_, n)| *n == 0) {
                    Some((name, _)) => format!("rotate({name})"),
                    None => format!("rotate({})", self.compound(1, scope)),
                },
            };
        }
        match self.rng.below(4) {
            0 => format!("move({})", self.number_arg(scope, -1.0, 1.0)),
            1 => "rotate".into(),
            2 => format!("grab({})", self.name_arg(scope)),
            _ => format!("rotate({})", self.number_arg(scope, -1.0, 1.0)),
        }
    }

    pub fn program(&mut self) -> String {
        let mut text = String::new();
        if self.arith {
            text.push_str(DECLARATIONS);
            for i in 0..self.rng.below(4) {
                let locals: Vec<String> = (0..self.rng.below(3)).map(|k| format!("t{k}")).collect();
                let body = self.expr(3, &[], &locals, i);
                let ps = if locals.is_empty() {
                    String::new()
                } else {
                    format!("({})", locals.join(", "))
                };
                writeln!(text, "num n{i}{ps} = {body};").unwrap();
                self.nums.push((format!("n{i}"), locals.len()));
            }
        }
        for i in 0..self.rng.below(3) {
            let params = self.params("u");
            let body = self.cond(2, &params, i);
            let list: Vec<&str> = params.iter().map(|(n, _)| n.as_str()).collect();
            let ps = if list.is_empty() {
                String::new()
            } else {
                format!("({})", list.join(", "))
            };
            writeln!(text, "pred d{i}{ps} = {body};").unwrap();
            self.preds.push(Def {
                name: format!("d{i}"),
                params,
            });
        }
        let nseqs = 1 + self.rng.below(4);
        for i in 0..nseqs {
            let params = if i == 0 { Vec::new() } else { self.params("v") };
            self.seqs.push(Def {
                name: format!("s{i}"),
                params,
            });
        }
        for i in 0..nseqs {
            let scope = self.seqs[i].params.clone();
            let list: Vec<&str> = scope.iter().map(|(n, _)| n.as_str()).collect();
            let ps = if list.is_empty() {
                String::new()
            } else {
                format!("({})", list.join(", "))
            };
            let main = if i == 0 { "main " } else { "" };
            writeln!(text, "{main}seq s{i}{ps} {{").unwrap();
            for _ in 0..1 + self.rng.below(6) {
                let cond = self.cond(3, &scope, self.preds.len());
                let actions = if self.rng.chance(15) {
                    "nil".to_string()
                } else {
                    let n = 1 + self.rng.below(3);
                    (0..n)
                        .map(|_| self.action(i, &scope))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                writeln!(text, "    {cond} -> {actions};").unwrap();
            }
            writeln!(text, "}}").unwrap();
        }
        text
    }
}

/// Numbers that make IEEE arithmetic misbehave: signed zeros, the largest
/// and smallest magnitudes (whose products overflow or underflow), and
/// values whose quotient, root or difference is not a number.
pub const SPECIAL: [f64; 10] = [
    0.0,
    -0.0,
    1e308,
    -1e308,
    5e-324,
    -5e-324,
    1.0,
    -1.0,
    2.0,
    f64::MAX,
];

/// [`frame`], with a numeric percept one of [`SPECIAL`] 40% of the time.
pub fn special_frame(rng: &mut Rng, netlist: &trc_ir::Netlist) -> (Vec<f64>, naive::Frame) {
    let (mut values, mut map) = frame(rng, netlist);
    for (v, input) in values.iter_mut().zip(&netlist.inputs) {
        if input.kind == InputKind::Number && rng.chance(40) {
            *v = SPECIAL[rng.below(SPECIAL.len())];
            map.insert(input.key.clone(), *v);
        }
    }
    (values, map)
}

pub fn frame(rng: &mut Rng, netlist: &trc_ir::Netlist) -> (Vec<f64>, naive::Frame) {
    let mut values = Vec::new();
    let mut map = HashMap::new();
    for input in &netlist.inputs {
        let v = match input.kind {
            // Exact 0s and 1s, and −0.0 (a legal truth value whose sign
            // shows in `min` ties and products).
            InputKind::Truth if rng.chance(30) => [0.0, 1.0, -0.0][rng.below(3)],
            InputKind::Truth => rng.unit(),
            InputKind::Number => rng.number(-2.0, 2.0),
        };
        values.push(v);
        map.insert(input.key.clone(), v);
    }
    (values, map)
}

/// Whether `engine`'s tick just stepped gave `reference`'s bits: every
/// block's activation, the commands, the goal, the faults (output and
/// value) and the memory of its state against `want`'s. `Err` says what
/// differs first, for the caller to add its context to.
pub fn same_tick(
    netlist: &trc_ir::Netlist,
    engine: &dyn trc_eval::Engine,
    state: &trc_eval::State,
    reference: &dyn trc_eval::Engine,
    want: &trc_eval::State,
) -> Result<(), String> {
    for b in 0..netlist.blocks.len() as u32 {
        let (got, exp) = (engine.activation(b), reference.activation(b));
        if got.to_bits() != exp.to_bits() {
            return Err(format!(
                "block {b}: activation {got:?}, the reference's {exp:?}"
            ));
        }
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    if bits(engine.commands()) != bits(reference.commands()) {
        return Err(format!(
            "commands {:?}, the reference's {:?}",
            engine.commands(),
            reference.commands()
        ));
    }
    if engine.goal().to_bits() != reference.goal().to_bits() {
        return Err(format!(
            "goal {:?}, the reference's {:?}",
            engine.goal(),
            reference.goal()
        ));
    }
    let faults = |e: &dyn trc_eval::Engine| {
        e.faults()
            .iter()
            .map(|f| (f.output, f.value.to_bits()))
            .collect::<Vec<_>>()
    };
    if faults(engine) != faults(reference) {
        return Err(format!(
            "faults {:?}, the reference's {:?}",
            faults(engine),
            faults(reference)
        ));
    }
    if bits(state.memory()) != bits(want.memory()) {
        return Err(format!(
            "memory {:?}, the reference's {:?}",
            state.memory(),
            want.memory()
        ));
    }
    Ok(())
}

/// Any mode, T-norm, blend and cut (1 or 0.5), for the property tests.
pub fn any_options() -> impl proptest::strategy::Strategy<Value = trc_eval::EvalOptions> {
    use proptest::prelude::*;
    use trc_eval::{Blend, EvalOptions, Mode, TNorm};
    (
        prop_oneof![Just(Mode::Crisp), Just(Mode::Fuzzy)],
        prop_oneof![
            Just(TNorm::Min),
            Just(TNorm::Product),
            Just(TNorm::Lukasiewicz)
        ],
        prop_oneof![Just(Blend::Sum), Just(Blend::Average), Just(Blend::Max)],
        prop_oneof![Just(1.0), Just(0.5)],
    )
        .prop_map(|(mode, tnorm, blend, cut)| EvalOptions {
            mode,
            tnorm,
            blend,
            cut,
        })
}
