"""agents.step_windows: the share of a controller's squared error after the hard benchmark's
steps."""

import pytest
from agents import step_windows
from agents.baselines import BASELINES


def test_the_observers_error_lies_mostly_in_the_moments_after_the_steps():
    windows = step_windows.step_windows(
        BASELINES["smc_eso_id_hard"], "figure8_8s", 2.75, 4, 2000, 3.0, 6.0, 0.3
    )
    # Each 0.3 s window is 3 % of the 9 s metrics window; the wrench's step answer holds far more
    # of the error than that, and the payload's too (a window off its step would not).
    assert windows.after_wrench > 0.2 and windows.after_payload > 0.1
    assert windows.elsewhere == pytest.approx(1 - windows.after_wrench - windows.after_payload)
    assert 0.05 < windows.rmse_pos_mm < 0.2


@pytest.mark.parametrize(
    "argv",
    [
        ["--payload-time", "3.0", "--wrench-time", "3.2"],  # windows overlap
        ["--payload-time", "0.5"],  # before the metrics window
        ["--wrench-time", "9.9"],  # its window ends after the episode
        ["--window", "0"],
        ["--episodes", "0"],
    ],
)
def test_windows_that_overlap_or_leave_the_episode_are_refused(argv, capsys):
    with pytest.raises(SystemExit):
        step_windows.parse_args(argv)
    assert "error:" in capsys.readouterr().err
