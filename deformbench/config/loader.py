"""Reading an experiment: file -> YAML mapping -> overrides -> the simulator's validated model."""

from __future__ import annotations

import copy
import functools
import re
import stat
from collections.abc import Iterable, Mapping
from pathlib import Path

import yaml
from pydantic import ValidationError

from deformbench.config.errors import ConfigError, from_validation, located, show
from deformbench.config.models import SHORTENED_BY, SIMULATORS, Config
from deformbench.config.overrides import Override, apply
from deformbench.config.overrides import parse as parse_override
from deformbench.config.yamlio import Loader, describe
from deformbench.registry import did_you_mean

__all__ = ["load", "parse_overrides", "read", "scale_times", "validate"]


#: Largest experiment file read, bytes (the largest schema-valid files are a few MiB).
MAX_FILE_BYTES = 16 * 2**20


def read(path: str | Path) -> dict:
    """The raw mapping of a YAML experiment file; ConfigError for a missing, empty or bad file
    (not a regular file, too large, not text, YAML that is invalid or too big once expanded)."""
    path = Path(path)
    _check_file(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise located(str(path), (), f"not a text file (byte {exc.start} is not UTF-8)") from None
    except OSError as exc:
        raise located(str(path), (), f"cannot be read ({exc.strerror})") from None
    try:
        raw = copy.deepcopy(_parse(text))
    except yaml.YAMLError as exc:
        raise located(str(path), (), describe(exc)) from None
    if raw is None:
        raise located(str(path), (), "the file is empty: an experiment needs at least duration, dt "
                      "and team (deformbench schema lists every key)")
    if not isinstance(raw, dict):
        raise located(str(path), (), "the file must hold a mapping of keys (duration: ..., team: ...), "
                      f"got {type(raw).__name__} {show(raw)}")
    return raw


@functools.lru_cache(maxsize=64)
def _parse(text: str):
    """The YAML document of ``text`` (:class:`~deformbench.config.yamlio.Loader`), parsed once per
    text in a process: the same files are read again and again (every run of a sweep, every
    compare arm), and PyYAML's pure-Python loader takes milliseconds a file. Callers get a copy."""
    return yaml.load(text, Loader=Loader)


def _check_file(path: Path) -> None:
    """ConfigError unless ``path`` is a regular file small enough to be an experiment (a
    device such as /dev/zero or a pipe would be read forever)."""
    try:
        info = path.stat()
    except OSError as exc:
        problem = "no such file" if isinstance(exc, FileNotFoundError) else f"cannot be read ({exc.strerror})"
        raise located(str(path), (), problem) from None
    if stat.S_ISDIR(info.st_mode):
        raise located(str(path), (), "is a folder, not an experiment file")
    if not stat.S_ISREG(info.st_mode):
        raise located(str(path), (), "not a regular file (a device, pipe or socket): give an experiment "
                      "YAML file")
    if info.st_size > MAX_FILE_BYTES:
        raise located(str(path), (), f"{info.st_size / 2**20:.0f} MiB is too large for an experiment file "
                      f"(at most {MAX_FILE_BYTES // 2**20} MiB): is it the right file?")


def scale_times(raw: dict, factor: float) -> dict:
    """A copy of a raw experiment with its duration, phase end times (its own and its compare
    arms') and compare snapshot times multiplied by ``factor`` (a shorter or longer version of
    the same plan, e.g. for tests and benchmarks)."""

    def phases(items: list) -> list:
        return [{**p, "until": p["until"] * factor} if isinstance(p, dict) and "until" in p else p for p in items]

    out = {**raw, "duration": raw["duration"] * factor}
    if "phases" in raw:
        out["phases"] = phases(raw["phases"])
    compare = raw.get("compare")
    if isinstance(compare, dict):
        compare = {**compare}
        if isinstance(compare.get("snapshots"), list):
            compare["snapshots"] = [s * factor for s in compare["snapshots"]]
        if isinstance(compare.get("arms"), dict):
            compare["arms"] = {name: {**arm, "phases": phases(arm["phases"])}
                               if isinstance(arm, dict) and isinstance(arm.get("phases"), list) else arm
                               for name, arm in compare["arms"].items()}
        out["compare"] = compare
    return out


def parse_overrides(overrides: str | Override | Iterable[str | Override]) -> list[Override]:
    """The :class:`Override` s of ``overrides``: one ``key.path=value`` str or Override, or an
    iterable of them; ConfigError for anything else (a mapping, bytes, a number, ...)."""
    if isinstance(overrides, (str, Override)):
        overrides = [overrides]
    elif isinstance(overrides, (bytes, Mapping)) or not isinstance(overrides, Iterable):
        kind = type(overrides).__name__
        got = f"a {kind}" if isinstance(overrides, (bytes, Mapping)) else f"{kind} {show(overrides)}"
        raise ConfigError(f"overrides: expected a KEY=VALUE str or a list of them, as --set takes (e.g. "
                          f"['seed=3', 'duration=5']), got {got}")
    parsed = []
    for o in overrides:
        if not isinstance(o, (str, Override)):
            raise ConfigError(f"overrides: each override must be a KEY=VALUE str, as --set takes (e.g. "
                              f"'duration=5'), got {type(o).__name__} {show(o)}")
        parsed.append(o if isinstance(o, Override) else parse_override(o))
    return parsed


def validate(raw: dict, source: str = "<config>", overrides: Iterable[Override] = ()) -> Config:
    """Validate a raw mapping (after applying ``overrides``) with its simulator's model. An
    override of ``duration`` fits the phases into it (:attr:`Config.notes` says how)."""
    overrides = list(overrides)
    raw = apply(raw, overrides, source)
    simulator = raw.get("simulator", "kinematic")
    if not isinstance(simulator, str) or simulator not in SIMULATORS:
        known = ", ".join(SIMULATORS)
        hint = did_you_mean(simulator, SIMULATORS) if isinstance(simulator, str) else ""
        raise located(source, ("simulator",), f"unknown simulator {show(simulator)}{hint}; allowed: {known}")
    duration = [o for o in overrides if o.path == ("duration",)]
    context = {SHORTENED_BY: str(duration[-1])} if duration else None
    try:
        return SIMULATORS[simulator].model_validate(raw, context=context)
    except ValidationError as exc:
        raise from_validation(exc, source, {o.path: str(o) for o in overrides}) from None


def load(path: str | Path, overrides: str | Override | Iterable[str | Override] = (),
         seed: int | None = None) -> Config:
    """Load and validate an experiment file.

    Args:
        path: the YAML file. Its stem is the default ``name`` (made file-name safe).
        overrides: ``key.path=value`` expressions (the CLI's ``--set``) or parsed
            :class:`Override` s (which name their own option, e.g. ``--grid``), applied in order;
            a single str is one expression.
        seed: replaces ``seed`` when given (the CLI's ``--seed``): a Python or NumPy integer.

    Raises ConfigError with a one-line message naming the file and the key path.
    """
    parsed = parse_overrides(overrides)
    if seed is not None:
        parsed.append(Override(str(seed), ("seed",), seed, option="--seed"))
    raw = read(path)
    stem = re.sub(r"[^A-Za-z0-9_.-]", "-", Path(path).stem).lstrip("-_.") or "experiment"
    raw.setdefault("name", stem)
    return validate(raw, str(path), parsed)
