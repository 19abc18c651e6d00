"""What goes on a terminal: a file name's control characters are shown, never obeyed."""

import unicodedata

from hypothesis import given
from hypothesis import strategies as st

from bgtui.printable import masked, printable

BIDI = "\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069"


def unsafe(ch: str) -> bool:
    return unicodedata.category(ch) in ("Cc", "Cs") or ch in BIDI


def test_escapes_read_as_python_writes_them():
    assert printable("a\x1b[2Jb") == "a\\x1b[2Jb"
    assert printable("one\ntwo\r\tz\x7f\x9b") == "one\\ntwo\\r\\tz\\x7f\\x9b"
    assert printable("abc\u202efdp.map") == "abc\\u202efdp.map"
    assert printable("b\udcff.map") == "b\\udcff.map"          # a name that is not UTF-8
    assert printable("x\ny\x07", lines=True) == "x\ny\\x07"
    assert masked("a\x1b[2Jb\n") == "a\ufffd[2Jb\ufffd"


@given(st.text())
def test_nothing_unsafe_comes_out_and_safe_text_is_kept(text):
    shown = printable(text)
    assert not any(unsafe(ch) for ch in shown)
    assert "\n" not in shown
    if not any(unsafe(ch) for ch in text):
        assert shown == text
    # every character kept, each unsafe one as its escape: decoding the escapes gives it back
    # (a backslash of the text itself is not doubled, so only text without one decodes)
    if "\\" not in text:
        assert shown.encode("ascii", "backslashreplace").decode("unicode_escape") \
            .encode("utf-16", "surrogatepass").decode("utf-16", "surrogatepass") == text


@given(st.text())
def test_lines_keep_their_newlines_only(text):
    shown = printable(text, lines=True)
    assert shown.split("\n") == [printable(part) for part in text.split("\n")]


@given(st.text())
def test_masked_is_as_long_and_as_safe(text):
    shown = masked(text)
    assert len(shown) == len(text)
    assert not any(unsafe(ch) for ch in shown)
    assert all(a == b or (unsafe(a) and b == "\ufffd") for a, b in zip(text, shown))
