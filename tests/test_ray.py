"""Ray: agents.sweep and agents.evaluate --ray on a two-node cluster kept on loopback.

The cluster runs inside a private network and PID namespace that the test makes
(``unshare --net --pid --mount --fork --mount-proc``): its only interface is its own loopback,
which tests/ray_cluster.py brings up before it starts the head and the second node as its child
processes and, after the commands, stops them by their process ids. Ray replaces 127.0.0.1 with
the machine's interface address where it has one; in the namespace it has none, so no traffic
leaves it, and when the helper (the namespace's pid 1) exits, nothing it started survives.
"""

import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from agents import evaluate, sweep
from agents.select import Candidate

from helpers import save_config_file, tiny_config

pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[scale]")')

ROOT = Path(__file__).resolve().parents[1]
UNSHARE = ["unshare", "--net", "--pid", "--mount", "--fork", "--mount-proc", "--kill-child"]


def namespaces_work() -> str | None:
    """Why this machine cannot make the namespace, or None where it can."""
    if shutil.which("unshare") is None:
        return "no unshare (util-linux) here"
    if not Path("/usr/sbin/ip").exists():
        return "no /usr/sbin/ip (iproute2) here"
    probe = subprocess.run([*UNSHARE, "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"unshare cannot make a network and PID namespace here: {probe.stderr.strip()}"
    return None


REASON = namespaces_work()
pytestmark = pytest.mark.skipif(REASON is not None, reason=REASON or "")


def in_cluster(commands: list[list[str]], timeout: float = 600) -> str:
    """Run ``commands`` (``{address}``: the head) against a fresh two-node cluster."""
    helper = [sys.executable, str(ROOT / "tests" / "ray_cluster.py")]
    lines = [shlex.join(c) for c in commands]
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [*UNSHARE, *helper, *lines],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-6000:]
    assert "ray_cluster: both nodes stopped, no process left" in result.stdout, output[-3000:]
    return output


def test_a_two_trial_sweep_and_a_distributed_evaluation_on_two_nodes(tmp_path):
    config = tiny_config("ppo")
    config["hyperparameters"]["n_epochs"] = 1
    config_path = save_config_file(config, tmp_path / "tiny.yml")
    out = tmp_path / "sweep"
    policies = "smc,smc_integral,zoo:ppo_integral_basecmd_lin"
    eval_args = [
        "--policies", policies, "--tasks", "circle,random", "--masses", "1.5,3.5",
        "--episodes", "5", "--episode-time", "0.3", "--window-start", "0.1", "--seed", "7",
        "--condition", "full", "--no-figures",
    ]  # fmt: skip
    py = sys.executable
    sweep_command = [py, "-m", "agents.sweep", "--config", str(config_path), "--seeds", "0-1"]
    sweep_command += ["--address", "{address}", "--out", str(out), "--episodes", "2"]
    sweep_command += ["--episode-time", "0.3"]
    output = in_cluster(
        [
            sweep_command,
            # The same command again continues the sweep in OUT (Tuner.restore): here, one
            # whose trials have all ended, so it only writes the table and the winner again.
            sweep_command,
            [py, "-m", "agents.evaluate", "--ray", "{address}", *eval_args]
            + ["--out", str(tmp_path / "ray_eval")],
            [py, "-m", "agents.evaluate", "--ray", "{address}", "--chunk", "2", *eval_args]
            + ["--out", str(tmp_path / "ray_eval_chunked")],
        ]
    )
    assert "two nodes up at 127.0.0.1:" in output

    assert output.count("continuing the sweep in") == 1, output[-3000:]
    # The sweep: two trials, each reporting its checkpoints; the best by agents.select's rule.
    table = (out / "results.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| ")][1:]
    assert len(rows) == 2, table
    assert sorted(r.split("|")[2].strip() for r in rows) == ["0", "1"]
    assert sum(r.rstrip(" |").endswith("yes") for r in rows) == 1, table
    for name in ("policy.safetensors", "vecnormalize.json", "config.yml", "selection.md"):
        assert (out / "best" / name).is_file(), name
    assert (out / "sweep").is_dir()

    # The distributed evaluations: the JSON of the local run, number for number, cells split
    # over the workers and, with --chunk 2, each cell's episodes too (the learned policy's
    # actions do not depend on the batch either: tests/test_inference_blocks.py).
    evaluate.main([*eval_args, "--out", str(tmp_path / "local")])
    local = (tmp_path / "local" / "metrics.json").read_text()
    assert len(json.loads(local)) == 3 * 2 * 2 * 5
    assert json.loads(local)[0]["rmse_pos_mm"] > 0
    for name in ("ray_eval", "ray_eval_chunked"):
        assert (tmp_path / name / "metrics.json").read_text() == local, name


def test_chunks_leave_the_controllers_episodes_as_they_are():
    """Episode i keeps seed + i in any chunking; a controller's metrics do not depend on the
    batch (a learned policy's neither: tests/test_inference_blocks.py)."""
    policies = [evaluate.BASELINES["smc_integral"]]
    scenario = evaluate.Scenario(episode_time=0.3, condition="full", window_start=0.1)
    args = (policies, ["random"], [2.5], 5, 11, scenario, False)
    whole = evaluate.evaluate(*args)
    assert evaluate.evaluate(*args, chunk=2) == whole
    assert evaluate.evaluate(*args, chunk=1) == whole
    assert len({r["rmse_pos_mm"] for r in whole}) == 5  # five different episodes


def test_episode_chunks_cover_every_episode_once_in_order():
    assert evaluate.episode_chunks(5, 2) == [(0, 2), (2, 2), (4, 1)]
    assert evaluate.episode_chunks(4, 10) == [(0, 4)]
    chunks = evaluate.episode_chunks(1000, 100)
    assert [a + j for a, n in chunks for j in range(n)] == list(range(1000))


def test_candidate_score_orders_as_select_best():
    from agents.select import best

    def c(name, met, slack, ratio):
        return Candidate(name, Path(name), met, 6, ratio, (), slack)

    pool = [c("a", 5, 0, 1.2), c("b", 6, 1, 0.9), c("c", 6, 0, 1.4), c("d", 6, 0, 0.99)]
    pool += [c("e", 4, 0, 0.1), c("f", 6, 2, 0.5), c("g", 0, 6, 50.0)]
    by_score = sorted(pool, key=sweep.candidate_score, reverse=True)
    assert by_score[0] is best(pool)
    rest = list(pool)
    order = []
    while rest:
        order.append(best(rest))
        rest.remove(order[-1])
    assert by_score == order


@pytest.mark.parametrize(
    ("text", "seeds"), [("0-3", [0, 1, 2, 3]), ("5", [5]), ("0,2,5-6", [0, 2, 5, 6])]
)
def test_seeds_parse(text, seeds):
    assert sweep.parse_seeds(text) == seeds


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seeds", "3-1"], "--seeds: expected seeds such as 0-15"),
        (["--seeds", "0,4294967296"], "--seeds: 4294967296 is not in [0, 2**32 - 1]"),
        (["--grid", "learning_rate"], "--grid: expected KEY=V1,V2"),
        (["--total-timesteps", "0"], "--total-timesteps must be at least 1"),
        (["--config", "no/such.yml"], "--config: no such file"),
    ],
)
def test_sweep_refuses_bad_input_naming_the_flag(args, message, capsys):
    argv = ["--config", str(ROOT / "agents" / "configs" / "ppo.yml"), *args]
    with pytest.raises(SystemExit):
        sweep.parse_args(argv)
    assert message in capsys.readouterr().err


def test_grid_overrides_set_dotted_keys_and_refuse_a_non_mapping():
    config = {"hyperparameters": {"learning_rate": 3e-4}, "n_envs": 16}
    assert sweep.apply_overrides(config, {"hyperparameters.learning_rate": 1e-4}) == {
        "hyperparameters": {"learning_rate": 1e-4},
        "n_envs": 16,
    }
    assert config["hyperparameters"]["learning_rate"] == 3e-4
    with pytest.raises(ValueError, match="n_envs is not a mapping"):
        sweep.apply_overrides(config, {"n_envs.x": 1})


def test_the_rllib_example_trains_ppo_on_the_env():
    try:
        import ray.rllib.algorithms.ppo  # noqa: F401
    except ImportError as err:
        # make setup installs the rllib extra, so CI must not pass by skipping the example.
        missing = f'RLlib cannot be imported ({err}): pip install -e ".[rllib]"'
        if os.environ.get("CI"):
            pytest.fail(missing)
        pytest.skip(missing)
    output = in_cluster(
        [
            [sys.executable, "-m", "agents.examples.rllib_ppo", "--address", "{address}"]
            + ["--iterations", "2", "--batch", "400", "--episode-time", "1.0"]
        ]
    )
    lines = [line for line in output.splitlines() if line.startswith("iteration ")]
    assert [line.split(":")[0] for line in lines] == ["iteration 1", "iteration 2"]
    assert lines[-1].endswith(" env steps sampled in all")
    assert int(lines[-1].split(", ")[-1].split()[0]) >= 800
