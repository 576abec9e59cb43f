"""Tests of `cablegym.rendering.CableRobotRenderer` (off-screen Agg rendering)."""

import matplotlib
import numpy as np
import pytest

from cablegym.rendering import PLATFORM_COLOR, SLACK_COLOR, TARGET_COLOR, CableRobotRenderer

matplotlib.use("Agg")  # headless; pyplot is imported only inside the tests, after this

# KNTU planar robot, MODEL.md §2 (m).
ANCHORS = np.array([[-1.05, 1.12], [1.05, 1.12], [-1.05, -1.12], [1.05, -1.12]])
ATTACHMENTS = np.array([[-0.155, 0.0], [0.155, 0.0], [-0.155, 0.0], [0.155, 0.0]])
TAUT = np.full(4, 30.0)  # N


@pytest.fixture
def renderer():
    r = CableRobotRenderer(ANCHORS, ATTACHMENTS, tau_max=60.0, width=320, height=320)
    yield r
    r.close()


def mask_of(frame: np.ndarray, rgb: tuple[int, int, int], tol: int = 12) -> np.ndarray:
    """Pixels of ``frame`` within ``tol`` of colour ``rgb`` in every channel."""
    return np.all(np.abs(frame.astype(int) - np.array(rgb)) <= tol, axis=-1)


def centroid(mask: np.ndarray) -> np.ndarray:
    """(row, column) centroid of a non-empty boolean mask."""
    rows, cols = np.nonzero(mask)
    assert rows.size > 0, "no pixels of the wanted colour"
    return np.array([rows.mean(), cols.mean()])


@pytest.mark.parametrize(("width", "height"), [(480, 480), (320, 240), (200, 360)])
def test_frame_shape_and_dtype(width, height):
    r = CableRobotRenderer(ANCHORS, ATTACHMENTS, width=width, height=height)
    frame = r.render(np.zeros(3), TAUT)
    assert frame.shape == (height, width, 3)
    assert frame.dtype == np.uint8
    assert frame.flags.c_contiguous
    assert frame.min() < 50 and frame.max() > 200  # something dark drawn on a light background
    r.close()


def test_render_returns_a_new_array(renderer):
    first = renderer.render([0.0, 0.0, 0.0], TAUT)
    kept = first.copy()
    renderer.render([0.4, 0.4, 0.0], TAUT)
    np.testing.assert_array_equal(first, kept)


def test_platform_moves_with_pose(renderer):
    left = renderer.render([-0.3, 0.0, 0.0], TAUT)
    right = renderer.render([0.3, 0.0, 0.0], TAUT)
    low = renderer.render([0.0, -0.3, 0.0], TAUT)
    high = renderer.render([0.0, 0.3, 0.0], TAUT)
    assert not np.array_equal(left, right)
    c_left, c_right = (
        centroid(mask_of(left, PLATFORM_COLOR)),
        centroid(mask_of(right, PLATFORM_COLOR)),
    )
    c_low, c_high = centroid(mask_of(low, PLATFORM_COLOR)), centroid(mask_of(high, PLATFORM_COLOR))
    # 0.6 m is about a quarter of the 2.1 m wide frame: expect a move of tens of pixels.
    assert c_right[1] - c_left[1] > 40
    assert abs(c_right[0] - c_left[0]) < 2
    assert c_low[0] - c_high[0] > 40  # image rows grow downwards, y grows upwards
    assert abs(c_low[1] - c_high[1]) < 2


def test_platform_rotates_with_phi(renderer):
    def extent(frame):
        rows, cols = np.nonzero(mask_of(frame, PLATFORM_COLOR))
        return np.ptp(rows), np.ptp(cols)

    flat_rows, flat_cols = extent(renderer.render([0.0, 0.0, 0.0], TAUT))
    upright_rows, upright_cols = extent(renderer.render([0.0, 0.0, np.pi / 2], TAUT))
    assert flat_cols > 3 * flat_rows
    assert upright_rows > 3 * upright_cols


def test_platform_tilt_direction(renderer):
    """φ > 0 is counter-clockwise: the right end of the bar rises (smaller row index)."""
    frame = renderer.render([0.0, 0.0, 0.4], TAUT)
    rows, cols = np.nonzero(mask_of(frame, PLATFORM_COLOR))
    right = cols > np.median(cols)
    assert rows[right].mean() < rows[~right].mean() - 5


@pytest.mark.parametrize("slack_tension", [0.0, -5.0])
def test_slack_cable_drawn_differently(renderer, slack_tension):
    taut = renderer.render([0.0, 0.0, 0.0], TAUT)
    tension = TAUT.copy()
    tension[2] = slack_tension  # cable 3: lower-left anchor
    slack = renderer.render([0.0, 0.0, 0.0], tension)
    assert not np.array_equal(taut, slack)
    assert mask_of(taut, SLACK_COLOR).sum() == 0
    slack_pixels = mask_of(slack, SLACK_COLOR)
    assert slack_pixels.sum() > 20
    row, col = centroid(slack_pixels)
    height, width = slack.shape[:2]
    assert row > height / 2 and col < width / 2  # lower-left quadrant, where cable 3 runs


@pytest.mark.parametrize("pose", [[0.4, 0.4, 0.0], [-0.3, 0.2, 1.2]])
def test_cable_runs_from_anchor_to_attachment(renderer, pose):
    """The (slack, hence red) cable 3 is centred between A_3 and p + R(φ) B_3."""
    tension = TAUT.copy()
    tension[2] = 0.0
    frame = renderer.render(pose, tension)
    x, y, phi = pose
    rotation = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    midpoint = 0.5 * (ANCHORS[2] + np.array([x, y]) + rotation @ ATTACHMENTS[2])
    display_x, display_y = renderer.figure.axes[0].transData.transform(midpoint)
    expected = np.array([frame.shape[0] - display_y, display_x])  # (row, column)
    np.testing.assert_allclose(centroid(mask_of(frame, SLACK_COLOR)), expected, atol=3.0)


def test_tension_shades_cables(renderer):
    weak = renderer.render([0.0, 0.0, 0.0], np.full(4, 5.0))
    strong = renderer.render([0.0, 0.0, 0.0], np.full(4, 55.0))
    tiny = renderer.render([0.0, 0.0, 0.0], np.full(4, 1e-6))
    assert not np.array_equal(weak, strong)
    assert mask_of(tiny, SLACK_COLOR).sum() == 0  # a small positive tension is not slack


def test_reference_path_target_and_time_are_drawn(renderer):
    pose = np.array([0.1, -0.1, 0.0])
    bare = renderer.render(pose, TAUT)
    s = np.linspace(0.0, 2 * np.pi, 100)
    path = np.column_stack([0.5 * np.cos(s), 0.5 * np.sin(s)])
    with_path = renderer.render(pose, TAUT, reference_path=path)
    with_target = renderer.render(pose, TAUT, target=[-0.5, 0.5, 0.0])
    with_time = renderer.render(pose, TAUT, time=1.5)
    later = renderer.render(pose, TAUT, time=2.5)
    assert not np.array_equal(bare, with_path)
    assert not np.array_equal(bare, with_time)
    assert not np.array_equal(with_time, later)
    assert mask_of(bare, TARGET_COLOR).sum() == 0
    row, col = centroid(mask_of(with_target, TARGET_COLOR))
    height, width = with_target.shape[:2]
    assert row < height / 2 and col < width / 2  # target at (-0.5, 0.5): upper left
    # Optional elements disappear again when not given.
    np.testing.assert_array_equal(renderer.render(pose, TAUT), bare)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"pose": np.zeros(2)}, "pose"),
        ({"pose": np.zeros((3, 1))}, "pose"),
        ({"pose": [0.0, np.nan, 0.0]}, "pose"),
        ({"tension": np.zeros(3)}, "tension"),
        ({"reference_path": np.zeros((5, 3))}, "reference_path"),
        ({"reference_path": np.zeros(10)}, "reference_path"),
        ({"target": np.zeros(2)}, "target"),
        ({"time": float("inf")}, "time"),
    ],
)
def test_render_rejects_bad_arguments(renderer, kwargs, name):
    arguments = {"pose": np.zeros(3), "tension": TAUT, **kwargs}
    with pytest.raises(ValueError, match=name):
        renderer.render(**arguments)


def test_shape_error_names_expected_shape(renderer):
    with pytest.raises(ValueError, match=r"pose must have shape \(3,\)"):
        renderer.render(np.zeros(4), TAUT)
    with pytest.raises(ValueError, match=r"tension must have shape \(4,\)"):
        renderer.render(np.zeros(3), np.zeros(5))
    with pytest.raises(ValueError, match=r"reference_path must have shape \(K, 2\)"):
        renderer.render(np.zeros(3), TAUT, reference_path=np.zeros((4, 3)))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"anchors": np.zeros((4, 3))}, "anchors"),
        ({"anchors": np.zeros((0, 2)), "attachments": np.zeros((0, 2))}, "anchors"),
        ({"attachments": np.zeros((3, 2))}, "attachments"),
        ({"tau_max": 0.0}, "tau_max"),
        ({"width": 10}, "width"),
        ({"height": 100.5}, "height"),
    ],
)
def test_constructor_rejects_bad_arguments(kwargs, name):
    arguments = {"anchors": ANCHORS, "attachments": ATTACHMENTS, **kwargs}
    with pytest.raises(ValueError, match=name):
        CableRobotRenderer(**arguments)


def test_show_under_agg_does_not_raise(renderer):
    import matplotlib.pyplot as plt

    assert matplotlib.get_backend().lower() == "agg"
    frame = renderer.render(np.zeros(3), TAUT)
    renderer.show(frame, fps=1000.0)
    renderer.show(renderer.render([0.2, 0.0, 0.0], TAUT), fps=1000.0)
    with pytest.raises(ValueError, match="frame"):
        renderer.show(frame[:, :, 0], fps=30.0)
    with pytest.raises(ValueError, match="fps"):
        renderer.show(frame, fps=0.0)
    renderer.close()
    renderer.close()  # idempotent
    assert plt.get_fignums() == []
    with pytest.raises(RuntimeError):
        renderer.render(np.zeros(3), TAUT)


def test_render_reuses_the_figure(renderer):
    import matplotlib.pyplot as plt

    s = np.linspace(0.0, 2 * np.pi, 50)
    path = np.column_stack([0.4 * np.cos(s), 0.4 * np.sin(s)])
    figure = renderer.figure
    renderer.render(np.zeros(3), TAUT, reference_path=path, target=[0.1, 0.1, 0.1], time=0.0)
    n_artists = len(figure.findobj())
    for k, angle in enumerate(s):
        tension = TAUT.copy()
        tension[k % 4] = -1.0
        renderer.render(
            [0.4 * np.cos(angle), 0.4 * np.sin(angle), 0.3 * np.sin(angle)],
            tension,
            reference_path=path,
            target=[0.0, 0.2, angle],
            time=0.02 * k,
        )
    assert renderer.figure is figure
    assert len(figure.findobj()) == n_artists
    assert len(figure.axes) == 2  # the robot and the colour bar
    assert plt.get_fignums() == []  # rgb rendering does not go through pyplot


def pixel(renderer: CableRobotRenderer, frame: np.ndarray, point) -> tuple[int, int]:
    """(row, column) of world ``point`` (m) in ``frame``."""
    x, y = renderer.figure.axes[0].transData.transform(point)
    return int(round(frame.shape[0] - y)), int(round(x))


def test_a_platform_wider_than_the_frame_stays_in_view():
    # Attachments 2 m out, past the anchors' ±1.05 m: the view holds the platform too.
    wide = np.array([[-2.0, 0.05], [2.0, 0.05], [-2.0, -0.05], [2.0, -0.05]])
    r = CableRobotRenderer(ANCHORS, wide, width=320, height=320)
    frame = r.render([0.0, 0.0, 0.0], TAUT)
    rows, cols = np.nonzero(mask_of(frame, PLATFORM_COLOR))
    assert cols.min() > 0 and cols.max() < frame.shape[1] - 1
    for end in wide[[0, 1]]:
        row, col = pixel(r, frame, end)
        assert 0 <= col < frame.shape[1] and 0 <= row < frame.shape[0]
    r.close()


def test_the_frame_is_drawn_through_the_anchors_not_their_bounding_box():
    trapezoid = np.array([[-1.4, 1.3], [1.4, 1.3], [-1.0, -1.2], [1.0, -1.2]])
    r = CableRobotRenderer(trapezoid, ATTACHMENTS, width=320, height=320)
    frame = r.render([0.0, 0.0, 0.0], TAUT)
    grey = (89, 89, 89)  # the frame's line colour, "0.35"

    def drawn_near(point) -> bool:
        row, col = pixel(r, frame, point)
        return bool(mask_of(frame[row - 3 : row + 4, col - 3 : col + 4], grey, tol=40).any())

    # The slanted sides' midpoints are drawn; the bounding box's lower corners are not.
    assert drawn_near(0.5 * (trapezoid[0] + trapezoid[2]))
    assert drawn_near(0.5 * (trapezoid[1] + trapezoid[3]))
    assert not drawn_near([-1.4, -1.2]) and not drawn_near([1.4, -1.2])
    r.close()
