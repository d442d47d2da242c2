"""Fuzzing every decoder (a small count here; `mi20 fuzz` runs a million per target)."""

import json

from mi20.protocol import fuzzing, messages
from mi20.services.cli import main


def test_the_message_decoder_accepts_or_rejects_every_input():
    report = fuzzing.fuzz_messages(20_000, seed=1)
    assert report.crashes == 0, report.examples[:1]
    assert report.accepted + report.rejected == report.inputs == 20_000
    assert report.accepted > 0 and report.rejected > 0  # both ways were taken


def test_a_decoder_that_raises_anything_else_is_caught_with_its_input():
    def fragile(data: bytes):
        if len(data) % 7 == 0:
            raise TypeError("not a ProtocolError")
        return messages.decode(data)

    report = fuzzing.fuzz_messages(2_000, seed=1, decode=fragile)
    assert report.crashes > 0 and report.crashes + report.accepted + report.rejected == 2_000
    data, trace = report.examples[0]
    assert len(data) % 7 == 0 and "TypeError: not a ProtocolError" in trace
    assert len(report.examples) == fuzzing.KEPT_CRASHES


def test_the_radio_receiver_survives_any_stream_and_still_finds_frames():
    report = fuzzing.fuzz_radio(20_000, seed=1)
    assert report.crashes == 0, report.examples[:1]
    assert report.accepted > 0 and report.rejected > 0


def test_mi20_fuzz_feeds_every_decoder_and_a_running_vision_receiver(tmp_path, capsys):
    out = tmp_path / "fuzz.json"
    assert main(["fuzz", "--inputs", "3000", "--json", str(out)]) == 0
    rows = {r["target"]: r for r in json.loads(out.read_text())["rows"]}
    assert set(rows) == {"wire messages", "radio frames", "SSL-Vision packets",
                         "vision receiver"}
    for row in rows.values():
        assert row["inputs"] == 3000 and row["crashes"] == 0
    receiver = rows["vision receiver"]
    assert receiver["accepted"] + receiver["rejected"] == 3000  # every one counted
    # the decoder's stream for the same seed: each input taken or refused as decode() did
    assert receiver["accepted"] == rows["wire messages"]["accepted"]
    assert "Fuzzing" in capsys.readouterr().out


def test_a_stream_of_bad_messages_is_logged_sparsely_but_counted_whole():
    from mi20.services.links import worth_logging

    logged = [count for count in range(1, 3001) if worth_logging(count)]
    assert logged[:10] == [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    assert logged[9:19] == [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
    assert logged[-3:] == [1000, 2000, 3000] and len(logged) == 30


def test_ssl_vision_packets_are_taken_or_refused_never_crashing():
    report = fuzzing.fuzz_ssl_vision(20_000, seed=1)
    assert report.crashes == 0, report.examples[:1]
    assert report.accepted > 100 and report.rejected > 10_000
    assert report.accepted + report.rejected == report.inputs


def test_mi20_fuzz_counts_its_deliberate_inputs_without_warning_of_each(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", "fuzz", "--inputs", "300",
                           "--json", str(tmp_path / "fuzz.json")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stderr == ""  # no "dropped a bad message" for the inputs it sent to be bad
    rows = {r["target"]: r for r in json.loads((tmp_path / "fuzz.json").read_text())["rows"]}
    assert rows["vision receiver"]["rejected"] > 0  # the table still counts them
    assert done.stdout.startswith("Fuzzing: every input")  # no blank line of a bar before it
    assert "│ SSL-Vision packets │" in done.stdout  # piped: the names whole, on one line
