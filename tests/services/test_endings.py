"""How mi20 launch words a module's end: the signal or exit code, and the module's own last
line, quoted (a compile notice is no reason, so it is never called 'its message')."""

import asyncio

from mi20.services.system.supervisor import _pass_errors, ending


def test_an_end_is_named_by_its_signal_or_code_and_its_last_words():
    assert ending(-9, None) == "killed by SIGKILL, with no message"
    assert ending(1, "mi20 rf: the radio port never opened") == \
        "exit code 1; its last words: mi20 rf: the radio port never opened"
    notice = "mi20: compiled kernels ready (took 61 s)"
    assert ending(-9, notice) == f"killed by SIGKILL; its last words: {notice}"
    assert ending(-77, None) == "killed by signal 77, with no message"


def test_the_last_non_blank_line_of_a_module_s_standard_error_is_kept(capsys):
    async def pass_on() -> dict[str, str]:
        stream = asyncio.StreamReader()
        stream.feed_data(b"mi20: compiling the kernels\nmi20 rf: it broke\n\n")
        stream.feed_eof()
        said: dict[str, str] = {}
        await _pass_errors("rf", stream, said)
        return said

    assert asyncio.run(pass_on()) == {"rf": "mi20 rf: it broke"}
    assert capsys.readouterr().err == "mi20: compiling the kernels\nmi20 rf: it broke\n\n"
