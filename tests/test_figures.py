"""figure.png's drawing shortcuts: curves decimated to their per-pixel-column envelope, log-axis
tick labels in plain text, minor ticks only on a log axis of few decades."""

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
