//! World-file errors: each one a Diagnostic with a code, a span at the
//! offending text, a message and a help.

use trc_botworld::{DEFAULT_WORLD_RON, World};
use trc_diagnostics::{Diagnostic, line_col};

const MINIMAL: &str = r#"(
    bot: (position: (2.0, 3.0)),
    bars: [(name: "a", center: (12.0, 11.0), length: 2.0)],
)"#;

fn error(text: &str) -> Diagnostic {
    match World::from_ron(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(d) => {
            assert!(d.is_error());
            assert!(d.help.is_some(), "no help in {d:?}");
            let span = d.primary_span().expect("a primary label");
            assert!(span.start <= span.end && span.end <= text.len(), "{span:?}");
            d
        }
    }
}

/// The text under the diagnostic's primary label.
fn pointed<'t>(text: &'t str, d: &Diagnostic) -> &'t str {
    &text[d.primary_span().unwrap()]
}

#[test]
fn defaults_fill_everything_but_bot_position_and_bars() {
    let world = World::from_ron(MINIMAL).unwrap();
    let default = World::default_world();
    assert_eq!(world.size(), default.size());
    assert_eq!(world.dt(), 0.1);
    assert_eq!(world.tolerances(), default.tolerances());
    assert_eq!(world.target(), "a");
    let bot = world.bot_state();
    assert_eq!(
        (bot.heading, bot.radius, bot.max_speed, bot.max_turn_rate),
        (0.0, 0.25, 1.0, 0.5)
    );
    assert!(world.obstacles().is_empty());
    assert_eq!(world.bars()[0].angle, 0.0);
}

#[test]
fn tolerances_default_field_by_field() {
    let text = MINIMAL.replace("bars:", "tolerances: (reach: 0.7), bars:");
    let world = World::from_ron(&text).unwrap();
    assert_eq!(world.tolerances().reach, 0.7);
    assert_eq!(world.tolerances().zone_far, 4.0);
}

#[test]
fn syntax_error_points_at_line_and_column() {
    let text = "(\n    size: (20.0, 20.0),\n    dt: 0.1 0.2,\n)";
    let d = error(text);
    assert_eq!(d.code, Some("W0001"));
    let span = d.primary_span().unwrap();
    assert_eq!(line_col(text, span.start).0, 3, "{d:?}");
}

#[test]
fn unknown_field_is_named_with_the_known_ones() {
    let text = MINIMAL.replace("position:", "radiuss: 0.3, position:");
    let d = error(&text);
    assert_eq!(d.code, Some("W0002"));
    assert!(
        d.message.contains("`radiuss`") && d.message.contains("`bot`"),
        "{}",
        d.message
    );
    let help = d.help.unwrap();
    assert!(help.contains("did you mean `radius`"), "{help}");
    assert!(help.contains("`max_turn_rate`"), "{help}");
    assert!(pointed(&text, &error(&text)).contains("radiuss"));
}

#[test]
fn unknown_top_level_field() {
    let text = MINIMAL.replace("bars:", "obstacle: [], bars:");
    let d = error(&text);
    assert_eq!(d.code, Some("W0002"));
    assert!(d.help.unwrap().contains("`obstacles`"));
}

#[test]
fn missing_bars_and_bot() {
    let d = error("(bot: (position: (2.0, 3.0)))");
    assert_eq!(d.code, Some("W0003"));
    assert!(d.message.contains("`bars`"), "{}", d.message);
    let d = error(r#"(bars: [(name: "a", center: (1.0, 1.0), length: 1.0)])"#);
    assert_eq!(d.code, Some("W0003"));
    assert!(d.message.contains("`bot`"), "{}", d.message);
}

#[test]
fn empty_bars() {
    let text = "(bot: (position: (2.0, 3.0)), bars: [])";
    let d = error(text);
    assert_eq!(d.code, Some("W0010"));
    assert_eq!(pointed(text, &d), "[]");
}

#[test]
fn unknown_target_suggests_bar_names() {
    let text = r#"(
    bot: (position: (2.0, 3.0), target: "bar_b"),
    bars: [(name: "bar_a", center: (12.0, 11.0), length: 2.0),
           (name: "bar_c", center: (5.0, 11.0), length: 2.0)],
)"#;
    let d = error(text);
    assert_eq!(d.code, Some("W0012"));
    assert!(d.message.contains("`bar_b`"));
    assert_eq!(pointed(text, &d), "\"bar_b\"");
    assert!(d.help.unwrap().contains("`bar_a`"));
}

#[test]
fn nan_and_infinity_are_rejected_where_written() {
    let text = MINIMAL.replace("(2.0, 3.0)", "(NaN, 3.0)");
    let d = error(&text);
    assert_eq!(d.code, Some("W0020"));
    assert!(d.message.contains("bot.position[0]"), "{}", d.message);
    assert_eq!(pointed(&text, &d), "NaN");
    let text = MINIMAL.replace("length: 2.0", "length: inf");
    let d = error(&text);
    assert_eq!(d.code, Some("W0020"));
    assert_eq!(pointed(&text, &d), "inf");
}

#[test]
fn negative_radius() {
    let text = MINIMAL.replace("position: (2.0, 3.0)", "position: (2.0, 3.0), radius: -0.5");
    let d = error(&text);
    assert_eq!(d.code, Some("W0022"));
    assert!(d.message.contains("bot.radius"), "{}", d.message);
    assert_eq!(pointed(&text, &d), "-0.5");
    let text = MINIMAL.replace(
        "bars:",
        "obstacles: [(center: (5.0, 5.0), radius: 0.0)], bars:",
    );
    let d = error(&text);
    assert_eq!(d.code, Some("W0022"));
    assert!(d.message.contains("obstacles[0].radius"), "{}", d.message);
}

#[test]
fn dt_must_be_in_zero_one() {
    for dt in ["0.0", "-0.1", "1.5"] {
        let text = MINIMAL.replace("bot:", &format!("dt: {dt}, bot:"));
        let d = error(&text);
        assert_eq!(d.code, Some("W0023"), "{dt}");
        assert_eq!(pointed(&text, &d), dt);
    }
    let text = MINIMAL.replace("bot:", "dt: 1.0, bot:");
    assert!(World::from_ron(&text).is_ok());
}

#[test]
fn bot_inside_obstacle() {
    let text = MINIMAL.replace(
        "bars:",
        "obstacles: [(center: (2.5, 3.0), radius: 1.0)], bars:",
    );
    let d = error(&text);
    assert_eq!(d.code, Some("W0032"));
    assert_eq!(pointed(&text, &d), "(2.0, 3.0)");
    assert_eq!(d.labels.len(), 2);
}

#[test]
fn bot_on_a_bar_or_outside_the_world() {
    let text = MINIMAL.replace("(2.0, 3.0)", "(12.5, 11.1)");
    assert_eq!(error(&text).code, Some("W0033"));
    let text = MINIMAL.replace("(2.0, 3.0)", "(0.1, 3.0)");
    let d = error(&text);
    assert_eq!(d.code, Some("W0031"));
    assert_eq!(pointed(&text, &d), "(0.1, 3.0)");
    let text = MINIMAL.replace("(12.0, 11.0)", "(19.5, 11.0)");
    assert_eq!(error(&text).code, Some("W0030"));
}

#[test]
fn inconsistent_tolerances() {
    let text = MINIMAL.replace("bars:", "tolerances: (angle: 0.6), bars:");
    let d = error(&text);
    assert_eq!(d.code, Some("W0024"));
    assert!(d.message.contains("`fov`"));
    let text = MINIMAL.replace("bars:", "tolerances: (zone_near: 5.0), bars:");
    assert_eq!(error(&text).code, Some("W0024"));
}

#[test]
fn duplicate_bar_names_and_huge_numbers() {
    let text = MINIMAL.replace(
        "length: 2.0)]",
        "length: 2.0), (name: \"a\", center: (5.0, 5.0), length: 1.0)]",
    );
    let d = error(&text);
    assert_eq!(d.code, Some("W0011"));
    assert_eq!(d.labels.len(), 2);
    let text = MINIMAL.replace("bot:", "size: (1e300, 20.0), bot:");
    assert_eq!(error(&text).code, Some("W0021"));
}

#[test]
fn wrong_type_is_a_shape_error() {
    let text = MINIMAL.replace("length: 2.0", "length: \"long\"");
    let d = error(&text);
    assert_eq!(d.code, Some("W0005"));
}

#[test]
fn narrow_crisp_bands_are_linted() {
    let text = MINIMAL.replace("bars:", "tolerances: (line: 0.01, angle: 0.01), bars:");
    let world = World::from_ron(&text).unwrap();
    let lints = world.lints(&text);
    let codes: Vec<_> = lints.iter().map(|d| d.code.unwrap()).collect();
    assert_eq!(codes, ["W0050", "W0051"]);
    assert!(lints.iter().all(|d| !d.is_error()));
    assert_eq!(pointed(&text, &lints[0]), "0.01");
    assert!(World::default_world().lints(DEFAULT_WORLD_RON).is_empty());
}

#[test]
fn no_input_panics() {
    let mut inputs: Vec<String> = vec![
        String::new(),
        "(".into(),
        "é".into(),
        "()".into(),
        "[]".into(),
        "(bot: (position: (2.0, 3.0)), bars: [(name: \"a\", center: (1.0, 1.0), length: 1.0)], size: (1.0, 1.0))".into(),
    ];
    // Every prefix of the default world.
    for (i, _) in DEFAULT_WORLD_RON.char_indices() {
        inputs.push(DEFAULT_WORLD_RON[..i].to_string());
    }
    for text in &inputs {
        if let Err(d) = World::from_ron(text) {
            let span = d.primary_span().unwrap();
            assert!(span.end <= text.len());
        }
    }
}
