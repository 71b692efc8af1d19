"""Errors are Python exceptions carrying the CLI's located messages."""

import subprocess

import numpy as np
import pytest

import trc


def test_a_parse_error_carries_the_clis_located_message(tmp_path, root):
    bad = root / "tests/bad/parse_missing_semicolon.tr"
    with pytest.raises(trc.CompileError) as e:
        trc.compile(bad)
    message = str(e.value)
    assert message.startswith("error[E")
    assert f"--> {bad}:" in message
    # Same text as `trc compile` prints, where a built CLI is at hand.
    cli = root / "target/debug/trc"
    if cli.exists():
        done = subprocess.run([cli, "compile", bad], capture_output=True, text=True)
        assert done.returncode == 1
        assert done.stderr.strip() == message


def test_compile_source_names_the_text_in_messages():
    with pytest.raises(trc.CompileError) as e:
        trc.compile_source("main seq s { x -> ; }", name="inline.tr")
    assert "--> inline.tr:1:" in str(e.value)
    assert isinstance(e.value, trc.TrcError)


def test_a_resolve_error_points_at_the_name():
    text = "main seq s { a -> t; }\nseq t { b -> s; }\n"
    with pytest.raises(trc.CompileError) as e:
        trc.compile_source(text)
    assert "recursi" in str(e.value)


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read"):
        trc.compile(tmp_path / "nope.tr")


def test_a_file_not_utf8_is_located(tmp_path):
    path = tmp_path / "latin1.tr"
    path.write_bytes(b"main seq s { caf\xe9 -> go; }\n")
    with pytest.raises(trc.CompileError, match=r"E0006") as e:
        trc.compile(path)
    assert f"{path}:1:17" in str(e.value)


def test_a_bad_netlist_is_located(root):
    with pytest.raises(trc.CompileError, match="E0007"):
        trc.compile(root / "tests/bad/netlists/forward_reference.ron")


@pytest.mark.parametrize(
    "kwargs, word",
    [({"mode": "sharp"}, "mode"), ({"tnorm": "max"}, "T-norm"), ({"blend": "mean"}, "blend"), ({"cut": 0.0}, "cut")],
)
def test_unknown_options_are_value_errors(kwargs, word):
    with pytest.raises(ValueError, match=word):
        trc.compile_source("main seq s { true -> go; }", **kwargs)


PROG = "main seq s { very(p) & x > 1 -> go; true -> stop; }"


def test_a_missing_percept_names_it():
    ctl = trc.compile_source(PROG).controller()
    with pytest.raises(trc.InputError, match=r"E0303.*percept `x` is missing") as e:
        ctl.step({"p": 1.0})
    assert "add \"x\": a number" in str(e.value)


def test_a_misspelt_percept_is_named_with_what_was_given():
    ctl = trc.compile_source(PROG).controller()
    with pytest.raises(trc.InputError, match=r"percept `p` is missing") as e:
        ctl.step({"P": 1.0, "x": 2.0})
    assert "this step gives `P`, which the program does not read: did you mean `p`?" in str(
        e.value
    )


def test_step_takes_a_mapping_and_says_so():
    ctl = trc.compile_source(PROG).controller()
    with pytest.raises(TypeError, match="mapping .* not list; for values in `inputs` order use step_array"):
        ctl.step([1.0, 2.0])


@pytest.mark.parametrize(
    "frame, problem",
    [
        ({"p": 1.5, "x": 0.0}, "truth value and must lie in"),
        ({"p": -0.1, "x": 0.0}, "truth value and must lie in"),
        ({"p": 1.0, "x": float("nan")}, "must be finite"),
        ({"p": 1.0, "x": float("inf")}, "must be finite"),
        ({"p": 1.0, "x": "two"}, "must be a number"),
    ],
)
def test_bad_values_are_input_errors(frame, problem):
    ctl = trc.compile_source(PROG).controller()
    with pytest.raises(trc.InputError, match=problem):
        ctl.step(frame)
    # The controller is still usable afterwards.
    assert ctl.step({"p": True, "x": 2}) == {"go": 1.0, "stop": 0.0}


def test_step_array_checks_length_and_values():
    ctl = trc.compile_source(PROG).controller()
    with pytest.raises(trc.InputError, match="has 3 values; the program reads 2"):
        ctl.step_array(np.zeros(3))
    with pytest.raises(trc.InputError, match="must be finite"):
        ctl.step_array(np.array([1.0, np.nan]))
    with pytest.raises(trc.InputError, match="1-D sequence"):
        ctl.step_array("ab")


def test_a_fault_is_a_zero_command_not_a_crash():
    # x / y with y = 0 is infinite: CONTRACT-2 §4 makes it a fault, command 0.
    prog = trc.compile_source(
        "action go(v); main seq s { true -> go(x / y); }", mode="fuzzy"
    )
    ctl = prog.controller()
    assert ctl.step({"x": 1.0, "y": 0.0}) == {"go": 0.0}
    assert ctl.step({"x": 1.0, "y": 2.0}) == {"go": 0.5}


def test_compile_warnings_are_python_warnings_with_the_clis_text(root):
    path = root / "tests/check/crisp_cut.tr"
    with pytest.warns(trc.CompileWarning, match="T0014") as caught:
        trc.compile(path)
    assert f"--> {path}:" in str(caught[0].message)
    # T0014 is about crisp mode's cut: a fuzzy program blends as written.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        trc.compile(path, mode="fuzzy")
