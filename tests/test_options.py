"""Every option is declared once, in the Rust core's table (`_core.OPTION_SPECS`): the Python
signature, the defaults, the docstring's Arguments table and the core's checks follow from it;
old names still work, with a DeprecationWarning; and per-robot reset overrides of the mass and
the starting pose (``BatchCore.reset(mass=..., init_pose=...)``) and their use by the envs."""

import inspect
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import cablegym
from cablegym import InvalidParameterError, InvalidShapeError, _core
from cablegym.config import OPTION_ALIASES, OPTION_SPECS, env_options
from cablegym.core_io import new_info_rows
from cablegym.option_docs import arguments_table
from helpers import peak_reference_speed

ROOT = Path(__file__).resolve().parents[1]
KINDS = {"choice", "number", "integer", "bool", "triple", "pair", "range", "rows", "points"}


# The declaration and what is derived from it.


def test_the_signature_is_the_table_row_for_row():
    params = list(inspect.signature(env_options).parameters.values())
    assert [p.name for p in params] == [s["name"] for s in OPTION_SPECS]
    for p, spec in zip(params, OPTION_SPECS, strict=True):
        assert p.default == spec["default"] and type(p.default) is type(spec["default"]), p.name
    assert params[0].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[1:])


def test_the_docstring_arguments_table_is_the_generated_one():
    # Regenerate with: python -m cablegym.option_docs
    doc = inspect.getdoc(cablegym.CableRobotEnv)
    table = doc.split("## Arguments\n", 1)[1].split("\n\n", 1)[0]
    assert table.splitlines() == arguments_table()


def test_every_declaration_is_complete():
    for spec in OPTION_SPECS:
        name = spec["name"]
        assert spec["kind"] in KINDS, name
        assert spec["doc"] and "|" not in spec["doc"], name
        assert (spec["choices"] is not None) == (spec["kind"] == "choice"), name
        numeric = spec["kind"] in ("number", "integer", "triple", "pair", "range", "points")
        assert (spec["bounds"] is not None) == numeric, name
        if spec["kind"] == "range":
            assert spec["per_episode"], name


def test_one_naming_rule_for_per_episode_ranges():
    # Named after the quantity; a number fixes it, (lo, hi) draws it at every reset.
    for spec in OPTION_SPECS:
        assert not spec["name"].endswith("_range"), spec["name"]
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5), inertia=(0.04, 0.06))
    masses = {env.reset(seed=s)[1]["mass"] for s in range(4)}
    assert len(masses) == 4 and all(1.5 <= m <= 3.5 for m in masses)
    fixed = cablegym.CableRobotEnv(task="random", mass=3.0)
    assert {fixed.reset(seed=s)[1]["mass"] for s in range(4)} == {3.0}


def test_the_core_refuses_each_number_outside_its_declared_bounds():
    for spec in OPTION_SPECS:
        if spec["bounds"] is None:
            continue
        lo, hi, lo_open, hi_open = spec["bounds"]
        outside = [math.nan]
        outside += [hi + max(1.0, abs(hi))] if math.isfinite(hi) else []
        outside += [lo - max(1.0, abs(lo))] if math.isfinite(lo) else []
        outside += [lo] if lo_open and math.isfinite(lo) else []
        outside += [hi] if hi_open and math.isfinite(hi) else []
        for value in outside:
            name = spec["name"]
            if spec["kind"] == "points":  # the first point's x, named as that point
                value = ((value, spec["default"][0][1]), *spec["default"][1:])
                name = f"{name}\\[0\\]"
            with pytest.raises(InvalidParameterError, match=f"invalid {name} "):
                _core.validate_config(env_options(**{spec["name"]: value}))


def test_the_core_config_dict_has_every_field_option():
    names = {s["name"] for s in _core.OPTION_SPECS} - {"reference"}
    assert set(_core.default_config()) == names
    assert set(cablegym.CableRobotEnv().core.config) == names


# Deprecated names.

ALIASES = [
    ("mass_range", (1.5, 3.5), "mass"),
    ("inertia_range", (0.04, 0.06), "inertia"),
    ("friction_range", (0.0, 0.002), "viscous_friction"),
]


@pytest.mark.parametrize(("old", "value", "new"), ALIASES)
def test_an_old_name_warns_and_sets_its_option(old, value, new):
    assert OPTION_ALIASES[old] == new
    with pytest.deprecated_call(match=f"{old} is deprecated: pass {new}"):
        old_env = cablegym.CableRobotEnv(task="random", **{old: value})
    new_env = cablegym.CableRobotEnv(task="random", **{new: value})
    assert old_env.core.config == new_env.core.config
    with pytest.deprecated_call():
        cablegym.CableRobotVectorEnv(2, **{old: value})
    with pytest.deprecated_call():
        _core.validate_config({old: value})


@pytest.mark.parametrize(("old", "value", "new"), ALIASES)
def test_an_old_name_beside_its_new_one_is_a_type_error(old, value, new):
    # Which of the two values was meant cannot be known (the old one used to win silently).
    both = {old: value, new: value[0]}
    message = f"got both option {new} and its deprecated name {old}: pass only {new}"
    for make in (
        cablegym.CableRobotEnv,
        lambda **kw: cablegym.CableRobotVectorEnv(2, **kw),
        lambda **kw: cablegym.sb3.CableRobotVecEnv(2, **kw),
        env_options,
    ):
        with pytest.raises(TypeError, match=message):
            make(**both)
    with pytest.raises(TypeError, match=message):
        cablegym.CableRobotEnv().reset(seed=0, options=both)
    with pytest.deprecated_call(), pytest.raises(TypeError, match=message):
        _core.validate_config(both)


def test_an_old_mass_range_of_none_leaves_mass_as_given():
    with pytest.deprecated_call():
        env = cablegym.CableRobotEnv(mass=3.0, mass_range=None)
    assert env.reset(seed=0)[1]["mass"] == 3.0


def test_run_experiment_takes_the_envs_names_and_warns_for_its_old_ones():
    new = cablegym.run_experiment("step_x", base="pid", mass=3.0, episode_time=1.0)
    with pytest.deprecated_call(match="controller is deprecated: pass base"):
        old = cablegym.run_experiment("step_x", controller="pid", mass=3.0, episode_time=1.0)
    assert old == new
    with pytest.deprecated_call(match="duration is deprecated: pass episode_time"):
        cablegym.run_experiment("step_x", "pid", 3.0, duration=1.0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'durations'"):
        cablegym.run_experiment("step_x", durations=1.0)


@pytest.mark.parametrize(
    ("kwargs", "new", "old"),
    [
        ({"base": "pid", "controller": "smc_sign"}, "base", "controller"),
        ({"base": "smc", "controller": "pid"}, "base", "controller"),
        ({"episode_time": 1.0, "duration": 2.0}, "episode_time", "duration"),
    ],
)
def test_run_experiment_refuses_a_new_name_beside_its_old_one(kwargs, new, old):
    with pytest.raises(TypeError, match=f"got both {new} and its deprecated name {old}"):
        cablegym.run_experiment("step_x", **kwargs)


def configs():
    yield from (ROOT / "agents" / "configs").rglob("*.yml")
    yield from (ROOT / "agents" / "zoo").glob("*/config.yml")


@pytest.mark.parametrize("path", sorted(configs()), ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_configs_use_no_deprecated_name(path):
    text = yaml.safe_load(path.read_text())
    found = [old for old in OPTION_ALIASES if old in str(text)]
    assert not found, f"{path}: {found}"


# BatchCore.reset(mass=..., init_pose=...).


def batch(n=3, **kwargs):
    options = env_options(**({"task": "random", "init_pose_noise": 0.05} | kwargs))
    core = _core.BatchCore(n, 7, options, 1)
    return core, np.zeros((n, core.obs_dim), dtype=np.float32), new_info_rows(n)


def reset(core, obs, info, **kwargs):
    core.reset(obs, info, **kwargs)
    return obs.copy(), info.copy()


def test_a_mass_override_is_the_episode_of_that_fixed_mass():
    core, obs, info = batch(mass=(1.5, 3.5))
    seeds = np.arange(3, dtype=np.uint64)
    got = reset(core, obs, info, seeds=seeds, mass=np.array([2.0, np.nan, 3.0]))
    for i, mass in enumerate([2.0, None, 3.0]):
        kwargs = {"mass": (1.5, 3.5) if mass is None else mass}
        twin, tobs, tinfo = batch(**kwargs)
        expected = reset(twin, tobs, tinfo, seeds=seeds)
        np.testing.assert_array_equal(got[0][i], expected[0][i])
        np.testing.assert_array_equal(got[1][i], expected[1][i])


def test_overrides_leave_the_streams_aligned():
    core, obs, info = batch(mass=(1.5, 3.5))
    twin, tobs, tinfo = batch(mass=(1.5, 3.5))
    reset(core, obs, info, mass=np.full(3, 2.0), init_pose=np.zeros((3, 3)))
    reset(twin, tobs, tinfo)
    np.testing.assert_array_equal(reset(core, obs, info)[0], reset(twin, tobs, tinfo)[0])


def test_an_init_pose_override_starts_at_rest_there():
    core, obs, info = batch()
    poses = np.array([[0.1, -0.2, 0.05], [np.nan] * 3, [-0.3, 0.4, -0.1]])
    reset(core, obs, info, seeds=np.zeros(3, dtype=np.uint64), init_pose=poses)
    for i in (0, 2):
        pose, velocity, t = core.state(i)
        np.testing.assert_array_equal(pose, poses[i])
        assert not velocity.any() and t == 0.0
    twin, tobs, tinfo = batch()
    reset(twin, tobs, tinfo, seeds=np.zeros(3, dtype=np.uint64))
    np.testing.assert_array_equal(core.state(1)[0], twin.state(1)[0])  # NaN row: the draw
    # Held in equilibrium there: every cable pulls.
    assert (info[:, _core.INFO_TENSION : _core.INFO_TENSION + 4] > 0).all()


BAD_OVERRIDES = [
    ({"mass": np.array([2.0, -1.0, 2.0])}, InvalidParameterError, "mass"),
    ({"mass": np.array([2.0, np.inf, 2.0])}, InvalidParameterError, "mass"),
    ({"mass": np.array([0.3, 2.0, 2.0])}, InvalidParameterError, "mass"),  # payload to 0.1 kg
    (
        {"init_pose": np.array([[0.0] * 3, [0.7, 0.0, 0.0], [0.0] * 3])},
        InvalidParameterError,
        "pose",
    ),
    (
        {"init_pose": np.array([[0.0, np.nan, 0.0], [0.0] * 3, [0.0] * 3])},
        InvalidParameterError,
        "pose",
    ),
    ({"mass": np.full(4, 2.0)}, InvalidShapeError, "mass"),
    ({"init_pose": np.zeros((3, 2))}, InvalidShapeError, "init_pose"),
    ({"init_pose": np.zeros(9)}, TypeError, "init_pose"),
]


@pytest.mark.parametrize(("kwargs", "error", "name"), BAD_OVERRIDES)
def test_bad_overrides_are_refused_naming_them_and_reset_nothing(kwargs, error, name):
    core, obs, info = batch(payload_change=(-0.5, 0.5))
    twin, tobs, tinfo = batch(payload_change=(-0.5, 0.5))
    before = reset(core, obs, info, seeds=np.zeros(3, dtype=np.uint64))
    reset(twin, tobs, tinfo, seeds=np.zeros(3, dtype=np.uint64))
    with pytest.raises(error, match=name):
        core.reset(obs, info, **kwargs)
    np.testing.assert_array_equal(obs, before[0])
    np.testing.assert_array_equal(reset(core, obs, info)[0], reset(twin, tobs, tinfo)[0])


def test_only_the_reset_robots_overrides_are_read():
    core, obs, info = batch()
    mask = np.array([True, False, True])
    masses = np.array([2.0, -5.0, 3.0])  # robot 1's entry is not checked: it is not reset
    poses = np.array([[0.1, 0.0, 0.0], [9.0, 9.0, 9.0], [0.0, 0.1, 0.0]])
    reset(core, obs, info, mask=mask, mass=masses, init_pose=poses)
    assert list(info[[0, 2], _core.INFO_MASS]) == [2.0, 3.0]


# The envs.


def test_env_reset_takes_an_init_pose():
    env = cablegym.CableRobotEnv(task="random", init_pose_noise=0.05)
    env.reset(seed=0, options={"init_pose": [0.1, 0.2, 0.0]})
    np.testing.assert_array_equal(env.core.state(0)[0], [0.1, 0.2, 0.0])
    env.reset(seed=0, options={"init_pose": (0.0, -0.1, 0.1), "inertia": 0.06, "mass": 3.0})
    np.testing.assert_array_equal(env.core.state(0)[0], [0.0, -0.1, 0.1])
    with pytest.raises(InvalidParameterError, match="init_pose"):
        env.reset(seed=0, options={"init_pose": (1.0, 0.0, 0.0)})
    with pytest.raises(InvalidShapeError, match="init_pose"):
        env.reset(seed=0, options={"init_pose": (0.0, 0.0)})
    with pytest.raises(TypeError, match="init_pose"):
        env.reset(seed=0, options={"init_pose": "home"})


def test_env_mass_and_init_pose_overrides_use_the_envs_own_core_and_stream():
    env = cablegym.CableRobotEnv(task="random", init_pose_noise=0.05, mass=(1.5, 3.5))
    twin = cablegym.CableRobotEnv(task="random", init_pose_noise=0.05, mass=(1.5, 3.5))
    env.reset(seed=1)
    twin.reset(seed=1)
    core = env.core
    assert env.reset(options={"mass": 3.3})[1]["mass"] == 3.3
    assert env.core is core  # no core built for it
    twin.reset()
    np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])  # the stream continues


@pytest.mark.parametrize("history", [None, 1, 2])
def test_resets_after_a_seeded_one_with_options_depend_on_its_seed_alone(history):
    # Gymnasium's rule: after reset(seed=s) the unseeded resets are fixed by s. An options key
    # other than a mass or pose runs the episode on a core of its own; the env's stream still
    # restarts from s, whatever the env did before.
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    if history is not None:
        env.reset(seed=history)
        env.reset()
    env.reset(seed=7, options={"init_pose_noise": 0.01})
    after = [env.reset()[1]["mass"] for _ in range(2)]
    plain = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    plain.reset(seed=7)
    assert after == [plain.reset()[1]["mass"] for _ in range(2)]


def test_vector_env_takes_per_sub_env_masses_and_poses_with_reset_mask():
    envs = cablegym.CableRobotVectorEnv(3, task="random", mass=(1.5, 3.5), init_pose_noise=0.05)
    _, info = envs.reset(seed=0, options={"mass": [2.0, np.nan, 3.0]})
    assert info["mass"][0] == 2.0 and info["mass"][2] == 3.0 and 1.5 <= info["mass"][1] <= 3.5
    mask = np.array([False, True, False])
    poses = np.array([[np.nan] * 3, [0.1, 0.1, 0.1], [np.nan] * 3])
    _, info = envs.reset(options={"reset_mask": mask, "mass": np.full(3, 2.7), "init_pose": poses})
    assert info["mass"][1] == 2.7 and list(info["_mass"]) == [False, True, False]
    np.testing.assert_array_equal(envs.core.state(1)[0], [0.1, 0.1, 0.1])
    with pytest.raises(InvalidShapeError, match="mass"):
        envs.reset(options={"mass": [2.0, 2.0]})
    with pytest.raises(TypeError, match="mass"):
        envs.reset(options={"mass": "heavy"})


def test_no_warning_for_the_current_names():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5), viscous_friction=0.001)
        cablegym.run_experiment("step_x", "smc", 2.5, episode_time=0.5)


def test_random_max_frequency_speeds_up_the_random_references():
    # The same seed draws the same amplitudes and phases, each frequency 0.05 Hz + u·(max − 0.05).
    for seed in range(3):
        slow, default, fast = (
            peak_reference_speed(seed, task="random", random_max_frequency=f)
            for f in (0.1, 0.3, 1.0)
        )
        assert slow < default < fast
        assert default < 0.5  # the documented bound at the default


def test_random_max_frequency_is_refused_outside_its_range():
    for bad in (0.05, 0.01, 2.5):
        with pytest.raises(cablegym.InvalidParameterError, match="random_max_frequency"):
            cablegym.CableRobotEnv(task="random", random_max_frequency=bad)


def test_a_reset_mass_or_pose_is_refused_with_the_constructors_range_and_the_users_shape():
    # A reset's mass is judged as the constructor's is, the payload change named only when it
    # is the reason, and a single env's pose shape is the user's, not the batch's (1, 3).
    env = cablegym.CableRobotEnv()
    for bad in (-1.0, 0.05):
        with pytest.raises(InvalidParameterError, match=r"expected a number in \[0.1, 1000\]$"):
            env.reset(options={"mass": bad})
    with pytest.raises(InvalidParameterError, match="payload change of -1 to 0.5 kg keeps"):
        cablegym.CableRobotEnv(payload_change=(-1.0, 0.5)).reset(options={"mass": 0.5})
    with pytest.raises(InvalidShapeError, match=r"must have shape \(3,\), one pose .*got \(2,\)$"):
        env.reset(options={"init_pose": [0.0, 0.0]})
    envs = cablegym.CableRobotVectorEnv(2)
    with pytest.raises(InvalidShapeError, match=r"or \(2, 3\), one each .*got \(3, 2\)"):
        envs.reset(options={"init_pose": [[0.0, 0.0]] * 3})
    # One pose is every sub-env's, as one number is every sub-env's mass.
    obs, _ = envs.reset(options={"init_pose": [0.05, -0.02, 0.1]})
    np.testing.assert_array_equal(obs[0], obs[1])
    assert not np.array_equal(obs[0], envs.reset(seed=0)[0][0])


def test_a_refused_reset_leaves_the_running_episode_and_np_random_as_they_were():
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(3, dtype=np.float32))
    state = env.core.state(0)
    generator = env.np_random.bit_generator.state
    for options in ({"inertia": -1.0}, {"init_pose_noise": 0.01, "init_pose": (5.0, 0.0, 0.0)}):
        with pytest.raises(InvalidParameterError):
            env.reset(seed=1, options=options)
        np.testing.assert_array_equal(env.core.state(0)[0], state[0])
        assert env.core.state(0)[2] == state[2] == pytest.approx(0.5)
        assert env.np_random.bit_generator.state == generator


def test_a_custom_reference_leaving_the_workspace_is_refused_naming_its_waypoint():
    rows = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0], [2.0, 0.9, 0.0, 0.0]]
    with pytest.raises(
        InvalidParameterError, match=r"reference = a waypoint \(0.9, 0, 0\) at t = 2"
    ):
        cablegym.CableRobotEnv(task="custom", reference=rows)
    wide = cablegym.CableRobotEnv(task="custom", reference=rows, workspace=(1.0, 0.7, 0.6))
    assert wide.reset(seed=0)[0].shape == wide.observation_space.shape
