"""Tables in steps (CONTRACT-2 §6): rows as lists or dicts, as `trc eval`
reads a frame's, and `Program.tables` for discovery."""

import numpy as np
import pytest

import trc

COLLECT = """
table see(thing: bottle | can | cup, dist, dir: left | centre | right) max 8;
table holding(thing: bottle | can | cup) max 1;

main seq collect {
    holding(T)                                  -> nil;
    see(T, D, _) & D < 0.3                      -> grab(T);
    see(bottle, D, Dir) & not see(_, _, centre) -> turn(Dir);
    see(T, D, centre)                           -> approach(T, D);
    true                                        -> turn(left);
}
"""

BARS = """
table bar(id: name, dist) max 4;

main seq s {
    bar(I, D) & I == spare -> take(D);
    bar(I, _) & bar(J, _) & I != J -> choose;
    true -> wait;
}
"""


def nonzero(commands):
    return {k: v for k, v in commands.items() if v != 0}


def test_tables_describe_names_fields_and_max():
    prog = trc.compile_source(COLLECT)
    # In the order the program first reads them, as their slots in `inputs`.
    assert prog.tables == [
        {
            "name": "holding",
            "max": 1,
            "fields": [
                {"name": "thing", "kind": "enum", "values": ["bottle", "can", "cup"]}
            ],
        },
        {
            "name": "see",
            "max": 8,
            "fields": [
                {"name": "thing", "kind": "enum", "values": ["bottle", "can", "cup"]},
                {"name": "dist", "kind": "number"},
                {"name": "dir", "kind": "enum", "values": ["left", "centre", "right"]},
            ],
        },
    ]
    assert trc.compile_source(BARS).tables[0]["fields"][0] == {"name": "id", "kind": "name"}
    # The slots are inputs, in `step_array`'s order.
    assert "see[0]" in prog.inputs and "see[7].dir" in prog.inputs


def test_positional_rows_bind_the_first_solution():
    ctl = trc.compile_source(COLLECT).controller()
    out = ctl.step({"see": [["cup", 0.1, "left"], ["can", 0.2, "right"]], "holding": []})
    assert nonzero(out) == {"grab(cup)": 1.0}
    assert ctl.active == {"collect.2": 1.0}


def test_keyed_rows_read_like_positional_ones():
    ctl = trc.compile_source(COLLECT).controller()
    rows = [
        {"thing": "bottle", "dist": 0.9, "dir": "right"},
        {"dir": "centre", "dist": 0.7, "thing": "cup"},
    ]
    assert nonzero(ctl.step({"see": rows, "holding": []})) == {"approach(cup)": 0.7}
    # Tuples and mixed rows are rows too.
    out = ctl.step({"see": (("bottle", 0.9, "right"),), "holding": [{"thing": "can"}]})
    assert nonzero(out) == {}
    assert ctl.active == {"collect.1": 1.0}


def test_an_enumerated_field_selects_a_channel():
    ctl = trc.compile_source(COLLECT).controller()
    for side in ["left", "right"]:
        out = ctl.step({"see": [["can", 0.5, "left"], ["bottle", 0.9, side]], "holding": []})
        assert nonzero(out) == {f"turn({side})": 1.0}


def test_name_fields_compare_with_literals_and_each_other():
    ctl = trc.compile_source(BARS).controller()
    assert nonzero(ctl.step({"bar": [["a", 1.0], ["spare", 0.5]]})) == {"take": 0.5}
    assert nonzero(ctl.step({"bar": [["a", 1.0], ["b", 0.5]]})) == {"choose": 1.0}
    assert nonzero(ctl.step({"bar": [["a", 1.0], ["a", 0.5]]})) == {"wait": 1.0}
    # numpy's strings are strings.
    assert nonzero(ctl.step({"bar": [[np.str_("spare"), np.float64(0.25)]]})) == {"take": 0.25}


def test_a_rule_over_a_table_follows_its_rows_step_by_step():
    text = """
    table see(thing: bottle | can, dist) max 2;
    action move(speed: -1..1);
    main seq s {
        see(_, D) & D < 1 or_while hold -> move(D);
        true -> wait;
    }
    """
    ctl = trc.compile_source(text).controller()
    steps = [
        ({"see": [["can", 0.5]], "hold": 0}, {"move": 0.5}),
        # Held: the rows are gone, the value stays.
        ({"see": [], "hold": 1}, {"move": 0.5}),
        ({"see": [["bottle", 0.25]], "hold": 0}, {"move": 0.25}),
        ({"see": [["bottle", 3.0]], "hold": 0}, {"wait": 1.0}),
    ]
    for percepts, want in steps:
        assert nonzero(ctl.step(percepts)) == want


def test_rows_and_slots_give_the_same_commands():
    prog = trc.compile_source(BARS)
    by_rows = prog.controller()
    by_slots = prog.controller()
    out = by_rows.step({"bar": [["spare", 0.5]]})
    # `spare` is the program's literal name 0; an empty slot is zeros.
    slots = {k: 0.0 for k in prog.inputs}
    slots.update({"bar[0]": 1.0, "bar[0].id": 0.0, "bar[0].dist": 0.5})
    assert by_slots.step(slots) == out
    row = np.array([slots[k] for k in prog.inputs])
    assert list(by_slots.step_array(row)) == [out[c] for c in prog.channels]


def test_too_many_rows_is_the_clis_frame_error():
    ctl = trc.compile_source(COLLECT).controller()
    with pytest.raises(trc.InputError) as e:
        ctl.step({"see": [["can", 1, "left"]] * 9, "holding": []})
    assert "error[E0310]: table `see` has 9 rows, more than its max of 8" in str(e.value)


@pytest.mark.parametrize(
    "see, code, text",
    [
        ("nope", "E0309", "table `see` must be an array of rows, found \"nope\""),
        ([["can", 1]], "E0311", "row 0 of table `see` has 2 values, but the table has 3 fields"),
        ([{"thing": "can", "dist": 1}], "E0311", "row 0 of table `see` lacks field `dir`"),
        (
            [{"thing": "can", "dist": 1, "dir": "up", "x": 1}],
            "E0311",
            "row 0 of table `see` has no field `x`",
        ),
        (
            [["jar", 1, "left"]],
            "E0312",
            'field `thing` of row 0 of table `see` must be one of "bottle", "can", "cup", found "jar"',
        ),
        (
            [["can", float("nan"), "left"]],
            "E0312",
            "field `dist` of row 0 of table `see` must be a finite number, found NaN",
        ),
        # What JSON cannot say is refused too, not taken as its text.
        (
            [["can", 1, float("inf")]],
            "E0312",
            'field `dir` of row 0 of table `see` must be one of "left", "centre", "right", found inf',
        ),
        (
            [["can", [1], "left"]],
            "E0312",
            "field `dist` of row 0 of table `see` must be a finite number, found a list",
        ),
        ([["can", 1, "left"], None], "E0311", "row 1 of table `see` is null, not an array or an object"),
    ],
)
def test_rows_of_the_wrong_shape_are_the_clis_frame_errors(see, code, text):
    ctl = trc.compile_source(COLLECT).controller()
    with pytest.raises(trc.InputError) as e:
        ctl.step({"see": see, "holding": []})
    assert f"error[{code}]: {text}" in str(e.value)


@pytest.mark.parametrize("cell, found", [(float("nan"), "NaN"), (None, "null"), (object(), "a object")])
def test_a_name_field_takes_only_strings(cell, found):
    # NaN, None and other objects became their text ("NaN", "None"), which a
    # `name` field took as a bar's name.
    ctl = trc.compile_source(BARS).controller()
    with pytest.raises(trc.InputError) as e:
        ctl.step({"bar": [[cell, 1.0]]})
    assert f"must be a string, found {found}" in str(e.value)


def test_an_endless_table_is_too_many_rows_not_a_hang():
    import itertools

    ctl = trc.compile_source(BARS).controller()
    with pytest.raises(trc.InputError, match="E0310"):
        ctl.step({"bar": itertools.repeat(["a", 1.0])})


def test_a_missing_table_is_named():
    ctl = trc.compile_source(COLLECT).controller()
    with pytest.raises(trc.InputError) as e:
        ctl.step({"see": []})
    assert "error[E0303]: table `holding` is missing from this frame" in str(e.value)


def test_a_text_keeps_its_code_from_step_to_step():
    ctl = trc.compile_source(BARS).controller()
    assert nonzero(ctl.step({"bar": [["a", 1.0]]})) == {"wait": 1.0}
    assert nonzero(ctl.step({"bar": [["b", 1.0], ["a", 1.0]]})) == {"choose": 1.0}
    assert nonzero(ctl.step({"bar": [["a", 1.0], ["a", 2.0]]})) == {"wait": 1.0}
    ctl.reset()
    assert nonzero(ctl.step({"bar": [["b", 1.0], ["b", 2.0]]})) == {"wait": 1.0}
