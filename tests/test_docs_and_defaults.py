"""CableRobotEnv's docstring tables agree with the code, and Python's defaults with Rust's."""

import ast
import functools
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

import cablegym
from cablegym import _core
from cablegym.config import env_options

ACTION_MODES = [("residual", "smc"), ("residual_torque", "smc"), ("torque", "none")]


def doc_table(section: str) -> list[list[str]]:
    """Body rows (cells stripped) of the first table under ``## {section}`` in the docstring."""
    text = inspect.getdoc(cablegym.CableRobotEnv)
    body = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    lines = [line.strip() for line in body.splitlines() if line.strip().startswith("|")]
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]
    return rows[2:]  # drop the header and its |---| rule


def unquote(cell: str) -> str:
    assert cell.startswith("`") and cell.endswith("`"), cell
    return cell[1:-1]


def documented_default(cell: str) -> object:
    # `inf` (an unlimited bound) is the one default that is not a Python literal.
    text = unquote(cell)
    return float("inf") if text == "inf" else ast.literal_eval(text)


def documented_arguments() -> list[tuple[str, object]]:
    return [(unquote(row[0]), documented_default(row[2])) for row in doc_table("Arguments")]


def real_arguments() -> list[tuple[str, object]]:
    params = list(inspect.signature(env_options).parameters.values())
    render_mode = inspect.signature(cablegym.CableRobotEnv.__init__).parameters["render_mode"]
    return [(p.name, p.default) for p in [*params, render_mode]]


def test_arguments_table_lists_every_option_in_signature_order():
    assert [name for name, _ in documented_arguments()] == [name for name, _ in real_arguments()]


def test_arguments_table_defaults_are_the_real_defaults():
    for (name, documented), (_, real) in zip(documented_arguments(), real_arguments(), strict=True):
        assert documented == real, name
        assert type(documented) is type(real), name  # 1.0 is not 1, (1, 2) is not [1, 2]


@pytest.mark.parametrize("option", ["task", "plant", "base", "action", "disturbance", "randomize"])
def test_arguments_table_names_every_valid_choice(option):
    # Regression: the table's `base` once omitted "smc_integral", the baseline of target (b).
    with pytest.raises(cablegym.UnknownChoiceError) as error:
        cablegym.CableRobotEnv(**{option: "no_such_choice"})
    choices = str(error.value).split("valid choices are ", 1)[1].split(", ")
    description = {unquote(row[0]): row[3] for row in doc_table("Arguments")}[option]
    assert sorted(set(re.findall(r'`"(\w+)"`', description))) == sorted(choices)


def observation_blocks() -> list[tuple[int, int | None]]:
    """(first, last) indices of each Observation Space row; last is None for an open "25–"."""
    blocks = []
    for row in doc_table("Observation Space"):
        match = re.fullmatch(r"(\d+)–(\d*)", row[0])
        assert match, row[0]
        blocks.append((int(match[1]), int(match[2]) if match[2] else None))
    return blocks


@pytest.mark.parametrize(("action", "base"), ACTION_MODES)
def test_observation_table_covers_exactly_obs_dim_entries(action, base):
    env = cablegym.CableRobotEnv(action=action, base=base)
    obs_dim, action_dim = env.observation_space.shape[0], env.action_space.shape[0]
    blocks = observation_blocks()
    *closed, (open_first, open_last) = blocks
    assert open_last is None  # only the previous action's block is open-ended
    covered = [i for first, last in closed for i in range(first, last + 1)]
    covered += range(open_first, obs_dim)
    assert covered == list(range(obs_dim))  # contiguous, no gap, no overlap
    assert obs_dim - open_first == action_dim  # the open block is the previous action


@pytest.mark.parametrize(("action", "base"), ACTION_MODES)
def test_action_table_gives_the_real_action_size(action, base):
    sizes = {unquote(row[0]).strip('"'): int(row[1]) for row in doc_table("Action Space")}
    env = cablegym.CableRobotEnv(action=action, base=base)
    assert env.action_space.shape == (sizes[action],)


def test_observation_blocks_hold_what_the_table_says():
    # The circle (radius 0.2 m, period 10 s, phi = 0) has a known reference velocity and
    # acceleration; no noise, so the measured pose is the true one.
    integral_time = 0.5
    env = cablegym.CableRobotEnv(
        task="circle", action="residual_torque", integral_time=integral_time
    )
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    integral = np.zeros(3)
    for _ in range(30):
        action = rng.uniform(-1.2, 1.2, 4).astype(np.float32)  # beyond ±1 to see the clipping
        obs, _, _, _, info = env.step(action)
        error = info["tracking_error"]
        # ż = e − z/T with e held over each 10 ms agent step, integrated exactly.
        decay = np.exp(-0.01 / integral_time)
        integral = integral * decay + error * integral_time * (1 - decay)
    pose, velocity, t = env.core.state(0)
    w = 2 * np.pi / 10.0
    ref_velocity = 0.2 * w * np.array([-np.sin(w * t), np.cos(w * t), 0.0])
    ref_acceleration = -0.2 * w**2 * np.array([np.cos(w * t), np.sin(w * t), 0.0])
    vel_scale = np.array([0.5, 0.5, 1.0])
    expected = np.concatenate(
        [
            error / 0.01,
            (ref_velocity - velocity) / 0.1,
            integral / 0.01,
            pose / 0.5,
            velocity / vel_scale,
            ref_velocity / vel_scale,
            ref_acceleration / 1.0,
            (info["tension"] - 30.0) / 30.0,
            np.clip(action, -1.0, 1.0),
        ]
    )
    assert obs.shape == expected.shape
    np.testing.assert_allclose(obs, expected, rtol=1e-5, atol=1e-5)


def test_action_filter_time_commands_the_documented_low_pass_of_the_action():
    # The filtered env must move like an unfiltered one handed the filter's output, and show
    # that output as its observation's last block.
    time_constant = 0.04
    filtered_env = cablegym.CableRobotEnv(task="circle", action_filter_time=time_constant)
    direct_env = cablegym.CableRobotEnv(task="circle")
    filtered_env.reset(seed=0)
    direct_env.reset(seed=0)
    gain = 1 - np.exp(-0.01 / time_constant)
    rng = np.random.default_rng(1)
    command = np.zeros(3)
    for _ in range(40):
        action = rng.uniform(-1.0, 1.0, 3)
        command += gain * (action - command)
        obs, *_ = filtered_env.step(action.astype(np.float32))
        direct_env.step(command.astype(np.float32))
        np.testing.assert_allclose(obs[-3:], command, atol=1e-6)
    np.testing.assert_allclose(
        filtered_env.core.state(0)[0], direct_env.core.state(0)[0], atol=1e-6
    )


def test_the_reward_is_the_sum_of_its_documented_terms():
    # One control tick per agent step, so the chattering term is the change of the info's
    # torques from one step to the next; the tracking term is recomputed from the info's error
    # with the Rewards section's formula.
    weights = {
        "tension_weight": 1.5,
        "smooth_weight": 0.5,
        "chatter_weight": 2.0,
        "action_weight": 0.7,
    }
    sigma_pos, sigma_phi = (0.002, 0.02), (0.004, 0.04)
    env = cablegym.CableRobotEnv(
        task="circle",
        agent_dt=0.001,
        control_dt=0.001,
        mass=1.5,
        pose_noise=(2e-4, 2e-4, 5e-4),
        sigma_pos=sigma_pos,
        sigma_phi=sigma_phi,
        **weights,
    )
    _, info = env.reset(seed=0)
    rng = np.random.default_rng(2)
    previous_action, previous_torque = np.zeros(3), info["torque"]
    chattering = []
    for _ in range(300):
        action = rng.uniform(-0.2, 0.2, 3)
        _, reward, _, _, info = env.step(action.astype(np.float32))
        e_xy2 = float(np.sum(info["tracking_error"][:2] ** 2))
        e_phi2 = float(info["tracking_error"][2] ** 2)
        tracking = 0.5 * sum(
            np.exp(-e_xy2 / sp**2 - e_phi2 / sf**2)
            for sp, sf in zip(sigma_pos, sigma_phi, strict=True)
        )
        torque_change = float(np.abs(info["torque"] - previous_torque).sum())
        assert info["reward_tracking"] == pytest.approx(tracking, rel=1e-9)
        assert info["reward_smooth"] == pytest.approx(np.sum((action - previous_action) ** 2))
        assert info["reward_chattering"] == pytest.approx(torque_change, rel=1e-9, abs=1e-15)
        assert info["reward_action"] == pytest.approx(np.sum(action**2))
        expected = (
            tracking
            - weights["tension_weight"] * info["reward_tension"]
            - weights["smooth_weight"] * info["reward_smooth"]
            - weights["chatter_weight"] * info["reward_chattering"]
            - weights["action_weight"] * info["reward_action"]
        )
        assert reward == pytest.approx(expected, rel=1e-6, abs=1e-6)
        previous_action, previous_torque = action, info["torque"]
        chattering.append(info["reward_chattering"])
    # Pose noise through the SMC's boundary layer moves the torques at every tick.
    assert min(chattering[10:]) > 0.0


def test_env_options_defaults_agree_with_rust_defaults():
    python = env_options()
    rust = _core.default_config()
    assert set(python) - {"reference"} == set(rust)
    for key in rust:
        value = python[key]
        if value is None:
            # "None given" (base): the core resolves it, to its own default for these options.
            value = cablegym.CableRobotEnv().core.config[key]
        value = tuple(value) if isinstance(value, list | tuple) else value
        if isinstance(rust[key], tuple) and not isinstance(value, tuple):
            # A range option given as one number is the point range (v, v).
            value = (value,) * len(rust[key])
        assert value == rust[key], key


def test_every_target_the_docs_name_exists():
    """A `--target NAME` in a command of the README, docs/ or a model card names one of
    agents.targets.TARGETS, so that the command runs as printed."""
    from agents.targets import TARGETS

    root = Path(__file__).resolve().parents[1]
    pages = [root / "README.md", *root.glob("docs/*.md"), *root.glob("agents/**/README.md")]
    named = {
        (page.name, name)
        for page in pages
        for name in re.findall(r"--target ([a-z_]+)", page.read_text(encoding="utf-8"))
    }
    assert len({name for _, name in named}) > 5
    assert [(page, name) for page, name in sorted(named) if name not in TARGETS] == []


def _without_fences(text: str) -> str:
    """``text`` without its fenced code blocks."""
    return re.sub(r"^(```|~~~).*?^\1", "", text, flags=re.MULTILINE | re.DOTALL)


def _without_code(text: str) -> str:
    """``text`` without its fenced code blocks and inline code spans, where a ``](...)`` is code,
    not a link."""
    return re.sub(r"`[^`\n]*`", "", _without_fences(text))


@functools.cache
def _anchors(page: Path) -> frozenset[str]:
    """The anchors GitHub gives the page's headings: lower case, punctuation but ``-`` and ``_``
    dropped, spaces as ``-``, a repeated one suffixed ``-1``, ``-2``, ... (read once per page,
    however many links point into it)."""
    text = _without_fences(page.read_text(encoding="utf-8"))
    seen: dict[str, int] = {}
    anchors = set()
    for heading in re.findall(r"^#{1,6} +(.+?) *#*$", text, flags=re.MULTILINE):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        anchors.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
        seen[slug] = seen.get(slug, 0) + 1
    return frozenset(anchors)


def test_every_relative_link_of_the_docs_reaches_its_file_and_heading():
    """A relative link of the README, docs/ or agents/' READMEs names a file of the repository,
    and its ``#anchor`` one of that page's headings (GitHub's anchors), so that a page can be
    split or a heading renamed without leaving a link that leads nowhere."""
    root = Path(__file__).resolve().parents[1]
    pages = [root / "README.md", *root.glob("docs/*.md"), *root.glob("agents/**/README.md")]
    broken, checked = [], 0
    for page in pages:
        text = _without_code(page.read_text(encoding="utf-8"))
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue  # https:, mailto:
            path, _, anchor = target.partition("#")
            linked = (page.parent / path).resolve() if path else page
            checked += 1
            if not linked.exists():
                broken.append(f"{page.relative_to(root)}: {target} (no such file)")
            elif anchor and linked.suffix == ".md" and anchor not in _anchors(linked):
                broken.append(f"{page.relative_to(root)}: {target} (no such heading)")
    assert checked > 50
    assert broken == []


def readme_option_defaults() -> dict[str, str]:
    """The README's main-options table: option name -> default cell, for the rows that name one
    option."""
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    body = text.split("| option | default | what it sets |", 1)[1].split("\n\n", 1)[0]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in body.splitlines()[2:]]
    return {row[0][1:-1]: row[1] for row in rows if re.fullmatch(r"`\w+`", row[0])}


def test_the_readmes_option_defaults_are_the_real_ones():
    """Each default the README's table gives is the signature's, read as the README writes it:
    a literal with an optional unit (``2.5 kg``), quoted choices in backticks, and for ``base``
    the signature's None after the controller the core picks (``"smc"`` (None))."""
    rows = readme_option_defaults()
    real = dict(real_arguments())
    assert {"task", "plant", "gravity", "mass", "randomize", "history_length"} <= set(rows)
    for name, cell in rows.items():
        cell = cell.replace("`", "")
        if match := re.fullmatch(r"(.+) \((\w+)\)", cell):
            cell = match[2]  # the signature's default, beside what it means
        value = ast.literal_eval(cell.split(" ")[0])
        assert value == real[name], (name, cell)


def test_the_shipped_model_reference_is_the_teams():
    """MODEL.md ships with the code (its sections are cited throughout); where the team's copy
    beside the repository is present, the shipped one must be the same text."""
    root = Path(__file__).resolve().parents[1]
    shipped = (root / "MODEL.md").read_text()
    assert "## 10. Metrics" in shipped
    team = root.parent / "shared" / "MODEL.md"
    if not team.exists():
        pytest.skip("no team copy of MODEL.md beside this checkout")
    assert shipped == team.read_text(), "MODEL.md differs from ../shared/MODEL.md: copy it over"
