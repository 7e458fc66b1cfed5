"""What the web app accepts from a browser: the page's origin, and well-formed input updates.

Any web page open in the user's browser can open a websocket to the app, so the handshake's
``Origin`` must be the app's own page (same host and port as the ``Host`` header, and a host name
of this machine: no DNS rebinding), or one the user allowed with ``--allow-origin``. Clients
without an ``Origin`` (scripts, not browsers) are accepted: they are not driven by a web page.

Every update of an input sent by a client is checked before viser applies it (and broadcasts it
to every other client): only the ``value`` property, of the input's own type, finite, inside the
input's range, and for dropdowns one of the offered options. Anything else is dropped silently
(one client must not be able to raise in the server or change what everyone sees to nonsense).

Inputs of a tab's own GUI (``client.gui``, one per browser tab) are checked the same way on that
tab's connection. A number that is only outside the input's range (a value typed into a
slider's box) is dropped too, and reported to ``on_refused(client_id, handle, value)`` so the
page can say why at the field; the tab's input is set back to the value the app still has (the
last valid one). The browser clamps a slider's box to the slider's end when it loses focus and
sends that end: that echo of a refused value (the clamped value, within :data:`ECHO_SECONDS` of
the refusal, before any other update of the input) is dropped as well, so it starts no run.

This uses viser 1.1's websocket server hooks (its connect callbacks and its incoming-message
dispatch), without changing viser itself.
"""

from __future__ import annotations

import asyncio
import math
import time
import urllib.parse
from collections.abc import Callable, Iterable
from typing import Any

import viser
from viser import _messages

__all__ = ["OriginGuard", "origin_allowed", "out_of_range", "valid_update"]

LOOPBACK = ("127.0.0.1", "localhost", "::1")
ECHO_SECONDS = 1.5  # [s] a slider box's clamp-on-blur of a refused value arrives within this


def _host_name(netloc: str) -> str:
    """``"[::1]:8080"`` -> ``"::1"``, ``"Localhost:80"`` -> ``"localhost"``."""
    return (urllib.parse.urlsplit(f"//{netloc}").hostname or "").lower()


def origin_allowed(origin: str | None, host_header: str | None, bound_host: str,
                   allowed: Iterable[str] = ()) -> bool:
    """True if a websocket handshake with this ``Origin`` and ``Host`` may drive the app."""
    if origin is None:
        return True
    origin = origin.strip().rstrip("/").lower()
    if origin in {a.strip().rstrip("/").lower() for a in allowed}:
        return True
    parts = urllib.parse.urlsplit(origin)
    if parts.scheme not in ("http", "https") or not host_header:
        return False
    if parts.netloc != host_header.strip().lower():
        return False
    name = _host_name(parts.netloc)
    if bound_host in ("0.0.0.0", "::", ""):  # exposed on purpose: the page's own host is fine
        return True
    return name in LOOPBACK or name == bound_host.lower()


def valid_update(handle: Any, updates: dict[str, Any]) -> bool:
    """True if a client's ``updates`` of ``handle`` are a well-formed new value."""
    if set(updates) != {"value"}:
        return False
    new = updates["value"]
    cur = handle._impl.value
    if isinstance(cur, bool):
        return isinstance(new, bool)
    if isinstance(cur, int | float):
        if isinstance(new, bool) or not isinstance(new, int | float) or not math.isfinite(new):
            return False
        lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
        return (lo is None or new >= lo) and (hi is None or new <= hi)
    if isinstance(cur, str):
        options = getattr(handle, "options", None)
        return isinstance(new, str) and (options is None or new in options)
    return False  # the app has no vector or file inputs


def out_of_range(handle: Any, updates: dict[str, Any]) -> float | None:
    """The number of a ``value`` update that is well-formed but outside the input's range."""
    if set(updates) != {"value"}:
        return None
    new, cur = updates["value"], handle._impl.value
    if isinstance(cur, bool) or not isinstance(cur, int | float):
        return None
    if isinstance(new, bool) or not isinstance(new, int | float) or not math.isfinite(new):
        return None
    lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
    if (lo is not None and new < lo) or (hi is not None and new > hi):
        return float(new)
    return None


def _restore(handle: Any) -> None:
    """Send ``handle``'s current value to its GUI's clients again (viser only sends changes)."""
    impl = handle._impl
    impl.gui_api._websock_interface.queue_message(
        _messages.GuiUpdateMessage(impl.uuid, {"value": impl.value}))


class OriginGuard:
    """Installed on a :class:`viser.ViserServer` right after it starts.

    Parameters
    ----------
    server : viser.ViserServer
        The app's server.
    bound_host : str
        Interface it listens on.
    allowed : iterable of str
        Extra origins accepted (``--allow-origin``).
    on_refused : callable, optional
        ``on_refused(client_id, handle, value)`` for a number outside an input's range.
    """

    def __init__(self, server: viser.ViserServer, bound_host: str,
                 allowed: Iterable[str] = (),
                 on_refused: Callable[[int, Any, float], None] | None = None) -> None:
        self.server = server
        self.on_refused = on_refused
        self.bound_host = bound_host
        self.allowed = tuple(allowed)
        self.refused: list[str] = []  # origins refused (for tests and logs)
        self.echoes = 0  # clamp echoes of refused values dropped (for tests)
        self._rejected: set[int] = set()
        self._clamped: dict[tuple[int, str], tuple[float, float]] = {}  # -> (clamped, time)
        ws = server._websock_server
        self._ws = ws
        dispatch = ws._handle_incoming_message

        async def guarded(client_id: int, message: Any) -> None:
            if client_id in self._rejected:
                return
            if isinstance(message, _messages.GuiUpdateMessage):
                handle = server.gui._gui_input_handle_from_uuid.get(message.uuid)
                if handle is None or not self._check(client_id, handle, message):
                    return
            await dispatch(client_id, message)

        ws._handle_incoming_message = guarded  # type: ignore[method-assign]
        ws._client_connect_cb.insert(0, self._on_connect)

    def _check(self, client_id: int, handle: Any, message: Any) -> bool:
        updates = dict(message.updates)
        key = (client_id, str(message.uuid))
        echo = self._clamped.pop(key, None)
        if valid_update(handle, updates):
            if echo is not None and updates["value"] == echo[0] \
                    and time.monotonic() - echo[1] < ECHO_SECONDS:
                self.echoes += 1  # the box clamped a refused value on blur: not the user's value
                _restore(handle)
                return False
            return True
        value = out_of_range(handle, updates)
        if value is not None:
            lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
            clamped = min(max(value, lo if lo is not None else value), hi if hi is not None else value)
            self._clamped[key] = (clamped, time.monotonic())
            _restore(handle)  # the box shows the value the app still has again
            if self.on_refused is not None:
                try:
                    self.on_refused(client_id, handle, value)
                except Exception:  # a report must never break the connection
                    pass
        return False

    def _client_scope(self, client: Any) -> None:
        """Check updates of the tab's own GUI (``client.gui``) on its connection."""
        own = client._handle_incoming_message

        async def checked(client_id: int, message: Any) -> None:
            if isinstance(message, _messages.GuiUpdateMessage):
                handle_client = self.server._connected_clients.get(client_id)
                gui = getattr(handle_client, "gui", None)
                handle = None if gui is None else gui._gui_input_handle_from_uuid.get(message.uuid)
                if handle is not None and not self._check(client_id, handle, message):
                    return
            await own(client_id, message)

        client._handle_incoming_message = checked

    async def _on_connect(self, client: Any) -> None:
        conn = self._ws._live_connections.get(client.client_id)
        if conn is None:
            return
        headers = conn.request.headers if conn.request is not None else {}
        origin = headers.get("Origin")
        if origin_allowed(origin, headers.get("Host"), self.bound_host, self.allowed):
            self._client_scope(client)
            return
        self._rejected.add(client.client_id)
        self.refused.append(str(origin))

        async def ignore(_client_id: int, _message: Any) -> None:
            return None

        client._handle_incoming_message = ignore
        try:
            await asyncio.wait_for(conn.close(1008, "origin not allowed"), 5.0)
        except Exception:  # a client that vanished or does not answer the close
            pass
