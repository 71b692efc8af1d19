"""`python -m trc.gym.evaluate PROGRAM --env ID --episodes N --seed S`

Runs N episodes of a T-R program in a Gymnasium environment, episode k
seeded S + k, and prints the mean and standard deviation of the return and
the mean episode length. `--plot FILE` also writes a chart of each
episode's return (needs matplotlib).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Optional, Sequence

import numpy as np

import trc
from trc.gym import Policy, load, run_episode


def evaluate(
    program: trc.Program,
    env_id: str,
    episodes: int,
    seed: int,
    header=None,
    observation: Optional[Sequence[str]] = None,
    action: Optional[Sequence[str]] = None,
) -> tuple[list[float], list[int]]:
    """Returns and lengths of `episodes` episodes seeded seed, seed + 1, …"""
    import gymnasium as gym

    try:
        env = gym.make(env_id)
    except gym.error.Error as e:
        # An unknown id or version: gymnasium's own message says which ids
        # are near, in one line rather than a traceback.
        raise ValueError(f"no Gymnasium environment `{env_id}`: {e}") from None
    try:
        policy = Policy.for_env(program, env, header, observation, action)
        returns, lengths = [], []
        for k in range(episodes):
            r, n = run_episode(env, policy, seed=seed + k)
            returns.append(r)
            lengths.append(n)
        return returns, lengths
    finally:
        env.close()


def plot(path: str, returns: Sequence[float], title: str, threshold: Optional[float]) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit(
            "error: --plot needs matplotlib, which is not installed\n"
            "  = help: pip install matplotlib"
        ) from None
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.bar(range(len(returns)), returns, color="#4c72b0", label="return")
    ax.axhline(float(np.mean(returns)), color="#dd8452", label="mean")
    if threshold is not None:
        ax.axhline(threshold, color="#55a868", linestyle="--", label="solved")
    ax.set_xlabel("episode")
    ax.set_ylabel("return")
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    # A command's warnings as the CLI prints them, not as Python source
    # locations: trc's CompileWarning text is already `warning[T…]: …`.
    text = str(message)
    print(text if text.startswith("warning") else f"warning: {text}", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m trc.gym.evaluate",
        description="Mean return of a T-R program over seeded Gymnasium episodes.",
    )
    parser.add_argument("program", help="a .tr program (or a netlist)")
    parser.add_argument("--env", help="Gymnasium id; default: the program's `// gym.env:`")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0, help="episode k is seeded SEED + k")
    parser.add_argument("--mode", choices=["crisp", "fuzzy"])
    parser.add_argument("--tnorm", choices=["min", "product", "lukasiewicz"])
    parser.add_argument("--blend", choices=["sum", "average", "max"])
    parser.add_argument("--cut", type=float)
    parser.add_argument("--plot", metavar="FILE", help="write a per-episode return chart")
    parser.add_argument("--per-episode", action="store_true", help="print each return")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    warnings.showwarning = _show_warning
    try:
        program, header = load(
            args.program, mode=args.mode, tnorm=args.tnorm, blend=args.blend, cut=args.cut
        )
        env_id = args.env or header.env
        if env_id is None:
            parser.error("no environment: give --env or a `// gym.env:` line in the program")
        returns, lengths = evaluate(program, env_id, args.episodes, args.seed, header)
    except (trc.TrcError, OSError, ValueError) as e:
        print(e if str(e).startswith("error") else f"error: {e}", file=sys.stderr)
        return 1
    if args.per_episode:
        for k, (r, n) in enumerate(zip(returns, lengths)):
            print(f"seed {args.seed + k}: return {r:.2f}, {n} steps")
    last = args.seed + args.episodes - 1
    print(
        f"{env_id}, {args.program} ({program.mode}), "
        f"{args.episodes} episode{'s' if args.episodes != 1 else ''}, "
        f"seeds {args.seed}..{last}"
    )
    print(f"return: {np.mean(returns):.1f} ± {np.std(returns):.1f} (mean ± std)")
    print(f"episode length: {np.mean(lengths):.1f} steps (mean)")
    if args.plot:
        import gymnasium as gym

        threshold = gym.spec(env_id).reward_threshold
        plot(args.plot, returns, f"{args.program} on {env_id}", threshold)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
