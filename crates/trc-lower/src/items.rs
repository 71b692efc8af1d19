//! The definitions a program names (predicates, sequences, actions,
//! numeric expressions, memories, tables), as name resolution indexes them
//! and the variable analysis ([`crate::vars`]) looks them up: apart from
//! both, so that neither imports the other for it.

use trc_syntax::ast::*;

/// A definition the program names.
#[derive(Debug, Clone, Copy)]
pub enum ItemRef<'a> {
    Pred(&'a PredDef),
    Seq(&'a SeqDef),
    Action(&'a ActionDecl),
    Num(&'a NumDef),
    Mem(&'a MemDecl),
    Table(&'a TableDecl),
}

impl<'a> ItemRef<'a> {
    pub(crate) fn params(self) -> &'a [Ident] {
        match self {
            ItemRef::Pred(p) => &p.params,
            ItemRef::Seq(s) => &s.params,
            ItemRef::Num(n) => &n.params,
            ItemRef::Action(_) | ItemRef::Mem(_) | ItemRef::Table(_) => &[],
        }
    }

    pub(crate) fn kind(self) -> &'static str {
        match self {
            ItemRef::Pred(_) => "predicate",
            ItemRef::Seq(_) => "sequence",
            ItemRef::Action(_) => "action",
            ItemRef::Num(_) => "numeric expression",
            ItemRef::Mem(_) => "memory",
            ItemRef::Table(_) => "table",
        }
    }

    pub(crate) fn name(self) -> &'a Ident {
        match self {
            ItemRef::Pred(p) => &p.name,
            ItemRef::Seq(s) => &s.name,
            ItemRef::Action(a) => &a.name,
            ItemRef::Num(n) => &n.name,
            ItemRef::Mem(m) => &m.name,
            ItemRef::Table(t) => &t.name,
        }
    }
}
