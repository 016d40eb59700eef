"""The daemon behind TLS with client certificates, a user/password check and access control,
set up by the example Zenoh config that `clearwayd --zenoh-config` takes untouched, and clients
that connect with the example client config (the `clearway` CLI through its
`--zenoh-config`)."""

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
import zenoh
from conftest import REPO, DaemonProcess, endpoint, free_port, load_fixture, publish_and_wait

from clearway import Commander, NoReplyError, PerceptionPublisher, open_session

#: Who may connect, as Zenoh's user/password dictionary reads it: `user:password` per line.
USERS = {"operator": "tabletop-7", "camera": "frames-30hz"}


#: The example configs of both sides that the tests run.
DAEMON_EXAMPLE = REPO / "config" / "zenoh" / "clearwayd-tls.json5"
CLIENT_EXAMPLE = REPO / "config" / "zenoh" / "client-tls.json5"


def config_from(example: Path, settings: dict[str, Any], path: Path) -> Path:
    """Writes to `path` the Zenoh config of file `example` with `settings` (key path: value)
    put in, as Zenoh reads and writes it; returns `path`."""
    config = zenoh.Config.from_file(str(example))
    for key, value in settings.items():
        config.insert_json5(key, json.dumps(value))
    path.write_text(str(config), encoding="utf-8")
    return path


@dataclass
class SecureNetwork:
    """A daemon listening on TLS only, and what a client needs to reach it."""

    daemon: DaemonProcess
    folder: Path
    locator: str

    def client_config(self, *, user: str | None = "operator", password: str | None = None,
                      certificate: bool = True) -> Path:
        """The example client config (config/zenoh/client-tls.json5) pointed at the daemon and
        the test CA's files, as `user` with the right password (or `password`; no user and
        password at all when `user` is None), with its client certificate unless
        `certificate` is false."""
        certs = self.folder / "certs"
        settings: dict[str, Any] = {
            "connect/endpoints": [self.locator],
            "transport/link/tls/root_ca_certificate": str(certs / "ca.pem"),
            "transport/link/tls/connect_certificate": str(certs / "client.pem"),
            "transport/link/tls/connect_private_key": str(certs / "client.key"),
            "transport/auth/usrpwd/user": user,
            "transport/auth/usrpwd/password": (password or USERS[user]) if user is not None else None,
        }
        if not certificate:
            settings |= {"transport/link/tls/enable_mtls": False, "transport/link/tls/connect_certificate": None,
                         "transport/link/tls/connect_private_key": None}
        name = f"client-{user}-{password or 'ok'}-{'cert' if certificate else 'nocert'}.json5"
        return config_from(CLIENT_EXAMPLE, settings, self.folder / name)


@pytest.fixture(scope="module")
def secure(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SecureNetwork]:
    """A test CA, a server certificate for localhost and a client certificate, a password
    file, and a daemon run with the example config (config/zenoh/clearwayd-tls.json5) on a
    free loopback port: TLS only, client certificates asked for, users checked, and the
    camera's user kept from commanding."""
    folder = tmp_path_factory.mktemp("tls")
    certs = folder / "certs"
    certs.mkdir()
    ca = trustme.CA()
    server = ca.issue_cert("localhost", "127.0.0.1")
    client = ca.issue_cert("clearway-client")
    ca.cert_pem.write_to_path(str(certs / "ca.pem"))
    server.cert_chain_pems[0].write_to_path(str(certs / "server.pem"))
    server.private_key_pem.write_to_path(str(certs / "server.key"))
    client.cert_chain_pems[0].write_to_path(str(certs / "client.pem"))
    client.private_key_pem.write_to_path(str(certs / "client.key"))
    users = folder / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in USERS.items()), encoding="utf-8")
    locator = f"tls/localhost:{free_port()}"
    daemon_file = config_from(DAEMON_EXAMPLE, {
        "listen/endpoints": [locator],
        "transport/link/tls/root_ca_certificate": str(certs / "ca.pem"),
        "transport/link/tls/listen_certificate": str(certs / "server.pem"),
        "transport/link/tls/listen_private_key": str(certs / "server.key"),
        "transport/auth/usrpwd/dictionary_file": str(users),
    }, folder / "clearwayd-zenoh.json5")
    daemon = DaemonProcess(extra_args=["--zenoh-config", str(daemon_file)])
    network = SecureNetwork(daemon, folder, locator)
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
        "unknown user": lambda: secure.client_config(user="visitor", password="tabletop-7"),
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
