"""User errors of the `clearway` console script and the Commander's no-reply cases: every one a
`clearway: <message>` line and an exit code, never a traceback."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh
from conftest import SCENES_DIR, DaemonClients, endpoint, free_port, wait_until

from clearway import Commander, DaemonError, NoReplyError, open_session
from clearway.cli import main
from clearway.keys import Keys

CLI = [sys.executable, "-m", "clearway.cli"]


@pytest.fixture
def silent_daemon() -> Iterator[tuple[str, zenoh.Session]]:
    """A session with a liveliness token and queryables on `command` and `world` that never
    reply: (its endpoint, its session)."""
    ep = endpoint(free_port())
    server = open_session(listen=[ep])
    keys = Keys("justin")
    # Queries are kept, not answered: a get on these keys waits for its timeout.
    held: list[zenoh.Query] = []
    queryables = [server.declare_queryable(k, held.append) for k in (keys.command, keys.world)]
    token = server.liveliness().declare_token(keys.alive)
    yield ep, server
    token.undeclare()
    for q in queryables:
        q.undeclare()
    held.clear()
    server.close()


def _connected_commander(ep: str, timeout: float) -> tuple[zenoh.Session, Commander]:
    client = open_session(connect=[ep])
    commander = Commander(client, timeout=timeout)
    # The token is declared after the queryables: once it is seen, so are they.
    commander.wait_alive(timeout=10)
    return client, commander


def test_a_get_that_times_out_raises_no_reply_error(silent_daemon: tuple[str, zenoh.Session]) -> None:
    """Zenoh's timeout comes from the asking session or from the routing core of the node
    with the queryable, whichever is first: several gets meet both."""
    client, commander = _connected_commander(silent_daemon[0], timeout=0.3)
    try:
        for _ in range(6):
            started = time.monotonic()
            with pytest.raises(NoReplyError) as info:
                commander.command("grasp the green bottle")
            assert time.monotonic() - started >= 0.25
            assert not info.value.no_queryable
            assert "within 0.3 s" in str(info.value) and "clearway/justin/command" in str(info.value)
    finally:
        client.close()


class _Payload:
    def __init__(self, data: bytes) -> None:
        self.data = data

    def to_bytes(self) -> bytes:
        return self.data


class _Reply:
    """The fields of a `zenoh.Reply` that tell Zenoh's own timeout from a queryable's error."""

    def __init__(self, payload: bytes, eid: int | None) -> None:
        self.ok = None
        self.err = type("Err", (), {"payload": _Payload(payload)})()
        self.replier_id = None if eid is None else type("Id", (), {"eid": eid})()


@pytest.mark.parametrize("payload, eid, is_timeout", [
    (b"Timeout", None, True),   # the asking session's own timer
    (b"Timeout", 0, True),      # a routing core's query clean-up (entity 0 is reserved for it)
    (b"Timeout", 7, False),     # a queryable that says so itself
    (b'{"code": "unavailable", "message": "Timeout"}', None, False),
])
def test_only_zenohs_own_timeout_is_taken_for_one(payload: bytes, eid: int | None, is_timeout: bool) -> None:
    from clearway.commander import _is_zenoh_timeout

    assert _is_zenoh_timeout(_Reply(payload, eid)) is is_timeout  # type: ignore[arg-type]


def test_an_error_reply_saying_timeout_from_a_queryable_is_still_the_daemons_error() -> None:
    """Only Zenoh's own timeout is a `NoReplyError`: a replier's error body `Timeout` is not."""
    ep = endpoint(free_port())
    server = open_session(listen=[ep])
    keys = Keys("justin")
    answer = server.declare_queryable(
        keys.world, lambda query: query.reply_err("Timeout", encoding=zenoh.Encoding.ZENOH_STRING))
    token = server.liveliness().declare_token(keys.alive)
    client, commander = _connected_commander(ep, timeout=5.0)
    try:
        with pytest.raises(DaemonError) as info:
            commander.world()
        assert info.value.code == "internal" and "Timeout" in info.value.message
    finally:
        client.close()
        token.undeclare()
        answer.undeclare()
        server.close()


def test_no_queryable_at_all_is_said_at_once_not_as_a_timeout() -> None:
    session = open_session()
    try:
        commander = Commander(session, robot="nobody", timeout=30.0)
        started = time.monotonic()
        with pytest.raises(NoReplyError) as info:
            commander.world()
        assert time.monotonic() - started < 5.0
        assert info.value.no_queryable
        message = str(info.value)
        assert "no daemon (queryable) answered on clearway/nobody/world" in message
        assert "reachable" in message and "30.0 s" not in message
    finally:
        session.close()


def test_cli_reports_a_timeout_as_no_reply(silent_daemon: tuple[str, zenoh.Session],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["world", "--connect", silent_daemon[0], "--timeout", "0.5"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: no reply on clearway/justin/world within 0.5 s"), err
    assert "not JSON" not in err


def _scene_file(tmp_path: Path, name: str, content: str | bytes) -> str:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("make, message", [
    (lambda d: str(d / "missing.json"), "cannot read the scene file"),
    (lambda d: str(d), "Is a directory"),
    (lambda d: _scene_file(d, "f.json", "{}") + "/below", "Not a directory"),
    (lambda d: _scene_file(d, "bad.json", '{"objects": [\n  {"id": 1,}\n]}'), "not valid JSON: "),
    (lambda d: _scene_file(d, "none.json", '{"table": {}}'), "holds no scene"),
    (lambda d: _scene_file(d, "list.json", "[1, 2]"), "holds no scene"),
    (lambda d: _scene_file(d, "bin.json", b"\xff\xfe\x00{"), "not UTF-8 text"),
])
def test_scene_files_that_hold_no_scene_are_named_with_the_reason(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], make: Any, message: str) -> None:
    path = make(tmp_path)
    assert main(["scene", "publish", path]) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: ") and message in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1


def test_broken_scene_json_names_its_line_and_column(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _scene_file(tmp_path, "bad.json", '{"objects": [\n  {"id": 1,}\n]}')
    assert main(["scene", "publish", path]) == 1
    assert "line 2 column 12" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--robot", "a/b", "world"], "argument --robot: robot name 'a/b' is not usable in a key expression"),
    (["world", "--robot", ""], "argument --robot: robot name '' is not usable in a key expression"),
    (["world", "--robot", "r*"], "not usable in a key expression"),
    (["--timeout", "-1", "world"], "argument --timeout: must be a positive finite number of seconds, not '-1'"),
    (["world", "--timeout", "inf"], "must be a positive finite number of seconds, not 'inf'"),
    (["world", "--timeout", "nan"], "must be a positive finite number of seconds, not 'nan'"),
    (["world", "--timeout", "0"], "must be a positive finite number of seconds"),
    (["world", "--timeout", "soon"], "must be a positive finite number of seconds, not 'soon'"),
    (["execute", "--fail-step", "-1"], "argument --fail-step: must be a step index, 0 or more, not '-1'"),
    (["execute", "--fail-step", "two"], "argument --fail-step: must be a step index"),
    (["execute", "--step-delay", "-0.5"], "argument --step-delay: must be a non-negative finite number of seconds"),
    (["execute", "--step-delay", "nan"], "must be a non-negative finite number of seconds, not 'nan'"),
    (["execute", "--step-delay", "inf"], "must be a non-negative finite number of seconds, not 'inf'"),
    (["cancel", "p1/status"], "argument PLAN_ID: plan id 'p1/status' is not usable in a key expression"),
    (["cancel", "*"], "argument PLAN_ID: plan id '*' is not usable in a key expression"),
    (["cancel"], "the following arguments are required: PLAN_ID"),
])
def test_bad_flags_are_usage_errors(argv: list[str], message: str) -> None:
    # A subprocess with a time limit: accepted by mistake, `execute` would run until interrupted.
    proc = subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout == ""


@pytest.mark.parametrize("argv, message", [
    (["--connect", "nonsense", "world"], "Endpoints must be of the form"),
    (["--mode", "client", "world"], "client mode needs a Zenoh router"),
    (["--mode", "client", "--connect", endpoint(free_port()), "world"], "Unable to connect"),
])
def test_sessions_that_cannot_open_are_reported(capsys: pytest.CaptureFixture[str], argv: list[str],
                                                message: str) -> None:
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: cannot open a Zenoh session: ") and message in err, err
    assert ".rs:" not in err, "Rust source locations are noise to a user"


def test_zenoh_config_files_that_cannot_be_used_are_named(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    missing = tmp_path / "none.json5"
    assert main(["--zenoh-config", str(missing), "world"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"clearway: cannot open a Zenoh session with {str(missing)!r}: No such file"), err
    typo = tmp_path / "typo.json5"
    typo.write_text("{mode: 'peer', scouting: {multicast: {enabled: false}}, conect: {endpoints: []}}")
    assert main(["--zenoh-config", str(typo), "world"]) == 1
    err = capsys.readouterr().err
    assert "unknown field `conect`" in err and ".rs:" not in err, err
    assert main(["--zenoh-config", str(typo), "--listen", endpoint(free_port()), "--multicast", "world"]) == 1
    assert capsys.readouterr().err == "clearway: --zenoh-config is used untouched: --listen, --multicast cannot be given beside it\n"


def test_open_session_refuses_settings_beside_a_config_file(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="connect, mode cannot be set beside it"):
        open_session(config_file=tmp_path / "z.json5", connect=["tcp/127.0.0.1:1"], mode="client")


def _run_cli(argv: list[str]) -> subprocess.Popen[bytes]:
    """The console script in a process of its own (stderr is line-buffered even into a pipe)."""
    return subprocess.Popen([*CLI, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def test_ctrl_c_during_a_command_exits_130_saying_interrupted() -> None:
    ep = endpoint(free_port())
    server = open_session(listen=[ep])
    arrived = threading.Event()
    held: list[zenoh.Query] = []

    def keep(query: zenoh.Query) -> None:
        held.append(query)
        arrived.set()

    queryable = server.declare_queryable(Keys("justin").command, keep)
    proc = _run_cli(["command", "grasp the green bottle", "--connect", ep, "--timeout", "60"])
    try:
        assert arrived.wait(30), "the command never arrived"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        queryable.undeclare()
        held.clear()
        server.close()
    assert proc.returncode == 130
    assert err.decode() == "clearway: interrupted\n"
    assert out == b""


@pytest.mark.parametrize("objects", [3, 20_000])
def test_output_into_a_closed_pipe_exits_quietly(fake_daemon: Any, objects: int) -> None:
    """Like `clearway world | head -1`: a small output fails at the last flush, a large one
    while it is written."""
    world = {"robot": "justin", "revision": 1, "held": [],
             "objects": [{"id": f"o{i}", "label": "cup", "position": [0.5, 0.0, 0.0],
                          "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}} for i in range(objects)]}
    fake = fake_daemon(lambda key, payload: world)
    reader, writer = os.pipe()
    os.close(reader)  # the reader is gone before anything is written
    try:
        proc = subprocess.run([*CLI, "world", "--connect", fake.endpoint, "--timeout", "20"],
                              stdout=writer, stderr=subprocess.PIPE, timeout=60)
    finally:
        os.close(writer)
    assert proc.returncode == 141
    assert proc.stderr == b"", proc.stderr.decode()


def test_scene_publish_serve_without_a_daemon_keeps_serving() -> None:
    ep = endpoint(free_port())
    fixture = SCENES_DIR / "walled.json"
    proc = _run_cli(["scene", "publish", str(fixture), "--serve", "--listen", ep])
    session = open_session(connect=[ep])
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline().decode()
        assert "warning" in line and "no daemon confirmed it" in line, line
        replies: list[Any] = []

        def served() -> bool:
            replies[:] = [r for r in session.get(Keys("justin").scene, timeout=2.0) if r.ok is not None]
            return bool(replies)

        wait_until(served, 10, "the served scene")
        assert json.loads(replies[0].ok.payload.to_bytes()) == json.loads(fixture.read_text())["scene"]
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
    finally:
        session.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_scene_publish_against_the_real_daemon(fresh_daemon: DaemonClients, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """The daemon's own refusal and revision, not a stand-in's."""
    ep = fresh_daemon.daemon.listen[0]
    cup = {"id": "a", "label": "cup", "position": [0.6, 0.2, 0.0],
           "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}
    twice = _scene_file(tmp_path, "twice.json", json.dumps({"objects": [cup, cup]}))
    assert main(["scene", "publish", twice, "--connect", ep, "--timeout", "10"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: the daemon refused the scene: invalid_value: "), err
    before = fresh_daemon.commander.world()["revision"]
    once = _scene_file(tmp_path, "once.json", json.dumps({"objects": [cup]}))
    assert main(["scene", "publish", once, "--connect", ep, "--timeout", "10"]) == 0
    err = capsys.readouterr().err
    after = fresh_daemon.commander.world()["revision"]
    assert after > before and f"revision {after}" in err and "warning" not in err, err
