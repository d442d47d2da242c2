"""``mi20 demo``'s tables footnote only what they show."""

from mi20.services.cli import main


def test_the_off_table_footnotes_no_correction_and_the_full_one_does(capsys):
    assert main(["demo", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    full = out[out.index("collision correction 'full'"):out.index("collision correction 'off'")]
    off = out[out.index("collision correction 'off'"):out.index("Summary")]
    assert "*" in full and "* a collision was corrected this frame" in full
    assert "*" not in off and "corrected this frame" not in off
    assert "'off' corrects no collision: 'corr' is the prediction" in off
