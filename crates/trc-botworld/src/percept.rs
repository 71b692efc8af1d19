//! Percepts: resolved by name once, sensed every tick without string work.

use crate::World;
use crate::geometry::{bearing, disc_in_cone, graded, min_opt, wall_in_cone};
use glam::DVec2;
use trc_diagnostics::{nearest_names, quote_list, ranked_names};

/// Whether a percept is a truth value (graded, in [0, 1]) or a number. The
/// netlist's `InputKind` is the same pair of words for what a program reads;
/// this crate keeps a type of its own because it knows nothing of netlists
/// (the runner's adapter maps one to the other).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PerceptKind {
    Truth,
    Number,
}

/// An argument of a percept as written in a program: `facing_bar(b)`.
#[derive(Debug, Clone, PartialEq)]
pub enum PerceptArg {
    Name(String),
    Number(f64),
}

/// A resolved percept: cheap to copy and to sense.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PerceptId {
    sensor: Sensor,
    /// Index of the bar the percept is about (0 and unused for the
    /// obstacle percepts).
    bar: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Sensor {
    IsGrabbing,
    AtBarCenter,
    FacingBar,
    OnBarMidline,
    FacingMidlineZone,
    ObstacleAhead,
    BarDistance,
    BarBearing,
    MidlineDistance,
    ZoneBearing,
    ZoneDistance,
    ObstacleDistance,
    ObstacleBearing,
    Blocked,
}

use PerceptKind::{Number, Truth};

/// Every percept: name, kind, sensor, whether it takes a bar argument.
const TABLE: [(&str, PerceptKind, Sensor, bool); 14] = [
    ("is_grabbing", Truth, Sensor::IsGrabbing, true),
    ("at_bar_center", Truth, Sensor::AtBarCenter, true),
    ("facing_bar", Truth, Sensor::FacingBar, true),
    ("on_bar_midline", Truth, Sensor::OnBarMidline, true),
    (
        "facing_midline_zone",
        Truth,
        Sensor::FacingMidlineZone,
        true,
    ),
    ("obstacle_ahead", Truth, Sensor::ObstacleAhead, false),
    ("bar_distance", Number, Sensor::BarDistance, true),
    ("bar_bearing", Number, Sensor::BarBearing, true),
    ("midline_distance", Number, Sensor::MidlineDistance, true),
    ("zone_bearing", Number, Sensor::ZoneBearing, true),
    ("zone_distance", Number, Sensor::ZoneDistance, true),
    ("obstacle_distance", Number, Sensor::ObstacleDistance, false),
    ("obstacle_bearing", Number, Sensor::ObstacleBearing, false),
    ("blocked", Truth, Sensor::Blocked, false),
];

const NAMES: [(&str, PerceptKind); TABLE.len()] = {
    let mut out = [("", Truth); TABLE.len()];
    let mut i = 0;
    while i < TABLE.len() {
        out[i] = (TABLE[i].0, TABLE[i].1);
        i += 1;
    }
    out
};

const CHANNEL_NAMES: [&str; CHANNEL_INFO.len()] = {
    let mut out = [""; CHANNEL_INFO.len()];
    let mut i = 0;
    while i < CHANNEL_INFO.len() {
        out[i] = CHANNEL_INFO[i].name;
        i += 1;
    }
    out
};

/// One percept as `trc percepts` lists it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceptInfo {
    pub name: &'static str,
    pub kind: PerceptKind,
    /// Takes an optional bar name (`facing_bar(b)`; without one, the target).
    pub takes_bar: bool,
    /// The unit of a number (`m`, `rad`); empty for a truth value.
    pub unit: &'static str,
    /// What it measures, in a line.
    pub what: &'static str,
}

/// One action channel as `trc percepts` lists it and binding checks it:
/// Botworld's declaration of the channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelInfo {
    pub name: &'static str,
    /// The range the physics acts on: a command is clamped to it.
    pub lo: f64,
    pub hi: f64,
    /// Discrete: fires when the command is at least 0.5.
    pub discrete: bool,
    pub what: &'static str,
}

const INFO_WHAT: [(&str, &str); TABLE.len()] = [
    ("is_grabbing", "the bot holds the bar"),
    ("at_bar_center", "bar_distance within reach"),
    ("facing_bar", "|bar_bearing| within angle"),
    ("on_bar_midline", "midline_distance within line"),
    ("facing_midline_zone", "|zone_bearing| within angle"),
    (
        "obstacle_ahead",
        "an obstacle or edge within sense_range inside the sense cone",
    ),
    ("bar_distance", "from the bot's centre to the bar's centre"),
    (
        "bar_bearing",
        "clockwise from the heading to the bar's centre",
    ),
    ("midline_distance", "from the bot to the bar's midline"),
    (
        "zone_bearing",
        "clockwise from the heading to the nearest point of the midline zone",
    ),
    (
        "zone_distance",
        "from the bot to the nearest point of the midline zone",
    ),
    (
        "obstacle_distance",
        "from the bot's centre to the nearest obstacle surface or edge",
    ),
    (
        "obstacle_bearing",
        "clockwise from the heading to the nearest obstacle surface or edge",
    ),
    (
        "blocked",
        "the last tick's move touched something and was stopped or slid",
    ),
];

/// In the order of [`crate::Commands`]' fields and of
/// [`crate::Commands::from_channels`]. `drive.left` and `drive.right` are
/// the keys the declaration `action drive(left: -1..1, right: -1..1);`
/// gives its two channels.
const CHANNEL_INFO: [ChannelInfo; 6] = [
    ChannelInfo {
        name: "move",
        lo: -1.0,
        hi: 1.0,
        discrete: false,
        what: "forward speed, a fraction of max_speed",
    },
    ChannelInfo {
        name: "rotate",
        lo: -1.0,
        hi: 1.0,
        discrete: false,
        what: "clockwise turn rate, a fraction of max_turn_rate",
    },
    ChannelInfo {
        name: "grab",
        lo: 0.0,
        hi: 1.0,
        discrete: true,
        what: "takes the target bar when at its centre and facing it",
    },
    ChannelInfo {
        name: "release",
        lo: 0.0,
        hi: 1.0,
        discrete: true,
        what: "puts the held bar down",
    },
    ChannelInfo {
        name: "drive.left",
        lo: -1.0,
        hi: 1.0,
        discrete: false,
        what: "left wheel: adds half to move and half to rotate",
    },
    ChannelInfo {
        name: "drive.right",
        lo: -1.0,
        hi: 1.0,
        discrete: false,
        what: "right wheel: adds half to move, takes half from rotate",
    },
];

impl World {
    /// Every percept's name and kind. The bar percepts (all but
    /// `obstacle_ahead`, `obstacle_distance`, `obstacle_bearing` and
    /// `blocked`) take an optional bar name.
    pub fn percept_names() -> &'static [(&'static str, PerceptKind)] {
        &NAMES
    }

    /// [`World::channel_info`], for constant tables built from it.
    pub const CHANNELS: [ChannelInfo; CHANNEL_INFO.len()] = CHANNEL_INFO;

    /// The names of [`World::channel_info`], in the same order.
    pub fn channel_names() -> &'static [&'static str] {
        &CHANNEL_NAMES
    }

    /// Every percept with its kind, unit and meaning, in the order of
    /// [`World::percept_names`].
    pub fn percept_info() -> Vec<PerceptInfo> {
        TABLE
            .iter()
            .zip(INFO_WHAT)
            .map(
                |(&(name, kind, sensor, takes_bar), (_, what))| PerceptInfo {
                    name,
                    kind,
                    takes_bar,
                    unit: match sensor {
                        Sensor::BarBearing | Sensor::ZoneBearing | Sensor::ObstacleBearing => "rad",
                        _ if kind == Number => "m",
                        _ => "",
                    },
                    what,
                },
            )
            .collect()
    }

    /// The range a percept's value lies in, in this world: [0, 1] for a
    /// truth value, [−π, π] for a bearing, from 0 to the world's diagonal
    /// for a distance (half its smaller side for `obstacle_distance`).
    pub fn percept_range(&self, name: &str) -> Option<(f64, f64)> {
        let &(_, kind, sensor, _) = TABLE.iter().find(|row| row.0 == name)?;
        Some(match (kind, sensor) {
            (Truth, _) => (0.0, 1.0),
            (_, Sensor::BarBearing | Sensor::ZoneBearing | Sensor::ObstacleBearing) => {
                (-std::f64::consts::PI, std::f64::consts::PI)
            }
            (_, Sensor::ObstacleDistance) => (0.0, self.size.min_element() / 2.0),
            _ => (0.0, self.size.length()),
        })
    }

    /// The world's action channels with their ranges, in the order of
    /// [`crate::Commands`]' fields: `move`, `rotate` (continuous, [−1, 1]),
    /// `grab`, `release` (discrete, [0, 1]: fire at ≥ 0.5), `drive.left`,
    /// `drive.right` (continuous, [−1, 1]: the wheels of a differential
    /// drive).
    pub fn channel_info() -> &'static [ChannelInfo] {
        &CHANNEL_INFO
    }

    /// Resolves a percept and its arguments once, for [`World::sense`].
    /// A bar percept without an argument means the bot's target. The error
    /// names the percept and suggests known percept or bar names.
    pub fn resolve_percept(
        &self,
        name: &str,
        args: &[PerceptArg],
    ) -> Result<(PerceptId, PerceptKind), String> {
        let Some(&(_, kind, sensor, takes_bar)) = TABLE.iter().find(|row| row.0 == name) else {
            if let Some(t) = World::table_info().iter().find(|t| t.name == name) {
                return Err(format!(
                    "`{name}` is a table of Botworld, not a percept: declare it as `{}` \
                     and read its rows",
                    t.declaration()
                ));
            }
            let near = nearest_names(name, TABLE.iter().map(|row| row.0));
            let all = ranked_names(name, TABLE.iter().map(|row| row.0));
            return Err(if near.is_empty() {
                format!(
                    "Botworld has no percept `{name}`; its percepts are {}",
                    quote_list(&all)
                )
            } else {
                format!(
                    "Botworld has no percept `{name}`; did you mean {}?",
                    quote_list(&near)
                )
            });
        };
        let bar = match (takes_bar, args) {
            (_, []) => self.target,
            (true, [PerceptArg::Name(bar)]) => {
                match self.bars.iter().position(|b| &b.name == bar) {
                    Some(i) => i,
                    None => {
                        let names: Vec<&str> = self.bars.iter().map(|b| b.name.as_str()).collect();
                        let near = nearest_names(bar, names.iter().copied());
                        let shown = if near.is_empty() {
                            &names[..names.len().min(5)]
                        } else {
                            &near[..]
                        };
                        return Err(format!(
                            "percept `{name}`: this world has no bar `{bar}`; did you mean {}?",
                            quote_list(shown)
                        ));
                    }
                }
            }
            (true, [PerceptArg::Number(x)]) => {
                return Err(format!(
                    "percept `{name}` takes a bar name, not the number {x}"
                ));
            }
            (true, _) => {
                return Err(format!(
                    "percept `{name}` takes at most one argument, a bar name; it was given {}",
                    args.len()
                ));
            }
            (false, _) => {
                return Err(format!(
                    "percept `{name}` takes no arguments; it was given {}",
                    args.len()
                ));
            }
        };
        Ok((PerceptId { sensor, bar }, kind))
    }

    /// The current value of a resolved percept: a truth value in [0, 1]
    /// (1 exactly where the crisp percept holds) or a finite number. An id
    /// resolved in a world with more bars senses 0.
    pub fn sense(&self, p: PerceptId) -> f64 {
        let value = self.sense_raw(p);
        if value.is_finite() { value } else { 0.0 }
    }

    fn sense_raw(&self, p: PerceptId) -> f64 {
        let t = &self.tolerances;
        match p.sensor {
            Sensor::ObstacleAhead => graded(
                self.obstacle_ahead_distance(),
                t.sense_range,
                2.0 * t.sense_range,
            ),
            Sensor::ObstacleDistance => self.nearest_obstacle().0,
            Sensor::ObstacleBearing => bearing(
                self.bot.position,
                self.bot.heading,
                self.nearest_obstacle().1,
            ),
            Sensor::Blocked => f64::from(u8::from(self.last_contact.is_some())),
            sensor => {
                let Some(geo) = self.bar_geometry(p.bar) else {
                    return 0.0;
                };
                match sensor {
                    Sensor::IsGrabbing => f64::from(u8::from(self.holding() == Some(p.bar))),
                    Sensor::AtBarCenter => graded(geo.distance, t.reach, 2.0 * t.reach),
                    Sensor::FacingBar => graded(geo.bearing.abs(), t.angle, t.fov),
                    Sensor::OnBarMidline => graded(geo.midline_distance, t.line, t.line_fuzz),
                    Sensor::FacingMidlineZone => graded(geo.zone_bearing.abs(), t.angle, t.fov),
                    Sensor::BarDistance => geo.distance,
                    Sensor::BarBearing => geo.bearing,
                    Sensor::MidlineDistance => geo.midline_distance,
                    Sensor::ZoneBearing => geo.zone_bearing,
                    Sensor::ZoneDistance => geo.zone_distance,
                    Sensor::ObstacleAhead
                    | Sensor::ObstacleDistance
                    | Sensor::ObstacleBearing
                    | Sensor::Blocked => 0.0,
                }
            }
        }
    }

    /// The midline zone of bar `bar` on the bot's current side: the segment
    /// of the bar's perpendicular bisector from `zone_near` to `zone_far`
    /// from the bar centre, near end first.
    pub fn midline_zone(&self, bar: usize) -> Option<(DVec2, DVec2)> {
        let b = self.bars.get(bar)?;
        let normal = self.side_normal(bar)?;
        let t = &self.tolerances;
        Some((
            b.center + normal * t.zone_near,
            b.center + normal * t.zone_far,
        ))
    }

    /// The bar's unit normal pointing to the bot's side (+normal when the
    /// bot is exactly on the bar's line).
    fn side_normal(&self, bar: usize) -> Option<DVec2> {
        let b = self.bars.get(bar)?;
        let n = b.axis().perp();
        let side = (self.bot.position - b.center).dot(n);
        Some(if side < 0.0 { -n } else { n })
    }

    fn bar_geometry(&self, bar: usize) -> Option<BarGeometry> {
        let b = self.bars.get(bar)?;
        let p = self.bot.position;
        let h = self.bot.heading;
        let rel = p - b.center;
        let normal = self.side_normal(bar)?;
        let t = &self.tolerances;
        let along_normal = rel.dot(normal).clamp(t.zone_near, t.zone_far);
        let zone_point = b.center + normal * along_normal;
        Some(BarGeometry {
            distance: rel.length(),
            bearing: bearing(p, h, b.center),
            midline_distance: rel.dot(b.axis()).abs(),
            zone_bearing: bearing(p, h, zone_point),
            zone_distance: (zone_point - p).length(),
        })
    }

    /// Every obstacle surface's distance from the bot's centre and its
    /// nearest point: the left, bottom, right and top edges (the foot of
    /// the perpendicular), then the discs in file order (the point on the
    /// ray to the centre). `obstacle_distance`/`obstacle_bearing` take the
    /// first nearest, the `obstacle` table sorts them all.
    pub(crate) fn obstacle_surfaces(&self) -> impl Iterator<Item = (f64, DVec2)> + '_ {
        let p = self.bot.position;
        let size = self.size;
        let edges = [
            (p.x, DVec2::new(0.0, p.y)),
            (p.y, DVec2::new(p.x, 0.0)),
            (size.x - p.x, DVec2::new(size.x, p.y)),
            (size.y - p.y, DVec2::new(p.x, size.y)),
        ];
        let discs = self.obstacles.iter().map(move |o| {
            let to_bot = p - o.center;
            // The bot never overlaps an obstacle, so its centre is never the
            // disc's; should it be, any surface point is nearest.
            let dir = to_bot.try_normalize().unwrap_or(DVec2::X);
            (to_bot.length() - o.radius, o.center + dir * o.radius)
        });
        edges.into_iter().chain(discs)
    }

    /// The nearest point of an obstacle surface or world edge to the bot's
    /// centre, and its distance (always finite). Ties go to the first of
    /// [`World::obstacle_surfaces`], so the point does not flicker between
    /// equals.
    fn nearest_obstacle(&self) -> (f64, DVec2) {
        let mut surfaces = self.obstacle_surfaces();
        // There are always the four edges.
        let mut best = surfaces.next().unwrap_or((0.0, self.bot.position));
        for (d, at) in surfaces {
            if d < best.0 {
                best = (d, at);
            }
        }
        (best.0.max(0.0), best.1)
    }

    /// Distance from the bot's centre to the nearest obstacle surface or
    /// world edge within ±sense_cone of the heading (infinite if none).
    fn obstacle_ahead_distance(&self) -> f64 {
        let p = self.bot.position;
        let h = self.bot.heading;
        let cone = self.tolerances.sense_cone;
        let walls = [
            (DVec2::ZERO, DVec2::X),
            (DVec2::ZERO, DVec2::Y),
            (self.size, -DVec2::X),
            (self.size, -DVec2::Y),
        ];
        let mut best = None;
        for (point, normal) in walls {
            best = min_opt(best, wall_in_cone(p, h, cone, point, normal));
        }
        for o in &self.obstacles {
            best = min_opt(best, disc_in_cone(p, h, cone, o.center, o.radius));
        }
        best.unwrap_or(f64::INFINITY)
    }
}

struct BarGeometry {
    distance: f64,
    bearing: f64,
    midline_distance: f64,
    zone_bearing: f64,
    zone_distance: f64,
}
