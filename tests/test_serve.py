"""``bgtui serve``: the app in a browser, through textual-serve, driven as the page drives it.

A real server process on a free port: its page over HTTP, then the page's websocket (the JSON
messages textual.js sends, the terminal bytes it receives), then a signal to stop it all.
"""

import asyncio
import contextlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import aiohttp
import psutil
import pytest

from bgtui.cli import main
from bgtui.exits import Exit

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "maps" / "paper_fig2.map"
START = 30.0  # seconds a server (or an app) under a loaded CI machine may take to start


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def env(tmp_path: Path) -> dict:
    # the served apps remember queries and themes: keep them out of the user's config
    return {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config")}


@contextlib.contextmanager
def serving(tmp_path: Path, *argv: str, cwd: Path | None = None):
    """``bgtui serve *argv`` on a free port, listening; yields (process, port, apps). On the
    way out, whatever the test did, the server, its children and the apps the test put in
    ``apps`` (which may have outlived it) are killed."""
    port = free_port()
    err = open(tmp_path / "serve.err", "w+")
    out = open(tmp_path / "serve.out", "w+")
    proc = subprocess.Popen([sys.executable, "-m", "bgtui", "serve", *argv, "--port", str(port)],
                            stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                            env=env(tmp_path), cwd=cwd or tmp_path)
    apps: list[psutil.Process] = []
    try:
        deadline = time.monotonic() + START
        while True:
            assert proc.poll() is None, f"the server ended: {(tmp_path / 'serve.err').read_text()}"
            assert time.monotonic() < deadline, "the server did not listen"
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 1):
                break
            time.sleep(0.05)
        yield proc, port, apps
    finally:
        with contextlib.suppress(psutil.NoSuchProcess):
            apps += psutil.Process(proc.pid).children(recursive=True)
        proc.kill()
        for app in apps:
            with contextlib.suppress(psutil.NoSuchProcess):
                app.kill()
        proc.wait(10)
        err.close()
        out.close()


def text_of(terminal: bytes) -> str:
    """What a terminal shows of these bytes, near enough to look for words: escapes removed."""
    return re.sub(r"\x1b(\[[0-9;?$<>=]*[ -/]*[@-~]|\][^\x07\x1b]*(\x07|\x1b\\)|[()][0-9A-B])",
                  "", terminal.decode("utf-8", "replace"))


async def read_until(ws: aiohttp.ClientWebSocketResponse, done, seconds: float,
                     ended: bool = False) -> bytes:
    """The terminal output received until ``done(output)`` holds, or with ``ended`` until the
    server closes the session; fails after ``seconds``."""
    got = b""
    deadline = time.monotonic() + seconds
    while not done(got):
        left = deadline - time.monotonic()
        assert left > 0, f"not seen in {seconds} s; the screen so far: {text_of(got)[-2000:]!r}"
        try:  # receive(timeout=) starts over at each ping the server sends: not a deadline
            msg = await asyncio.wait_for(ws.receive(), left)
        except asyncio.TimeoutError:
            continue
        if ended and msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED):
            return got
        assert msg.type == aiohttp.WSMsgType.BINARY, f"the session ended: {msg}"
        got += msg.data
    return got


def test_the_page_and_its_websocket_serve_the_app_and_sigterm_ends_every_app(tmp_path):
    # the map as the issue gives it, relative to the working folder
    with serving(tmp_path, "maps/paper_fig2.map", cwd=ROOT) as (proc, port, apps):
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as r:
            assert r.status == 200
            page = r.read().decode()
        # textual-serve's page (xterm.js under textual.js), titled with the app and its map
        assert f'src="http://127.0.0.1:{port}/static/js/textual.js"' in page
        assert "<div>bgtui paper_fig2.map</div>" in page
        ws_url = re.search(r'data-session-websocket-url="([^"]+)"', page).group(1)
        assert ws_url == f"ws://127.0.0.1:{port}/ws"
        # through a tunnel or by another address, the page's URLs are the ones the browser used
        for host in ("localhost:9000", "192.0.2.7:8000", "[::1]:9000"):
            ask = urllib.request.Request(f"http://127.0.0.1:{port}/", headers={"Host": host})
            with urllib.request.urlopen(ask, timeout=10) as r:
                assert f'data-session-websocket-url="ws://{host}/ws"' in r.read().decode()
        # a name the server does not know is refused: DNS rebinding makes a hostile site's
        # name resolve here, and its page would then be "the same site" as the app's
        ask = urllib.request.Request(f"http://127.0.0.1:{port}/",
                                     headers={"Host": f"rebound.example:{port}"})
        with pytest.raises(urllib.error.HTTPError) as refused_page:
            urllib.request.urlopen(ask, timeout=10)
        assert refused_page.value.code == 403

        async def browse() -> None:
            async with aiohttp.ClientSession() as http:
                # a page from another site may not open the session
                with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
                    await http.ws_connect(ws_url, origin="http://elsewhere.example")
                assert refused.value.status == 403
                with pytest.raises(aiohttp.WSServerHandshakeError) as rebound:
                    await http.ws_connect(ws_url, origin=f"http://rebound.example:{port}",
                                          headers={"Host": f"rebound.example:{port}"})
                assert rebound.value.status == 403
                assert psutil.Process(proc.pid).children() == []

                # as textual.js connects: the page's origin, the terminal's size in the URL
                async with http.ws_connect(f"{ws_url}?width=80&height=24",
                                           origin=f"http://127.0.0.1:{port}") as ws:
                    first = await read_until(
                        ws, lambda b: b"paper_fig2.map" in b and b"\x1b[24;1H" in b, START)
                    assert b"\x1b[25;" not in first  # drawn at the size the page asked
                    apps.extend(psutil.Process(proc.pid).children(recursive=True))
                    # the app on the same map as `bgtui maps/paper_fig2.map`, wherever it runs
                    assert [a.cmdline() for a in apps] == [
                        [sys.executable, "-m", "bgtui", str(PAPER)]]

                    # the browser window grows: the app redraws at the new size
                    await ws.send_str(json.dumps(["resize", {"width": 132, "height": 43}]))
                    grown = await read_until(ws, lambda b: b"\x1b[43;1H" in b, START)
                    shown = text_of(grown)
                    for word in ("paper_fig2.map", "Settings", "Result", "population"):
                        assert word in shown

                    # the server stops: the app quits, and the page is told the session ended
                    proc.send_signal(signal.SIGTERM)
                    await read_until(ws, lambda b: False, 15, ended=True)

        asyncio.run(browse())
        assert proc.wait(15) == Exit.TERMINATED
        assert psutil.wait_procs(apps, timeout=5)[1] == []  # no app outlives the server
        err = (tmp_path / "serve.err").read_text()
        assert f"bgtui: serving paper_fig2.map on http://127.0.0.1:{port}/" in err
        assert err.rstrip().endswith("bgtui: interrupted by SIGTERM")
        assert "Traceback" not in err


def test_an_app_that_cannot_start_ends_its_session(tmp_path):
    """The map goes away after the server checked it: the session's app refuses it (exit 3)
    and the page is told the session ended, rather than waiting on a blank terminal."""
    shutil.copy(PAPER, tmp_path / "gone.map")
    with serving(tmp_path, str(tmp_path / "gone.map")) as (proc, port, _):
        (tmp_path / "gone.map").unlink()

        async def browse() -> None:
            async with aiohttp.ClientSession() as http:
                async with http.ws_connect(f"ws://127.0.0.1:{port}/ws") as ws:
                    await read_until(ws, lambda b: False, START, ended=True)

        asyncio.run(browse())
        assert proc.poll() is None  # the server goes on, for the next session
        assert psutil.Process(proc.pid).children() == []
        # the app's own error reaches the server's stderr; stdout stays empty
        assert "gone.map: cannot read: no such file" in (tmp_path / "serve.err").read_text()
        assert (tmp_path / "serve.out").read_text() == ""


def test_a_malformed_request_is_one_log_line_and_the_server_goes_on(tmp_path):
    """A 100 kB URL is answered 400, and the server's log says so in one line: it was a Rich
    traceback of ~60 lines with its local variables, the request's bytes among them."""
    with serving(tmp_path) as (proc, port, _):
        with socket.create_connection(("127.0.0.1", port), 5) as sock:
            sock.sendall(b"GET /" + b"a" * 100_000 + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            assert sock.recv(64).split(b" ")[1] == b"400"
        with socket.create_connection(("127.0.0.1", port), 5) as sock:
            sock.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            assert sock.recv(64).split(b" ")[1] == b"200"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(15) == 128 + signal.SIGTERM
    log = (tmp_path / "serve.err").read_text()
    assert "Traceback" not in log and "aaaaaaaa" not in log
    assert " ".join(log.split()).count("refused a malformed request (400): Got more than") == 1


def test_ctrl_c_stops_the_server_with_130(tmp_path):
    with serving(tmp_path) as (proc, _, _):
        proc.send_signal(signal.SIGINT)
        assert proc.wait(15) == Exit.INTERRUPTED
    assert (tmp_path / "serve.err").read_text().rstrip().endswith("bgtui: interrupted")


def test_without_the_extra_it_says_what_to_install():
    code = ("import sys; sys.modules['textual_serve'] = None  # as if not installed\n"
            "from bgtui.cli import main; raise SystemExit(main(sys.argv[1:]))")
    p = subprocess.run([sys.executable, "-c", code, "serve", str(PAPER)], capture_output=True,
                       text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert p.returncode == Exit.USAGE and p.stdout == ""
    assert p.stderr == "bgtui: error: bgtui serve needs textual-serve: pip install 'bgtui[serve]'\n"


def test_a_port_in_use_is_one_line(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        p = subprocess.run([sys.executable, "-m", "bgtui", "serve", "--port", str(port)],
                           capture_output=True, text=True, timeout=60, env=env(tmp_path),
                           stdin=subprocess.DEVNULL)
    assert p.returncode == Exit.USAGE and p.stdout == ""
    assert p.stderr == (f"bgtui: error: cannot listen on 127.0.0.1:{port}: the port is in use "
                        f"(choose another with --port)\n")


def test_a_host_it_cannot_listen_on_is_one_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "bgtui", "serve", "--host", "nosuch.invalid",
                        "--port", str(free_port())], capture_output=True, text=True,
                       timeout=60, env=env(tmp_path), stdin=subprocess.DEVNULL)
    assert p.returncode == Exit.USAGE and p.stdout == ""
    assert p.stderr.startswith("bgtui: error: cannot listen on nosuch.invalid:")
    assert p.stderr.count("\n") == 1


@pytest.mark.parametrize("argv, code, message", [
    (["--port", "0"], Exit.USAGE, "--port must be in 1..65535, got 0"),
    (["--port", "65536"], Exit.USAGE, "--port must be in 1..65535, got 65536"),
    (["--port", "http"], Exit.USAGE, "--port must be an integer, got 'http'"),
    (["--host", ""], Exit.USAGE, "--host must be a host name or an address, got ''"),
    (["--host", "a b"], Exit.USAGE, "--host must be a host name or an address, got 'a b'"),
    (["--batch"], Exit.USAGE, "unrecognized arguments: --batch"),
    (["nosuch.map"], Exit.INPUT, "nosuch.map: cannot read: no such file"),
    (["/dev/zero"], Exit.INPUT, "/dev/zero: cannot read: it is a character device"),
])
def test_bad_arguments_and_maps_are_refused_before_serving(capsys, argv, code, message):
    assert main(["serve", *argv]) == code
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(f"bgtui: error: {message}") and err.count("\n") == 1


def test_a_log_line_shows_a_requests_text_as_it_is():
    """A refused request's Host is the remote side's text: its bidi override and C1 CSI went
    to the terminal raw in the log line (aiohttp itself refuses C0 controls there)."""
    import logging

    from bgtui.serve import _printable_record

    record = logging.LogRecord("bgtui.serve", logging.WARNING, __file__, 1,
                               "refused a request for host %s", ("evil\u202eab\x9b2J",), None)
    assert _printable_record(record)
    assert record.getMessage() == "refused a request for host evil\\u202eab\\x9b2J"
