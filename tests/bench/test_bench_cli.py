"""`deformbench bench`'s flags: --compare prints the change table or a one-line error naming the
file, --repeat and --budget refuse what is not a count or a duration, --only what is not a
section, and run() measures only the sections it is given (nothing is measured)."""

from __future__ import annotations

import pytest

from deformbench import bench, cli
from deformbench.bench.report import Row, to_json


def bench_json(path, samples):
    path.write_text(to_json([Row("1 s", "c", "us/step", samples, target="<= 1.05")], {"quick": True}))
    return str(path)


def test_compare_prints_the_change_of_each_row(tmp_path, capsys):
    before = bench_json(tmp_path / "before.json", ((100.0, 100.0), (110.0, 100.0), (120.0, 100.0)))
    after = bench_json(tmp_path / "after.json", ((50.0, 100.0), (55.0, 100.0), (60.0, 100.0)))
    assert cli.main(["bench", "--compare", before, after]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "| section | case | before | after | change | ranges overlap |", "|---|---|---|---|---|---|",
        "| 1 s | c | 1.1 (1 to 1.2, 3) | 0.55 (0.5 to 0.6, 3) | -50.0 % | no |"]


def test_compare_with_a_missing_file_is_a_one_line_error_naming_it(tmp_path, capsys):
    after = bench_json(tmp_path / "after.json", ((1.0, 1.0),))
    assert cli.main(["bench", "--compare", str(tmp_path / "gone.json"), after]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert err == (f"deformbench: error: {tmp_path / 'gone.json'}: no such file: write one with "
                   f"`deformbench bench --json {tmp_path / 'gone.json'}`\n")


@pytest.mark.parametrize(("flag", "value", "expected"), [("--repeat", "0", "expected a whole number >= 1, got '0'"),
                                                         ("--budget", "-1", "expected seconds >= 0, got '-1'"),
                                                         ("--budget", "soon", "expected seconds >= 0, got 'soon'")])
def test_effort_flags_refuse_bad_values(flag, value, expected, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", flag, value])
    assert exit_.value.code == 2
    assert f"argument {flag}: {expected}" in capsys.readouterr().err


def test_only_refuses_an_unknown_section_and_lists_them(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "--only", "physic"])
    assert exit_.value.code == 2
    assert ("argument --only: invalid choice: 'physic' (choose from 'physics', 'kinematic', 'render', 'sweep', "
            "'resolution', 'waiting', 'next')") in capsys.readouterr().err


def test_run_measures_only_the_sections_named_once_each_in_order(monkeypatch):
    called = []
    for name in bench.SECTIONS:
        monkeypatch.setitem(bench.SECTIONS, name, lambda effort, name=name: called.append(name) or [name])
    told = []
    rows = bench.run(bench.Effort(), progress=lambda i, total: told.append((i, total)),
                     only=["next", "physics", "next"])
    assert called == rows == ["next", "physics"]
    assert told == [(0, 2), (1, 2)]
    with pytest.raises(ValueError, match="unknown bench section 'gpu'; the sections are: physics, kinematic"):
        bench.run(bench.Effort(), only=["gpu"])
