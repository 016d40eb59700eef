"""The daemon behind TLS with client certificates, a user/password check and access control, set up by a Zenoh
config file that `clearwayd --zenoh-config` takes untouched, and clients that connect with
their own config files (the `clearway` CLI through its `--zenoh-config`)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import trustme
from conftest import DaemonProcess, endpoint, free_port, load_fixture, publish_and_wait

from clearway import Commander, NoReplyError, PerceptionPublisher, open_session

#: Who may connect, as Zenoh's user/password dictionary reads it: `user:password` per line.
USERS = {"operator": "tabletop-7", "camera": "frames-30hz"}


@dataclass
class SecureNetwork:
    """A daemon listening on TLS only, and what a client needs to reach it."""

    daemon: DaemonProcess
    folder: Path
    locator: str
    ca: Path
    client_cert: Path
    client_key: Path

    def client_config(self, *, user: str | None = "operator", password: str | None = None,
                      certificate: bool = True, locator: str | None = None) -> Path:
        """A client's Zenoh config file: connects to the daemon over TLS, trusting the test CA,
        with the client certificate (unless `certificate` is false) and the user's password
        (the right one unless `password` is given; none when `user` is None)."""
        tls: dict[str, Any] = {"root_ca_certificate": str(self.ca)}
        if certificate:
            tls |= {"enable_mtls": True, "connect_certificate": str(self.client_cert),
                    "connect_private_key": str(self.client_key)}
        config: dict[str, Any] = {
            "mode": "peer",
            "scouting": {"multicast": {"enabled": False}},
            "connect": {"endpoints": [locator or self.locator]},
            "transport": {"link": {"tls": tls}},
        }
        if user is not None:
            config["transport"]["auth"] = {"usrpwd": {"user": user, "password": password or USERS[user]}}
        name = f"client-{user}-{password or 'ok'}-{'cert' if certificate else 'nocert'}-{abs(hash(locator))}.json5"
        path = self.folder / name
        path.write_text(json.dumps(config, indent=2), encoding="utf-8")
        return path


@pytest.fixture(scope="module")
def secure(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SecureNetwork]:
    """A test CA, a server certificate for localhost and a client certificate, and a daemon that
    listens on `tls/localhost:PORT` only, asks for client certificates (mutual TLS) and checks
    users against a password dictionary."""
    folder = tmp_path_factory.mktemp("tls")
    ca = trustme.CA()
    server = ca.issue_cert("localhost", "127.0.0.1")
    client = ca.issue_cert("clearway-client")
    paths = {name: folder / name for name in ("ca.pem", "server.pem", "server.key", "client.pem", "client.key")}
    ca.cert_pem.write_to_path(str(paths["ca.pem"]))
    server.cert_chain_pems[0].write_to_path(str(paths["server.pem"]))
    server.private_key_pem.write_to_path(str(paths["server.key"]))
    client.cert_chain_pems[0].write_to_path(str(paths["client.pem"]))
    client.private_key_pem.write_to_path(str(paths["client.key"]))
    users = folder / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in USERS.items()), encoding="utf-8")
    locator = f"tls/localhost:{free_port()}"
    daemon_config = {
        "mode": "peer",
        "scouting": {"multicast": {"enabled": False}},
        "listen": {"endpoints": [locator]},
        "transport": {
            "link": {"tls": {
                "root_ca_certificate": str(paths["ca.pem"]),
                "listen_certificate": str(paths["server.pem"]),
                "listen_private_key": str(paths["server.key"]),
                "enable_mtls": True,
            }},
            "auth": {"usrpwd": {"dictionary_file": str(users)}},
        },
        # The camera's user may publish scenes and read the world, not command the robot.
        "access_control": {
            "enabled": True,
            "default_permission": "allow",
            "rules": [{"id": "no-commands", "messages": ["query", "put"], "flows": ["ingress"],
                       "permission": "deny", "key_exprs": ["clearway/*/command"]}],
            "subjects": [{"id": "cameras", "usernames": ["camera"]}],
            "policies": [{"rules": ["no-commands"], "subjects": ["cameras"]}],
        },
    }
    daemon_file = folder / "clearwayd-zenoh.json5"
    daemon_file.write_text(json.dumps(daemon_config, indent=2), encoding="utf-8")
    daemon = DaemonProcess(extra_args=["--zenoh-config", str(daemon_file)])
    network = SecureNetwork(daemon, folder, locator, paths["ca.pem"], paths["client.pem"], paths["client.key"])
    daemon.start(wait_config=network.client_config())
    yield network
    assert daemon.stop() == 0, daemon.log_tail()


def _sees_the_daemon(config: Path) -> bool:
    """Whether a session opened with `config` sees the daemon's liveliness token within 2 s."""
    session = open_session(config_file=config)
    try:
        return Commander(session).is_alive(timeout=2.0)
    finally:
        session.close()


def _still_served(secure: SecureNetwork) -> None:
    """The daemon is running and a client with the right credentials reaches it."""
    assert secure.daemon.running(), secure.daemon.log_tail()
    session = open_session(config_file=secure.client_config())
    try:
        Commander(session).wait_alive(timeout=15.0)
    finally:
        session.close()


def test_a_client_with_its_certificate_and_password_gets_plans_over_tls(secure: SecureNetwork) -> None:
    camera = open_session(config_file=secure.client_config(user="camera"))
    operator = open_session(config_file=secure.client_config(user="operator"))
    try:
        perception = PerceptionPublisher(camera)
        commander = Commander(operator, timeout=60)
        commander.wait_alive(timeout=15.0)
        try:
            world = publish_and_wait(perception, commander, load_fixture("paper-exp1"))
            plan = commander.command("grasp the green bottle with the right hand", checks="heuristic")
            assert plan["status"] == "ok" and plan["target"] == "T"
            assert plan["world_revision"] == world["revision"]
            assert [s["action"] for s in plan["steps"]][-1] == "grasp"
        finally:
            perception.close()
    finally:
        operator.close()
        camera.close()


def test_access_control_keeps_the_camera_from_commanding(secure: SecureNetwork) -> None:
    camera = open_session(config_file=secure.client_config(user="camera"))
    try:
        commander = Commander(camera, timeout=3)
        commander.wait_alive(timeout=15.0)
        perception = PerceptionPublisher(camera)
        try:
            publish_and_wait(perception, commander, load_fixture("paper-exp1"))
        finally:
            perception.close()
        assert commander.world()["robot"] == "justin", "the camera may read the world"
        with pytest.raises(NoReplyError):
            commander.command("grasp the green bottle", checks="heuristic")
    finally:
        camera.close()
    operator = open_session(config_file=secure.client_config(user="operator"))
    try:
        plan = Commander(operator, timeout=60).command("grasp the green bottle", checks="heuristic")
        assert plan["status"] == "ok" and plan["target"] == "T", "the operator may"
    finally:
        operator.close()


@pytest.mark.parametrize("case", ["wrong password", "unknown user", "no password", "no client certificate"])
def test_clients_without_the_credentials_are_turned_away(secure: SecureNetwork, case: str) -> None:
    config = {
        "wrong password": lambda: secure.client_config(password="guess"),
        "unknown user": lambda: secure.client_config(user="camera", password="frames-30hz-x"),
        "no password": lambda: secure.client_config(user=None),
        "no client certificate": lambda: secure.client_config(certificate=False),
    }[case]()
    assert not _sees_the_daemon(config), case
    _still_served(secure)


def test_plain_tcp_does_not_reach_a_tls_only_daemon(secure: SecureNetwork) -> None:
    port = secure.locator.rsplit(":", 1)[1]
    session = open_session(connect=[endpoint(int(port))])
    try:
        assert not Commander(session).is_alive(timeout=2.0)
    finally:
        session.close()
    _still_served(secure)


def test_the_cli_reaches_the_daemon_through_its_zenoh_config(secure: SecureNetwork) -> None:
    config = secure.client_config()
    cli = [sys.executable, "-m", "clearway.cli", "--zenoh-config", str(config)]
    out = subprocess.run(cli + ["world"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["robot"] == "justin"
    refused = subprocess.run(cli + ["--connect", "tcp/127.0.0.1:1", "world"], capture_output=True, text=True, timeout=60)
    assert refused.returncode != 0
    assert "--zenoh-config is used untouched: --connect cannot be given beside it" in refused.stderr, refused.stderr
