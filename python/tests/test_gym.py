"""trc.gym: observations to percepts, commands to actions, and the programs
in programs/gym/ reaching their environments' solved thresholds."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import trc
from trc.gym import Policy, load, read_header, run_episode


def spaces():
    return gym.spaces


def test_the_header_declares_env_mapping_and_options():
    header = read_header(
        "// gym.env: CartPole-v1\n"
        "/// gym.observation: a, b ,c\n"
        "// gym.action: left, right\n"
        "// gym.mode: fuzzy\n"
        "main seq s { true -> left; }\n"
    )
    assert header.env == "CartPole-v1"
    assert header.observation == ["a", "b", "c"]
    assert header.action == ["left", "right"]
    assert header.options == {"mode": "fuzzy"}


def test_an_unknown_header_key_is_an_error():
    with pytest.raises(ValueError, match="gym.obs"):
        read_header("// gym.obs: a, b\n")


@pytest.mark.parametrize(
    "line, message",
    [
        (
            "// gym.mode: fuzy",
            ':2: `gym.mode: fuzy`: unknown mode `fuzy`: expected one of "crisp", "fuzzy"; '
            "did you mean `fuzzy`?",
        ),
        ("// gym.cut: abc", ":2: `gym.cut: abc`: cut must be a number in (0, 1], not `abc`"),
        ("// gym.cut: 2", ":2: `gym.cut: 2`: cut must lie in (0, 1], not 2"),
        (
            "// gym.blend: mean",
            ':2: `gym.blend: mean`: unknown blend `mean`: expected one of "sum", "average", "max"',
        ),
    ],
)
def test_a_bad_header_value_is_located(tmp_path, line, message):
    program = tmp_path / "p.tr"
    program.write_text(f"// gym.env: CartPole-v1\n{line}\nmain seq s {{ true -> go; }}\n")
    with pytest.raises(ValueError) as e:
        load(program)
    assert str(e.value) == f"{program}{message}"
    # An option given by the caller wins over the header's, bad or not:
    # this loads.
    key = line.split(".")[1].split(":")[0]
    load(program, **{key: {"mode": "crisp", "cut": 0.5, "blend": "sum"}[key]})


def test_load_takes_the_headers_mode_unless_overridden(root):
    prog, header = load(root / "programs/gym/lunar_lander_continuous.tr")
    assert prog.mode == "fuzzy" and header.env == "LunarLanderContinuous-v3"
    prog, _ = load(root / "programs/gym/lunar_lander_continuous.tr", mode="crisp")
    assert prog.mode == "crisp"


TWO = """
action a(v: -5..5);
action b(v: -5..5);
main seq s { true -> a(p), b(q); }
"""


def test_discrete_takes_the_most_activated_channel_first_on_a_tie():
    prog = trc.compile_source(TWO)
    policy = Policy(prog, spaces().Discrete(3), ["p", "q"], ["a", "b", "none"])
    assert policy([0.5, 0.25]) == 0
    assert policy([0.25, 0.5]) == 1
    assert policy([0.5, 0.5]) == 0
    # Both negative: the name with no channel (command 0) is the most activated.
    assert policy([-1.0, -2.0]) == 2


def test_discrete_honours_the_spaces_start():
    prog = trc.compile_source(TWO)
    policy = Policy(prog, spaces().Discrete(2, start=-1), ["p", "q"], ["a", "b"])
    assert policy([0.0, 1.0]) == 0
    assert policy([1.0, 0.0]) == -1


def test_continuous_clips_commands_to_the_box():
    prog = trc.compile_source(TWO)
    box = spaces().Box(low=-1.0, high=np.array([1.0, 0.5], dtype=np.float32), dtype=np.float32)
    policy = Policy(prog, box, ["p", "q"], ["b", "a"])
    action = policy(np.array([3.0, 0.25], dtype=np.float32))
    assert action.dtype == np.float32 and action.shape == (2,)
    assert list(action) == [0.25, 0.5]
    assert list(policy([-4.0, -0.5])) == [-0.5, -1.0]


def test_observation_fields_are_gathered_by_name():
    # The program reads q before p; the observation has an unread field.
    prog = trc.compile_source("action a(v: -5..5); main seq s { q <= 0 -> nil; true -> a(p); }")
    box = spaces().Box(low=-5.0, high=5.0, shape=(1,))
    policy = Policy(prog, box, ["unused", "p", "q"], ["a"])
    assert list(policy([9.0, 2.0, 1.0])) == [2.0]
    assert list(policy([9.0, 2.0, -1.0])) == [0.0]


def test_a_percept_the_observation_lacks_is_an_error():
    prog = trc.compile_source("main seq s { x > 0 & y > 0 -> go; true -> stop; }")
    with pytest.raises(trc.TrcError, match="does not provide: `y`"):
        Policy(prog, spaces().Discrete(1), ["x"], ["go"])


def test_the_action_mapping_must_fit_the_space():
    prog = trc.compile_source(TWO)
    with pytest.raises(trc.TrcError, match="3 actions, but 2"):
        Policy(prog, spaces().Discrete(3), ["p", "q"], ["a", "b"])
    with pytest.raises(trc.TrcError, match="1 dimension, but 2 channel names"):
        Policy(prog, spaces().Box(-1.0, 1.0, shape=(1,)), ["p", "q"], ["a", "b"])


def test_a_channel_no_action_reads_is_warned_of_with_the_name_it_misspells():
    # `push_rigth` would be dropped in silence: the policy only ever pushes left.
    prog = trc.compile_source("main seq s { angle > 0 -> push_rigth; true -> push_left; }")
    with pytest.warns(trc.gym.MappingWarning, match="`push_rigth`.*did you mean `push_right`"):
        Policy(prog, spaces().Discrete(2), ["angle"], ["push_left", "push_right"])


def test_a_misspelt_observation_field_is_named():
    prog = trc.compile_source("main seq s { angle > 0 -> go; true -> stop; }")
    with pytest.raises(trc.TrcError, match="`angle`; did you mean `angel`"):
        Policy(prog, spaces().Discrete(2), ["x", "angel"], ["go", "stop"])


def test_an_unknown_environment_is_one_line_not_a_traceback(root, tmp_path):
    done = subprocess.run(
        [
            sys.executable, "-m", "trc.gym.evaluate",
            root / "programs/gym/cartpole.tr", "--env", "Cartpole-v1", "--episodes", "1",
        ],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert done.returncode == 1
    assert done.stderr.startswith("error: no Gymnasium environment `Cartpole-v1`"), done.stderr
    assert "CartPole" in done.stderr and "Traceback" not in done.stderr


def test_evaluate_prints_a_mapping_warning_as_one_line(tmp_path):
    program = tmp_path / "typo.tr"
    program.write_text(
        "// gym.env: CartPole-v1\n"
        "// gym.observation: x, x_velocity, angle, angular_velocity\n"
        "// gym.action: push_left, push_right\n"
        "main seq s { angle > 0 -> push_rigth; true -> push_left; }\n"
    )
    done = subprocess.run(
        [sys.executable, "-m", "trc.gym.evaluate", program, "--episodes", "1"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == (
        "warning: the program's channel `push_rigth` is not in the action mapping "
        "(push_left, push_right), so its commands are dropped; did you mean `push_right`?\n"
    )


def test_reset_gives_each_episode_a_fresh_clock():
    prog = trc.compile_source("main seq s { now > 0.05 -> late; true -> early; }")
    policy = Policy(prog, spaces().Discrete(2), [], ["early", "late"], dt=0.1)
    assert [policy([]) for _ in range(3)] == [0, 1, 1]
    policy.reset()
    assert policy([]) == 0


SOLVED = [
    ("cartpole.tr", "CartPole-v1", 475),
    ("mountain_car.tr", "MountainCar-v0", -110),
    ("mountain_car_continuous.tr", "MountainCarContinuous-v0", 90),
    ("lunar_lander.tr", "LunarLander-v3", 200),
    ("lunar_lander_continuous.tr", "LunarLanderContinuous-v3", 200),
]


@pytest.mark.parametrize("program, env_id, threshold", SOLVED)
def test_each_program_solves_its_environment_over_20_seeds(root, program, env_id, threshold):
    prog, header = load(root / "programs/gym" / program)
    assert header.env == env_id
    env = gym.make(env_id)
    policy = Policy.for_env(prog, env, header)
    returns = [run_episode(env, policy, seed=s)[0] for s in range(20)]
    env.close()
    assert np.mean(returns) >= threshold, returns


def test_the_fuzzy_lander_lands_at_least_as_well_as_the_heuristic(root):
    # Issue 16's target, on the test's 20 seeds (docs/python.md has the 100).
    from gymnasium.envs.box2d.lunar_lander import heuristic

    prog, header = load(root / "programs/gym/lunar_lander_continuous.tr")
    assert prog.mode == "fuzzy"
    env = gym.make(header.env)
    policy = Policy.for_env(prog, env, header)
    ours = [run_episode(env, policy, seed=s)[0] for s in range(20)]
    theirs = []
    for s in range(20):
        observation, _ = env.reset(seed=s)
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(
                heuristic(env.unwrapped, observation)
            )
            total += float(reward)
            done = terminated or truncated
        theirs.append(total)
    env.close()
    assert np.mean(ours) >= np.mean(theirs), (np.mean(ours), np.mean(theirs))


def blended(active, seq):
    """Whether two or more rules of sub-sequence `seq` are active (> 0.05)."""
    return sum(1 for rule, a in active.items() if f"/{seq}." in rule and a > 0.05) >= 2


def test_the_fuzzy_lander_blends_its_rules(root):
    # "Fuzzy: blended engine commands": in flight, most steps' throttle and
    # side engine are each blended from two or more of their graded rules.
    prog, header = load(root / "programs/gym/lunar_lander_continuous.tr")
    env = gym.make(header.env)
    policy = Policy.for_env(prog, env, header)
    flying = throttle = steer = 0
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        policy.reset()
        done = False
        while not done:
            action = policy(observation)
            active = policy.controller.active
            if "land.2" in active and "land.1" not in active:
                flying += 1
                throttle += blended(active, "throttle")
                steer += blended(active, "steer")
            observation, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    env.close()
    assert flying > 300
    assert throttle / flying > 0.5 and steer / flying > 0.5, (flying, throttle, steer)


def test_evaluate_prints_mean_std_and_length(root, tmp_path):
    chart = tmp_path / "returns.png"
    done = subprocess.run(
        [
            sys.executable, "-m", "trc.gym.evaluate",
            root / "programs/gym/cartpole.tr",
            "--env", "CartPole-v1", "--episodes", "3", "--seed", "5", "--plot", chart,
        ],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "3 episodes, seeds 5..7" in done.stdout
    assert "return: 500.0 ± 0.0 (mean ± std)" in done.stdout
    assert "episode length: 500.0 steps (mean)" in done.stdout
    assert chart.read_bytes().startswith(b"\x89PNG")


def test_evaluate_reports_a_compile_error_and_exits_1(tmp_path):
    bad = tmp_path / "bad.tr"
    bad.write_text("// gym.env: CartPole-v1\nmain seq s { x -> ; }\n")
    done = subprocess.run(
        [sys.executable, "-m", "trc.gym.evaluate", bad, "--episodes", "1"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert done.returncode == 1
    assert done.stderr.startswith("error[E") and f"{bad}:2:" in done.stderr
