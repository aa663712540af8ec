"""The rows of deformbench bench on synthetic samples: their statistics, the met rule, the table,
placeholder rows, the JSON round trip and --compare (no timing is measured or asserted here)."""

from __future__ import annotations

import json

import pytest

from deformbench.bench import machine
from deformbench.bench.report import BenchFileError, Row, compare, format_table, read, summary_table, to_json
from deformbench.bench.stats import Spread

# ratios 1.0, 1.2, 1.1, 0.9, 1.3: median 1.1, range 0.9 to 1.3
PAIRS = ((100.0, 100.0), (120.0, 100.0), (110.0, 100.0), (90.0, 100.0), (130.0, 100.0))


def row(samples=PAIRS, **kwargs) -> Row:
    return Row(**({"section": "1 s", "case": "c", "unit": "us/step", "samples": samples} | kwargs))


def table_cells(r: Row) -> list[str]:
    return [c.strip() for c in format_table([r]).splitlines()[2].strip("|").split("|")]


def test_a_row_reports_the_median_ratio_of_its_pairs_with_its_range():
    r = row()
    assert r.ratio == Spread(1.1, 0.9, 1.3, 5)
    assert r.value == Spread(110.0, 90.0, 130.0, 5) and r.reference == Spread(100.0, 100.0, 100.0, 5)


def test_an_inverse_row_divides_reference_by_subject():
    assert row(((50.0, 100.0), (25.0, 100.0), (100.0, 100.0)), inverse=True).ratio == Spread(2.0, 1.0, 4.0, 3)


def test_a_row_without_reference_judges_its_value():
    r = row(((0.8,), (1.4,), (0.9,)), unit="s", target="<= 1")
    assert r.ratio is None and r.judged == Spread(0.9, 0.8, 1.4, 3)
    assert r.met is True and r.straddles is True


def test_met_follows_the_median_and_straddles_says_the_range_crosses():
    assert (row(target="<= 1.15").met, row(target="<= 1.15").straddles) == (True, True)
    assert (row(target="<= 1.05").met, row(target="<= 1.05").straddles) == (False, True)
    assert (row(target="<= 1.5").met, row(target="<= 1.5").straddles) == (True, False)
    assert (row().met, row().straddles) == (None, None)


def test_the_table_shows_median_range_pairs_and_a_straddled_target():
    assert table_cells(row(target="<= 1.05")) == ["1 s", "c", "110", "us/step", "100", "1.1", "0.9 to 1.3", "5",
                                                  "<= 1.05", "NO, range straddles it", ""]


def test_a_placeholder_row_says_not_yet_measured_and_shows_no_number():
    r = Row("7 next", "decoupled law", "us/step", issue=22)
    assert (r.value, r.ratio, r.met, r.straddles) == (None, None, None, None)
    assert table_cells(r) == ["7 next", "decoupled law", "not yet measured (issue 22)", "us/step", "", "", "", "", "",
                              "", ""]
    assert summary_table([r, row(target="<= 1.05")]).splitlines()[2:] == [
        "| c (ratio) | 1.1 | 0.9 to 1.3 | 5 | <= 1.05 | NO, range straddles it |"]


def test_a_row_that_could_not_be_measured_says_so_and_is_left_out_of_the_summary():
    skipped = Row("3 rendering", "video", "frames/s", target=">= 0.9", note="no OpenGL")
    assert table_cells(skipped)[2:] == ["not measured", "frames/s", "", "", "", "", ">= 0.9", "", "no OpenGL"]
    assert summary_table([skipped]).splitlines()[2:] == []


def write(path, rows, meta=None):
    path.write_text(to_json(rows, meta or {"quick": True}))
    return path


def test_the_json_keeps_every_sample_and_reads_back_the_same_rows(tmp_path):
    rows = [row(target="<= 1.05"), Row("7 next", "msm", "us/step", issue=22)]
    path = write(tmp_path / "b.json", rows, {"quick": False, "commit": None})
    doc = json.loads(path.read_text())
    assert doc["rows"][0]["samples"] == [list(p) for p in PAIRS]
    assert doc["rows"][0]["ratio_stats"] == {"median": 1.1, "low": 0.9, "high": 1.3, "n": 5}
    assert doc["rows"][0]["met"] is False and doc["rows"][0]["straddles"] is True
    assert read(path) == ({"quick": False, "commit": None}, rows)


def test_compare_gives_each_rows_change_and_whether_the_ranges_overlap(tmp_path):
    faster = ((100.0, 100.0), (80.0, 100.0), (90.0, 100.0))  # median 0.9, 0.8 to 1.0: overlaps 0.9 to 1.3
    much = ((50.0, 100.0), (55.0, 100.0), (60.0, 100.0))  # median 0.55, 0.5 to 0.6: does not
    before = write(tmp_path / "before.json", [row(), row(case="d"), Row("7", "p", "s", issue=23)])
    after = write(tmp_path / "after.json", [row(faster), row(much, case="d"), Row("7", "p", "s", issue=23)])
    assert compare(before, after).splitlines()[2:] == [
        "| 1 s | c | 1.1 (0.9 to 1.3, 5) | 0.9 (0.8 to 1, 3) | -18.2 % | yes |",
        "| 1 s | d | 1.1 (0.9 to 1.3, 5) | 0.55 (0.5 to 0.6, 3) | -50.0 % | no |",
        "| 7 | p | not yet measured (issue 23) | not yet measured (issue 23) |  |  |"]


def test_compare_takes_the_rows_both_files_hold_and_counts_the_others(tmp_path):
    before = write(tmp_path / "before.json", [row(), row(case="old")])
    after = write(tmp_path / "after.json", [row(), row(case="new"), row(case="newer")])
    lines = compare(before, after).splitlines()
    assert lines[2:] == ["| 1 s | c | 1.1 (0.9 to 1.3, 5) | 1.1 (0.9 to 1.3, 5) | +0.0 % | yes |", "",
                         f"Rows not compared: 1 only in {before}; 2 only in {after}."]


def test_compare_refuses_files_that_share_no_row(tmp_path):
    before = write(tmp_path / "before.json", [row(case="old")])
    after = write(tmp_path / "after.json", [row(case="new")])
    with pytest.raises(BenchFileError, match=r"before.json and .*after.json share no row: compare two runs"):
        compare(before, after)


def test_compare_names_a_missing_file(tmp_path):
    with pytest.raises(BenchFileError, match=r"missing.json: no such file: write one with `deformbench bench --json"):
        compare(tmp_path / "missing.json", write(tmp_path / "after.json", [row()]))


def test_compare_names_a_file_that_is_not_json(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(BenchFileError, match=r"bad.json: not JSON \(Expecting property name enclosed in double "
                                             r"quotes at line 1\)"):
        compare(write(tmp_path / "before.json", [row()]), bad)


def test_compare_names_a_json_that_is_not_a_bench(tmp_path):
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"results": []}))
    with pytest.raises(BenchFileError, match=r"other.json: not a bench JSON of this version \(its rows: 'rows'\)"):
        compare(other, write(tmp_path / "after.json", [row()]))


def test_compare_names_a_bench_json_of_an_older_version(tmp_path):
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"quick": False, "rows": [{"section": "1", "case": "c", "value": 1.0, "unit": "s"}]}))
    with pytest.raises(BenchFileError, match=r"old.json: not a bench JSON of this version \(its rows: 'samples'\)"):
        compare(old, write(tmp_path / "after.json", [row()]))


def test_the_commit_is_none_outside_a_git_checkout(tmp_path):
    assert machine.commit(tmp_path) is None


def test_the_cpu_model_comes_from_cpuinfo(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Some CPU 9000 \nprocessor\t: 1\nmodel name\t: Some CPU 9000\n")
    assert machine.cpu_model(info) == "Some CPU 9000"


def test_a_median_past_the_physical_bound_is_flagged_as_noise_or_error():
    assert row(bound=">= 1").past_bound == ""
    noise = row(((95.0, 100.0), (90.0, 100.0), (105.0, 100.0)), bound=">= 1")  # median 0.95, up to 1.05
    assert noise.past_bound == "median past its physical bound >= 1, within the range: noise"
    error = row(((80.0, 100.0), (90.0, 100.0)), bound=">= 1", note="n")
    assert error.past_bound == "the whole range past its physical bound >= 1: a measurement error"
    assert table_cells(error)[-1] == "the whole range past its physical bound >= 1: a measurement error; n"


def test_no_target_is_met_by_a_median_past_the_physical_bound():
    r = row(((150.0, 100.0), (50.0, 100.0), (250.0, 100.0)), inverse=True, bound="<= 1", target=">= 0.3")
    assert r.ratio == Spread(100.0 / 150.0, 0.4, 2.0, 3)
    assert (r.met, r.past_bound) == (True, "")
    past = row(((50.0, 100.0), (40.0, 100.0), (150.0, 100.0)), inverse=True, bound="<= 1", target=">= 0.3")
    assert past.ratio == Spread(2.0, 100.0 / 150.0, 2.5, 3)
    assert past.met is False and past.past_bound == "median past its physical bound <= 1, within the range: noise"


def test_compare_prints_the_machines_yardstick_of_both_runs(tmp_path):
    def meta(speed):
        return {"quick": False, "machine": {"cpu": "x", "cores": 2, "yardstick_start": speed}}

    before = write(tmp_path / "before.json", [row()], meta(0.2))
    after = write(tmp_path / "after.json", [row()], meta(0.25))
    assert compare(before, after).splitlines()[-2:] == [
        "", "The machine's yardstick (bench.machine.yardstick, at each run's start): 0.2 s before, 0.25 s after "
            "(+25.0 %): a row in seconds moves with it, a ratio much less."]
    older = write(tmp_path / "older.json", [row()], {"quick": False, "machine": {"cpu": "x"}})  # before yardsticks
    assert "yardstick" not in compare(older, after)
    odd = write(tmp_path / "odd.json", [row()], {"quick": False, "machine": "a text"})
    assert "yardstick" not in compare(odd, after)


def test_the_yardstick_is_the_median_of_three_timed_loops(monkeypatch):
    clock = iter([0.0, 3.0, 10.0, 11.0, 20.0, 22.0])  # loops of 3, 1 and 2 s
    monkeypatch.setattr(machine.time, "perf_counter", lambda: next(clock))
    assert machine.yardstick() == 2.0
    assert machine.YARDSTICK_ADDITIONS == 2_000_000


def test_the_machine_records_load_and_yardstick_at_the_start_and_the_end(monkeypatch):
    monkeypatch.setattr(machine, "yardstick", lambda: 0.31)
    m = machine.machine(0.5, 0.3)
    assert (m["load_start"], m["yardstick_start"], m["yardstick_end"]) == (0.5, 0.3, 0.31)
    assert isinstance(m["load_end"], float) and m["cores"] >= 1
