"""``mi20 assign`` refuses what no estimator should be asked: a pose off the field is one
line and exit 2, before anything is sent."""

from pathlib import Path

from mi20.services.cli import main

SYSTEM = Path(__file__).parents[2] / "configs" / "system.toml"


def test_a_pose_off_the_field_is_refused_in_one_line_before_it_is_sent(capsys):
    """(5, 5) on the 2.2 x 1.8 m field: refused as the start rules refuse it, without
    waiting for an estimator (none runs here: sent, it would wait 5 s and exit 1)."""
    assert main(["assign", "--config", str(SYSTEM), "--set", "2", "5", "5", "0"]) == 2
    err = capsys.readouterr().err
    assert err == ("mi20 assign: --set 2: x = 5 m is off the 2.2 x 1.8 m field (a robot's "
                   "centre heading 0 rad stays within ±1.0625 m, its goals aside)\n")


def test_the_second_of_two_poses_is_named_when_it_is_the_one_off(capsys):
    args = ["--set", "1", "0.2", "0.1", "0", "--set", "3", "0.2", "-0.95", "1.5"]
    assert main(["assign", "--config", str(SYSTEM), *args]) == 2
    assert capsys.readouterr().err.startswith("mi20 assign: --set 3: y = -0.95 m is off the")
