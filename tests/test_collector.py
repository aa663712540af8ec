"""deformbench.collector: the garbage collector paused inside a block, and back as it was after."""

from __future__ import annotations

import gc

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from deformbench import collector, figures, runner
from tests.support import shortened


@pytest.mark.parametrize("was", [True, False])
def test_the_collector_is_paused_inside_and_back_as_it_was_after_even_on_an_error(was):
    (gc.enable if was else gc.disable)()
    try:
        with collector.paused():
            assert not gc.isenabled()
        assert gc.isenabled() == was
        with pytest.raises(KeyError), collector.paused():
            raise KeyError("inside")
        assert gc.isenabled() == was
    finally:
        gc.enable()


@pytest.mark.slow  # a figure.png
def test_a_figure_is_drawn_with_the_collector_paused(monkeypatch):
    seen = []
    draw = FigureCanvasAgg.draw
    monkeypatch.setattr(FigureCanvasAgg, "draw", lambda self: seen.append(gc.isenabled()) or draw(self))
    cfg = shortened("kinematic_rotate", 0.02)
    figures.png(runner.execute(cfg).data, cfg)
    assert seen == [False] and gc.isenabled()
