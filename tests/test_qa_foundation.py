"""Acceptance fixes to the foundation (issue 2): each test failed before its fix."""
from __future__ import annotations

import pytest

from schema.errors import WayframeError
from schema.pose import Pose
from wayframe.cli import main


@pytest.mark.parametrize("text", ["J2@nan", "J2@inf", "J2@-inf", "J2@1e400"])
def test_pose_parse_refuses_a_heading_that_is_not_finite(text: str) -> None:
    with pytest.raises(WayframeError, match="not a finite number of degrees"):
        Pose.parse(text)


def test_pose_refuses_a_nan_heading() -> None:
    with pytest.raises(WayframeError, match="not a finite number"):
        Pose("J2", float("nan"))


def test_map_show_with_a_nan_heading_is_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--pose", "J2@nan"]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == ["wayframe: error: pose 'J2@nan': heading 'nan' is not a finite number of degrees"]
