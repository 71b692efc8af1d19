//! Source text -> [`File`], or one located [`Diagnostic`].
//!
//! pest does the parsing. Two things are added around it: a linear pre-scan
//! that bounds parenthesis nesting (pest is a recursive-descent parser, so an
//! unbounded `((((x))))` would overflow its stack), and a translation of pest's
//! "expected rule" sets into messages and hints a person can act on.

use pest::Parser as _;
use pest::iterators::Pair;
use pest_derive::Parser;
use trc_diagnostics::{Diagnostic, Span};

use crate::ast::*;

#[derive(Parser)]
#[grammar = "../../grammar/tr.pest"]
struct TrParser;

/// The deepest parenthesis nesting accepted. Deeper input is rejected with a
/// diagnostic before pest runs; see `docs/limits.md`.
pub const MAX_NESTING: usize = 256;

/// Parses a whole `.tr` file.
pub fn parse(text: &str) -> Result<File, Diagnostic> {
    check_nesting(text)?;
    let mut pairs = TrParser::parse(Rule::file, text).map_err(|e| parse_error(text, e))?;
    let file = pairs.next().expect("pest returns the file pair on success");
    let mut items = Vec::new();
    for pair in file.into_inner() {
        match pair.as_rule() {
            Rule::pred_def => items.push(Item::Pred(pred_def(pair)?)),
            Rule::seq_def => items.push(Item::Seq(seq_def(pair)?)),
            Rule::EOI => {}
            other => unreachable!("grammar: unexpected item {other:?}"),
        }
    }
    Ok(File { items })
}

/// Rejects parenthesis nesting deeper than [`MAX_NESTING`], skipping comments.
fn check_nesting(text: &str) -> Result<(), Diagnostic> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 1;
            }
            b'(' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Diagnostic::error(format!(
                        "parentheses nested more than {MAX_NESTING} levels deep"
                    ))
                    .with_code("E0002")
                    .with_primary(i..i + 1, "this parenthesis is too deep")
                    .with_help("split the condition into named `pred` definitions"));
                }
            }
            b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// A pair's byte range without the trailing whitespace that pest includes
/// when an optional part (such as `args?`) was tried and not found.
fn span(pair: &Pair<'_, Rule>) -> Span {
    let s = pair.as_span();
    s.start()..s.start() + pair.as_str().trim_end().len()
}

/// A name. Keywords are rejected here rather than by a negative lookahead
/// in the grammar's `name` rule: where a keyword is meant (`true`, `not`,
/// `nil`, ...) the grammar tries the keyword first, so a keyword only reaches
/// `name` when it is misused, and the lookahead would cost eleven string
/// comparisons on every name of every program.
fn ident(pair: Pair<'_, Rule>) -> Result<Ident, Diagnostic> {
    let text = pair.as_str();
    if KEYWORDS.contains(&text) {
        return Err(
            Diagnostic::error(format!("expected a name, found `{text}`"))
                .with_code("E0001")
                .with_primary(span(&pair), "a keyword")
                .with_help(format!(
                    "`{text}` is a keyword and cannot be used as a name"
                )),
        );
    }
    Ok(Ident {
        span: span(&pair),
        name: text.to_string(),
    })
}

/// Punctuation and keywords are named rules (for error messages); the tree
/// builders skip them.
fn is_punct(r: Rule) -> bool {
    matches!(
        r,
        Rule::semi
            | Rule::arrow
            | Rule::eq
            | Rule::comma
            | Rule::lparen
            | Rule::rparen
            | Rule::lbrace
            | Rule::rbrace
            | Rule::kw_pred
            | Rule::kw_seq
    )
}

fn children(pair: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    pair.into_inner().filter(|p| !is_punct(p.as_rule()))
}

fn params(pair: Pair<'_, Rule>) -> Result<Vec<Ident>, Diagnostic> {
    children(pair).map(ident).collect()
}

fn pred_def(pair: Pair<'_, Rule>) -> Result<PredDef, Diagnostic> {
    let sp = span(&pair);
    let mut name = None;
    let mut ps = Vec::new();
    let mut body = None;
    for p in children(pair) {
        match p.as_rule() {
            Rule::name => name = Some(ident(p)?),
            Rule::params => ps = params(p)?,
            Rule::cond => body = Some(cond(p)?),
            other => unreachable!("grammar: unexpected {other:?} in pred"),
        }
    }
    Ok(PredDef {
        name: name.expect("grammar: pred has a name"),
        params: ps,
        body: body.expect("grammar: pred has a body"),
        span: sp,
    })
}

fn seq_def(pair: Pair<'_, Rule>) -> Result<SeqDef, Diagnostic> {
    let sp = span(&pair);
    let mut main = None;
    let mut name = None;
    let mut ps = Vec::new();
    let mut rules = Vec::new();
    for p in children(pair) {
        match p.as_rule() {
            Rule::kw_main => main = Some(span(&p)),
            Rule::name => name = Some(ident(p)?),
            Rule::params => ps = params(p)?,
            Rule::tr_rule => rules.push(rule(p)?),
            other => unreachable!("grammar: unexpected {other:?} in seq"),
        }
    }
    Ok(SeqDef {
        main,
        name: name.expect("grammar: seq has a name"),
        params: ps,
        rules,
        span: sp,
    })
}

fn rule(pair: Pair<'_, Rule>) -> Result<crate::ast::Rule, Diagnostic> {
    let sp = span(&pair);
    let mut it = children(pair);
    let c = cond(it.next().expect("grammar: rule has a condition"))?;
    let acts = it.next().expect("grammar: rule has actions");
    let actions = {
        let mut list = Vec::new();
        let mut nil = None;
        for a in children(acts) {
            match a.as_rule() {
                Rule::kw_nil => nil = Some(span(&a)),
                Rule::action => list.push(action(a)?),
                other => unreachable!("grammar: unexpected {other:?} in actions"),
            }
        }
        match nil {
            Some(s) => Actions::Nil(s),
            None => Actions::List(list),
        }
    };
    Ok(crate::ast::Rule {
        cond: c,
        actions,
        span: sp,
    })
}

fn action(pair: Pair<'_, Rule>) -> Result<Action, Diagnostic> {
    let sp = span(&pair);
    let mut it = children(pair);
    let name = ident(it.next().expect("grammar: action has a name"))?;
    let args = match it.next() {
        Some(a) => args(a)?,
        None => Vec::new(),
    };
    Ok(Action {
        name,
        args,
        span: sp,
    })
}

fn args(pair: Pair<'_, Rule>) -> Result<Vec<Arg>, Diagnostic> {
    children(pair).map(arg).collect()
}

fn arg(pair: Pair<'_, Rule>) -> Result<Arg, Diagnostic> {
    match pair.as_rule() {
        Rule::number => Ok(Arg::Number(number(&pair)?, span(&pair))),
        Rule::name => Ok(Arg::Name(ident(pair)?)),
        other => unreachable!("grammar: unexpected {other:?} as argument"),
    }
}

fn number(pair: &Pair<'_, Rule>) -> Result<f64, Diagnostic> {
    let text = pair.as_str();
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(
            Diagnostic::error(format!("number `{}` is out of range", short(text)))
                .with_code("E0003")
                .with_primary(span(pair), "too large to represent")
                .with_help("numbers must fit in a 64-bit float (at most about 1.8e308)"),
        ),
    }
}

fn short(text: &str) -> String {
    if text.len() > 24 {
        format!("{}...", &text[..20])
    } else {
        text.to_string()
    }
}

fn cond(pair: Pair<'_, Rule>) -> Result<Cond, Diagnostic> {
    debug_assert_eq!(pair.as_rule(), Rule::cond);
    let sp = span(&pair);
    let operands: Vec<Cond> = pair
        .into_inner()
        .filter(|p| p.as_rule() == Rule::conj)
        .map(conj)
        .collect::<Result<_, _>>()?;
    Ok(join(operands, sp, CondKind::Or))
}

fn conj(pair: Pair<'_, Rule>) -> Result<Cond, Diagnostic> {
    let sp = span(&pair);
    let operands: Vec<Cond> = pair
        .into_inner()
        .filter(|p| p.as_rule() == Rule::unary)
        .map(unary)
        .collect::<Result<_, _>>()?;
    Ok(join(operands, sp, CondKind::And))
}

fn join(mut operands: Vec<Cond>, sp: Span, make: fn(Vec<Cond>) -> CondKind) -> Cond {
    if operands.len() == 1 {
        operands.pop().expect("one operand")
    } else {
        Cond {
            kind: make(operands),
            span: sp,
        }
    }
}

fn unary(pair: Pair<'_, Rule>) -> Result<Cond, Diagnostic> {
    let sp = span(&pair);
    let mut ops = Vec::new();
    let mut operand = None;
    for p in pair.into_inner() {
        if p.as_rule() == Rule::prefix_op {
            let op_span = span(&p);
            let inner = p.into_inner().next().expect("grammar: prefix op");
            let op = match inner.as_rule() {
                Rule::not_op => PrefixOp::Not,
                Rule::kw_very => PrefixOp::Very,
                Rule::kw_somewhat => PrefixOp::Somewhat,
                other => unreachable!("grammar: unexpected prefix {other:?}"),
            };
            ops.push((op, op_span));
        } else {
            operand = Some(atom(p)?);
        }
    }
    let operand = operand.expect("grammar: unary has an operand");
    if ops.is_empty() {
        Ok(operand)
    } else {
        Ok(Cond {
            kind: CondKind::Prefix {
                ops,
                operand: Box::new(operand),
            },
            span: sp,
        })
    }
}

fn atom(pair: Pair<'_, Rule>) -> Result<Cond, Diagnostic> {
    let sp = span(&pair);
    let kind = match pair.as_rule() {
        Rule::paren => {
            let inner = children(pair).next().expect("grammar: paren holds a cond");
            CondKind::Paren(Box::new(cond(inner)?))
        }
        Rule::kw_true => CondKind::True,
        Rule::kw_false => CondKind::False,
        Rule::membership => {
            let mut it = children(pair);
            let kind = match it.next().expect("grammar: mf name").as_str() {
                "up" => MfKind::Up,
                "down" => MfKind::Down,
                "tri" => MfKind::Tri,
                _ => MfKind::Trap,
            };
            let value = value(it.next().expect("grammar: mf value"))?;
            let params = it.map(arg).collect::<Result<Vec<_>, _>>()?;
            if params.len() != kind.arity() {
                return Err(Diagnostic::error(format!(
                    "`{}` takes a value and {} breakpoints, found {}",
                    kind.name(),
                    kind.arity(),
                    params.len()
                ))
                .with_code("E0005")
                .with_primary(sp, "wrong number of breakpoints")
                .with_help(mf_help(kind)));
            }
            CondKind::Membership {
                kind,
                value,
                params,
            }
        }
        Rule::operand => {
            let text = pair.as_str().trim_end().to_string();
            let mut it = children(pair);
            let value = value(it.next().expect("grammar: operand value"))?;
            match it.next() {
                Some(op) => {
                    let op = match op.as_str() {
                        "<" => CmpOp::Lt,
                        "<=" => CmpOp::Le,
                        ">" => CmpOp::Gt,
                        _ => CmpOp::Ge,
                    };
                    let threshold = arg(it.next().expect("grammar: threshold"))?;
                    CondKind::Compare {
                        value,
                        op,
                        threshold,
                    }
                }
                None => match value {
                    Value::Call(call) => CondKind::Call(call),
                    Value::Number(v, _) => {
                        if !(0.0..=1.0).contains(&v) {
                            return Err(Diagnostic::error(format!(
                                "fuzzy constant {} is outside [0, 1]",
                                text
                            ))
                            .with_code("E0004")
                            .with_primary(sp, "a truth value must be between 0 and 1")
                            .with_help("to compare a number, write a comparison such as `x < 3`"));
                        }
                        CondKind::Constant(v)
                    }
                },
            }
        }
        other => unreachable!("grammar: unexpected atom {other:?}"),
    };
    Ok(Cond { kind, span: sp })
}

fn mf_help(kind: MfKind) -> &'static str {
    match kind {
        MfKind::Up => "write `up(x, a, b)`: 0 for x <= a, 1 for x >= b",
        MfKind::Down => "write `down(x, a, b)`: 1 for x <= a, 0 for x >= b",
        MfKind::Tri => "write `tri(x, a, b, c)`: 0 outside (a, c), 1 at b",
        MfKind::Trap => "write `trap(x, a, b, c, d)`: 0 outside (a, d), 1 on [b, c]",
    }
}

fn value(pair: Pair<'_, Rule>) -> Result<Value, Diagnostic> {
    let inner = pair.into_inner().next().expect("grammar: value");
    match inner.as_rule() {
        Rule::number => Ok(Value::Number(number(&inner)?, span(&inner))),
        Rule::call => Ok(Value::Call(call(inner)?)),
        other => unreachable!("grammar: unexpected value {other:?}"),
    }
}

fn call(pair: Pair<'_, Rule>) -> Result<Call, Diagnostic> {
    let sp = span(&pair);
    let mut it = children(pair);
    let name = ident(it.next().expect("grammar: call name"))?;
    let args = match it.next() {
        Some(a) => args(a)?,
        None => Vec::new(),
    };
    Ok(Call {
        name,
        args,
        span: sp,
    })
}

/// Turns pest's error into a diagnostic with a readable "expected" list and a hint.
fn parse_error(text: &str, err: pest::error::Error<Rule>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let pos = match err.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let positives = match &err.variant {
        ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    // A missing terminator is what the user most likely forgot; the tokens
    // that could merely continue the expression are noise next to it.
    let terminators = [Rule::semi, Rule::arrow, Rule::rparen];
    let missing: Vec<Rule> = terminators
        .into_iter()
        .filter(|r| positives.contains(r))
        .collect();
    let shown: &[Rule] = if missing.is_empty() {
        &positives
    } else {
        &missing
    };
    let mut expected: Vec<&str> = shown.iter().filter_map(|r| describe(*r)).collect();
    expected.sort_unstable();
    expected.dedup();
    let found = describe_found(text, pos);
    let message = if expected.is_empty() {
        format!("unexpected {found}")
    } else {
        format!("expected {}, found {found}", or_list(&expected))
    };
    // Point just after the previous token when a terminator is missing, as
    // rustc does: that is where the `;` belongs, not at the next line's start.
    let before = text[..pos].trim_end().len();
    let span = if !missing.is_empty() && before < pos {
        before..before
    } else {
        pos..pos + found_len(text, pos)
    };
    let label = match missing.first() {
        Some(_) => format!("expected {} here", or_list(&expected)),
        None => "unexpected here".to_string(),
    };
    let mut d = Diagnostic::error(message)
        .with_code("E0001")
        .with_primary(span, label);
    if let Some(h) = hint(text, pos, &positives) {
        d = d.with_help(h);
    }
    d
}

fn or_list(items: &[&str]) -> String {
    match items.len() {
        0 => String::new(),
        1 => items[0].to_string(),
        n => format!("{} or {}", items[..n - 1].join(", "), items[n - 1]),
    }
}

fn found_len(text: &str, pos: usize) -> usize {
    let rest = &text[pos..];
    let word: usize = rest
        .char_indices()
        .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
        .map(|(_, c)| c.len_utf8())
        .sum();
    if word > 0 {
        word
    } else {
        rest.chars().next().map_or(0, char::len_utf8)
    }
}

fn describe_found(text: &str, pos: usize) -> String {
    let rest = &text[pos..];
    match rest.chars().next() {
        None => "end of file".to_string(),
        Some(c) if c.is_ascii_alphanumeric() || c == '_' => {
            format!("`{}`", short(&rest[..found_len(text, pos)]))
        }
        Some('\n') => "end of line".to_string(),
        Some(c) => format!("`{c}`"),
    }
}

/// A readable name for a grammar rule in an "expected" list; `None` hides it.
fn describe(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::semi => "`;`",
        Rule::arrow => "`->`",
        Rule::eq => "`=`",
        Rule::comma => "`,`",
        Rule::lparen => "`(`",
        Rule::rparen => "`)`",
        Rule::lbrace => "`{`",
        Rule::rbrace => "`}`",
        Rule::kw_seq => "`seq`",
        Rule::kw_pred | Rule::pred_def | Rule::seq_def | Rule::kw_main => {
            "an item (`pred`, `seq` or `main seq`)"
        }
        Rule::tr_rule => "a rule",
        Rule::cond | Rule::conj | Rule::unary | Rule::prefix_op | Rule::not_op => "a condition",
        Rule::or_op => "`|`",
        Rule::and_op => "`&`",
        Rule::cmp_op => "a comparison",
        Rule::action | Rule::actions | Rule::kw_nil => "an action",
        Rule::name | Rule::call => "a name",
        Rule::number | Rule::value => "a number",
        Rule::operand => "a condition",
        Rule::params | Rule::args => "`(`",
        Rule::EOI => "end of file",
        Rule::file => "an item (`pred`, `seq` or `main seq`)",
        Rule::kw_and => "`&`",
        Rule::kw_or => "`|`",
        _ => return None,
    })
}

const KEYWORDS: &[&str] = &[
    "pred", "seq", "main", "nil", "true", "false", "not", "and", "or", "very", "somewhat",
];

/// A hint for the most common mistakes, judged from what pest expected and
/// the text around the error.
fn hint(text: &str, pos: usize, positives: &[Rule]) -> Option<String> {
    let has = |r: Rule| positives.contains(&r);
    let rest = &text[pos..];
    let prev = text[..pos].trim_end().chars().last();
    if rest.starts_with('-')
        && !rest.starts_with("->")
        && prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return Some("`-` is not allowed in names: write `facing_bar`, not `facing-bar`".into());
    }
    if rest.starts_with("/*") {
        return Some("this comment is never closed: end it with `*/`".into());
    }
    if (rest.starts_with('&') && prev == Some('&')) || (rest.starts_with('|') && prev == Some('|'))
    {
        return Some("write `&` (or `and`) and `|` (or `or`), not `&&` or `||`".into());
    }
    // The statement being parsed: from the last `;` or `{` to the error.
    let statement = text[..pos].rsplit([';', '{']).next().unwrap_or("");
    let in_rule = statement.contains("->");
    if has(Rule::semi) && in_rule && statement.trim_end().ends_with("nil") {
        return Some("`nil` is the whole action: it cannot be combined with others".into());
    }
    if has(Rule::semi) && (has(Rule::comma) || in_rule) {
        return Some("expected `;` after the rule's action".into());
    }
    if has(Rule::arrow) {
        return Some("a rule is `condition -> action;`: expected `->` after the condition".into());
    }
    if has(Rule::rparen) {
        return Some("close the parenthesis with `)`".into());
    }
    if has(Rule::semi) {
        return Some("expected `;` at the end of the predicate's definition".into());
    }
    if prev == Some('{') && rest.starts_with('}') {
        return Some("a sequence needs at least one rule: `condition -> action;`".into());
    }
    if has(Rule::rbrace) {
        return Some("a sequence's rules end with `}`".into());
    }
    if has(Rule::action) || has(Rule::actions) {
        return Some("after `->` comes `nil`, an action, or actions separated by `,`".into());
    }
    if has(Rule::file) {
        return Some("items are `pred NAME = condition;` and `main? seq NAME { rules }`".into());
    }
    if has(Rule::name) && prev.is_some_and(|c| c == 'q') {
        return Some("a sequence needs a name: `seq NAME { ... }`".into());
    }
    if has(Rule::number) || has(Rule::name) {
        return Some("arguments are numbers or names, separated by `,`".into());
    }
    if has(Rule::cond) || has(Rule::unary) {
        return Some(
            "a condition is a percept, `true`, `false`, a number in [0, 1], a comparison, \
             `up`/`down`/`tri`/`trap(...)`, or these joined with `&`, `|`, `!`"
                .into(),
        );
    }
    None
}
