//! Checks against a world: does it provide every percept and action the
//! program uses, with the kind the program uses it as?

use std::collections::HashMap;

use trc_diagnostics::{Diagnostic, Span, nearest_names, quote_list};
use trc_ir::InputKind;
use trc_ir::Netlist;
use trc_runner::{Kind, World};
use trc_syntax::ast::*;

/// Where each name is first used in the source: conditions and actions apart.
#[derive(Debug, Default)]
pub struct Uses {
    pub percepts: HashMap<String, Span>,
    pub actions: HashMap<String, Span>,
}

impl Uses {
    pub fn of(file: &File) -> Uses {
        let mut uses = Uses::default();
        for item in &file.items {
            match item {
                Item::Pred(p) => uses.cond(&p.body),
                Item::Seq(s) => {
                    for rule in &s.rules {
                        uses.cond(&rule.cond);
                        if let Actions::List(actions) = &rule.actions {
                            for a in actions {
                                uses.actions
                                    .entry(a.name.name.clone())
                                    .or_insert_with(|| a.name.span.clone());
                            }
                        }
                    }
                }
            }
        }
        uses
    }

    fn cond(&mut self, cond: &Cond) {
        let mut stack = vec![cond];
        while let Some(c) = stack.pop() {
            match &c.kind {
                CondKind::Or(cs) | CondKind::And(cs) => stack.extend(cs.iter().rev()),
                CondKind::Prefix { operand, .. } => stack.push(operand),
                CondKind::Paren(inner) => stack.push(inner),
                CondKind::Membership {
                    value: Value::Call(call),
                    ..
                }
                | CondKind::Compare {
                    value: Value::Call(call),
                    ..
                }
                | CondKind::Call(call) => {
                    self.percepts
                        .entry(call.name.name.clone())
                        .or_insert_with(|| call.name.span.clone());
                }
                _ => {}
            }
        }
    }
}

/// T0010 percept the world lacks, T0011 action the world lacks, T0012 a
/// percept used as the wrong kind. All errors: the program cannot run there.
pub fn check<W: World>(netlist: &Netlist, world: &W, uses: &Uses) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let at = |map: &HashMap<String, Span>, name: &str| map.get(name).cloned().unwrap_or(0..0);
    for input in &netlist.inputs {
        let span = at(&uses.percepts, &input.name);
        match world.bind_percept(&input.name, &input.args) {
            Err(why) => out.push(
                Diagnostic::error(format!(
                    "the world does not provide percept `{}`",
                    input.key
                ))
                .with_code("T0010")
                .with_primary(span, "not a percept of this world")
                .with_note(why)
                .with_help("use one of the world's percepts (docs/botworld.md lists them)"),
            ),
            Ok((_, kind)) => {
                let wanted = match input.kind {
                    InputKind::Truth => Kind::Truth,
                    InputKind::Number => Kind::Number,
                };
                if kind != wanted {
                    let (used, is) = match input.kind {
                        InputKind::Truth => ("a truth value", "a number"),
                        InputKind::Number => ("a number", "a truth value"),
                    };
                    out.push(
                        Diagnostic::error(format!(
                            "percept `{}` is used as {used}, but the world gives {is}",
                            input.key
                        ))
                        .with_code("T0012")
                        .with_primary(span, format!("used as {used}"))
                        .with_help(match input.kind {
                            InputKind::Truth => {
                                "turn a number into a truth value with a comparison or a \
                                 membership function, e.g. `down(bar_distance, 0.5, 1)`"
                            }
                            InputKind::Number => {
                                "a truth percept is a condition on its own; compare numbers only"
                            }
                        }),
                    );
                }
            }
        }
    }
    let channels: Vec<&str> = world.channels().iter().map(|c| c.name).collect();
    for channel in &netlist.channels {
        if channels.contains(&channel.key.as_str()) {
            continue;
        }
        let near = nearest_names(&channel.key, channels.iter().copied());
        let mut d = Diagnostic::error(format!("the world has no action `{}`", channel.key))
            .with_code("T0011")
            .with_primary(
                at(&uses.actions, &channel.key),
                "not an action of this world",
            );
        d = if near.is_empty() {
            d.with_help(format!("the world's actions are {}", quote_list(&channels)))
        } else {
            d.with_help(format!("did you mean {}?", quote_list(&near)))
        };
        out.push(d);
    }
    out
}
