"""Type stubs of the native module `trc._trc` (re-exported by `trc`)."""

from os import PathLike
from typing import Literal, Mapping, Sequence, TypedDict, Union, final

import numpy as np
import numpy.typing as npt

Mode = Literal["crisp", "fuzzy"]
TNorm = Literal["min", "product", "lukasiewicz"]
Blend = Literal["sum", "average", "max"]

Cell = Union[float, str]
"""A table cell: a number, an enumerated value's name, or a `name` field's text."""
Row = Union[Sequence[Cell], Mapping[str, Cell]]
"""A table row: its cells in field order, or keyed by field name."""
Percepts = Mapping[str, Union[float, bool, Sequence[Row]]]
"""A step's percepts: numbers and truth values by key, each table as its rows."""

class _FieldBase(TypedDict):
    name: str
    kind: Literal["number", "name", "enum"]

class Field(_FieldBase, total=False):
    """A table field; `values` only for an enumerated one (kind "enum")."""

    values: list[str]

class Table(TypedDict):
    """A table the program reads: its name, its rows' most, its fields in order."""

    name: str
    max: int
    fields: list[Field]

class TrcError(Exception):
    """Base class of trc's errors."""

class CompileError(TrcError):
    """A program that does not compile; the message is the CLI's, located in the source."""

class CompileWarning(UserWarning):
    """What `trc compile` warns of (unused items, dead rules, a crisp cut to a point), located."""

class InputError(TrcError):
    """Percept values a step cannot take: missing, out of range or not finite."""

@final
class Program:
    """A compiled program: a netlist and the options it is evaluated with."""

    @property
    def inputs(self) -> list[str]:
        """The percept keys the program reads, in `step_array`'s order. A
        table's slots are inputs too: `NAME[k]` (1 when slot k holds a row)
        and `NAME[k].FIELD` (the field's number: an enumerated value's
        index, a `name` field's code)."""
    @property
    def tables(self) -> list[Table]:
        """The tables the program reads, in the order of their slots in
        `inputs`."""
    @property
    def truth_inputs(self) -> list[bool]:
        """Which inputs are truth values in [0, 1], in `inputs` order."""
    @property
    def channels(self) -> list[str]:
        """The command channels, in the order `step_array` returns them."""
    @property
    def entry(self) -> str:
        """The entry sequence's name."""
    @property
    def mode(self) -> Mode: ...
    def controller(self) -> Controller:
        """A controller with fresh state (memory, registers, timers)."""

@final
class Controller:
    """One running controller: an engine and its state."""

    def step(self, percepts: Percepts, *, time: float | None = None) -> dict[str, float]:
        """One tick; every key of `Program.inputs` must be given, a table as
        its rows under its name (at most its `max`; or slot by slot under
        its keys). `time` defaults to 0.1 s per step taken. Returns
        `{channel: command}`."""
    def step_array(
        self,
        row: Union[npt.NDArray[np.float64], npt.NDArray[np.float32], Sequence[float]],
        *,
        time: float | None = None,
    ) -> npt.NDArray[np.float64]:
        """One tick on values in `Program.inputs` order; commands in
        `Program.channels` order."""
    @property
    def active(self) -> dict[str, float]:
        """Each rule with activation > 0 in the last step, by rule id."""
    @property
    def memory(self) -> dict[str, bool | float]:
        """The memory the next step reads, by name: truth registers as bool,
        numeric ones as float; empty when the program declares none."""
    @property
    def commands(self) -> npt.NDArray[np.float64]:
        """The last step's commands, in `Program.channels` order."""
    def reset(self) -> None:
        """Back to fresh state without setting up the engine again."""

def compile(
    path: Union[str, PathLike[str]],
    *,
    mode: Mode = "crisp",
    tnorm: TNorm = "min",
    blend: Blend = "sum",
    cut: float = 1.0,
    entry: str | None = None,
) -> Program:
    """Compiles a `.tr` file or reads a netlist (`.ron`, `.json`)."""

def compile_source(
    text: str,
    *,
    mode: Mode = "crisp",
    tnorm: TNorm = "min",
    blend: Blend = "sum",
    cut: float = 1.0,
    entry: str | None = None,
    name: str = "<string>",
) -> Program:
    """Compiles `.tr` source text; `name` is what messages call it."""

# Private, for trc.gym: compile's check of one option's value given as
# text (raises its ValueError), and the CLI's ranking of "did you mean".
def _check_option(key: str, value: str) -> None: ...
def _nearest_names(name: str, known: Sequence[str]) -> list[str]: ...
