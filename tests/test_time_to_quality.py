"""agents.time_to_quality: runs trained per seed, checkpoints judged in step order, the wall time
of learning up to the first one that meets the target."""

import json
import math

import pytest
from agents import time_to_quality as ttq
from agents.baselines import BASELINES
from agents.evaluate import Scenario, evaluate
from agents.targets import Target
from agents.train import TIMING_FILE, read_timing

from helpers import save_config_file, tiny_config

# A target every trained candidate meets (any error, any chattering) and one none can
# (a billionth of the baseline's error), on one quick cell.
EASY = Target("smc", 1e9, 1e9, False, ("circle",), "nominal", masses=(2.5,))
IMPOSSIBLE = Target("smc", 1e-9, 1e9, False, ("circle",), "nominal", masses=(2.5,))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two seeds of a tiny PPO config (checkpoints at 128, 256 and 384 of 512 steps), trained by
    the program's own loop."""
    tmp = tmp_path_factory.mktemp("ttq")
    config = tiny_config("ppo") | {"total_timesteps": 512, "checkpoint_every": 128}
    config["hyperparameters"].update(n_steps=32, batch_size=32)
    path = save_config_file(config, tmp / "ppo.yml")
    for seed in (0, 1):
        ttq.train_seed(path, seed, tmp / f"seed_{seed}")
    return tmp, path


def test_every_checkpoint_records_its_step_and_the_wall_time_so_far(runs):
    tmp, _ = runs
    run = tmp / "seed_0"
    steps, seconds = [], []
    for step in (128, 256, 384):
        timing = read_timing(run / "checkpoints" / f"step_{step}")
        assert timing is not None
        steps.append(timing["num_timesteps"])
        seconds.append(timing["train_seconds"])
    final = read_timing(run)
    assert steps == [128, 256, 384] and final["num_timesteps"] == 512
    assert 0 < seconds[0] < seconds[1] < seconds[2] < final["train_seconds"]
    assert "--seed 0" in (run / "command.txt").read_text()


def test_a_finished_run_is_not_trained_again(runs):
    tmp, path = runs
    timing = tmp / "seed_1" / TIMING_FILE
    before = timing.read_text()
    ttq.train_seed(path, 1, tmp / "seed_1")
    assert timing.read_text() == before


# Random references under every imperfection: each episode differs from the next, so records
# stitched from the wrong episodes would change the ratios.
EASY_RANDOM = Target("smc", 1e9, 1e9, False, ("random",), "full", masses=(2.5,))


def judge(run, target, episodes=2, screen=0):
    scenario = Scenario(condition=target.condition)
    baseline = evaluate(
        [BASELINES["smc"]], target.tasks, target.masses, episodes, 5000, scenario, False
    )
    return ttq.first_reaching(run, 0, target, baseline, scenario, episodes, 5000, screen)


def test_the_first_checkpoint_meeting_the_target_gives_the_time(runs):
    tmp, _ = runs
    outcome = judge(tmp / "seed_0", EASY)
    first = read_timing(tmp / "seed_0" / "checkpoints" / "step_128")
    assert outcome.reached is not None and outcome.reached.name == "step_128"
    assert (outcome.step, outcome.seconds) == (128, first["train_seconds"])
    assert outcome.judged == 1 and outcome.run_steps == 512


def test_a_run_that_never_meets_the_target_has_no_time(runs):
    tmp, _ = runs
    outcome = judge(tmp / "seed_0", IMPOSSIBLE)
    assert outcome.reached is None and outcome.seconds is None
    assert outcome.judged == 4  # three checkpoints and the final model
    text = ttq.table([outcome])
    assert "not reached" in text and "Reached quality: 0 of 1 seeds" in text


def test_the_screen_sets_aside_every_candidate_that_clearly_misses(runs):
    tmp, _ = runs
    outcome = judge(tmp / "seed_0", IMPOSSIBLE, episodes=4, screen=2)
    assert outcome.reached is None
    assert (outcome.judged, outcome.screened_out) == (4, 4)
    assert "| 4 | 4 |" in ttq.table([outcome])


def test_a_candidate_the_screen_keeps_is_judged_on_every_episode_as_without_it(runs):
    tmp, _ = runs
    screened = judge(tmp / "seed_0", EASY_RANDOM, episodes=4, screen=2)
    whole = judge(tmp / "seed_0", EASY_RANDOM, episodes=4)
    assert screened.reached is not None and screened.screened_out == 0
    assert screened.reached.name == whole.reached.name == "step_128"
    # 2 episodes, then 2, against 4: the same ratio to the last bit (a policy's actions do not
    # depend on its batch, agents.policies.INFERENCE_BLOCK).
    assert screened.reached.worst_ratio == whole.reached.worst_ratio


def test_records_of_a_range_of_episodes_are_those_episodes_of_the_whole_evaluation():
    target, scenario = EASY_RANDOM, Scenario(condition="full")
    policy = BASELINES["smc_integral"]
    whole = evaluate([policy], target.tasks, target.masses, 4, 5000, scenario, False)
    parts = [
        r
        for episodes in (range(0, 1), range(1, 4))
        for r in ttq.validation_records(policy, target, scenario, episodes, 5000)
    ]
    assert [r["episode"] for r in parts] == [0, 1, 2, 3]
    assert parts == whole


def row(pos=1.0, pos_spread=0.01, chatter=1.0, chatter_spread=0.01, failed=()):
    return {
        "pos_ratio": pos,
        "pos_spread": pos_spread,
        "chatter_ratio": chatter,
        "chatter_spread": chatter_spread,
        "failed": list(failed),
    }


@pytest.mark.parametrize(
    ("rows", "clear"),
    [
        ([row(pos=1.014)], False),  # 1.4 spreads above the bound: might pass on the whole set
        ([row(pos=1.016)], True),  # 1.6 spreads
        ([row(pos=0.9), row(chatter=1.02)], True),  # one cell is enough
        ([row(pos=1.5, pos_spread=None)], False),  # no spread, no verdict
        ([row(pos=0.9, failed=["slack"])], True),  # the whole set holds the slack episode
        ([row(pos=0.9, failed=["ended early"])], True),
        ([row(pos=0.999, failed=["pos"])], False),
    ],
)
def test_a_candidate_clearly_misses_only_beyond_the_margin_or_on_a_certain_failure(rows, clear):
    target = Target("smc", 1.0, 1.0, False, ("circle",), "nominal")
    assert ttq.clearly_misses(rows, target) is clear


def outcome(seconds):
    return ttq.Outcome(0, None, None, seconds, 1.0, 1, 1)


@pytest.mark.parametrize(
    ("times", "median"),
    [
        ([3.0, 1.0, 2.0], 2.0),
        ([4.0, 1.0, 2.0, 3.0], 2.5),
        ([1.0, None, 2.0, None, 3.0], 3.0),  # failures count as the longest
        ([1.0, None, None], math.inf),
        ([1.0, 2.0, None, None], math.inf),
    ],
)
def test_the_median_counts_a_run_that_never_reached_quality_as_longest(times, median):
    assert ttq.median_time([outcome(t) for t in times]) == median


def test_the_program_judges_every_seed_and_writes_its_table(runs, capsys):
    tmp, path = runs
    table = tmp / "ttq.md"
    ttq.main(
        [
            "--config",
            str(path),
            "--seeds",
            "0-1",
            "--out",
            str(tmp),
            "--target",
            "smc",
            "--episodes",
            "1",
            "--table",
            str(table),
        ]
    )
    text = table.read_text()
    seeds = [line.split("|")[1].strip() for line in text.splitlines() if line.startswith("| ")]
    assert seeds == ["seed", "0", "1"]
    assert "Reached quality:" in text and "of 2 seeds" in text
    assert "agents.time_to_quality" in text
    assert json.loads((tmp / "seed_0" / TIMING_FILE).read_text())["num_timesteps"] == 512


def test_a_config_without_checkpoints_is_refused(tmp_path):
    config = tiny_config("ppo")
    config.pop("checkpoint_every", None)
    path = save_config_file(config, tmp_path / "ppo.yml")
    with pytest.raises(SystemExit, match="checkpoint_every"):
        ttq.main(["--config", str(path), "--seeds", "0", "--out", str(tmp_path)])
