"""``bgtui serve``: the app in a browser, through textual-serve (the ``bgtui[serve]`` extra).

textual-serve runs a web server whose page holds a terminal (xterm.js). Each browser tab that
opens the page connects a websocket to ``/ws``, and the server starts one app process for it,
``python -m bgtui MAP`` with Textual's web driver, relaying the app's output to the page and
the page's keys, mouse and size to the app. :class:`AppServer` is textual-serve's ``Server``
with what bgtui needs on top:

* the exit of the CLI: Ctrl+C, SIGTERM and SIGHUP stop it as they stop a batch (the CLI then
  exits 128 + the signal), and an address it cannot listen on is one line, not a traceback;
* every app it started has ended when it returns: each is asked to quit, and killed if it has
  not within :data:`GRACE` seconds;
* the page points its websocket and files at the address the browser used, so it works through
  ``--host 0.0.0.0`` or an SSH tunnel (textual-serve would name the address it listens on);
* a websocket opened by a page from another site is refused: any page a local browser shows
  could otherwise drive the app, which reads and writes files;
* a request that names the server by a host name it does not know is refused (DNS
  rebinding: a site whose name is made to resolve to this machine would otherwise be "the
  same site" as the page). Known: IP addresses, ``localhost``, this machine's name and the
  ``--host`` given;
* the apps' error output, which textual-serve prints, goes to the server's stderr: stdout
  stays empty.

This module imports textual-serve (and aiohttp) at the top; ``bgtui.cli`` imports it only for
``bgtui serve`` and turns its absence into the one-line hint to install the extra.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import ipaddress
import logging
import re
import signal
import socket
import sys
from urllib.parse import urlsplit

from aiohttp import web
from aiohttp.http_exceptions import BadHttpMessage
from aiohttp.web_runner import GracefulExit
from rich.console import Console
from textual_serve.app_service import AppService
from textual_serve.server import Server, log, to_int

from bgtui.exits import CliError, Exit
from bgtui.printable import printable
from bgtui.signals import Terminated

__all__ = ["GRACE", "AppServer"]

GRACE = 5.0  # seconds an app has to quit when its session or the server ends
_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                 if hasattr(signal, name))


def _one_line_for_bad_requests(record: logging.LogRecord) -> bool:
    """A log record of aiohttp's about a request it could not parse, without its traceback."""
    exc = record.exc_info[1] if record.exc_info else None
    if isinstance(exc, BadHttpMessage):
        reason = getattr(exc, "message", "") or type(exc).__name__
        # (not the request's bytes, which aiohttp's reason goes on to quote)
        reason = re.sub(r":\s*(bytearray\()?b['\"].*$", "", " ".join(str(reason).split()))[:200]
        record.msg, record.args = "refused a malformed request (400): %s", (reason,)
        record.exc_info, record.exc_text = None, None
        record.levelno, record.levelname = logging.WARNING, "WARNING"
    return True


def _printable_record(record: logging.LogRecord) -> bool:
    """A log record's message with its control characters and bidi marks escaped: a request's
    Host (or Referer, User-Agent) is the remote side's text, and went to the terminal raw."""
    record.msg, record.args = printable(record.getMessage()), None
    return True


class AppServer(Server):
    """Serve ``command`` (a shell command line) on ``host``:``port`` until a signal stops it."""

    def __init__(self, command: str, *, host: str, port: int, title: str, label: str) -> None:
        super().__init__(command, host=host, port=port, title=title)
        self.label = label  # what is served, for the one line said once it listens
        self.console = Console(stderr=True)  # textual-serve's log; stdout stays empty
        self.signum: int | None = None
        self._sessions: dict[AppService, web.WebSocketResponse] = {}
        self.names = {"localhost", socket.gethostname().lower(), host.lower().strip("[]")}

    def initialize_logging(self) -> None:
        """textual-serve's logging, and aiohttp's word on a malformed request (a 100 kB URL,
        a header too long: answered 400) is one line: it logged a Rich traceback of ~60
        lines with its local variables, the request's bytes among them."""
        super().initialize_logging()
        logging.getLogger("aiohttp.server").addFilter(_one_line_for_bad_requests)
        for handler in logging.getLogger().handlers:     # what a request says, shown as it is
            handler.addFilter(_printable_record)

    def run(self) -> None:
        """Serve until Ctrl+C (raises KeyboardInterrupt), SIGTERM or SIGHUP (raises
        :class:`~bgtui.signals.Terminated`); an address it cannot listen on is a CliError."""
        self.initialize_logging()
        loop = asyncio.new_event_loop()
        with contextlib.suppress(NotImplementedError):  # Windows: Ctrl+C still stops it
            for sig in _SIGNALS:
                loop.add_signal_handler(sig, self._stop, sig)
        try:
            with contextlib.redirect_stdout(sys.stderr):
                web.run_app(self._make_app(), host=self.host, port=self.port, loop=loop,
                            handle_signals=False, shutdown_timeout=GRACE,
                            print=self._listening)
        except (OSError, UnicodeError) as exc:  # UnicodeError: a host name too long for IDNA
            raise CliError(Exit.USAGE, self._cannot_listen(exc))
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        if self.signum is not None:
            raise Terminated(self.signum)

    def _stop(self, signum: int) -> None:
        if self.signum is not None:  # a second signal must not cut the clean-up short
            return
        self.signum = signum
        raise GracefulExit()  # a SystemExit: it leaves the loop, and run_app cleans up

    def _listening(self, *_: object) -> None:
        """aiohttp's "Running on" message, printed once the address is bound."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        where = (" (every interface: browse to this machine's address)"
                 if self.host in ("0.0.0.0", "::") else "")
        print(f"bgtui: serving {printable(self.label)} on http://{host}:{self.port}/{where}; "
              f"Ctrl+C stops it", file=sys.stderr, flush=True)

    def _cannot_listen(self, exc: BaseException) -> str:
        where = f"cannot listen on {self.host}:{self.port}"
        if isinstance(exc, OSError) and exc.errno == errno.EADDRINUSE:
            return f"{where}: the port is in use (choose another with --port)"
        if isinstance(exc, OSError) and exc.errno == errno.EACCES:
            return f"{where}: permission denied (ports below 1024 need privileges)"
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        # asyncio's "error while attempting to bind on address ('::1', 80): <the reason>"
        reason = re.sub(r"^error while attempting to bind on address .*?\): ", "", reason)
        return f"{where}: {' '.join(reason.split())}"

    async def on_startup(self, app: web.Application) -> None:
        """textual-serve prints its logo here, before the address is bound; bgtui prints one
        line once it is (:meth:`_listening`)."""

    async def on_shutdown(self, app: web.Application) -> None:
        """End every session: its app quits (or is killed), then its websocket closes."""
        await asyncio.gather(*(self._end(service, ws)
                               for service, ws in list(self._sessions.items())))

    def known_host(self, request: web.Request) -> bool:
        """Whether the request names this server by an address or a name it knows."""
        name = urlsplit(f"//{request.host}").hostname
        if not name:
            return False
        try:
            ipaddress.ip_address(name)
            return True
        except ValueError:
            return name in self.names or name.endswith(".localhost")

    def _refuse_unknown_host(self, request: web.Request) -> None:
        if not self.known_host(request):
            log.warning("refused a request for host %s", request.host)
            raise web.HTTPForbidden(text=f"bgtui serve does not answer to the name "
                                         f"{request.host!r}; use an address, localhost, or "
                                         f"the name given with --host")

    async def handle_index(self, request: web.Request) -> web.StreamResponse:
        self._refuse_unknown_host(request)
        # textual-serve builds the page's URLs from public_url, with no await in between, so
        # setting it per request cannot leak into another request's page
        self.public_url = f"{request.scheme}://{request.host}"
        return await super().handle_index(request)

    async def handle_websocket(self, request: web.Request) -> web.WebSocketResponse:
        """textual-serve's session (the same messages, the same AppService), with the origin
        checked and the session's app ended however the session ends. AppService keeps the
        app's process to itself (``_process``); bgtui waits on it and kills it if need be."""
        self._refuse_unknown_host(request)
        origin = request.headers.get("Origin")
        if origin is not None and urlsplit(origin).netloc.lower() != request.host.lower():
            log.warning("refused a websocket from a page of %s", origin)
            raise web.HTTPForbidden(text="a page from another site may not drive the app")
        websocket = web.WebSocketResponse(heartbeat=15)
        await websocket.prepare(request)
        service = AppService(self.command, write_bytes=websocket.send_bytes,
                             write_str=websocket.send_str, close=websocket.close,
                             download_manager=self.download_manager, debug=self.debug)
        self._sessions[service] = websocket
        pending: set[asyncio.Future] = set()
        try:
            await service.start(to_int(request.query.get("width", "80"), 80),
                                to_int(request.query.get("height", "24"), 24))
            # the session ends with the page, or with the app even if it never said goodbye
            # (it failed to start, or crashed): the page then says "Session ended"
            pending = {asyncio.ensure_future(self._process_messages(websocket, service)),
                       asyncio.ensure_future(service._process.wait())}
            done, pending = await asyncio.wait(pending, return_when=asyncio.FIRST_COMPLETED)
            for task in done:
                task.result()
        except Exception as error:  # as textual-serve does: a broken session is logged
            log.exception(error)
        finally:
            for task in pending:
                task.cancel()
            await self._end(service, websocket)
        return websocket

    async def _end(self, service: AppService, websocket: web.WebSocketResponse) -> None:
        """Ask the session's app to quit, kill it after GRACE seconds, wait for it to exit,
        close the websocket. Safe to call twice (the session's end and the server's)."""
        self._sessions.pop(service, None)
        process = service._process

        async def ended() -> None:
            await service.stop()  # sends "quit" and waits for the app's output to end
            if process is not None:
                await process.wait()

        try:
            await asyncio.wait_for(ended(), GRACE)
        except asyncio.TimeoutError:
            if process is not None and process.returncode is None:
                with contextlib.suppress(ProcessLookupError):
                    process.kill()
                await process.wait()
        with contextlib.suppress(Exception):
            await websocket.close()
