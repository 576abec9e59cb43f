"""The agents' programs turn bad input into one line, ``error: ...``, before doing any work
where they can, and never into a traceback."""

import socket

import pytest
from agents import (
    ablation,
    bench,
    bench_inference,
    delay_probe,
    evaluate,
    export,
    main,
    ray_setup,
    slack_trace,
    step_windows,
    sweep,
    time_to_quality,
    train,
    tune,
    tune_observer,
    tune_tension,
)
from agents.baselines import BASELINES
from agents.common import CONFIG_DIR, number_list, reports_bad_input
from agents.policies import resolve_policies


def test_a_programs_value_and_path_errors_end_it_in_one_line():
    @reports_bad_input
    def main(argv=None):
        raise ValueError(argv[0])

    with pytest.raises(SystemExit, match="^error: invalid mass = -1$"):
        main(["invalid mass = -1"])

    @reports_bad_input
    def opens(argv=None):
        open(argv[0])  # noqa: SIM115

    with pytest.raises(SystemExit, match="^error: .*No such file"):
        opens(["/nonexistent/file"])


def test_evaluate_names_the_mass_the_core_refuses():
    argv = ["--policies", "smc", "--tasks", "circle", "--masses", "-1", "--episodes", "1"]
    with pytest.raises(SystemExit, match=r"error: invalid mass = -1: expected a number in \[0.1"):
        evaluate.main([*argv, "--episode-time", "0.1", "--no-figures"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--masses", "1.5,,3.5"], "--masses: expected comma-separated numbers"),
        (["--masses", ""], "--masses: give at least one"),
        (["--tasks", "circle", "--reference", "x.csv"], "--reference is the custom task's"),
        (["--seed", "-1"], "--seed must be at least 0"),
        (["--episode-time", "0"], "--episode-time: expected a number of seconds in (0, 1e+06]"),
        # An infinite or NaN episode failed converting to a step count, with a traceback.
        (["--episode-time", "inf"], "--episode-time: expected a number of seconds"),
        (["--episode-time", "nan"], "--episode-time: expected a number of seconds"),
        # A repeated mass or task made one cell of twice the episodes, each counted twice.
        (["--masses", "2.5,1.5,2.5"], "--masses: 2.5 given more than once"),
        (["--masses", "2.5,2.5000001,2.5"], "--masses: 2.5 given more than once"),
        (["--tasks", "circle,circle"], "--tasks: circle given more than once"),
    ],
)
def test_evaluate_refuses_before_running(argv, message, capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(argv)
    assert message in capsys.readouterr().err


def test_short_episodes_take_their_metrics_from_the_start(capsys):
    args = evaluate.parse_args(["--tasks", "circle", "--episode-time", "0.3"])
    assert args.window_start == 0.0
    assert "the metrics cover them from 0 s" in capsys.readouterr().err
    assert evaluate.parse_args(["--tasks", "circle"]).window_start == evaluate.WINDOW_START


@pytest.mark.parametrize(
    ("module", "argv", "message"),
    [
        (train, ["--algo", "ppo", "--total-timesteps", "0"], "--total-timesteps must be at least"),
        (train, ["--algo", "ppo", "--max-minutes", "-1"], "--max-minutes must be positive"),
        (
            bench,
            ["--compare", f"{CONFIG_DIR / 'ppo.yml'},{CONFIG_DIR / 'sac.yml'}"],
            "not PPO configs",
        ),
    ],
)
def test_budgets_and_configs_are_refused(module, argv, message, capsys):
    with pytest.raises(SystemExit):
        module.parse_args(argv)
    assert message in capsys.readouterr().err


LIST_PROGRAMS = [evaluate, delay_probe, step_windows, slack_trace, bench_inference, ablation]


@pytest.mark.parametrize(
    ("module", "flag", "value"),
    [(m, "--policies", v) for m in LIST_PROGRAMS for v in ("smc,,pid", "smc,", "")]
    + [(evaluate, "--tasks", "circle,"), (ablation, "--tasks", "circle, ,random")],
)
def test_every_program_refuses_an_empty_name_in_a_list(module, flag, value, capsys):
    # Every program reads a comma-separated list the same way (agents.common.name_list): an empty
    # item is a typo, refused before any policy loads, not silently a shorter list.
    with pytest.raises(SystemExit):
        (module.main if module is slack_trace else module.parse_args)([flag, value])
    assert f"argument {flag}: expected comma-separated names, none empty" in capsys.readouterr().err


def test_spaces_around_listed_names_are_dropped():
    assert evaluate.parse_args(["--policies", "smc, pid"]).policies == ["smc", "pid"]
    assert delay_probe.parse_args(["--policies", " smc_eso_id_hard "]).policies == [
        "smc_eso_id_hard"
    ]


def closed_port() -> int:
    """A loopback port where nothing listens (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_ray_address_where_nothing_listens_is_refused_at_once():
    port = closed_port()
    with pytest.raises(ValueError, match=f"--ray 127.0.0.1:{port}: no Ray cluster answers there"):
        ray_setup.check_address(f"127.0.0.1:{port}", "--ray")
    with pytest.raises(ValueError, match="--address 'head': expected HOST:PORT"):
        ray_setup.check_address("head", "--address")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--address", "ADDR"], "error: --address 127.0.0.1:PORT: no Ray cluster answers there"),
        (["--grid", "env.mas=1,2"], "error: config: unknown key 'env.mas'; did you mean 'mass'?"),
        (["--grid", "env.mass=2,-1"], r"error: config: env: invalid mass = -1"),
    ],
)
def test_sweep_refuses_a_dead_cluster_and_a_bad_grid_before_starting_ray(argv, message, tmp_path):
    pytest.importorskip("ray.tune", reason='Ray is not installed (pip install -e ".[scale]")')
    port = str(closed_port())
    argv = [a.replace("ADDR", f"127.0.0.1:{port}") for a in argv]
    config = ["--config", str(CONFIG_DIR / "ppo.yml"), "--out", str(tmp_path / "sweep")]
    with pytest.raises(SystemExit, match=message.replace("PORT", port)):
        sweep.main([*config, *argv])
    assert not (tmp_path / "sweep").exists()


OUTPUT_FLAGS = [
    (ablation, "--out", "file"),
    (bench, "--out", "file"),
    (bench_inference, "--out", "file"),
    (evaluate, "--out", "dir"),
    (evaluate, "--json", "file"),
    (main, "--out", "dir"),
    (slack_trace, "--out", "file"),
    (sweep, "--out", "dir"),
    (time_to_quality, "--out", "dir"),
    (time_to_quality, "--table", "file"),
    (train, "--out", "dir"),
    (tune, "--out", "dir"),
    (tune_observer, "--out", "file"),
    (tune_tension, "--out", "file"),
]


@pytest.mark.parametrize(
    ("module", "flag", "kind"), OUTPUT_FLAGS, ids=[f"{m.__name__}{f}" for m, f, _ in OUTPUT_FLAGS]
)
def test_an_output_path_that_cannot_be_written_is_refused_before_the_work(
    module, flag, kind, tmp_path, capsys
):
    """Each program's output path is checked as the command line is read: a directory where it
    writes a file, a file where it makes a directory, or a file in the way of either's folder."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    wrong_kind = blocker if kind == "dir" else tmp_path
    expected = "is a file; expected a directory" if kind == "dir" else "is a directory; expected"
    for path, message in [(wrong_kind, expected), (blocker / "x", "cannot make")]:
        with pytest.raises(SystemExit):
            module.main([flag, str(path)])
        err = capsys.readouterr().err
        assert f"argument {flag}: " in err and message in err, err


def test_a_default_output_path_is_checked_as_a_given_one(tmp_path, monkeypatch, capsys):
    """evaluate's default --out, results/eval, where results is a file."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").write_text("")
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--tasks", "circle"])
    assert "cannot make results/eval: results is a file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("module", "argv", "message"),
    [
        (main, ["--episode-time", "inf"], "--episode-time: expected a number of seconds"),
        (sweep, ["--episode-time", "-1"], "--episode-time: expected a number of seconds"),
        (ablation, ["--episode-time", "nan"], "--episode-time: expected a number of seconds"),
        (tune_tension, ["--floors", "", "--gains", ""], "--floors and --gains: give at least one"),
        (tune_observer, ["--bandwidths", ""], "--bandwidths: give at least one"),
    ],
)
def test_an_empty_list_or_an_endless_episode_is_refused_in_one_line(module, argv, message, capsys):
    """Each ended in a traceback (IndexError, OverflowError) after or before its work."""
    with pytest.raises(SystemExit):
        module.main(argv)
    assert message in capsys.readouterr().err


def test_a_list_of_numbers_refuses_an_empty_or_non_numeric_item(capsys):
    for value in ("20,,40", "20,fast"):
        with pytest.raises(SystemExit):
            tune_observer.main(["--bandwidths", value])
        assert f"--bandwidths: expected comma-separated numbers, got {value!r}" in (
            capsys.readouterr().err
        )
    assert number_list("20, 40") == [20.0, 40.0] and number_list("") == []


@pytest.mark.parametrize(
    ("changes", "error", "message"),
    [
        ({"masses": []}, ValueError, "masses: give at least one"),
        ({"tasks": "circle"}, TypeError, "tasks must be a list of task names, got str"),
        ({"tasks": ["circel"]}, ValueError, "tasks: unknown 'circel'"),
        ({"masses": [2.5, 2.5]}, ValueError, r"masses: each must be given once, got \[2.5, 2.5\]"),
        ({"masses": ["2.5"]}, TypeError, "masses must be real numbers, got '2.5'"),
        ({"episodes": 0}, ValueError, "episodes must be at least 1, not 0"),
        ({"episodes": 1.5}, TypeError, "episodes must be an integer, got float"),
        ({"seed": "0"}, TypeError, "seed must be an integer, got str"),
        ({"chunk": -1}, ValueError, "chunk must be at least 1, not -1"),
    ],
)
def test_evaluate_names_a_bad_argument_of_its_python_api(changes, error, message):
    """An empty list or a chunk of -1 returned no records; episodes=0 failed inside range()."""
    arguments = {"tasks": ["circle"], "masses": [2.5], "episodes": 1, "seed": 0, "chunk": None}
    arguments |= changes
    with pytest.raises(error, match=f"^{message}"):
        evaluate.evaluate([BASELINES["smc"]], show_progress=False, **arguments)


def test_resolve_policies_takes_a_list_not_a_string():
    """resolve_policies("smc") read each letter as a name ("unknown policy 's'")."""
    with pytest.raises(TypeError, match="specs must be a list of policy names, not the string"):
        resolve_policies("smc")
    assert [p.name for p in resolve_policies(["smc"])] == ["smc"]


def test_export_refuses_a_negative_seed_before_writing_its_destination(tmp_path, capsys):
    """The env refused it only after DEST's safe files were written."""
    dest = tmp_path / "dest"
    with pytest.raises(SystemExit):
        export.parse_args([str(tmp_path / "run"), str(dest), "--trust-pickle", "--seed", "-1"])
    assert "--seed must be at least 0, not -1" in capsys.readouterr().err
    assert not dest.exists()
