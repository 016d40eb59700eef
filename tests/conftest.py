"""Shared, opt-in fixtures of the pytest suite: nothing here is autouse.

`daemon` starts the real `clearwayd` binary once per session on a free loopback port with
multicast scouting off, and waits for its liveliness token before any test queries it;
`DaemonProcess` starts further daemons (other robots, routers, restarts) inside a test.
`FakeDaemon` is a small in-process Zenoh responder for the client tests, which need no binary.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
import zenoh

from clearway import Commander, PerceptionPublisher, open_session
from clearway.keys import Keys

REPO = Path(__file__).resolve().parent.parent
SCENES_DIR = REPO / "tests" / "fixtures" / "scenes"
SCHEMA_DIR = REPO / "proto" / "schema"
URDF = REPO / "config" / "robots" / "justin.urdf"
JSON = zenoh.Encoding.APPLICATION_JSON
#: This run's daemon logs: removed when every test passed, kept (and named) when one failed.
LOG_DIR = Path(tempfile.mkdtemp(prefix="clearway-test-logs-"))


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Removes the run's daemon logs after a clean run; names their folder otherwise."""
    if exitstatus == 0:
        shutil.rmtree(LOG_DIR, ignore_errors=True)
    else:
        print(f"\nclearwayd logs of this run: {LOG_DIR}")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def endpoint(port: int) -> str:
    """The Zenoh endpoint of a loopback port."""
    return f"tcp/127.0.0.1:{port}"


def daemon_binary(profile: str = "debug") -> Path:
    """`CLEARWAYD_BIN`, else `$CARGO_TARGET_DIR/{profile}/clearwayd`, else `target/{profile}/clearwayd`."""
    if profile == "debug" and os.environ.get("CLEARWAYD_BIN"):
        return Path(os.environ["CLEARWAYD_BIN"])
    if os.environ.get("CARGO_TARGET_DIR"):
        return Path(os.environ["CARGO_TARGET_DIR"]) / profile / "clearwayd"
    return REPO / "target" / profile / "clearwayd"


def run_tool_lines(tool: str, args: Sequence[str], requests: Sequence[Any]) -> list[Any]:
    """Runs `clearwayd TOOL ARGS`, sends the requests as JSON lines and returns one parsed
    answer per request (the offline tools' protocol)."""
    binary = daemon_binary()
    assert binary.exists(), f"build clearwayd first (cargo build): {binary} is missing"
    text = "".join(json.dumps(r) + "\n" for r in requests)
    out = subprocess.run([str(binary), tool, *args], input=text, capture_output=True, text=True, check=True)
    answers = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(answers) == len(requests)
    return answers


def load_fixture(name: str) -> dict[str, Any]:
    """A fixture file of tests/fixtures/scenes by stem ("paper-exp1")."""
    return json.loads((SCENES_DIR / f"{name}.json").read_text(encoding="utf-8"))


FIXTURE_NAMES = sorted(p.stem for p in SCENES_DIR.glob("*.json"))


class DaemonProcess:
    """One `clearwayd` process: started with `start`, stopped with SIGTERM by `stop`.

    Its standard output and error go to a log file, shown when a start fails.
    """

    def __init__(
        self,
        robot: str = "justin",
        *,
        listen: Sequence[str] = (),
        connect: Sequence[str] = (),
        mode: str | None = None,
        extra_args: Sequence[str] = (),
        binary: Path | None = None,
    ) -> None:
        self.robot = robot
        self.listen = list(listen)
        self.connect = list(connect)
        self.mode = mode
        self.extra_args = list(extra_args)
        self.binary = binary or daemon_binary()
        self.proc: subprocess.Popen[bytes] | None = None
        fd, log_path = tempfile.mkstemp(prefix=f"clearwayd-{robot}-", suffix=".log", dir=LOG_DIR)
        os.close(fd)
        self.log_path = Path(log_path)

    def argv(self) -> list[str]:
        """The daemon's command line: robot, Zenoh endpoints and mode. Multicast scouting is off
        in the daemon's default configuration, so it only meets the endpoints named here."""
        args = [str(self.binary), "--robot", self.robot]
        for ep in self.listen:
            args += ["--listen", ep]
        for ep in self.connect:
            args += ["--connect", ep]
        if self.mode is not None:
            args += ["--mode", self.mode]
        return args + self.extra_args

    def start(self, wait_endpoint: str | None = None, timeout: float = 60.0, *,
              wait_config: Path | None = None) -> "DaemonProcess":
        """Starts the process and waits for its liveliness token, seen through `wait_endpoint`
        (default: its first listen endpoint), or through a session opened with the Zenoh
        config file `wait_config` (a daemon behind TLS or a password)."""
        if not self.binary.exists():
            raise FileNotFoundError(
                f"clearwayd binary not found at {self.binary}: build it (cargo build) or set CLEARWAYD_BIN"
            )
        log = self.log_path.open("ab")
        env = dict(os.environ)
        env.setdefault("RUST_LOG", "info")
        self.proc = subprocess.Popen(self.argv(), stdout=log, stderr=subprocess.STDOUT, env=env)
        log.close()
        ep = wait_endpoint or (self.listen[0] if self.listen else None)
        if ep is None and wait_config is None:
            raise ValueError("a daemon without a listen endpoint needs wait_endpoint or wait_config")
        session = open_session(config_file=wait_config) if wait_config is not None else open_session(connect=[ep])
        try:
            deadline = time.monotonic() + timeout
            commander = Commander(session, self.robot)
            while time.monotonic() < deadline:
                if self.proc.poll() is not None:
                    raise RuntimeError(f"clearwayd exited with {self.proc.returncode} at start:\n{self.log_tail()}")
                if commander.is_alive(timeout=0.5):
                    return self
                time.sleep(0.1)
            raise TimeoutError(f"clearwayd showed no liveliness token within {timeout} s:\n{self.log_tail()}")
        finally:
            session.close()

    def stop(self, timeout: float = 20.0) -> int:
        """SIGTERM, then waits; returns the exit code (kills and raises after `timeout`)."""
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError(f"clearwayd did not exit within {timeout} s of SIGTERM:\n{self.log_tail()}")

    def running(self) -> bool:
        """Whether the process is still alive."""
        return self.proc is not None and self.proc.poll() is None

    def log_tail(self, lines: int = 40) -> str:
        """The end of the process's log."""
        text = self.log_path.read_text(encoding="utf-8", errors="replace")
        return "\n".join(text.splitlines()[-lines:])


@pytest.fixture(scope="session")
def daemon() -> Iterator[DaemonProcess]:
    """The session's daemon (robot `justin`), listening on a free loopback port."""
    proc = DaemonProcess("justin", listen=[endpoint(free_port())]).start()
    yield proc
    code = proc.stop()
    assert code == 0, f"clearwayd exited with {code} after SIGTERM:\n{proc.log_tail()}"


@pytest.fixture(scope="session")
def session(daemon: DaemonProcess) -> Iterator[zenoh.Session]:
    """A client session connected to the session's daemon."""
    s = open_session(connect=daemon.listen)
    yield s
    s.close()


@pytest.fixture(scope="session")
def commander(session: zenoh.Session) -> Commander:
    """A commander of the session's daemon."""
    return Commander(session, "justin", timeout=60.0)


@pytest.fixture(scope="session")
def perception(session: zenoh.Session) -> Iterator[PerceptionPublisher]:
    """The session's perception publisher (one, so that gets on the scene key have one answer)."""
    pub = PerceptionPublisher(session, "justin")
    yield pub
    pub.close()


class Rejections:
    """Collects every `RejectionMsg` the daemon puts on `rejected`."""

    def __init__(self, session: zenoh.Session, robot: str) -> None:
        self._lock = threading.Lock()
        self.messages: list[dict[str, Any]] = []
        self._sub = session.declare_subscriber(Keys(robot).rejected, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        doc = json.loads(sample.payload.to_bytes())
        with self._lock:
            self.messages.append(doc)

    def wait_new(self, seen: int, timeout: float = 10.0) -> dict[str, Any]:
        """The first rejection after the first `seen` ones."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if len(self.messages) > seen:
                    return self.messages[seen]
            time.sleep(0.02)
        raise TimeoutError(f"no rejection within {timeout} s")

    def count(self) -> int:
        """How many have arrived."""
        with self._lock:
            return len(self.messages)

    def close(self) -> None:
        """Undeclares the subscriber."""
        self._sub.undeclare()


@pytest.fixture(scope="session")
def rejections(session: zenoh.Session) -> Iterator[Rejections]:
    """The session daemon's rejections."""
    r = Rejections(session, "justin")
    yield r
    r.close()


@pytest.fixture(scope="session")
def validate() -> Callable[[str, Any], None]:
    """`validate("plan", doc)` checks `doc` against proto/schema/plan.json."""
    import jsonschema

    cache: dict[str, Any] = {}

    def check(name: str, doc: Any) -> None:
        if name not in cache:
            path = SCHEMA_DIR / f"{name}.json"
            assert path.exists(), f"JSON Schema {path} is missing"
            schema = json.loads(path.read_text(encoding="utf-8"))
            cache[name] = jsonschema.validators.validator_for(schema)(schema)
        errors = sorted(cache[name].iter_errors(doc), key=lambda e: list(e.path))
        assert not errors, f"{name} message fails its schema: " + "; ".join(
            f"{list(e.path)}: {e.message}" for e in errors[:5]
        )

    return check


def wait_until(predicate: Callable[[], bool], timeout: float = 10.0, what: str = "condition") -> None:
    """Polls `predicate` until it holds, or fails the test."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"{what} did not hold within {timeout} s")


def publish_and_wait(perception: PerceptionPublisher, commander: Commander, scene: Any) -> dict[str, Any]:
    """Publishes a scene and waits until the daemon's world has taken it (a newer revision with
    exactly its objects, none held); returns that world."""
    before = commander.world()["revision"]
    doc = perception.publish_scene(scene)
    want = sorted(o["id"] for o in doc["objects"])
    result: dict[str, Any] = {}

    def arrived() -> bool:
        world = commander.world()
        result.clear()
        result.update(world)
        return world["revision"] > before and sorted(o["id"] for o in world["objects"]) == want and not world.get("held")

    wait_until(arrived, 20.0, "the published scene reaching the daemon")
    return result


class FakeDaemon:
    """An in-process stand-in of the daemon for the client tests: answers `command`, `world`
    and `explain` gets with whatever `respond(key, payload)` returns (a dict, or an
    `("err", body)` pair for an error reply), and records what it received."""

    def __init__(self, respond: Callable[[str, bytes | None], Any], robot: str = "justin") -> None:
        self.port = free_port()
        self.endpoint = endpoint(self.port)
        self.session = open_session(listen=[self.endpoint])
        self.keys = Keys(robot)
        self.respond = respond
        self.received: list[tuple[str, bytes | None]] = []
        self._queryables = [self.session.declare_queryable(k)
                            for k in (self.keys.command, self.keys.world, self.keys.explain)]
        self._token = self.session.liveliness().declare_token(self.keys.alive)
        self._threads = [threading.Thread(target=self._serve, args=(q,), daemon=True) for q in self._queryables]
        for t in self._threads:
            t.start()

    def _serve(self, queryable: zenoh.Queryable) -> None:
        for query in queryable:
            try:
                key = str(query.key_expr)
                payload = None if query.payload is None else query.payload.to_bytes()
                self.received.append((key, payload))
                answer = self.respond(key, payload)
                if isinstance(answer, tuple) and answer[0] == "err":
                    query.reply_err(json.dumps(answer[1]), encoding=JSON)
                elif answer is not None:
                    query.reply(key, json.dumps(answer), encoding=JSON)
            finally:
                query.drop()

    def close(self) -> None:
        """Undeclares everything and closes the session."""
        self._token.undeclare()
        for q in self._queryables:
            q.undeclare()
        for t in self._threads:
            t.join(timeout=5.0)
        self.session.close()


@pytest.fixture
def fake_daemon() -> Iterator[Callable[[Callable[[str, bytes | None], Any]], FakeDaemon]]:
    """Makes `FakeDaemon`s that are closed at the end of the test."""
    made: list[FakeDaemon] = []

    def make(respond: Callable[[str, bytes | None], Any]) -> FakeDaemon:
        fake = FakeDaemon(respond)
        made.append(fake)
        return fake

    yield make
    for fake in made:
        fake.close()


SCHEMA_DIR_OVERRIDE = os.environ.get("CLEARWAY_SCHEMA_DIR")
if SCHEMA_DIR_OVERRIDE:
    SCHEMA_DIR = Path(SCHEMA_DIR_OVERRIDE)

WAYPOINTS = {
    "remove": ["pregrasp", "grasp", "lift", "place_above", "place", "retreat"],
    "grasp": ["pregrasp", "grasp", "lift"],
}
ALPHA = 5.0 * 3.141592653589793 / 180.0


def urdf_joint_limits(path: Path = URDF) -> dict[str, tuple[float, float] | None]:
    """The robot's movable non-mimic joints in URDF order, with [lower, upper] (None: unlimited)."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    limits: dict[str, tuple[float, float] | None] = {}
    for joint in root.findall("joint"):
        kind = joint.get("type")
        if kind in ("fixed", "floating", "planar") or joint.find("mimic") is not None:
            continue
        limit = joint.find("limit")
        if kind == "continuous" or limit is None:
            limits[str(joint.get("name"))] = None
        else:
            limits[str(joint.get("name"))] = (float(limit.get("lower", "0")), float(limit.get("upper", "0")))
    return limits


def rotate(q: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """Rotates vector `v` by the unit quaternion `q` = [x, y, z, w]."""
    x, y, z, w = q
    vx, vy, vz = v
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2 * (w * cx + ccx), vy + 2 * (w * cy + ccy), vz + 2 * (w * cz + ccz))


def check_plan_structure(
    plan: dict[str, Any],
    scene: dict[str, Any],
    target: str,
    limits: dict[str, tuple[float, float] | None] | None = None,
) -> None:
    """method.md's structural rules of an `ok` plan: steps, waypoints, joints (all of the
    URDF's movable non-mimic joints, within `limits`, default the URDF's), poses, sectors."""
    import math

    from clearway.scene import approach_direction, footprint_radius

    limits = urdf_joint_limits() if limits is None else limits
    assert limits, f"{URDF} names no movable joint"
    objects = {o["id"]: copy_obj(o) for o in scene["objects"]}
    steps = plan["steps"]
    assert plan["status"] == "ok" and plan["target"] == target
    assert steps and steps[-1]["action"] == "grasp" and steps[-1]["object"] == target
    removed = [s["object"] for s in steps[:-1]]
    assert all(s["action"] == "remove" for s in steps[:-1])
    assert target not in removed and len(set(removed)) == len(removed)
    n_sectors = round((math.pi / 2) / ALPHA)
    for k, step in enumerate(steps):
        where = f"step {k} ({step['action']} {step['object']})"
        obj = objects[step["object"]]
        assert obj.get("movable", True), f"{where}: the object is not movable"
        assert step["arm"] in plan["arms"], f"{where}: arm {step['arm']} not allowed"
        assert 0 <= step["sector"] < n_sectors
        assert step["phi"] == approx_abs((step["sector"] + 0.5) * ALPHA), f"{where}: phi does not match its sector"
        names = [w["name"] for w in step["waypoints"]]
        assert names == WAYPOINTS[step["action"]], f"{where}: waypoints {names}"
        for w in step["waypoints"]:
            q = w["tcp"]["quaternion"]
            assert abs(math.sqrt(sum(c * c for c in q)) - 1.0) < 1e-6, f"{where} {w['name']}: quaternion not unit"
            assert set(w["joints"]) == set(limits), (
                f"{where} {w['name']}: joints differ from the URDF's: "
                f"missing {sorted(set(limits) - set(w['joints']))}, extra {sorted(set(w['joints']) - set(limits))}")
            for name, value in w["joints"].items():
                assert math.isfinite(value), f"{where} {w['name']}: {name} = {value}"
                lim = limits[name]
                if lim is not None:
                    assert lim[0] - 1e-9 <= value <= lim[1] + 1e-9, f"{where} {w['name']}: {name} = {value} outside {lim}"
        # The grasp pose of method.md: TCP at c + (r + 0.02) u, at z_g, its z axis along -u.
        c = obj["position"]
        u = approach_direction((c[0], c[1]), step["arm"], step["phi"])
        h = obj["shape"]["height"] if obj["shape"]["type"] == "cylinder" else obj["shape"]["size"][2]
        r = footprint_radius(obj) + 0.02
        grasp = step["waypoints"][1]["tcp"]
        want = (c[0] + r * u[0], c[1] + r * u[1], c[2] + min(0.5 * h, h - 0.02))
        assert max(abs(a - b) for a, b in zip(grasp["position"], want)) < 1e-6, f"{where}: grasp TCP {grasp['position']} != {want}"
        z_axis = rotate(grasp["quaternion"], (0.0, 0.0, 1.0))
        assert max(abs(a + b) for a, b in zip(z_axis, (u[0], u[1], 0.0))) < 1e-6, f"{where}: TCP z is not -u"
        u3 = (u[0], u[1], 0.0)
        up = (0.0, 0.0, 1.0)

        def near(name: str, got: Sequence[float], expected: Sequence[float]) -> None:
            assert max(abs(a - b) for a, b in zip(got, expected)) < 1e-6, f"{where} {name}: {got} != {expected}"

        poses = {w["name"]: w["tcp"] for w in step["waypoints"]}
        near("pregrasp", poses["pregrasp"]["position"], [want[i] + 0.10 * u3[i] for i in range(3)])
        near("lift", poses["lift"]["position"], [want[i] + 0.05 * up[i] for i in range(3)])
        if step["action"] == "remove":
            px, py = step["place"]
            place = (want[0] + px - c[0], want[1] + py - c[1], want[2])
            near("place", poses["place"]["position"], place)
            near("place_above", poses["place_above"]["position"], [place[i] + 0.05 * up[i] for i in range(3)])
            near("retreat", poses["retreat"]["position"], [place[i] + 0.10 * u3[i] for i in range(3)])
            near("place orientation", rotate(poses["place"]["quaternion"], (0.0, 0.0, 1.0)), z_axis)
            obj["position"] = [px, py, c[2]]


def copy_obj(o: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of an object."""
    return json.loads(json.dumps(o))


def approx_abs(value: float, tol: float = 1e-9) -> Any:
    """`pytest.approx` with an absolute tolerance."""
    return pytest.approx(value, abs=tol)


def request_arms(fixture: dict[str, Any]) -> list[str] | None:
    """The fixture's `request.arms` where its text does not name a hand (it then says itself)."""
    text = fixture["request"]["command"].lower()
    if "right hand" in text or "left hand" in text or "right arm" in text or "left arm" in text:
        return None
    return list(fixture["request"]["arms"])


class DaemonClients:
    """A daemon of its own with a session, commander and perception publisher connected to it."""

    def __init__(self, daemon: DaemonProcess) -> None:
        self.daemon = daemon
        self.session = open_session(connect=daemon.listen)
        self.commander = Commander(self.session, daemon.robot, timeout=60.0)
        self.perception = PerceptionPublisher(self.session, daemon.robot)

    def close(self) -> int:
        """Closes the clients, stops the daemon and returns its exit code."""
        self.perception.close()
        self.session.close()
        return self.daemon.stop()


@pytest.fixture
def fresh_daemon() -> Iterator[DaemonClients]:
    """A daemon started for one test (no plans of other tests in its plan book)."""
    clients = DaemonClients(DaemonProcess("justin", listen=[endpoint(free_port())]).start())
    yield clients
    code = clients.close()
    assert code == 0, f"clearwayd exited with {code} after SIGTERM:\n{clients.daemon.log_tail()}"


class StatusLog:
    """Every plan status the daemon publishes."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.statuses: list[dict[str, Any]] = []
        self.sub = session.declare_subscriber(Keys("justin").plan_status_wildcard, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.statuses.append(json.loads(sample.payload.to_bytes()))

    def states(self, plan_id: str) -> list[str]:
        with self.lock:
            return [s["state"] for s in self.statuses if s["plan_id"] == plan_id]

    def last(self, plan_id: str) -> dict[str, Any] | None:
        with self.lock:
            mine = [s for s in self.statuses if s["plan_id"] == plan_id]
        return mine[-1] if mine else None
