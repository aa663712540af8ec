"""The Recording schema: what it holds and every check it makes when it is made."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench.errors import Error, RecordingError
from deformbench.recordings import Recording, ends
from tests.support import arc_markers

HELD = ((0, 1), (12, 11))


def recording(markers=None, t=None, held=HELD, rate=100.0) -> Recording:
    markers = arc_markers() if markers is None else markers
    t = np.arange(len(markers)) / 100.0 if t is None else t
    return Recording(t=t, markers=markers, held=held, rate=rate, source="rope.npz")


def refusal(**fields) -> str:
    with pytest.raises(RecordingError) as info:
        recording(**fields)
    return str(info.value)


def test_a_recording_error_is_a_deformbench_error_and_a_value_error():
    assert issubclass(RecordingError, Error) and issubclass(RecordingError, ValueError)


def test_a_recording_holds_read_only_float64_copies():
    markers = arc_markers().astype(np.float32)
    rec = recording(markers=markers)
    markers[0, 0, 0] = 99.0
    assert rec.markers.dtype == np.float64 and rec.t.dtype == np.float64
    assert rec.markers[0, 0, 0] == np.float32(arc_markers()[0, 0, 0])
    assert not rec.markers.flags.writeable and not rec.t.flags.writeable


def test_frames_count_duration_and_the_free_markers():
    rec = recording()
    assert (rec.frames, rec.count, rec.duration) == (4, 13, 0.03)
    assert rec.free == (2, 3, 4, 5, 6, 7, 8, 9, 10)
    assert rec.held == HELD and rec.rate == 100.0


def test_the_default_ends_are_the_first_two_and_the_last_two_markers_outer_first():
    assert ends(13) == ((0, 1), (12, 11))
    assert ends(4) == ((0, 1), (3, 2))


def test_a_non_finite_marker_is_named_by_its_first_frame_and_marker():
    markers = arc_markers()
    markers[2, 5, 1] = np.nan
    markers[3, 1, 0] = np.inf
    assert refusal(markers=markers) == (
        f"rope.npz: marker 5 of frame 2 is not finite ({markers[2, 5].tolist()}); 2 marker positions are "
        "(fill or drop those frames)")


def test_markers_of_the_wrong_shape_are_refused():
    assert refusal(markers=arc_markers()[..., :2]) == (
        "rope.npz: markers must be (frames, markers, 3) in metres, got shape (4, 13, 2)")


def test_a_single_frame_is_refused():
    assert refusal(markers=arc_markers(frames=1), t=[0.0]) == "rope.npz: a recording needs at least 2 frames, got 1"


def test_fewer_than_three_markers_are_refused():
    assert refusal(markers=arc_markers(count=2), held=((0, 1),)) == (
        "rope.npz: a recording needs at least 3 markers along the object, got 2")


def test_consecutive_markers_at_one_position_are_refused():
    markers = arc_markers()
    markers[1, 4] = markers[1, 3]
    assert refusal(markers=markers) == (
        f"rope.npz: markers 3 and 4 of frame 1 are at the same position {markers[1, 3].tolist()}: consecutive "
        "markers must be apart for the arc length")


def test_a_held_marker_out_of_range_is_refused():
    assert refusal(markers=arc_markers(count=12)) == (
        "rope.npz: held marker 12 is out of range: there are 12 markers (0..11); held pairs ((0, 1), (12, 11))")


def test_a_held_marker_named_twice_is_refused():
    assert refusal(held=((0, 1), (1, 2))) == (
        "rope.npz: held marker 1 is named twice in the held pairs ((0, 1), (1, 2)): each end is two distinct "
        "markers, and no marker holds two ends")


@pytest.mark.parametrize("rate", [0.0, -100.0, np.inf, np.nan])
def test_a_rate_that_is_not_positive_and_finite_is_refused(rate):
    assert refusal(rate=rate) == f"rope.npz: the rate must be a positive number of samples per second, got {rate:g}"


def test_times_that_do_not_increase_are_refused():
    assert refusal(t=[0.0, 0.01, 0.01, 0.03], rate=None) == (
        "rope.npz: t must be strictly increasing: t[2] = 0.01 s after t[1] = 0.01 s")


def test_one_time_per_frame_is_required():
    assert refusal(t=[0.0, 0.01, 0.02]) == "rope.npz: t must be (4,) seconds, one per frame, got shape (3,)"


def test_times_off_the_rate_are_refused():
    assert refusal(t=[0.0, 0.01, 0.025, 0.035]) == (
        "rope.npz: t is not sampled at 100 Hz: step 1 is 0.015 s, not 0.01 s (give the rate the file was "
        "recorded at, or none)")


def test_times_rounded_to_nine_digits_match_their_rate_and_uneven_times_need_no_rate():
    assert recording(t=np.round(np.arange(4) / 30.0, 9), rate=30.0).rate == 30.0
    assert recording(t=[0.0, 0.01, 0.025, 0.035], rate=None).rate is None
