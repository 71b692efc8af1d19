//! Tables: percepts with rows (CONTRACT-2 §8). `obstacle(distance,
//! bearing) max 16` has a row per obstacle surface (the four world edges and
//! every disc), `bar(id: name, distance, bearing) max 8` a row per bar; rows
//! are sorted by distance, nearest first, and cut at `max`.
//!
//! A row's numbers are exactly those of the single-valued percepts, so a
//! program can relate the two: the first `obstacle` row is
//! (`obstacle_distance`, `obstacle_bearing`), and bar `b`'s row is
//! (`b`, `bar_distance(b)`, `bar_bearing(b)`). Reading a table allocates
//! nothing ([`World::rows`]): the runner reads them every tick.

use glam::DVec2;
use trc_diagnostics::{nearest_names, quote_list};

use crate::World;
use crate::geometry::bearing;

/// The kind of a table field: a number, or free text (`id: name`), which a
/// program may only compare with `==`/`!=` and pass on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldKind {
    Number,
    Name,
}

/// One field of a table, as `trc percepts` lists it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldInfo {
    pub name: &'static str,
    pub kind: FieldKind,
    /// The unit of a number (`m`, `rad`); empty for a name.
    pub unit: &'static str,
    pub what: &'static str,
}

/// A table as the world declares it: the declaration a program writes is
/// `table NAME(FIELD, ...) max MAX;`, with `id: name` for a name field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableInfo {
    pub name: &'static str,
    /// In row order.
    pub fields: &'static [FieldInfo],
    /// The most rows the world gives; nearer rows are kept.
    pub max: usize,
    pub what: &'static str,
}

/// One cell of a row: a number, or a name borrowed from the world (a bar's
/// name in the world file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<'a> {
    Number(f64),
    Name(&'a str),
}

/// A resolved table, cheap to copy (see [`World::resolve_table`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TableId(Table);

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Table {
    Obstacle,
    Bar,
}

impl TableInfo {
    /// The declaration a program writes to read the table:
    /// `table bar(id: name, distance, bearing) max 8;`.
    pub fn declaration(&self) -> String {
        let fields: Vec<String> = self
            .fields
            .iter()
            .map(|f| match f.kind {
                FieldKind::Number => f.name.to_string(),
                FieldKind::Name => format!("{}: name", f.name),
            })
            .collect();
        format!(
            "table {}({}) max {};",
            self.name,
            fields.join(", "),
            self.max
        )
    }
}

impl TableId {
    /// The table's declaration.
    pub fn info(self) -> &'static TableInfo {
        match self.0 {
            Table::Obstacle => &TABLES[0],
            Table::Bar => &TABLES[1],
        }
    }
}

/// The fields both tables share, in their order.
const DISTANCE: FieldInfo = FieldInfo {
    name: "distance",
    kind: FieldKind::Number,
    unit: "m",
    what: "from the bot's centre",
};
const BEARING: FieldInfo = FieldInfo {
    name: "bearing",
    kind: FieldKind::Number,
    unit: "rad",
    what: "clockwise from the heading",
};

const OBSTACLE_FIELDS: [FieldInfo; 2] = [DISTANCE, BEARING];

const BAR_FIELDS: [FieldInfo; 3] = [
    FieldInfo {
        name: "id",
        kind: FieldKind::Name,
        unit: "",
        what: "the bar's name in the world file",
    },
    DISTANCE,
    BEARING,
];

/// Every table, in the order `trc percepts` lists them.
const TABLES: [TableInfo; 2] = [
    TableInfo {
        name: "obstacle",
        fields: &OBSTACLE_FIELDS,
        max: 16,
        what: "each world edge and obstacle disc: its nearest surface point \
               (as obstacle_distance and obstacle_bearing)",
    },
    TableInfo {
        name: "bar",
        fields: &BAR_FIELDS,
        max: 8,
        what: "each bar, the held one too: its centre (as bar_distance and bar_bearing)",
    },
];

/// The largest `max` of [`TABLES`]: the size of [`Rows`]' buffer.
const MOST_ROWS: usize = 16;

// A table with a larger `max` would be cut at the buffer's size instead.
const _: () = {
    let mut i = 0;
    while i < TABLES.len() {
        assert!(TABLES[i].max <= MOST_ROWS);
        i += 1;
    }
};

/// The rows of one table at one moment, nearest first, at most its `max`:
/// an iterator of [`Row`]s that allocates nothing.
#[derive(Debug, Clone)]
pub struct Rows<'a> {
    world: &'a World,
    table: Table,
    /// (distance, source, point): the source is an edge (0–3: left, bottom,
    /// right, top) then a disc (4 + its index) for `obstacle`, a bar's index
    /// for `bar`; the point is what the bearing is measured to.
    kept: [(f64, usize, DVec2); MOST_ROWS],
    len: usize,
    next: usize,
}

/// One row: its cells in field order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    cells: [Cell<'a>; 3],
    len: usize,
}

impl<'a> Row<'a> {
    pub fn cells(&self) -> &[Cell<'a>] {
        &self.cells[..self.len]
    }
}

impl<'a> std::ops::Deref for Row<'a> {
    type Target = [Cell<'a>];
    fn deref(&self) -> &[Cell<'a>] {
        self.cells()
    }
}

impl<'a> Iterator for Rows<'a> {
    type Item = Row<'a>;

    fn next(&mut self) -> Option<Row<'a>> {
        if self.next >= self.len {
            return None;
        }
        let (distance, source, point) = self.kept[self.next];
        self.next += 1;
        let bot = &self.world.bot;
        let bearing = Cell::Number(bearing(bot.position, bot.heading, point));
        Some(match self.table {
            // Clamped as obstacle_distance is: rounding can put a touching
            // bot a hair inside a disc.
            Table::Obstacle => Row {
                cells: [Cell::Number(distance.max(0.0)), bearing, bearing],
                len: 2,
            },
            Table::Bar => Row {
                cells: [
                    Cell::Name(&self.world.bars[source].name),
                    Cell::Number(distance),
                    bearing,
                ],
                len: 3,
            },
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.len - self.next;
        (left, Some(left))
    }
}

impl ExactSizeIterator for Rows<'_> {}

impl World {
    /// [`World::table_info`], for constant tables built from it.
    pub const TABLES: [TableInfo; TABLES.len()] = TABLES;

    /// Every table the world gives, with its fields and `max`.
    pub fn table_info() -> &'static [TableInfo] {
        &TABLES
    }

    /// Resolves a table by name once, for [`World::rows`]. The error names
    /// the table and the world's tables.
    pub fn resolve_table(&self, name: &str) -> Result<TableId, String> {
        match name {
            "obstacle" => Ok(TableId(Table::Obstacle)),
            "bar" => Ok(TableId(Table::Bar)),
            _ => {
                let names = TABLES.iter().map(|t| t.name);
                let near = nearest_names(name, names.clone());
                let all: Vec<&str> = names.collect();
                Err(if near.is_empty() {
                    format!(
                        "Botworld has no table `{name}`; its tables are {}",
                        quote_list(&all)
                    )
                } else {
                    format!(
                        "Botworld has no table `{name}`; did you mean {}?",
                        quote_list(&near)
                    )
                })
            }
        }
    }

    /// The current rows of a table, nearest first (ties in a fixed order:
    /// the left, bottom, right and top edge, then the discs in file order;
    /// the bars in file order), at most its `max`. Allocates nothing.
    pub fn rows(&self, table: TableId) -> Rows<'_> {
        let mut rows = Rows {
            world: self,
            table: table.0,
            kept: [(0.0, 0, DVec2::ZERO); MOST_ROWS],
            len: 0,
            next: 0,
        };
        let max = table.info().max;
        match table.0 {
            Table::Obstacle => {
                for (source, (distance, point)) in self.obstacle_surfaces().enumerate() {
                    rows.keep(max, distance, source, point);
                }
            }
            Table::Bar => {
                let p = self.bot.position;
                for (i, bar) in self.bars.iter().enumerate() {
                    rows.keep(max, (bar.center - p).length(), i, bar.center);
                }
            }
        }
        rows
    }

    /// The range of a numeric field's values in this world: [−π, π] for a
    /// bearing, from 0 to the world's diagonal for a distance. `None` for a
    /// name field or a field the table lacks.
    pub fn field_range(&self, table: TableId, field: &str) -> Option<(f64, f64)> {
        let f = table.info().fields.iter().find(|f| f.name == field)?;
        match (f.kind, f.unit) {
            (FieldKind::Name, _) => None,
            (_, "rad") => Some((-std::f64::consts::PI, std::f64::consts::PI)),
            _ => Some((0.0, self.size.length())),
        }
    }

    /// A table's rows by name, as [`World::rows`] gives them (`None` for a
    /// table the world lacks). Allocates: for tests and tools; a run loop
    /// resolves once and reads [`World::rows`].
    pub fn table(&self, name: &str) -> Option<Vec<Vec<Cell<'_>>>> {
        let id = self.resolve_table(name).ok()?;
        Some(self.rows(id).map(|row| row.to_vec()).collect())
    }
}

impl Rows<'_> {
    /// Inserts a candidate in distance order, after those at the same
    /// distance (so ties keep the candidates' order), keeping the nearest
    /// `max`: a stable sort and a cut, without a heap buffer.
    fn keep(&mut self, max: usize, distance: f64, source: usize, point: DVec2) {
        let at = self.kept[..self.len]
            .iter()
            .position(|k| distance < k.0)
            .unwrap_or(self.len);
        if at >= max {
            return;
        }
        let end = self.len.min(max - 1);
        self.kept.copy_within(at..end, at + 1);
        self.kept[at] = (distance, source, point);
        self.len = (self.len + 1).min(max);
    }
}
