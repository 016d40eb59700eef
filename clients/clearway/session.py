"""Opening Zenoh sessions the way every clearway client does."""

from __future__ import annotations

import json
from collections.abc import Sequence
from os import PathLike

import zenoh


def session_config(
    *,
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    mode: str = "peer",
    multicast: bool = False,
) -> zenoh.Config:
    """A Zenoh config: `mode` (peer, client or router), endpoints, multicast scouting off by default.

    With multicast off, sessions only find each other through `connect`/`listen` endpoints,
    which keeps tests on loopback and away from other Zenoh nodes on the network.
    """
    if mode not in ("peer", "client", "router"):
        raise ValueError(f"mode must be peer, client or router, not {mode!r}")
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("scouting/multicast/enabled", "true" if multicast else "false")
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    return config


def settings_beside_a_config_file(*, connect: Sequence[str], listen: Sequence[str], mode: str,
                                  multicast: bool) -> list[str]:
    """The names of the settings given other than their defaults, which a Zenoh config file
    would leave unused: `open_session` refuses them beside one."""
    return [name for name, is_set in (("connect", bool(connect)), ("listen", bool(listen)),
                                      ("mode", mode != "peer"), ("multicast", multicast)) if is_set]


def open_session(
    *,
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    mode: str = "peer",
    multicast: bool = False,
    config_file: str | PathLike[str] | None = None,
) -> zenoh.Session:
    """Opens a session with `session_config`, or with the Zenoh config file `config_file`
    taken untouched (TLS, authentication, access control as Zenoh documents them); the caller
    closes it.

    `config_file` replaces the other settings, so giving one of them beside it is refused:
    it would be ignored. What the file leaves out takes Zenoh's own defaults (multicast
    scouting on), as the daemon's `--zenoh-config` does.
    """
    if config_file is not None:
        given = settings_beside_a_config_file(connect=connect, listen=listen, mode=mode, multicast=multicast)
        if given:
            raise ValueError(f"a Zenoh config file is used untouched: {', '.join(given)} cannot be set beside it")
        return zenoh.open(zenoh.Config.from_file(str(config_file)))
    return zenoh.open(session_config(connect=connect, listen=listen, mode=mode, multicast=multicast))
