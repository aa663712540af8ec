"""figure.png's drawing shortcuts: curves decimated to their per-pixel-column envelope, log-axis
tick labels in plain text, minor ticks only on a log axis of few decades, the snapshot row as one
Axes without ticks, major ticks only inside the view."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import figures


def test_the_envelope_keeps_the_min_and_max_of_every_pixel_column():
    rng = np.random.default_rng(7)
    columns = 97
    t = np.sort(rng.uniform(0.0, 30.0, 5000))
    y = rng.normal(size=5000).cumsum()
    y[1234] = 1e3  # a peak one sample wide
    keep = figures.envelope(t, y, columns)
    assert np.all(np.diff(keep) > 0) and keep[0] == 0 and keep[-1] == len(t) - 1  # in time order, ends kept
    assert len(keep) <= 2 * columns + 2 and 1234 in keep
    column = np.minimum(np.floor((t - t[0]) / (t[-1] - t[0]) * columns), columns - 1)
    for c in range(columns):
        drawn, full = y[keep][column[keep] == c], y[column == c]
        assert (drawn.min(), drawn.max()) == (full.min(), full.max())


def test_a_curve_of_few_samples_or_with_gaps_is_drawn_whole():
    t = np.linspace(0.0, 1.0, 200)
    assert np.array_equal(figures.envelope(t, np.sin(t), 100), np.arange(200))  # two samples a column
    y = np.sin(np.linspace(0.0, 1.0, 1000))
    y[500] = np.nan  # the line's gap must stay where it is
    assert np.array_equal(figures.envelope(np.linspace(0.0, 1.0, 1000), y, 100), np.arange(1000))


def test_log_axis_labels_are_matplotlibs_in_plain_text():
    assert figures._plain(r"$\mathdefault{10^{-2}}$") == "10\u207b\u00b2"
    assert figures._plain(r"$\mathdefault{2\times10^{-13}}$") == "2\u00d710\u207b\u00b9\u00b3"
    assert figures._plain(r"$\mathdefault{10^{0}}$") == "10\u2070"
    assert figures._plain(r"$\mathdefault{0.01}$") == "0.01"
    assert figures._plain("") == ""


@pytest.mark.parametrize("decades, minor", [(2.5, True), (3.0, True), (3.5, False), (9.0, False)])
def test_a_log_axis_has_minor_ticks_only_over_few_decades(decades, minor):
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullLocator

    ax = Figure().add_subplot()
    values = np.array([1.0, 10.0 ** decades])
    ax.plot([0.0, 1.0], values)
    figures._log_scale(ax, values)
    assert ax.get_yscale() == "log"
    assert isinstance(ax.yaxis.get_minor_locator(), NullLocator) is not minor




@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    """A planar run with a synthesised object (a rod of 9 vertices): a snapshot row."""
    from deformbench import config, runner
    from tests.support import team_file, write

    cfg = config.load(write(tmp_path_factory.mktemp("fig"), team_file(duration=1.0, sides=4, record=0.05)))
    data = runner.execute(cfg).data
    rng = np.random.default_rng(3)
    return cfg, data | {"object": data["q"][:, :1] + rng.normal(size=(len(data["t"]), 9, 2)) * 0.2}


@pytest.fixture(scope="module")
def drawn(planar):
    """figure.png of ``planar`` as :func:`figures.png` makes it: (the Figure it built, the PNG
    bytes, text.hinting while the canvas drew, matplotlib's settings before and after)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    cfg, data = planar
    seen, figs = [], []
    draw, build = FigureCanvasAgg.draw, figures.draw
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(FigureCanvasAgg, "draw", lambda self: seen.append(matplotlib.rcParams["text.hinting"])
                      or draw(self))
        patch.setattr(figures, "draw", lambda *a: figs.append(build(*a)) or figs[-1])
        before = dict(matplotlib.rcParams)
        png = figures.png(data, cfg)
        after = dict(matplotlib.rcParams)
    (fig,) = figs
    return fig, png, seen, before, after


def test_the_snapshot_row_is_one_axes_without_ticks_of_translated_panels(planar, drawn):
    cfg, data = planar
    fig = drawn[0]
    (row,) = [a for a in fig.axes if not a.axison]
    assert len(fig.axes) == 8  # the row, six main axes and the sizes' twin
    t, picks = data["t"], np.unique(np.linspace(0, len(data["t"]) - 1, figures.SNAPSHOTS).round().astype(int))
    assert [text.get_text() for text in row.texts][:-1] == [f"t = {t[k]:.3g} s" for k in picks]
    rod, robots, robot0 = row.get_lines()
    xy = np.concatenate([data["object"][picks].reshape(-1, 2), data["q"][picks].reshape(-1, 2)])
    half = 0.55 * np.max(xy.max(0) - xy.min(0)) + 1e-3
    corner, side = (xy.min(0) + xy.max(0)) / 2 - half, 2 * half
    panels = np.split(rod.get_xydata(), np.flatnonzero(np.isnan(rod.get_xydata()[:, 0])))
    assert len(panels) == len(picks) == len(row.patches)
    for n, (k, panel, border) in enumerate(zip(picks, panels, row.patches)):
        left = n * (1 + figures.SNAPSHOT_GAP) * side
        np.testing.assert_allclose(panel[n > 0:], data["object"][k] - corner + [left, 0.0], atol=1e-12)
        assert border.get_xy() == pytest.approx((left, 0.0)) and border.get_width() == pytest.approx(side)
    np.testing.assert_allclose(robot0.get_xydata()[::2], data["q"][picks, 0] - corner
                               + np.c_[np.arange(len(picks)) * (1 + figures.SNAPSHOT_GAP) * side, 0 * picks])


def test_major_ticks_are_few_on_plots_and_built_only_inside_the_view(drawn):
    fig = drawn[0]  # drawn into figure.png
    for a in fig.axes:
        for axis in (a.xaxis, a.yaxis) if a.axison else ():
            lo, hi = sorted(axis.get_view_interval())
            locs = axis.get_majorticklocs()
            assert len(locs) >= 2 and np.all((locs >= lo - 1e-9 * (hi - lo)) & (locs <= hi + 1e-9 * (hi - lo)))
            if a.get_aspect() == "auto" and axis.get_scale() == "linear":  # a plot, not a map
                assert len(locs) <= figures.TICK_BINS + 1


def test_png_is_built_and_rasterised_under_its_settings_and_leaves_matplotlibs(drawn):
    fig, png, seen, before, after = drawn
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and seen == ["none"]
    # every title sits at the top of its axes: none is placed by measuring the tick labels
    titled = [ax for ax in fig.axes if ax.get_title()]
    assert titled and all(ax._autotitlepos is False and ax.title.get_position()[1] == 1.0 for ax in titled)
    assert after == before


@pytest.mark.parametrize("peak, k, label", [(3.7e-5, -5, "strain (x 1e-5)"), (2e-7, -7, "strain (x 1e-7)"),
                                            (8.8e-3, 0, "strain"), (2e-4, 0, "strain"), (0.0, 0, "strain")])
def test_a_small_strain_is_drawn_in_its_decade_with_the_decade_in_the_label(peak, k, label):
    """matplotlib would print a multiplier such as 1e-5 above the strain axes, over its title."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 3))
    ax = {key: fig.add_subplot(1, 3, j + 1) for j, key in enumerate(("grasp_force", "strain", "grasp_error"))}
    t = np.linspace(0.0, 1.0, 11)
    strain = np.outer(np.linspace(0.0, 1.0, 11), [peak, -peak / 2])  # (T, 2 edges), the largest |.| is the first
    strain[3, 1] = np.nan  # a diverged sample: drawn as a gap, left out of the scale
    data = {"t": t, "grasp_force": np.zeros((11, 2, 2)), "strain": strain, "grasp_error": np.zeros((11, 2))}
    figures._physics(ax, data, ["C0", "C1"])
    assert ax["strain"].get_ylabel() == label
    np.testing.assert_allclose(ax["strain"].get_lines()[0].get_ydata(), np.abs(strain).max(axis=1) / 10.0**k)
