"""`chutesim explore` without a browser: its controls, flights, server limits and CLI.

The page itself is tested in headless Chromium in test_explore_browser.py.
"""

from __future__ import annotations

import base64
import http.client
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from browser import served

from chutesim import Scenario, simulate
from chutesim.cli import app as cli
from chutesim.errors import EventError, ScenarioError
from chutesim.explore import Explorer, default_parameters, parse_param_spec
from chutesim.explore import server as server_mod
from chutesim.explore import session as session_mod
from chutesim.explore.params import merge
from chutesim.explore.server import MAX_BODY_BYTES, MAX_CONNECTIONS, static_assets

DEFAULT_PATHS = [
    "release.mach",
    "release.alt_m",
    "release.flight_path_deg",
    "events[0].trigger.t_s",
    "events[1].trigger.t_s",
    "events[2].trigger.dt_s",
    "stages[0].ct_scale",
    "stages[1].ct_scale",
    "stages[0].normal_force.trim_alpha_deg",
    "environment.wind_perturbation.speed_mps",
    "environment.wind_perturbation.toward_deg",
]


@pytest.fixture(scope="module")
def explorer() -> Explorer:
    sc = Scenario.default()
    return Explorer(sc, default_parameters(sc))


@pytest.fixture(scope="module")
def server(explorer):
    with served(explorer) as srv:
        yield srv


# -- controls ----------------------------------------------------------------------------------


def test_default_controls_of_the_default_scenario(default_scenario):
    sc = default_scenario
    params = default_parameters(sc)
    assert [p.path for p in params] == DEFAULT_PATHS
    for p in params:
        assert p.value == sc.get(p.path)
        assert p.lo <= p.value <= p.hi and p.step > 0
        assert (p.hi - p.lo) / p.step <= 1000
    by_path = {p.path: p for p in params}
    assert by_path["events[0].trigger.t_s"].label.startswith("line stretch of lifting")
    assert by_path["events[1].trigger.t_s"].label.startswith("cut-away of lifting")
    assert by_path["events[2].trigger.dt_s"].label.startswith("line stretch of descent")
    assert by_path["release.alt_m"].unit == "m" and by_path["release.alt_m"].lo > 0
    assert by_path["release.mach"].unit == "-"
    assert by_path["environment.wind_perturbation.toward_deg"].unit == "deg"


def test_events_are_found_by_their_action_not_their_name(default_scenario):
    sc = default_scenario.with_values(
        {
            "events[0].name": "lifting_line_stretch",
            "events[1].name": "lifting_cut_away",
            "events[2].name": "descent_line_stretch",
            "events[2].trigger.event": "lifting_cut_away",
        }
    )
    params = default_parameters(sc)
    assert [p.path for p in params] == DEFAULT_PATHS
    labels = {p.path: p.label for p in params}
    assert "(lifting_cut_away)" in labels["events[1].trigger.t_s"]
    assert "delay after lifting_cut_away" in labels["events[2].trigger.dt_s"]


def test_release_by_airspeed_and_no_lifting_canopy(default_scenario):
    sc = default_scenario.with_values(
        {
            "release.mach": None,
            "release.speed_mps": 300.0,
            "stages[0].normal_force": {"kind": "axisymmetric", "cn_alpha_per_rad": 0.5},
        }
    )
    paths = [p.path for p in default_parameters(sc)]
    assert paths[0] == "release.speed_mps"
    assert "release.mach" not in paths
    assert not any("trim_alpha" in p for p in paths)


def test_param_specs(default_scenario):
    sc = default_scenario
    p = parse_param_spec(sc, "stages[1].riser_length_m=5:20")
    assert (p.path, p.value, p.lo, p.hi, p.unit) == ("stages[1].riser_length_m", 13.0, 5, 20, "m")
    auto = parse_param_spec(sc, "forebody.structure_mass_kg")
    assert auto.lo <= 1040.0 <= auto.hi and auto.unit == "kg"
    with pytest.raises(ScenarioError) as e:
        parse_param_spec(sc, "stages[1].riser_length_m=abc")
    assert e.value.field == "stages[1].riser_length_m"
    with pytest.raises(ScenarioError) as e:
        parse_param_spec(sc, "stages[1].riser_length_m=9:3")
    assert e.value.field == "stages[1].riser_length_m"
    with pytest.raises(ScenarioError):
        parse_param_spec(sc, "release.no_such_field")
    with pytest.raises(ScenarioError) as e:
        parse_param_spec(sc, "stages[0].name")
    assert "numbers only" in str(e.value)
    merged = merge(default_parameters(sc), [parse_param_spec(sc, "release.mach=0.5:1")])
    assert [m.path for m in merged] == DEFAULT_PATHS and merged[0].lo == 0.5


# -- flights -----------------------------------------------------------------------------------


def _decode(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


def test_baseline_is_the_scenarios_own_flight(default_scenario, explorer):
    traj = simulate(default_scenario, dt_out=explorer.dt_out)
    base = explorer.baseline
    assert base["summary"]["impact_speed_mps"] == 20.770091368013905
    assert base["summary"] == json.loads(traj.summary_json())
    assert base["n"] == len(traj.t)
    np.testing.assert_array_equal(_decode(base["t_s"]), traj.t.astype(np.float32))
    for name in ("alt_m", "riser_force_n", "eta_deg"):
        np.testing.assert_array_equal(
            _decode(base["channels"][name]), traj[name].astype(np.float32)
        )
    assert [e["name"] for e in base["events"]] == [e.name for e in traj.events]
    # about 600+ samples over the flight, and the summary does not depend on the spacing
    assert 600 <= base["n"] <= 1500


def test_fly_applies_values_given_as_text(default_scenario, explorer):
    flight = explorer.fly({"release.mach": "0.8", "stages[1].ct_scale": 1.2}, None)
    expect = simulate(
        default_scenario.with_values({"release.mach": 0.8, "stages[1].ct_scale": 1.2}),
        dt_out=explorer.dt_out,
    )
    assert flight["summary"]["impact_downrange_m"] == expect.summary()["impact_downrange_m"]
    assert flight["impact"]["downrange_m"] != explorer.baseline["impact"]["downrange_m"]
    again = explorer.fly({"stages[1].ct_scale": 1.2, "release.mach": "0.8"}, None)
    assert again["cached"] and again["summary"] == flight["summary"]
    twelve = explorer.fly({}, "12dof")
    assert twelve["model"] == "12dof" and twelve["ok"]


@pytest.mark.parametrize(
    ("values", "field", "kind"),
    [
        ({"release.mach": "-1"}, "release.mach", ScenarioError),
        ({"stages[0].ct_scale": "abc"}, "stages[0].ct_scale", ScenarioError),
        ({"release.alt_m": "nan"}, "release.alt_m", ScenarioError),
        ({"stages[0].normal_force.trim_alpha_deg": "85"}, None, ScenarioError),
        ({"events[1].trigger.t_s": "0.2"}, "events[1].action.stage", EventError),
        ({"forebody.structure_mass_kg": "1"}, "forebody.structure_mass_kg", ScenarioError),
    ],
)
def test_bad_values_raise_the_typed_error_naming_the_field(explorer, values, field, kind):
    with pytest.raises(kind) as e:
        explorer.fly(values, None)
    assert e.value.field == (field or next(iter(values)))
    payload = session_mod.error_payload(e.value)
    assert payload["type"] == kind.__name__ and payload["field"] == e.value.field
    assert payload["message"] == str(e.value)
    json.dumps(payload, allow_nan=False)


def test_bad_model(explorer):
    with pytest.raises(ScenarioError) as e:
        explorer.fly({}, "6dof")
    assert e.value.field == "model"


def test_flight_cache_is_bounded(default_scenario, monkeypatch):
    monkeypatch.setattr(session_mod, "CACHE_SIZE", 3)
    sc = default_scenario
    ex = Explorer(sc, default_parameters(sc), dt_out=0.05)
    for k in range(6):
        assert not ex.fly({"release.mach": 0.7 + 0.01 * k}, None)["cached"]
    assert len(ex._cache) == 3


# -- the server --------------------------------------------------------------------------------


def _request(srv, method, path, body=None, headers=None):
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=30)
    try:
        conn.request(method, path, body=body, headers=headers or {})
        resp = conn.getresponse()
        return resp.status, resp.getheader("Content-Type"), resp.read()
    finally:
        conn.close()


def _fly(srv, obj, ctype="application/json"):
    body = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
    return _request(srv, "POST", "/api/fly", body, {"Content-Type": ctype})


def test_serves_the_page_and_its_assets_from_the_package(server):
    status, ctype, body = _request(server, "GET", "/")
    assert status == 200 and ctype.startswith("text/html")
    for name in re.findall(rb'(?:src|href)="/static/([^"]+)"', body):
        status, ctype, data = _request(server, "GET", "/static/" + name.decode())
        assert status == 200 and data == static_assets()[name.decode()][0]
    status, ctype, body = _request(server, "GET", "/api/config")
    cfg = json.loads(body)
    assert [p["path"] for p in cfg["parameters"]] == DEFAULT_PATHS
    assert cfg["baseline"]["summary"]["impact_speed_mps"] == 20.770091368013905


def test_display_endpoint_serves_the_presentation_declarations(server):
    from chutesim.presentation import CHANNELS, declarations_json

    status, ctype, body = _request(server, "GET", "/api/display")
    assert status == 200 and ctype == "application/json"
    doc = json.loads(body)
    assert doc == json.loads(json.dumps(declarations_json()))
    assert doc["outputs"]["peak_riser_force_n"]["unit"] == "kN"
    assert doc["channels"]["riser_force_n"]["scale"] == 1e-3
    assert doc["outputs"]["impact_lat_deg"]["decimals"] == 7
    # every channel the page plots is declared there, and sent with each flight
    status, _, body = _request(server, "GET", "/api/config")
    cfg = json.loads(body)
    plotted = {c for p in cfg["plots"] for c in [*p["series"], *([p["x"]] if "x" in p else [])]}
    assert plotted == set(session_mod.CHANNELS) and plotted <= set(CHANNELS)
    assert set(cfg["summary_rows"]) <= set(doc["outputs"])
    assert set(cfg["baseline"]["channels"]) == plotted


def test_the_page_declares_no_units_or_scales_of_its_own():
    js = static_assets()["explore.js"][0].decode()
    for declared in ("kPa", "kN", "scale: 1e-3", "scale: -1", "[m]", "[s]", "m/s"):
        assert declared not in js, declared


def test_assets_are_package_data_and_need_no_internet():
    from importlib import resources

    import chutesim.explore

    assets = static_assets()
    assert {"index.html", "explore.js", "explore.css"} <= set(assets)
    folder = resources.files(chutesim.explore).joinpath("static")
    assert all(folder.joinpath(n).is_file() for n in assets)
    for name, (data, _) in assets.items():
        text = data.decode("utf-8")
        urls = set(re.findall(r"(?:https?:)?//[\w.-]+\.[a-z]{2,}[^\s\"')]*", text))
        assert urls <= {"http://www.w3.org/2000/svg"}, (name, urls)
        assert "import " not in text or name != "explore.js"


def test_fly_endpoint(server):
    status, ctype, body = _fly(server, {"values": {"release.mach": "0.9"}})
    assert status == 200 and ctype == "application/json"
    flight = json.loads(body)["flight"]
    assert flight["ok"] and flight["summary"]["impact_downrange_m"] > 0
    status, _, body = _fly(server, {"values": {"release.mach": "-1"}})
    assert status == 422
    err = json.loads(body)["error"]
    assert err["type"] == "ScenarioError" and err["field"] == "release.mach"
    status, _, body = _fly(server, {"values": {"forebody.length_m": 2}})
    assert status == 422 and "not an explorer control" in json.loads(body)["error"]["message"]


@pytest.mark.parametrize(
    ("method", "path", "body", "headers", "status"),
    [
        ("GET", "/nope", None, {}, 404),
        ("GET", "/static/../server.py", None, {}, 404),
        ("GET", "/static/server.py", None, {}, 404),
        ("GET", "/api/fly", None, {}, 405),
        ("PUT", "/api/fly", b"{}", {"Content-Type": "application/json"}, 405),
        ("POST", "/api/nope", b"{}", {"Content-Type": "application/json"}, 404),
        ("POST", "/api/fly", b"values=1", {"Content-Type": "text/plain"}, 415),
        ("POST", "/api/fly", b"{not json", {"Content-Type": "application/json"}, 400),
        ("POST", "/api/fly", b'{"values": [1]}', {"Content-Type": "application/json"}, 400),
        ("POST", "/api/fly", b'{"model": 9}', {"Content-Type": "application/json"}, 400),
        (
            "POST",
            "/api/fly",
            b"[" * 30000 + b"]" * 30000,
            {"Content-Type": "application/json"},
            400,
        ),
        ("GET", "/", None, {"Host": "evil.example:80"}, 403),
    ],
)
def test_requests_it_refuses(server, method, path, body, headers, status):
    got, ctype, data = _request(server, method, path, body, headers)
    assert got == status
    assert ctype == "application/json"
    assert "message" in json.loads(data)["error"]


def test_oversized_body_is_refused_before_it_is_read(server):
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(
            b"POST /api/fly HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
            b"Content-Length: %d\r\n\r\n" % (server.port, MAX_BODY_BYTES + 1)
        )
        reply = s.recv(4096)
    assert reply.startswith(b"HTTP/1.1 413")


def test_a_silent_client_is_dropped(server, monkeypatch):
    monkeypatch.setattr(server_mod._Handler, "timeout", 0.5)
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(b"POST /api/fly HTTP/1.1\r\n")  # and then nothing
        t0 = time.monotonic()
        assert s.recv(4096) == b""  # closed by the server
        assert time.monotonic() - t0 < 5


def test_connections_beyond_the_cap_get_503(server):
    idle = [
        socket.create_connection(("127.0.0.1", server.port), timeout=10)
        for _ in range(MAX_CONNECTIONS)
    ]
    try:
        time.sleep(0.5)  # let the server accept them all
        with socket.create_connection(("127.0.0.1", server.port), timeout=10) as extra:
            extra.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            assert extra.recv(4096).startswith(b"HTTP/1.1 503")
    finally:
        for s in idle:
            s.close()
    deadline = time.monotonic() + 10
    while True:  # the slots come back once the idle connections are gone
        try:
            status, _, _ = _request(server, "GET", "/api/config")
            if status == 200:
                break
        except OSError:
            pass
        assert time.monotonic() < deadline, "the server did not recover its connection slots"
        time.sleep(0.1)


def test_an_interrupt_after_the_handler_ran_releases_its_slot_once(explorer, monkeypatch):
    # Ctrl-C reaches the main thread between bytecodes: under load it can land in
    # process_request after the handler thread has already served and released the
    # connection. The slot must be released once: twice raised "Semaphore released too many
    # times" in place of the KeyboardInterrupt (and a traceback at the explorer's stop).
    import socketserver
    import threading

    handlers: list[threading.Thread] = []

    def interrupted_process_request(self, request, client_address):
        before = set(threading.enumerate())
        original(self, request, client_address)
        for t in set(threading.enumerate()) - before:  # the handler thread, if still running
            t.join(10)
            handlers.append(t)
        raise KeyboardInterrupt

    original = socketserver.ThreadingMixIn.process_request
    monkeypatch.setattr(socketserver.ThreadingMixIn, "process_request", interrupted_process_request)
    srv = server_mod.make_server(explorer, 0)
    try:
        with socket.create_connection(("127.0.0.1", srv.port), timeout=10) as client:
            request, address = srv.socket.accept()
            client.sendall(
                f"GET /api/config HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\n"
                "Connection: close\r\n\r\n".encode()
            )
            with pytest.raises(KeyboardInterrupt):
                srv.process_request(request, address)
            assert not any(t.is_alive() for t in handlers)
            assert client.recv(64).startswith(b"HTTP/1.1 200")
        # Every slot is free again, and no more than every slot.
        assert all(srv._slots.acquire(blocking=False) for _ in range(MAX_CONNECTIONS))
        assert not srv._slots.acquire(blocking=False)
    finally:
        srv.server_close()


# -- the command line --------------------------------------------------------------------------


def _error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("chutesim: error: ") and "Traceback" not in err
    return lines[0]


def test_port_in_use_is_one_line_and_exit_2(capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        rc = cli.main(["explore", "--no-browser", "--port", str(port)])
    assert rc == 2
    line = _error_line(capsys.readouterr().err)
    assert f"port {port}" in line and "already in use" in line and "--port" in line


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--param", "release.mach=1:x"], "release.mach"),
        (["--param", "release.nothing"], "release.nothing"),
        (["no/such/scenario.toml"], "no such file"),
    ],
)
def test_bad_arguments_exit_2(capsys, argv, needle):
    assert cli.main(["explore", "--no-browser", "--port", "0", *argv]) == 2
    assert needle in _error_line(capsys.readouterr().err)


def test_bad_port_is_a_usage_error(capsys):
    assert cli.main(["explore", "--port", "70000"]) == 2
    assert "--port" in capsys.readouterr().err


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_explore_serves_until_interrupted(tmp_path, stop):
    Scenario.write_default(tmp_path)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "chutesim",
            "explore",
            str(tmp_path / "scenario.toml"),
            "--no-browser",
            "--port",
            "0",
            "--param",
            "stages[1].riser_length_m=5:20",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONFAULTHANDLER": "1"},
        # Ctrl-C as at a terminal, even if this test runs where SIGINT is ignored (a
        # background job): Python then would not turn it into KeyboardInterrupt
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert m, line
        conn = http.client.HTTPConnection("127.0.0.1", int(m.group(1)), timeout=60)
        conn.request("GET", "/api/config")
        cfg = json.loads(conn.getresponse().read())
        conn.close()
        assert cfg["parameters"][-1]["path"] == "stages[1].riser_length_m"
        proc.send_signal(stop)
        try:
            out, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGABRT)  # faulthandler prints every thread's stack
            out, err = proc.communicate(timeout=30)
            pytest.fail(f"explore did not stop on {stop!r}; stdout {out!r}, stderr {err}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, (out, err)
    assert "stopped" in out and "Traceback" not in err


def test_browser_is_opened_only_on_a_desktop(monkeypatch, capsys):
    from chutesim.cli import explore as explore_cli

    opened = []
    monkeypatch.setattr(explore_cli.webbrowser, "open", lambda url: opened.append(url))
    monkeypatch.setattr(explore_cli.sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    explore_cli._open_browser("http://127.0.0.1:1/")
    assert "open the address in a browser" in capsys.readouterr().out and not opened
    monkeypatch.setenv("DISPLAY", ":0")
    explore_cli._open_browser("http://127.0.0.1:1/")
    deadline = time.monotonic() + 5
    while not opened and time.monotonic() < deadline:
        time.sleep(0.01)
    assert opened == ["http://127.0.0.1:1/"]
