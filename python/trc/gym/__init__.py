"""A T-R program as a Gymnasium policy.

Observations become percepts by name, commands become actions:

- **observation**: the names of the observation vector's fields, in order. A
  field the program does not read is skipped; a percept the program reads
  that is not a field is an error when the policy is made.
- **action**, for a `Discrete(n)` space: n channel names, one per action
  index. The action taken is the index whose channel has the largest command
  (the most activated action), the first one on a tie, so when no action
  channel is active at all it is action 0. A name the program has no channel
  for is never chosen over an active one (its command counts as 0), which is
  how an action the program never takes (`noop`) is named.
- A channel of the program that no action name reads would have its commands
  dropped: making the policy warns of it (`trc.gym.MappingWarning`), with the
  action name it most likely misspells.
- **action**, for a `Box` space: one channel name per dimension; the action
  is the channels' commands clipped to the space's bounds.

Both come from the caller, or from the program's header, in comments:

    // gym.env: LunarLander-v3
    // gym.mode: crisp
    // gym.observation: x, y, vx, vy, angle, angular_velocity, left_leg, right_leg
    // gym.action: noop, fire_left, fire_main, fire_right

`gym.env` and `gym.mode` (and `gym.tnorm`, `gym.blend`, `gym.cut`) are the
defaults `python -m trc.gym.evaluate` uses when the command line gives none.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence, Union

import numpy as np

import trc
from trc._trc import _check_option, _nearest_names

__all__ = ["Header", "MappingWarning", "Policy", "read_header", "load"]


class MappingWarning(UserWarning):
    """A program channel the action mapping does not read: its commands are
    dropped (most often a misspelt name, in the program or the mapping)."""


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _did_you_mean(name: str, known: Sequence[str]) -> str:
    # Ranked as the CLI ranks its suggestions (trc_diagnostics::nearest_names).
    close = _nearest_names(name, list(known))
    return f"; did you mean `{close[0]}`?" if close else ""

_HEADER_LINE = re.compile(r"^\s*//+\s*gym\.(\w+)\s*:\s*(.*?)\s*$")


@dataclass
class Header:
    """What a program's `// gym.KEY: VALUE` comments declare."""

    env: Optional[str] = None
    observation: Optional[list[str]] = None
    action: Optional[list[str]] = None
    options: dict[str, str] = field(default_factory=dict)
    #: The line (from 1) each key was declared on, for messages.
    lines: dict[str, int] = field(default_factory=dict)


def read_header(text: str) -> Header:
    """The `// gym.KEY: VALUE` lines of a program's source, anywhere in it."""
    header = Header()
    for number, line in enumerate(text.splitlines(), start=1):
        m = _HEADER_LINE.match(line)
        if not m:
            continue
        key, value = m.group(1), m.group(2)
        header.lines[key] = number
        if key == "env":
            header.env = value
        elif key in ("observation", "action"):
            names = [n.strip() for n in value.split(",") if n.strip()]
            setattr(header, key, names)
        elif key in ("mode", "tnorm", "blend", "cut"):
            header.options[key] = value
        else:
            raise ValueError(
                f"unknown header key `gym.{key}`: expected env, observation, action, "
                "mode, tnorm, blend or cut"
            )
    return header


def load(path: Union[str, os.PathLike], **options: Any) -> tuple[trc.Program, Header]:
    """Compiles the program at `path` with the options its header declares,
    overridden by `options` (those that are not None)."""
    with open(path, encoding="utf-8") as f:
        header = read_header(f.read())
    merged: dict[str, Any] = {}
    for key, value in header.options.items():
        if options.get(key) is not None:
            continue
        # A bad value is said where it was written, as the CLI locates
        # errors (`PROGRAM:LINE: gym.KEY: ...`), in compile's own words.
        try:
            _check_option(key, value)
        except ValueError as e:
            where = f"{os.fspath(path)}:{header.lines.get(key, 1)}: `gym.{key}: {value}`"
            raise ValueError(f"{where}: {e}") from None
        merged[key] = float(value) if key == "cut" else value
    merged.update({k: v for k, v in options.items() if v is not None})
    return trc.compile(path, **merged), header


class Policy:
    """Drives a Gymnasium action space from a program's commands.

    `policy(observation)` steps the program's controller once and returns
    the action; `policy.reset()` starts a new episode with fresh state.
    """

    def __init__(
        self,
        program: trc.Program,
        action_space: Any,
        observation: Sequence[str],
        action: Sequence[str],
        dt: float = 0.02,
        env_id: Optional[str] = None,
    ) -> None:
        self.program = program
        self.controller = program.controller()
        self.dt = dt
        fields = list(observation)
        missing = [p for p in program.inputs if p not in fields]
        if missing:
            unread = [f for f in fields if f not in program.inputs]
            raise trc.TrcError(
                "the program reads percepts the observation does not provide: "
                + ", ".join(f"`{p}`" for p in missing)
                + _did_you_mean(missing[0], unread)
                + f"\n  = note: the observation's fields are {', '.join(fields)}"
            )
        # The observation field of each input, so a row is one gather.
        self._gather = np.array([fields.index(p) for p in program.inputs], dtype=np.intp)
        channels = program.channels
        # Action i reads channel _take[i]; a name with no channel reads the
        # extra zero appended at index len(channels).
        names = list(action)
        self._take = np.array(
            [channels.index(n) if n in channels else len(channels) for n in names],
            dtype=np.intp,
        )
        unknown = [n for n in names if n not in channels]
        self.unused_actions = unknown
        for c in channels:
            if c not in names:
                warnings.warn(
                    f"the program's channel `{c}` is not in the action mapping "
                    f"({', '.join(names)}), so its commands are dropped"
                    + _did_you_mean(c, unknown),
                    MappingWarning,
                    stacklevel=3,
                )
        kind = type(action_space).__name__
        env = f"{env_id}'s" if env_id else "the"
        if kind == "Discrete":
            if len(names) != int(action_space.n):
                raise trc.TrcError(
                    f"{env} action space has {_plural(int(action_space.n), 'action')}, but "
                    f"{_plural(len(names), 'action name')} were given ({', '.join(names)})"
                )
            self.discrete = True
            self._start = int(getattr(action_space, "start", 0))
        elif kind == "Box":
            if len(names) != int(np.prod(action_space.shape)):
                raise trc.TrcError(
                    f"{env} action space has "
                    f"{_plural(int(np.prod(action_space.shape)), 'dimension')}, but "
                    f"{_plural(len(names), 'channel name')} were given ({', '.join(names)})"
                )
            self.discrete = False
            self._low = np.asarray(action_space.low, dtype=np.float64).reshape(-1)
            self._high = np.asarray(action_space.high, dtype=np.float64).reshape(-1)
            self._shape = action_space.shape
            self._dtype = action_space.dtype
        else:
            raise trc.TrcError(
                f"action space {kind} is not supported: only Discrete and Box"
            )
        self._commands = np.zeros(len(channels) + 1)
        self._ticks = 0

    @classmethod
    def for_env(
        cls,
        program: trc.Program,
        env: Any,
        header: Optional[Header] = None,
        observation: Optional[Sequence[str]] = None,
        action: Optional[Sequence[str]] = None,
    ) -> "Policy":
        """A policy for `env`: the mapping given, else the program header's."""
        header = header or Header()
        observation = observation or header.observation
        action = action or header.action
        if observation is None:
            raise trc.TrcError(
                "no observation mapping: pass observation=[...] or add a "
                "`// gym.observation: a, b, ...` line to the program"
            )
        if action is None:
            raise trc.TrcError(
                "no action mapping: pass action=[...] or add a "
                "`// gym.action: a, b, ...` line to the program"
            )
        dt = getattr(getattr(env, "unwrapped", env), "tau", None) or 0.02
        spec = getattr(env, "spec", None)
        return cls(
            program,
            env.action_space,
            observation,
            action,
            dt=float(dt),
            env_id=getattr(spec, "id", None),
        )

    def reset(self) -> None:
        """Fresh controller state for a new episode."""
        self.controller.reset()
        self._ticks = 0

    def __call__(self, observation: Any) -> Any:
        row = np.asarray(observation, dtype=np.float64).reshape(-1)[self._gather]
        commands = self.controller.step_array(row, time=self._ticks * self.dt)
        self._ticks += 1
        self._commands[:-1] = commands
        chosen = self._commands[self._take]
        if self.discrete:
            # argmax returns the first maximum: first on a tie.
            return int(np.argmax(chosen)) + self._start
        return np.clip(chosen, self._low, self._high).astype(self._dtype).reshape(self._shape)


def run_episode(env: Any, policy: Policy, seed: Optional[int] = None) -> tuple[float, int]:
    """One episode from `env.reset(seed=seed)`: its return and length."""
    observation, _ = env.reset(seed=seed)
    policy.reset()
    total, steps = 0.0, 0
    while True:
        observation, reward, terminated, truncated, _ = env.step(policy(observation))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            return total, steps
