"""A robot of one's own: the `anchors`, `attachments`, `drum_radius` and `motor_inertia`
options and params, and the `nominal_mass` and `nominal_inertia` its controllers assume."""

import copy
import pickle

import numpy as np
import pytest

import cablegym
from cablegym import InvalidParameterError, InvalidShapeError
from cablegym.config import OPTION_DEFAULTS
from cablegym.sb3 import CableRobotVecEnv

KNTU_ANCHORS = np.array([[-1.05, 1.12], [1.05, 1.12], [-1.05, -1.12], [1.05, -1.12]])
KNTU_ATTACHMENTS = np.array([[-0.155, 0.0], [0.155, 0.0], [-0.155, 0.0], [0.155, 0.0]])
# A wider, trapezoidal frame with a platform whose attachments are not symmetric in y.
TRAPEZOID = np.array([[-1.4, 1.3], [1.4, 1.3], [-1.0, -1.2], [1.0, -1.2]])
PLATFORM = np.array([[-0.12, 0.05], [0.12, 0.05], [-0.15, -0.04], [0.15, -0.04]])


def test_the_defaults_are_the_kntu_robots():
    config = cablegym.CableRobotEnv().core.config
    np.testing.assert_array_equal(config["anchors"], KNTU_ANCHORS)
    np.testing.assert_array_equal(config["attachments"], KNTU_ATTACHMENTS)


def test_the_models_cables_run_from_the_given_anchors_to_the_given_attachments():
    params = {"anchors": TRAPEZOID, "attachments": PLATFORM}
    pose = np.array([0.05, -0.03, 0.1])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    points = pose[:2] + PLATFORM @ np.array([[c, s], [-s, c]])

    def lengths(x):
        cs, sn = np.cos(x[2]), np.sin(x[2])
        return np.linalg.norm(
            TRAPEZOID - x[:2] - PLATFORM @ np.array([[cs, sn], [-sn, cs]]), axis=1
        )

    model = cablegym.kinematics(pose, params=params)
    np.testing.assert_allclose(model["lengths"], np.linalg.norm(TRAPEZOID - points, axis=1))
    h = 1e-6
    numeric = np.stack(
        [(lengths(pose + h * e) - lengths(pose - h * e)) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(model["jacobian"], numeric.T, atol=1e-8)


def test_the_env_simulates_the_geometry_it_is_given():
    # The env's torque mode on the trapezoid steps as simulate() does with the same params.
    kwargs = {
        "anchors": TRAPEZOID,
        "attachments": PLATFORM,
        "drum_radius": 0.04,
        "motor_inertia": 3e-4,
    }
    env = cablegym.CableRobotEnv(action="torque", episode_time=0.5, **kwargs)
    env.reset(seed=0)
    actions = np.tile(np.array([0.30, 0.32, 0.10, 0.12], dtype=np.float32), (30, 1))
    for a in actions:
        env.step(a)
    torque_scale = env.core.config["torque_scale"]
    run = cablegym.simulate(
        np.repeat(actions.astype(np.float64) * torque_scale, 10, axis=0), dt=0.001, params=kwargs
    )
    np.testing.assert_allclose(env.core.state(0)[0], run["pose"][-1], atol=1e-9)
    kntu = cablegym.simulate(np.repeat(actions * torque_scale, 10, axis=0), dt=0.001)
    assert np.abs(kntu["pose"][-1] - run["pose"][-1]).max() > 1e-3  # the geometry matters


def test_a_robot_turned_half_round_tracks_the_turned_reference_with_the_same_tensions():
    # On the horizontal table (no gravity along y to break the symmetry), negating every anchor
    # and attachment turns the robot by 180°: it must track the turned reference along the
    # turned path, each cable with the tension its counterpart had. The KNTU robot turned is
    # itself with its cables relabelled (0 <-> 3, 1 <-> 2), so an env that ignored the given
    # geometry would show cable 3's tensions as cable 0's.
    reference = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.1, 0.05, 0.1], [2.0, -0.05, 0.1, 0.0]])
    turned = reference * [1.0, -1.0, -1.0, 1.0]

    def track(anchors, attachments, rows):
        geometry = {"anchors": anchors, "attachments": attachments}
        env = cablegym.CableRobotEnv(
            task="custom", reference=rows, gravity=False, episode_time=2.0, **geometry
        )
        env.reset(seed=0)
        poses, tensions = [], []
        for _ in range(200):
            _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
            poses.append(env.core.state(0)[0])
            tensions.append(info["tension"])
        return np.array(poses), np.array(tensions)

    poses, tensions = track(KNTU_ANCHORS, KNTU_ATTACHMENTS, reference)
    turned_poses, turned_tensions = track(-KNTU_ANCHORS, -KNTU_ATTACHMENTS, turned)
    np.testing.assert_allclose(turned_poses, poses * [-1.0, -1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(turned_tensions, tensions, atol=1e-9)
    assert np.abs(tensions[:, 0] - tensions[:, 3]).max() > 1.0  # the relabelling would show


def test_the_smc_tracks_the_circle_on_another_robot():
    env = cablegym.CableRobotEnv(task="circle", anchors=TRAPEZOID, attachments=PLATFORM)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        done = terminated or truncated
    metrics = info["episode_metrics"]
    assert info["termination_reason"] == "" and metrics["slack_events"] == 0
    assert metrics["rmse_pos_mm"] < 1.0 and metrics["min_tension_n"] > 4.0


def test_a_quarter_size_robots_random_references_stay_inside_its_workspace():
    """The random task's 0.25 m excursions were the KNTU frame's whatever the workspace: in a
    0.1 m box about nine references in ten left it (a Monte Carlo of the draws); they now reach
    at most half of it."""
    kntu = {name: np.array(OPTION_DEFAULTS[name]) for name in ("anchors", "attachments")}
    small = {name: 0.25 * points for name, points in kntu.items()}
    env = cablegym.CableRobotVectorEnv(
        8,
        task="random",
        workspace=(0.1, 0.1, 0.3),
        mass=0.5,
        nominal_mass=0.5,
        inertia=0.003,
        nominal_inertia=0.003,
        **small,
    )
    env.reset(seed=0)
    ended = []
    for _ in range(1000):  # the 10 s episodes
        _, _, terminated, truncated, info = env.step(np.zeros((8, 3), np.float32))
        ended += list(info["termination_reason"][terminated])
    assert ended == [] and truncated.all()
    assert np.all(info["episode_metrics"]["rmse_pos_mm"] < 0.1)


# A frame 4 cm tall: in wrench closure, but holding the weight needs tensions above 60 N.
FLAT_FRAME = {
    "anchors": [[-0.2, 0.02], [0.2, 0.02], [-0.2, -0.02], [0.2, -0.02]],
    "attachments": [[-0.1, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.1, 0.0]],
}


@pytest.mark.parametrize(
    ("kwargs", "field", "reason"),
    [
        # Every anchor above the platform: nothing pulls it down.
        ({"anchors": [[-1, 1], [1, 1], [-1, 0.1], [1, 0.1]]}, "anchors", "wrench closure"),
        # Every cable at the platform's centre: nothing holds its rotation.
        ({"attachments": [[0, 0]] * 4}, "attachments", "wrench closure"),
        # Both changed: the trapezoid holds the KNTU platform, so the attachments are at fault.
        ({"anchors": TRAPEZOID, "attachments": [[0, 0.5]] * 4}, "attachments", "wrench closure"),
        (
            {"anchors": [[-1, 1], [1, 1], [-1, 0.1], [1, 0.1]], "attachments": PLATFORM},
            "anchors",
            "wrench closure",
        ),
        ({"anchors": [[-1, 1], [1, 1], [-1, -1], [1, -200]]}, r"anchors\[3\]", r"\[-100, 100\]"),
    ],
)
def test_a_geometry_that_cannot_hold_the_platform_at_home_is_refused(kwargs, field, reason):
    with pytest.raises(InvalidParameterError, match=f"invalid {field} = .*{reason}"):
        cablegym.CableRobotEnv(**kwargs)


def test_tension_bounds_too_low_for_the_load_are_reported_as_infeasible_ticks_not_refused():
    # Whether the bounds suffice depends on the mass, the floor and the motion: the distribution
    # clips and counts the ticks it could not meet (a high floor on the KNTU robot alike).
    for kwargs in (FLAT_FRAME, {"tension_min": 50.0}, {"nominal_mass": 10.0, "mass": 10.0}):
        env = cablegym.CableRobotEnv(task="step_x", episode_time=0.1, **kwargs)
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
        assert info["infeasible_ticks"] > 0, kwargs
    env = cablegym.CableRobotEnv(task="step_x", episode_time=0.1)
    env.reset(seed=0)
    assert env.step(np.zeros(3, dtype=np.float32))[4]["infeasible_ticks"] == 0


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        ([[0.0, 1.0]] * 3, InvalidShapeError, r"got 3 rows of lengths \(2, 2, 2\)"),
        ([[0.0, 1.0, 2.0]] * 4, InvalidShapeError, r"got 4 rows of lengths \(3, 3, 3, 3\)"),
        (1.0, TypeError, "got float"),
        ("kntu", TypeError, "got str"),
        ([[True, 1.0]] * 4, TypeError, "got bool"),
        (np.ones((4, 2), dtype=bool), TypeError, "got bool"),
        (TRAPEZOID.astype(complex), TypeError, "got complex"),
    ],
)
def test_anchors_that_are_not_four_points_are_refused(value, error, message):
    with pytest.raises(error, match="anchors"):
        cablegym.CableRobotEnv(anchors=value)
    with pytest.raises(error, match=f"anchors.* must be 4 points .*{message}"):
        cablegym.kinematics(np.zeros(3), params={"anchors": value})


def test_the_renderer_draws_the_envs_frame():
    env = cablegym.CableRobotEnv(anchors=TRAPEZOID, attachments=PLATFORM, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3
    np.testing.assert_array_equal(env._renderer._anchors, TRAPEZOID)


def test_a_controller_told_the_true_mass_loses_the_load_mismatchs_error():
    # At 3.5 kg the SMC's model of 2.5 kg leaves a steady error inside its boundary layer; told
    # nominal_mass = 3.5 it plans on the platform's true mass, with the slackest cable at the
    # floor instead of below it.
    def circle(**kwargs):
        env = cablegym.CableRobotEnv(task="circle", mass=3.5, **kwargs)
        env.reset(seed=0)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
            done = terminated or truncated
        return info["episode_metrics"]

    assumed, told = circle(), circle(nominal_mass=3.5)
    assert told["rmse_pos_mm"] < assumed["rmse_pos_mm"] / 3
    assert told["min_tension_n"] == pytest.approx(5.0, abs=0.05)
    assert assumed["min_tension_n"] < 4.5
    # Told a heavier inertia than the plant has, it tracks phi differently.
    assert circle(nominal_inertia=0.1)["rmse_phi_mrad"] != assumed["rmse_phi_mrad"]


def test_the_observers_mass_adaptation_plans_from_the_nominal_mass_up_to_three_times_it():
    kwargs = {"observer_bandwidth": 80.0, "observer_mass_adaptation": 0.1, "mass": 8.0}
    cablegym.CableRobotEnv(nominal_mass=8.0, observer_adapted_mass_min=8.0, **kwargs)
    with pytest.raises(InvalidParameterError, match=r"at most 3x nominal_mass = 6 kg"):
        cablegym.CableRobotEnv(nominal_mass=2.0, observer_adapted_mass_min=8.0, **kwargs)


def test_an_array_the_caller_changes_after_construction_changes_no_env():
    # The envs copy their options: an episode with reset options, a copy and a pickle all keep
    # the geometry and the reference the env was built with.
    anchors = TRAPEZOID.copy()
    original = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.05, 0.0, 0.0]])
    reference = original.copy()
    env = cablegym.CableRobotEnv(anchors=anchors, task="custom", reference=reference)
    vector = cablegym.CableRobotVectorEnv(2, anchors=anchors)
    sb3_env = CableRobotVecEnv(2, anchors=anchors)
    anchors *= 1.5
    reference[1, 1] = 0.3
    # A mass range in the options builds the episode's core from the env's options.
    unchanged = cablegym.CableRobotEnv(anchors=TRAPEZOID, task="custom", reference=original)
    for each in (env, unchanged):
        each.reset(seed=0, options={"mass": (2.0, 3.0)})
    np.testing.assert_array_equal(env.core.config["anchors"], TRAPEZOID)
    action = np.zeros(3, dtype=np.float32)
    for _ in range(30):
        np.testing.assert_array_equal(env.step(action)[0], unchanged.step(action)[0])
    for copied in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        np.testing.assert_array_equal(copied.core.config["anchors"], TRAPEZOID)
    for batch in (vector, sb3_env):
        for copied in (copy.deepcopy(batch), pickle.loads(pickle.dumps(batch))):
            np.testing.assert_array_equal(copied.core.config["anchors"], TRAPEZOID)


@pytest.mark.parametrize("call", ["kinematics", "distribute_tensions", "simulate"])
def test_the_models_params_take_the_envs_bounds_on_points(call):
    # ±210 m is beyond the env's [-100, 100] for anchors: the model functions refuse it too.
    params = {"anchors": TRAPEZOID * 150}
    zero = np.zeros(3)
    run = {
        "kinematics": lambda: cablegym.kinematics(zero, params=params),
        "distribute_tensions": lambda: cablegym.distribute_tensions(
            zero, zero, zero, params=params
        ),
        "simulate": lambda: cablegym.simulate(np.full((3, 4), 0.3), dt=0.01, params=params),
    }[call]
    with pytest.raises(InvalidParameterError, match=r"invalid anchors\[0\] = .*\[-100, 100\]"):
        run()


@pytest.mark.parametrize("bound", ["tension_min", "tension_max"])
def test_distribute_tensions_takes_only_numbers_as_tension_bounds(bound):
    zero = np.zeros(3)
    with pytest.raises(TypeError, match=f"{bound} must be a number"):
        cablegym.distribute_tensions(zero, zero, zero, **{bound: True})


def test_a_reference_file_changed_after_construction_changes_no_env(tmp_path):
    path = tmp_path / "reference.csv"
    path.write_text("t,x,y,phi\n0,0,0,0\n2,0.05,0,0\n")
    env = cablegym.CableRobotEnv(task="custom", reference=path)
    unchanged = cablegym.CableRobotEnv(task="custom", reference=path)
    path.write_text("t,x,y,phi\n0,0,0,0\n2,0.2,0,0\n")
    for each in (env, unchanged):
        each.reset(seed=0)
    copied = copy.deepcopy(env)
    path.unlink()
    for each in (env, unchanged):
        each.reset(seed=0, options={"mass": (2.0, 3.0)})
    copied.reset(seed=0, options={"mass": (2.0, 3.0)})
    action = np.zeros(3, dtype=np.float32)
    for _ in range(30):
        expected = unchanged.step(action)[0]
        np.testing.assert_array_equal(env.step(action)[0], expected)
        np.testing.assert_array_equal(copied.step(action)[0], expected)


def test_an_option_that_is_not_a_sequence_is_refused_naming_it():
    with pytest.raises(TypeError, match="anchors"):
        cablegym.CableRobotEnv(anchors=(point for point in TRAPEZOID))
    with pytest.raises(TypeError, match="mass"):
        cablegym.CableRobotVectorEnv(2, mass=(m for m in (1.5, 2.5)))
