"""Reading recordings: a hand-written DEFORM-format fixture (never DEFORM's data), hostile and
broken pickles, .npz and .csv files and their round trips."""

from __future__ import annotations

import builtins
import io
import os
import pickle
import pickletools

import numpy as np
import pytest

from deformbench.errors import RecordingError
from deformbench.recordings import Recording, read, write
from deformbench.recordings.readers import DEFORM_LAYOUT
from tests.support import arc_markers, deform_pickle


def refusal(path, **options) -> str:
    with pytest.raises(RecordingError) as info:
        read(path, **options)
    return str(info.value)


@pytest.fixture
def deform_file(tmp_path):
    path = tmp_path / "100.pkl"
    path.write_bytes(deform_pickle(arc_markers()))
    return path


def test_a_deform_fixture_reads_as_its_markers_at_100_hz_held_by_both_end_pairs(deform_file):
    rec = read(deform_file)
    assert np.array_equal(rec.markers, arc_markers())
    assert np.array_equal(rec.t, np.arange(4) / 100.0)
    assert (rec.rate, rec.held, rec.source) == (100.0, ((0, 1), (12, 11)), str(deform_file))


def test_the_format_may_be_named_instead_of_the_suffix(tmp_path):
    path = tmp_path / "take.dat"
    path.write_bytes(deform_pickle(arc_markers()))
    assert np.array_equal(read(path, format="deform").markers, arc_markers())
    assert refusal(path) == (f"{path}: unknown recording suffix '.dat': use one of .pkl, .pickle, .npz, .csv "
                             "(or name the format)")
    assert refusal(path, format="bvh") == f"{path}: unknown recording format 'bvh': use one of csv, deform, npz"


def test_rate_and_held_given_replace_the_files(deform_file):
    rec = read(deform_file, rate=50.0, held=[(12, 11)])
    assert np.array_equal(rec.t, np.arange(4) / 50.0)
    assert (rec.rate, rec.held) == (50.0, ((12, 11),))


class _System:
    """Unpickling it would call os.system(command)."""

    def __init__(self, command):
        self.command = command

    def __reduce__(self):
        return os.system, (self.command,)


class _Eval:
    """Unpickling it would call builtins.eval(expression)."""

    def __init__(self, expression):
        self.expression = expression

    def __reduce__(self):
        return builtins.eval, (self.expression,)


@pytest.mark.parametrize("hostile, asked", [(_System, f"{os.system.__module__}.system"), (_Eval, "builtins.eval")])
def test_a_pickle_that_would_call_a_function_is_refused_and_the_function_never_runs(tmp_path, hostile, asked):
    witness = tmp_path / "ran"
    code = f"touch {witness}" if hostile is _System else f"open({str(witness)!r}, 'w')"
    data = pickle.dumps([hostile(code)])
    opcodes = {op.name for op, _, _ in pickletools.genops(data)}
    assert {"STACK_GLOBAL", "REDUCE"} <= opcodes  # it is a real call: plain pickle.loads would run it
    path = tmp_path / "hostile.pkl"
    path.write_bytes(data)
    assert refusal(path) == (f"{path}: refused: the pickle asks for the global {asked}, which loading it would "
                             f"import and could call; {DEFORM_LAYOUT} and need no global")
    assert not witness.exists()


def test_a_pickled_persistent_id_is_refused(tmp_path):
    class Pickler(pickle.Pickler):
        def persistent_id(self, obj):
            return "frames" if obj == "outside" else None

    buffer = io.BytesIO()
    Pickler(buffer).dump(["outside"])
    path = tmp_path / "persistent.pkl"
    path.write_bytes(buffer.getvalue())
    assert refusal(path) == (f"{path}: refused: the pickle asks for the persistent object 'frames'; "
                             f"{DEFORM_LAYOUT} and hold none")


@pytest.mark.parametrize("cut, raised", [(0.5, "UnpicklingError: pickle data was truncated"),
                                         (0.0, "EOFError: Ran out of input")])
def test_a_truncated_pickle_is_refused_naming_the_file(tmp_path, cut, raised):
    data = deform_pickle(arc_markers())
    path = tmp_path / "cut.pkl"
    path.write_bytes(data[:int(len(data) * cut)])
    assert refusal(path) == (f"{path}: not a complete pickle ({raised}): the file is truncated or not a "
                             f"DEFORM recording; {DEFORM_LAYOUT}")


def test_nan_markers_in_a_deform_file_are_named_by_frame_and_marker(tmp_path):
    markers = arc_markers()
    markers[1, 7, 2] = np.nan
    path = tmp_path / "nan.pkl"
    path.write_bytes(deform_pickle(markers))
    assert refusal(path) == (f"{path}: marker 7 of frame 1 is not finite ({markers[1, 7].tolist()}); 1 marker "
                             "positions are (fill or drop those frames)")


def test_a_wrong_marker_count_for_the_held_pairs_is_refused(tmp_path):
    path = tmp_path / "dlo2.pkl"
    path.write_bytes(deform_pickle(arc_markers(count=12)))
    assert refusal(path, held=((0, 1), (12, 11))) == (
        f"{path}: held marker 12 is out of range: there are 12 markers (0..11); held pairs ((0, 1), (12, 11))")
    assert read(path).held == ((0, 1), (11, 10))


def test_too_few_markers_for_the_default_ends_are_refused(tmp_path):
    path = tmp_path / "three.pkl"
    path.write_bytes(deform_pickle(arc_markers(count=3)))
    assert refusal(path) == (f"{path}: 3 markers: the default held ends (the first two and the last two markers) "
                             "need at least 4; name the held pairs")


def test_frames_nested_in_the_wrong_order_are_refused(tmp_path):
    path = tmp_path / "transposed.pkl"
    path.write_bytes(pickle.dumps(arc_markers().tolist()))  # frames x markers x coordinates
    assert refusal(path) == f"{path}: {DEFORM_LAYOUT}; this one is nested as (4, 13, 3)"


@pytest.mark.parametrize("frames, said", [
    ([[[0.0, 1.0], [0.0]]], "this one has lists of unequal lengths"),
    ([[["0.1", "0.2"]]], "(numbers); this one holds <U3 elements"),
    ({"frames": []}, "(numbers); this one holds dict"),
])
def test_a_pickle_of_something_else_than_numbers_in_nested_lists_is_refused(tmp_path, frames, said):
    path = tmp_path / "other.pkl"
    path.write_bytes(pickle.dumps(frames))
    assert refusal(path) == f"{path}: {DEFORM_LAYOUT}{' ' if said.startswith('(') else '; '}{said}"


def test_a_missing_file_is_named(tmp_path):
    assert refusal(tmp_path / "none.pkl") == f"{tmp_path / 'none.pkl'}: cannot read it: No such file or directory"


def _same(a: Recording, b: Recording) -> bool:
    return (np.array_equal(a.t, b.t) and np.array_equal(a.markers, b.markers) and a.held == b.held
            and a.rate == b.rate)


def test_an_npz_round_trip_gives_the_same_recording(deform_file, tmp_path):
    rec = read(deform_file, held=((0, 1), (12, 10)))
    write(rec, tmp_path / "rope.npz")
    assert _same(read(tmp_path / "rope.npz"), rec)
    loose = Recording(t=rec.t, markers=rec.markers, held=(), rate=None, source="no held ends")
    write(loose, tmp_path / "loose.npz")
    assert _same(read(tmp_path / "loose.npz"), loose)


def test_a_csv_round_trip_gives_the_same_recording_with_its_rate_given(tmp_path):
    rng = np.random.default_rng(3)
    rec = Recording(t=np.arange(5) / 120.0, markers=rng.normal(size=(5, 6, 3)), held=((0, 1), (5, 4)), rate=120.0,
                    source="random")
    write(rec, tmp_path / "rope.csv")
    assert (tmp_path / "rope.csv").read_text().splitlines()[0] == ",".join(
        ["t"] + [f"m{i}{a}" for i in range(6) for a in "xyz"])
    assert _same(read(tmp_path / "rope.csv", rate=120.0), rec)
    assert read(tmp_path / "rope.csv").rate is None


def test_a_deform_recording_is_not_written_back_as_a_pickle(deform_file, tmp_path):
    with pytest.raises(RecordingError) as info:
        write(read(deform_file), tmp_path / "copy.pkl")
    assert str(info.value) == f"{tmp_path / 'copy.pkl'}: recordings are written as .npz or .csv, not as deform files"


def test_an_npz_with_a_rate_and_no_times_is_sampled_at_its_rate(tmp_path):
    np.savez(tmp_path / "r.npz", markers=arc_markers(), rate=25.0)
    rec = read(tmp_path / "r.npz")
    assert np.array_equal(rec.t, np.arange(4) / 25.0) and rec.rate == 25.0 and rec.held == ((0, 1), (12, 11))


@pytest.mark.parametrize("arrays, said", [
    ({"markers": arc_markers()},
     "an .npz recording needs t (seconds) or rate (Hz): it has neither"),
    ({"markers": arc_markers(), "rate": 100.0, "fps": 100.0},
     "an .npz recording holds markers and optionally t, rate, held; this one has fps, markers, rate"),
    ({"markers": arc_markers(), "rate": [100.0, 100.0]},
     "rate must be a single number (Hz), got an array of shape (2,)"),
    ({"markers": arc_markers(), "rate": 100.0, "held": [0, 1]},
     "held must be (K, 2) marker indices, (outer, inner) per end, got shape (2,)"),
    ({"markers": arc_markers(), "rate": 100.0, "held": [[0.0, 1.0]]},
     "the array held holds float64 values, not integers"),
    ({"markers": arc_markers().astype(str), "rate": 100.0}, "the array markers holds <U32 values, not numbers"),
])
def test_an_npz_recording_of_the_wrong_arrays_is_refused(tmp_path, arrays, said):
    np.savez(tmp_path / "r.npz", **arrays)
    assert refusal(tmp_path / "r.npz") == f"{tmp_path / 'r.npz'}: {said}"


def test_an_npz_of_pickled_objects_or_truncated_is_refused(tmp_path):
    np.savez(tmp_path / "objects.npz", markers=np.array([None, 1.0], dtype=object))
    assert refusal(tmp_path / "objects.npz").startswith(f"{tmp_path / 'objects.npz'}: not a readable .npz of arrays (")
    np.savez(tmp_path / "whole.npz", markers=arc_markers(), rate=100.0)
    data = (tmp_path / "whole.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[:len(data) // 2])
    message = refusal(tmp_path / "cut.npz")
    assert message.startswith(f"{tmp_path / 'cut.npz'}: not a readable .npz of arrays (")
    assert message.endswith("): the file is truncated, not an .npz, or holds pickled objects")


@pytest.mark.parametrize("text, said", [
    ("time,m0x,m0y,m0z\n0,1,2,3\n", "the header row must be t,m0x,m0y,m0z,m1x,... (t, then x, y, z of each marker), "
                                    "got 'time,m0x,m0y,m0z'"),
    ("t,m0x,m0y,m0z\n", "a header and no frames: a recording needs at least 2 rows"),
    ("t,m0x,m0y,m0z\n0,1,2,3,4\n0.1,1,2,3,4\n", "rows of 5 numbers under a header of 4 columns"),
])
def test_a_csv_recording_that_does_not_match_its_columns_is_refused(tmp_path, text, said):
    (tmp_path / "r.csv").write_text(text)
    assert refusal(tmp_path / "r.csv") == f"{tmp_path / 'r.csv'}: {said}"


def test_a_csv_cell_that_is_not_a_number_is_named(tmp_path):
    (tmp_path / "r.csv").write_text("t,m0x,m0y,m0z\n0,1,2,3\n0.1,1,x,3\n")
    message = refusal(tmp_path / "r.csv")
    assert message.startswith(f"{tmp_path / 'r.csv'}: could not convert string 'x' to float64 at row 1, column 3")
    assert message.endswith("(line 1 is the header; 4 numbers a row)")


@pytest.mark.parametrize("held", [[(0,)], [(0, 1.0)], [(True, 1)], 3])
def test_held_pairs_given_that_are_not_index_pairs_are_refused(deform_file, held):
    assert refusal(deform_file, held=held) == (
        f"{deform_file}: held must be (outer, inner) pairs of marker indices, got {held!r}")
