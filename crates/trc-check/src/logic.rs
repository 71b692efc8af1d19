//! The crisp circuit as a SAT problem.
//!
//! In crisp mode every gate is 0 or 1, so a netlist is a boolean circuit over
//! its inputs: a truth percept is a free boolean (is it ≥ the cut?), and a
//! numeric percept `x` is a free *number* that every membership function and
//! comparison over it cuts into an interval. Atoms over the same number are
//! related (`x < 3 | x >= 3` is a tautology), so each numeric percept is
//! encoded once over the elementary regions its atoms' endpoints cut the
//! number line into (an order encoding: `y_j` means "x lies in region j or
//! above"), and every atom becomes the conjunction of two of those literals.
//! Gates are Tseitin-encoded in index order (the netlist is topologically
//! sorted), so the encoding is linear in the netlist and never recurses.
//!
//! The analysis is exact: a satisfying assignment is a real crisp frame, and
//! an unsatisfiable query has no crisp frame at all. (For a `--cut` below 1,
//! interval bounds are computed in floating point and may differ from the
//! evaluator at a breakpoint by one rounding step.)

use std::collections::HashMap;

use trc_netlist::ir::{Compare, InputId, InputKind, Membership, Netlist, Node, NodeId};
use varisat::{ExtendFormula, Lit, Solver};

/// One side of an interval: `None` is unbounded.
#[derive(Debug, Clone, Copy)]
struct Bound {
    value: f64,
    closed: bool,
}

/// The set of `x` on which an atom is true: `(lo, hi)`, possibly empty.
#[derive(Debug, Clone, Copy)]
struct Interval {
    lo: Option<Bound>,
    hi: Option<Bound>,
}

fn closed(value: f64) -> Option<Bound> {
    Some(Bound {
        value,
        closed: true,
    })
}

fn open(value: f64) -> Option<Bound> {
    Some(Bound {
        value,
        closed: false,
    })
}

/// Where a membership function is ≥ `cut`, or a comparison holds.
fn interval(node: &Node, cut: f64) -> Option<(InputId, Interval)> {
    let iv = |lo, hi| Interval { lo, hi };
    Some(match *node {
        Node::Cmp(i, op, t) => (
            i,
            match op {
                Compare::Lt => iv(None, open(t)),
                Compare::Le => iv(None, closed(t)),
                Compare::Gt => iv(open(t), None),
                Compare::Ge => iv(closed(t), None),
            },
        ),
        Node::Member(i, mf) => {
            // Rising edge from a to b reaches `cut` at a + cut·(b − a); a
            // vertical edge (a = b) jumps at a, where `up` is still 0.
            let rise = |a: f64, b: f64| {
                if a < b {
                    closed(a + cut * (b - a))
                } else {
                    open(a)
                }
            };
            let fall = |c: f64, d: f64| {
                if c < d {
                    closed(d - cut * (d - c))
                } else {
                    closed(c)
                }
            };
            (
                i,
                match mf {
                    Membership::Up(a, b) => iv(rise(a, b), None),
                    // down = 1 − up, which is ≥ cut where up ≤ 1 − cut.
                    Membership::Down(a, b) => iv(
                        None,
                        if a < b {
                            closed(a + (1.0 - cut) * (b - a))
                        } else {
                            closed(a)
                        },
                    ),
                    Membership::Tri(a, b, c) => {
                        iv(if a < b { rise(a, b) } else { closed(b) }, fall(b, c))
                    }
                    Membership::Trap(a, b, c, d) => {
                        iv(if a < b { rise(a, b) } else { closed(b) }, fall(c, d))
                    }
                },
            )
        }
        _ => return None,
    })
}

/// A numeric percept's regions: the sorted endpoints and the order literals.
struct Number {
    points: Vec<f64>,
    /// `ge[j - 1]` is `y_j`: x lies in region j or above (regions 0 ..= 2k).
    ge: Vec<Lit>,
}

impl Number {
    fn regions(&self) -> usize {
        2 * self.points.len() + 1
    }

    /// A value inside region `r` (points are odd regions).
    fn representative(&self, r: usize) -> f64 {
        let k = self.points.len();
        if k == 0 {
            return 0.0;
        }
        if r % 2 == 1 {
            return self.points[r / 2];
        }
        if r == 0 {
            return self.points[0] - 1.0;
        }
        if r == 2 * k {
            return self.points[k - 1] + 1.0;
        }
        (self.points[r / 2 - 1] + self.points[r / 2]) / 2.0
    }

    /// The region range `[l, h]` an interval covers; `None` when empty.
    fn range(&self, iv: &Interval) -> Option<(usize, usize)> {
        let index = |v: f64| {
            self.points
                .binary_search_by(|p| p.total_cmp(&v))
                .expect("every endpoint was collected")
        };
        let l = match iv.lo {
            None => 0,
            Some(b) => 2 * index(b.value) + if b.closed { 1 } else { 2 },
        };
        let h = match iv.hi {
            None => self.regions() - 1,
            Some(b) => {
                let j = 2 * index(b.value) + 1;
                if b.closed { j } else { j - 1 }
            }
        };
        (l <= h).then_some((l, h))
    }
}

/// A value a counterexample gives one input.
#[derive(Debug, Clone, PartialEq)]
pub enum Witness {
    Truth(bool),
    Number(f64),
}

/// The crisp netlist in a SAT solver, with one literal per gate.
pub struct Circuit<'n> {
    netlist: &'n Netlist,
    pub solver: Solver<'static>,
    lits: Vec<Lit>,
    truth: HashMap<InputId, Lit>,
    numbers: HashMap<InputId, Number>,
    top: Lit,
}

impl<'n> Circuit<'n> {
    /// Encodes every gate of `netlist` under crisp cut `cut`.
    pub fn new(netlist: &'n Netlist, cut: f64) -> Self {
        let mut solver = Solver::new();
        let top = solver.new_lit();
        solver.add_clause(&[top]);

        // Every endpoint of every atom over each numeric input.
        let mut endpoints: HashMap<InputId, Vec<f64>> = HashMap::new();
        for node in &netlist.nodes {
            if let Some((i, iv)) = interval(node, cut) {
                let e = endpoints.entry(i).or_default();
                e.extend(iv.lo.map(|b| b.value));
                e.extend(iv.hi.map(|b| b.value));
            }
        }
        let mut numbers = HashMap::new();
        for (i, input) in netlist.inputs.iter().enumerate() {
            if input.kind != InputKind::Number {
                continue;
            }
            let mut points = endpoints.remove(&(i as InputId)).unwrap_or_default();
            points.sort_by(f64::total_cmp);
            points.dedup();
            let ge: Vec<Lit> = (0..2 * points.len()).map(|_| solver.new_lit()).collect();
            for w in ge.windows(2) {
                // y_{j+1} -> y_j
                solver.add_clause(&[!w[1], w[0]]);
            }
            numbers.insert(i as InputId, Number { points, ge });
        }

        let mut c = Circuit {
            netlist,
            solver,
            lits: Vec::with_capacity(netlist.nodes.len()),
            truth: HashMap::new(),
            numbers,
            top,
        };
        for node in &netlist.nodes {
            let lit = c.encode(node, cut);
            c.lits.push(lit);
        }
        c
    }

    fn and(&mut self, a: Lit, b: Lit) -> Lit {
        let v = self.solver.new_lit();
        self.solver.add_clause(&[!v, a]);
        self.solver.add_clause(&[!v, b]);
        self.solver.add_clause(&[v, !a, !b]);
        v
    }

    fn or(&mut self, a: Lit, b: Lit) -> Lit {
        !self.and(!a, !b)
    }

    fn encode(&mut self, node: &Node, cut: f64) -> Lit {
        match *node {
            Node::Const(v) => {
                if v >= cut {
                    self.top
                } else {
                    !self.top
                }
            }
            Node::Percept(i) => {
                if let Some(&l) = self.truth.get(&i) {
                    return l;
                }
                let l = self.solver.new_lit();
                self.truth.insert(i, l);
                l
            }
            Node::Member(..) | Node::Cmp(..) => {
                let (i, iv) = interval(node, cut).expect("an atom has an interval");
                let number = &self.numbers[&i];
                let Some((l, h)) = number.range(&iv) else {
                    return !self.top;
                };
                let last = number.regions() - 1;
                let lower = if l == 0 { self.top } else { number.ge[l - 1] };
                let upper = if h == last { self.top } else { !number.ge[h] };
                self.and(lower, upper)
            }
            Node::Not(a) => !self.lits[a as usize],
            Node::Very(a) | Node::Somewhat(a) => self.lits[a as usize],
            Node::And(a, b) => {
                let (a, b) = (self.lits[a as usize], self.lits[b as usize]);
                self.and(a, b)
            }
            Node::Or(a, b) => {
                let (a, b) = (self.lits[a as usize], self.lits[b as usize]);
                self.or(a, b)
            }
        }
    }

    /// The literal of gate `node` (true when the gate is 1).
    pub fn lit(&self, node: NodeId) -> Lit {
        self.lits[node as usize]
    }

    /// A fresh literal constrained to `a ∧ ¬b`.
    pub fn and_not(&mut self, a: Lit, b: Lit) -> Lit {
        self.and(a, !b)
    }

    /// A fresh unconstrained literal (a selector for guarded clauses).
    pub fn fresh(&mut self) -> Lit {
        self.solver.new_lit()
    }

    pub fn add_clause(&mut self, clause: &[Lit]) {
        self.solver.add_clause(clause);
    }

    pub fn top(&self) -> Lit {
        self.top
    }

    /// Solves under `assumptions`; `true` when satisfiable.
    pub fn satisfiable(&mut self, assumptions: &[Lit]) -> bool {
        self.solver.assume(assumptions);
        // varisat fails only on proof-writing errors, which we never enable.
        self.solver.solve().unwrap_or(false)
    }

    /// After an unsatisfiable [`Circuit::satisfiable`]: the assumptions that
    /// were needed.
    pub fn core(&self) -> Vec<Lit> {
        self.solver
            .failed_core()
            .map(<[Lit]>::to_vec)
            .unwrap_or_default()
    }

    /// After a satisfiable solve: the value of each of `inputs`.
    pub fn witness(&self, inputs: &[InputId]) -> Vec<(InputId, Witness)> {
        // The model lists every variable once; index it so each lookup is O(1).
        let mut positive = Vec::new();
        for l in self.solver.model().unwrap_or_default() {
            let i = l.var().index();
            if i >= positive.len() {
                positive.resize(i + 1, false);
            }
            positive[i] = l.is_positive();
        }
        let truth_of =
            |l: Lit| positive.get(l.var().index()).copied().unwrap_or(false) == l.is_positive();
        inputs
            .iter()
            .map(|&i| {
                let w = match self.netlist.inputs[i as usize].kind {
                    InputKind::Truth => {
                        Witness::Truth(self.truth.get(&i).is_some_and(|&l| truth_of(l)))
                    }
                    InputKind::Number => {
                        let n = &self.numbers[&i];
                        let region = n.ge.iter().take_while(|&&l| truth_of(l)).count();
                        Witness::Number(n.representative(region))
                    }
                };
                (i, w)
            })
            .collect()
    }
}

/// The inputs that the gates `roots` read, in input order.
pub fn inputs_of(netlist: &Netlist, roots: &[NodeId]) -> Vec<InputId> {
    let Some(&max) = roots.iter().max() else {
        return Vec::new();
    };
    let mut needed = vec![false; max as usize + 1];
    for &r in roots {
        needed[r as usize] = true;
    }
    let mut inputs = Vec::new();
    // Topological order: a gate's operands come before it, so one backward
    // pass marks everything reachable.
    for i in (0..=max as usize).rev() {
        if !needed[i] {
            continue;
        }
        let node = &netlist.nodes[i];
        for op in node.operands() {
            needed[op as usize] = true;
        }
        if let Node::Percept(p) | Node::Member(p, _) | Node::Cmp(p, _, _) = *node {
            inputs.push(p);
        }
    }
    inputs.sort_unstable();
    inputs.dedup();
    inputs
}
