"""Forged websocket traffic: the app reads no path a client names and obeys only its own page.

A raw websocket client (no browser) speaks viser's protocol: it sends input updates the page
would never send (file paths as scenario or vehicle, unknown properties, NaN), and connects with a
foreign ``Origin``. Each is refused; no answer depends on whether a named file exists.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import msgspec
import pytest
import viser
from fake_solver import FakeSolver
from viser import _messages
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from railviz.app import RailvizApp
from railviz.app.guard import origin_allowed


@pytest.fixture
def app(tmp_path):
    a = RailvizApp(FakeSolver(run_time=0.05), port=0, light=True, export_dir=tmp_path / "exports",
                   debounce=0.05, run_on_start=False, per_tab=False)
    yield a
    a.stop()


def _client(app: RailvizApp, origin: str | None):
    headers = {"Origin": origin} if origin is not None else {}
    return connect(f"ws://127.0.0.1:{app.port}", additional_headers=headers,
                   subprotocols=[f"viser-v{viser.__version__}"], open_timeout=5)


def _send(ws, handle, updates: dict) -> None:
    msg = _messages.GuiUpdateMessage(handle._impl.uuid, updates)
    ws.send(msgspec.msgpack.encode(msg.as_serializable_dict()))


def _settle(app: RailvizApp) -> None:
    time.sleep(0.4)
    app.worker.wait_idle(5)


def _state(app: RailvizApp) -> tuple:
    c = app.controls
    return (c.scenario.value, c.vehicle.value, c.radius.value, c.mu.value, len(app.worker.runs),
            list(app.messages), c.status.content)


def test_forged_values_are_refused_alike_for_existing_and_missing_files(app, tmp_path):
    secret = tmp_path / "id_rsa"
    secret.write_text("-----BEGIN PRIVATE KEY-----\n")
    other = tmp_path / "other.toml"
    other.write_text('[scenario]\nname = "x"\n[rig]\nduration = 1.0\n')
    c = app.controls
    with _client(app, f"http://127.0.0.1:{app.port}") as ws:
        before = _state(app)
        answers = []
        for handle in (c.scenario, c.vehicle):
            for value in ("/etc/passwd", str(secret), str(tmp_path / "missing_key"), str(other),
                          "../sample_tracks/stationary_rig.toml"):
                _send(ws, handle, {"value": value})
                _settle(app)
                answers.append(_state(app))
        # unknown properties and NaN never reach the handles (or the other clients)
        _send(ws, c.radius, {"no_such_property": 1})
        _send(ws, c.radius, {"update_cb": []})
        _send(ws, c.radius, {"value": float("nan")})
        _send(ws, c.mu, {"value": float("inf")})
        _settle(app)
        after = _state(app)
        # outside the slider: dropped, and said at the field (no run, the value kept)
        speed = c.speed.value
        _send(ws, c.speed, {"value": 1e9})
        _settle(app)
        assert c.speed.value == speed and len(app.worker.runs) == 0
        assert "over the limit" in app.messages[-1] and c.notes["speed"].visible
        # an offered value still works through the same connection
        _send(ws, c.radius, {"value": "200"})  # a text field: its text, checked on commit
        _settle(app)
        assert c.radius.value == "200"
    assert all(a == before for a in answers), "a forged value changed what the app shows"
    assert after == before
    assert app.errors == [] and app.worker.errors == []


def test_foreign_origin_is_closed_before_it_can_drive_the_app(app):
    c = app.controls
    before = _state(app)
    with _client(app, "http://evil.example") as ws:
        _send_ok = True
        try:
            _send(ws, c.radius, {"value": "300"})
            ws.recv(timeout=3)
            while True:  # drain until the server's close arrives
                ws.recv(timeout=3)
        except ConnectionClosed as exc:
            assert exc.rcvd is not None and exc.rcvd.code == 1008
        except TimeoutError:
            _send_ok = False
    assert _send_ok, "the connection of a foreign origin stayed open"
    _settle(app)
    assert c.radius.value == "160" and _state(app) == before
    assert app.guard.refused == ["http://evil.example"]


def test_origin_rules():
    assert origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", "127.0.0.1")
    assert origin_allowed("http://localhost:8080", "localhost:8080", "127.0.0.1")
    assert origin_allowed(None, "127.0.0.1:8080", "127.0.0.1")  # not a browser
    assert not origin_allowed("http://evil.example", "127.0.0.1:8080", "127.0.0.1")
    assert not origin_allowed("http://127.0.0.1:9999", "127.0.0.1:8080", "127.0.0.1")
    # DNS rebinding: the page's own host name, but not a name of this machine
    assert not origin_allowed("http://evil.example:8080", "evil.example:8080", "127.0.0.1")
    assert not origin_allowed("null", "127.0.0.1:8080", "127.0.0.1")
    assert origin_allowed("http://evil.example", "127.0.0.1:8080", "127.0.0.1",
                          ["http://evil.example/"])


def test_serve_allow_origin_flag_reaches_the_app(tmp_path):
    import argparse

    from railviz.cli import serve

    stop = threading.Event()
    seen = {}

    class Probe(RailvizApp):
        def __init__(self, *a, **kw):
            seen.update(kw)
            raise SystemExit(0)

    import railviz.app

    orig = railviz.app.RailvizApp
    railviz.app.RailvizApp = Probe
    try:
        with pytest.raises(SystemExit):
            serve.run(argparse.Namespace(scenario=None, host="127.0.0.1", port=0, light=True,
                                         out=Path(tmp_path), allow_origin=["http://a:1"]), stop)
    finally:
        railviz.app.RailvizApp = orig
    assert seen["allow_origins"] == ["http://a:1"]


def test_clamp_echo_of_a_refused_slider_value_is_dropped_once(app, monkeypatch):
    """A slider box left at 3 (LV dead zone ±1.5°) is clamped by the browser to 1.5 on blur and
    that value sent: it is dropped (no run), the box is set back; 1.5 chosen again is taken."""
    import railviz.app.guard as guard_mod

    g, lv1 = app.guard, app.controls.lv[0]
    before, n_runs = lv1.value, len(app.worker.runs)
    sent: list = []
    monkeypatch.setattr(guard_mod, "_restore", lambda h: sent.append((h, h.value)))

    def update(v: float):
        return _messages.GuiUpdateMessage(lv1._impl.uuid, {"value": v})

    assert not g._check(7, lv1, update(3.0))  # out of range: refused, said at the field
    assert sent == [(lv1, before)] and "outside the dead zone" in app.messages[-1]
    assert not g._check(7, lv1, update(lv1.max))  # the echo: dropped, the box set back again
    assert g.echoes == 1 and sent[-1] == (lv1, before)
    assert g._check(7, lv1, update(lv1.max))  # the same value once more: the user's choice
    assert not g._check(7, lv1, update(-4.0))
    monkeypatch.setattr(guard_mod, "ECHO_SECONDS", 0.0)  # a blur long after: a real choice
    assert g._check(7, lv1, update(lv1.min))
    _settle(app)
    assert len(app.worker.runs) == n_runs and lv1.value == before  # _check only decides
