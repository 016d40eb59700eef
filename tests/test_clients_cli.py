"""The `clearway` console script against an in-process stand-in of the daemon."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import SCENES_DIR, endpoint, free_port, load_fixture
from test_clients_plots import paper_plan

from clearway import open_session
from clearway.cli import main
from clearway.keys import Keys


def _respond_with_paper_plan(key: str, payload: bytes | None) -> Any:
    plan, objects = paper_plan()
    if key.endswith("/command"):
        body = json.loads(payload or b"{}")
        if "purple" in body.get("text", ""):
            return ("err", {"code": "unknown_target", "message": "nothing purple on the table"})
        return plan
    if key.endswith("/world"):
        return {"robot": "justin", "revision": 4, "table": {"x": [0.3, 1.1], "y": [-0.8, 0.8], "thickness": 0.05},
                "objects": objects}
    return {"object": "T", "world_revision": 4, "histograms": plan["diagnostics"]["histograms"],
            "reachability": [], "tree": plan["diagnostics"]["tree"]}


def test_command_world_and_explain_print_json_and_plot(fake_daemon: Any, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    fake = fake_daemon(_respond_with_paper_plan)
    common = ["--connect", fake.endpoint, "--timeout", "10"]
    out_png = tmp_path / "plan.png"
    assert main(["command", "grasp the green bottle", "--arms", "right", "--checks", "heuristic",
                 "--plot", str(out_png), *common]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert [s["object"] for s in printed["steps"]] == ["1", "2", "T"]
    assert json.loads(fake.received[0][1]) == {"text": "grasp the green bottle", "arms": ["right"],
                                               "checks": "heuristic"}
    assert out_png.stat().st_size > 10_000
    assert main(["world", *common]) == 0
    assert json.loads(capsys.readouterr().out)["revision"] == 4
    explain_png = tmp_path / "explain.png"
    assert main(["explain", "T", "--plot", str(explain_png), *common]) == 0
    assert json.loads(capsys.readouterr().out)["object"] == "T"
    assert explain_png.stat().st_size > 10_000


def test_daemon_error_exits_non_zero_with_its_code(fake_daemon: Any, capsys: pytest.CaptureFixture[str]) -> None:
    fake = fake_daemon(_respond_with_paper_plan)
    assert main(["command", "grasp the purple cup", "--connect", fake.endpoint, "--timeout", "10"]) == 1
    assert "unknown_target: nothing purple on the table" in capsys.readouterr().err


def test_scene_publish_puts_the_fixture_scene(fake_daemon: Any) -> None:
    import threading

    import zenoh

    fake = fake_daemon(_respond_with_paper_plan)
    got: list[dict[str, Any]] = []
    arrived = threading.Event()

    def on_scene(sample: zenoh.Sample) -> None:
        got.append(json.loads(sample.payload.to_bytes()))
        arrived.set()

    sub = fake.session.declare_subscriber("clearway/justin_b/perception/scene", on_scene)
    try:
        import time

        time.sleep(0.2)
        assert main(["scene", "publish", str(SCENES_DIR / "walled.json"), "--robot", "justin_b",
                     "--connect", fake.endpoint]) == 0
        assert arrived.wait(5)
        assert got[0] == load_fixture("walled")["scene"]
    finally:
        sub.undeclare()


def test_command_text_that_is_a_json_object_is_sent_as_a_structured_command(
        fake_daemon: Any, capsys: pytest.CaptureFixture[str]) -> None:
    fake = fake_daemon(_respond_with_paper_plan)
    common = ["--connect", fake.endpoint, "--timeout", "10"]
    assert main(["command", '  {"task": "grasp", "target": {"id": "T"}}', "--arms", "left", *common]) == 0
    assert json.loads(fake.received[-1][1]) == {"task": "grasp", "target": {"id": "T"}, "arms": ["left"]}
    # --arms and --checks override what the JSON says.
    assert main(["command", '{"text": "grasp T", "arms": ["right"], "checks": "full"}', "--arms", "left",
                 "--checks", "heuristic", *common]) == 0
    assert json.loads(fake.received[-1][1]) == {"text": "grasp T", "arms": ["left"], "checks": "heuristic"}
    capsys.readouterr()


def test_command_that_is_broken_json_is_refused_with_its_position_and_not_sent(
        fake_daemon: Any, capsys: pytest.CaptureFixture[str]) -> None:
    fake = fake_daemon(_respond_with_paper_plan)
    assert main(["command", '{"task": grasp}', "--connect", fake.endpoint, "--timeout", "10"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: ") and "not valid JSON" in err and "line 1 column 10" in err
    assert "Traceback" not in err
    assert fake.received == []


@pytest.mark.parametrize("verb", [["command", "grasp the green bottle"], ["explain", "T"]])
@pytest.mark.parametrize("plot, message", [
    ("missing-dir/plan.png", "does not exist"),
    ("plan.txt", ".txt is not a picture format"),
    ("plan", "has no extension"),
    (".", "is a directory"),
])
def test_a_bad_plot_path_is_refused_before_anything_is_sent(
        fake_daemon: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        verb: list[str], plot: str, message: str) -> None:
    fake = fake_daemon(_respond_with_paper_plan)
    assert main([*verb, "--plot", str(tmp_path / plot), "--connect", fake.endpoint, "--timeout", "10"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: --plot: ") and message in err, err
    assert fake.received == [], "the command was sent although its plot could not be written"
    assert list(tmp_path.iterdir()) == []


class SceneDaemon:
    """A stand-in of the daemon's scene handling: answers world gets with its revision and
    takes a scene put (revision + 1), refuses it (a `RejectionMsg` on `rejected`, naming the
    scene key) or ignores it. Puts are handled on a worker thread, not in a Zenoh callback."""

    def __init__(self, behaviour: str, robot: str = "justin") -> None:
        self.endpoint = endpoint(free_port())
        self.session = open_session(listen=[self.endpoint])
        self.keys = Keys(robot)
        self.behaviour = behaviour
        self.revision = 7
        self.scenes: list[dict[str, Any]] = []
        self._world = self.session.declare_queryable(self.keys.world)
        self._scene_sub = self.session.declare_subscriber(self.keys.scene)
        self._threads = [threading.Thread(target=self._serve_world, daemon=True),
                         threading.Thread(target=self._take_scenes, daemon=True)]
        for t in self._threads:
            t.start()

    def _serve_world(self) -> None:
        for query in self._world:
            try:
                query.reply(self.keys.world, json.dumps({"robot": "justin", "revision": self.revision,
                                                         "objects": [], "held": []}))
            finally:
                query.drop()

    def _take_scenes(self) -> None:
        for sample in self._scene_sub:
            scene = json.loads(sample.payload.to_bytes())
            self.scenes.append(scene)
            if self.behaviour == "take":
                self.revision += 1
            elif self.behaviour == "refuse":
                rejection = {"key": str(sample.key_expr),
                             "error": {"code": "invalid_value", "message": 'two objects have the id "a"'}}
                self.session.put(self.keys.rejected, json.dumps(rejection))

    def close(self) -> None:
        """Undeclares everything and closes the session."""
        self._world.undeclare()
        self._scene_sub.undeclare()
        for t in self._threads:
            t.join(timeout=5.0)
        self.session.close()


@pytest.fixture
def scene_daemon() -> Any:
    """Makes `SceneDaemon`s that are closed at the end of the test."""
    made: list[SceneDaemon] = []

    def make(behaviour: str) -> SceneDaemon:
        made.append(SceneDaemon(behaviour))
        return made[-1]

    yield make
    for fake in made:
        fake.close()


def _publish(fake: SceneDaemon, *extra: str) -> int:
    return main(["scene", "publish", str(SCENES_DIR / "walled.json"), "--connect", fake.endpoint, *extra])


def test_scene_publish_confirms_the_daemon_took_the_scene(scene_daemon: Any,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    fake = scene_daemon("take")
    assert _publish(fake, "--timeout", "10") == 0
    err = capsys.readouterr().err
    assert "published 13 objects" in err and "revision 8" in err and "warning" not in err, err
    assert fake.scenes == [load_fixture("walled")["scene"]]


def test_scene_publish_fails_when_the_daemon_refuses_the_scene(scene_daemon: Any,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    fake = scene_daemon("refuse")
    assert _publish(fake, "--timeout", "10") == 1
    err = capsys.readouterr().err
    assert err.startswith("clearway: the daemon refused the scene: ") and 'two objects have the id "a"' in err, err
    assert "published" not in err


def test_scene_publish_warns_when_the_daemon_says_nothing(scene_daemon: Any,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    fake = scene_daemon("ignore")
    started = time.monotonic()
    assert _publish(fake, "--timeout", "1") == 0
    assert time.monotonic() - started < 5, "the wait for a confirmation is not bounded by --timeout"
    err = capsys.readouterr().err
    assert "warning" in err and "neither took nor refused" in err and "revision 7" in err, err


def test_scene_publish_without_a_daemon_warns_and_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scene", "publish", str(SCENES_DIR / "walled.json"), "--robot", "nobody_here"]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "no daemon confirmed it" in err and "clearway/nobody_here/world" in err, err
