"""The `clearway` console script against an in-process stand-in of the daemon."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from conftest import SCENES_DIR, load_fixture
from test_clients_plots import paper_plan

from clearway.cli import main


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
