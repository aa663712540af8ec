"""team.max_speed and safety.max_speed: one speed limit for every robot, or a list of N."""

from __future__ import annotations

import pytest

from deformbench import config
from deformbench.config import ConfigError
from tests.support import team_file, write

#: Four robots.
SQUARE_TEAM = team_file(sides=4)


@pytest.mark.parametrize(("sets", "value"), [
    (("team.max_speed=0.2",), 0.2),
    (("team.max_speed=[0.2, 0.15, 0.25, 0.18]",), [0.2, 0.15, 0.25, 0.18]),
    (("team.max_speed=[1, 2, 3, 4]",), [1.0, 2.0, 3.0, 4.0]),
], ids=["one", "one-per-robot", "integers"])
def test_team_max_speed_takes_one_limit_or_one_per_robot(tmp_path, sets, value):
    assert config.load(write(tmp_path, SQUARE_TEAM), sets).team.max_speed == value


def test_safety_max_speed_takes_one_limit_per_robot(tmp_path):
    cfg = config.load(write(tmp_path, SQUARE_TEAM), ["safety={max_speed: [0.5, 0.6, 0.7, 0.8]}"])
    assert cfg.safety.max_speed == [0.5, 0.6, 0.7, 0.8]


@pytest.mark.parametrize(("sets", "message"), [
    (("team.max_speed=[0.2, 0.15, 0.25]",),
     "team.max_speed: 3 speed limits for a team of 4 robots: give one speed limit, or one per robot "
     "(set by --set team.max_speed=[0.2, 0.15, 0.25])"),
    (("safety={max_speed: [0.5, 0.6, 0.7, 0.8, 0.9]}",),
     "safety.max_speed: 5 speed limits for a team of 4 robots: give one speed limit, or one per robot "
     "(set by --set safety={max_speed: [0.5, 0.6, 0.7, 0.8, 0.9]})"),
    (("team.max_speed=[0.2, 0.0, 0.25, 0.1]",), "team.max_speed[1]: must be > 0, got 0"),
    (("team.max_speed=[0.2, 0.1, -0.25, 0.1]",), "team.max_speed[2]: must be > 0, got -0.25"),
    (("team.max_speed=[0.2, 0.1, 2000, 0.1]",), "team.max_speed[2]: must be <= 1000, got 2000"),
    (("team.max_speed=[]",), "team.max_speed: needs at least 1 item, got 0"),
], ids=["team-too-few", "safety-too-many", "zero", "negative", "too-fast", "empty"])
def test_limits_that_are_not_one_or_n_in_range_are_refused_naming_the_key(tmp_path, sets, message):
    with pytest.raises(ConfigError) as info:
        config.load(write(tmp_path, SQUARE_TEAM), sets)
    assert message in str(info.value)
