"""`clearway`: the command-line client of the clearway daemon.

User errors (a bad file, a bad flag, an unreachable daemon, a refused scene) end the program
with `clearway: <message>` on stderr and exit code 1, never a traceback; argparse's usage
errors exit with 2, Ctrl-C with 130, and a closed output pipe quietly with 141.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import orjson
import zenoh

from clearway.commander import Commander
from clearway.errors import ClearwayError, DaemonError, NoReplyError
from clearway.executor import ExecutionRecord, ExecutorSim, FailureInjection
from clearway.keys import Keys
from clearway.perception import PerceptionPublisher
from clearway.scene import Scene, load_scene
from clearway.session import open_session, settings_beside_a_config_file

EXIT_ERROR = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report a Ctrl-C
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as shells report a writer whose reader went away

SCENE_CONFIRM_BOUND = 3.0
"""At most this long (and never longer than --timeout), `scene publish` waits for the
daemon to take or refuse the scene."""
_CONFIRM_POLL = 0.05


class CliError(ClearwayError):
    """A user error the command line itself finds (files, flags), reported as its message."""


def _robot_name(value: str) -> str:
    """argparse type of --robot: a name usable as one key chunk."""
    try:
        return Keys(value).robot
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _plan_id(value: str) -> str:
    """argparse type of a plan id: usable as one key chunk."""
    try:
        Keys().plan(value)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return value


def _seconds(value: str, *, allow_zero: bool) -> float:
    try:
        seconds = float(value)
    except ValueError:
        seconds = math.nan
    if not math.isfinite(seconds) or seconds < 0 or (seconds == 0 and not allow_zero):
        kind = "a non-negative" if allow_zero else "a positive"
        raise argparse.ArgumentTypeError(f"must be {kind} finite number of seconds, not {value!r}")
    return seconds


def _positive_seconds(value: str) -> float:
    """argparse type of --timeout: 0, negative, NaN and infinite waits are refused."""
    return _seconds(value, allow_zero=False)


def _non_negative_seconds(value: str) -> float:
    """argparse type of --step-delay: 0 is no delay."""
    return _seconds(value, allow_zero=True)


def _step_index(value: str) -> int:
    """argparse type of --fail-step: a step index counted from 0."""
    try:
        step = int(value)
    except ValueError:
        step = -1
    if step < 0:
        raise argparse.ArgumentTypeError(f"must be a step index, 0 or more, not {value!r}")
    return step


def _common(suppress: bool) -> argparse.ArgumentParser:
    """The flags every verb takes; `suppress` leaves them unset so that a value given before
    the verb is not overwritten by the verb's default."""

    def default(value: Any) -> Any:
        return argparse.SUPPRESS if suppress else value

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--robot", type=_robot_name, default=default("justin"),
                        help="robot name in the keys (default justin)")
    common.add_argument("--connect", action="append", default=default([]), metavar="EP",
                        help="Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    common.add_argument("--listen", action="append", default=default([]), metavar="EP",
                        help="Zenoh endpoint to listen on (repeatable)")
    common.add_argument("--mode", default=default("peer"), choices=["peer", "client"],
                        help="Zenoh mode (default peer)")
    common.add_argument("--multicast", action="store_true", default=default(False),
                        help="turn multicast scouting on (off by default)")
    common.add_argument("--zenoh-config", default=default(None), metavar="FILE",
                        help="a Zenoh config file (JSON5), used untouched instead of --connect, --listen, "
                             "--mode and --multicast: TLS and authentication are set there as Zenoh documents them")
    common.add_argument("--timeout", type=_positive_seconds, default=default(30.0),
                        help="seconds to wait for a reply (default 30)")
    return common


def _parser() -> argparse.ArgumentParser:
    common = _common(suppress=True)
    parser = argparse.ArgumentParser(prog="clearway", description="Client of the clearway task planner",
                                     parents=[_common(suppress=False)])
    sub = parser.add_subparsers(dest="verb", required=True)

    scene = sub.add_parser("scene", help="publish scenes", parents=[common])
    scene_sub = scene.add_subparsers(dest="scene_verb", required=True)
    publish = scene_sub.add_parser("publish", help="publish a scene file and wait for the daemon to take it",
                                   parents=[common])
    publish.add_argument("file", help="a scene JSON file (or a fixture file with a 'scene' field)")
    publish.add_argument("--serve", action="store_true",
                         help="keep running and answer scene gets until interrupted")

    command = sub.add_parser("command", help="send a command and print the plan", parents=[common])
    command.add_argument("text", help='the command, e.g. "grasp the green bottle", or a JSON object '
                                      '(\'{"task": "grasp", "target": {"id": "cup_3"}}\')')
    command.add_argument("--arms", help="comma-separated arms allowed (right,left)")
    command.add_argument("--checks", choices=["full", "heuristic"], help="checks mode")
    command.add_argument("--plot", metavar="FILE", help="also draw figures 5 and 6 to this picture (.png, .pdf, .svg, ...)")

    sub.add_parser("world", help="print the daemon's world model", parents=[common])

    explain = sub.add_parser("explain", help="histograms and removal tree of an object", parents=[common])
    explain.add_argument("id", help="the object id")
    explain.add_argument("--arms", help="comma-separated arms (right,left)")
    explain.add_argument("--checks", choices=["full", "heuristic"], help="checks mode")
    explain.add_argument("--plot", metavar="FILE", help="draw figures 5 and 6 to this picture (.png, .pdf, .svg, ...)")

    cancel = sub.add_parser("cancel", help="cancel a plan and print its new status", parents=[common])
    cancel.add_argument("plan_id", type=_plan_id, metavar="PLAN_ID", help="the id of the plan to cancel")
    cancel.add_argument("--reason", metavar="TEXT", help="why, for a person: it goes into the plan's status")

    execute = sub.add_parser("execute", help="run the executor simulator until interrupted", parents=[common])
    execute.add_argument("--fail-step", type=_step_index, metavar="K", help="fail step K (from 0) of the first plan")
    execute.add_argument("--step-delay", type=_non_negative_seconds, default=0.0,
                         help="seconds per step (default 0)")
    return parser


def _arms(value: str | None) -> list[str] | None:
    return None if value is None else [a.strip() for a in value.split(",") if a.strip()]


def _print(doc: Any) -> None:
    json.dump(doc, sys.stdout, indent=1)
    sys.stdout.write("\n")


def _say(message: str) -> None:
    """`clearway: message` on stderr; a closed stderr is no reason for a traceback."""
    try:
        print(f"clearway: {message}", file=sys.stderr)
    except OSError:
        pass


def _wait_for_interrupt() -> None:
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        stop.wait()
    except KeyboardInterrupt:
        pass


def _record_line(record: ExecutionRecord) -> str:
    """`p12-3: done after 3 step(s)`, with the reason when there is one."""
    line = f"{record.plan_id}: {record.outcome} after {record.steps_done} step(s)"
    return f"{line}: {record.message}" if record.message else line


def _report_until_interrupted(executor: ExecutorSim) -> None:
    """Prints each plan the executor finishes, as it finishes, until SIGINT or SIGTERM."""
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    printed = 0

    def print_new() -> None:
        nonlocal printed
        records = list(executor.records)
        for record in records[printed:]:
            print(_record_line(record), flush=True)
        printed = len(records)

    try:
        while not stop.wait(0.1):
            print_new()
    except KeyboardInterrupt:
        pass
    print_new()


def _json_error(err: json.JSONDecodeError) -> str:
    return f"{err.msg} at line {err.lineno} column {err.colno}"


def _scene_from_file(path: str) -> Scene:
    """The scene of a file, or a `CliError` naming the file and what is wrong with it."""
    try:
        return load_scene(path)
    except OSError as err:
        raise CliError(f"cannot read the scene file {path!r}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise CliError(f"the scene file {path!r} is not UTF-8 text") from None
    except json.JSONDecodeError as err:
        raise CliError(f"the scene file {path!r} is not valid JSON: {_json_error(err)}") from None
    except ValueError as err:
        raise CliError(f"the scene file {path!r} holds no scene: {err}") from None


def _command_from_text(text: str) -> str | dict[str, Any]:
    """The command to send: a structured command when `text` is a JSON object (the daemon
    never reads a payload that starts with `{` as a sentence either), else the text."""
    if not text.lstrip().startswith("{"):
        return text
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise CliError(f"the command starts with '{{' but is not valid JSON: {_json_error(err)}") from None
    if not isinstance(doc, dict):
        raise CliError("the command starts with '{' but is not a JSON object")
    return doc


def _plot_path(path: str | None) -> str | None:
    """`path` checked before the command is sent, so that no plan is made for nothing."""
    if path is None:
        return None
    from clearway import plots

    try:
        plots.check_output_path(path)
    except ValueError as err:
        raise CliError(f"--plot: {err}") from None
    return path


def _draw(draw: Callable[[], Any], path: str) -> None:
    try:
        draw()
    except OSError as err:
        raise CliError(f"cannot write the plot {path!r}: {err.strerror or err}") from None


_SOURCE_LOCATION = re.compile(r"\s+at \S+\.rs:\d+\.?")
_JSON5_MESSAGE = re.compile(r'msg: "(.*?)(?<!\\)"')


def _zenoh_message(err: zenoh.ZError) -> str:
    """A Zenoh error without the Rust source locations and debug wrapping it comes with."""
    text = str(err)
    found = _JSON5_MESSAGE.search(text)
    if found:
        text = found.group(1)
    return _SOURCE_LOCATION.sub("", text).strip()


def _open(args: argparse.Namespace) -> zenoh.Session:
    if args.zenoh_config is not None:
        beside = [f"--{name}" for name in settings_beside_a_config_file(
            connect=args.connect, listen=args.listen, mode=args.mode, multicast=args.multicast)]
        if beside:
            raise CliError(f"--zenoh-config is used untouched: {', '.join(beside)} cannot be given beside it")
    try:
        return open_session(connect=args.connect, listen=args.listen, mode=args.mode, multicast=args.multicast,
                            config_file=args.zenoh_config)
    except zenoh.ZError as err:
        if args.zenoh_config is not None:
            raise CliError(f"cannot open a Zenoh session with {args.zenoh_config!r}: {_zenoh_message(err)}") from None
        hint = ""
        if args.mode == "client":
            hint = " (client mode needs a Zenoh router reachable through --connect EP)"
        raise CliError(f"cannot open a Zenoh session: {_zenoh_message(err)}{hint}") from None


class _SceneRefusals:
    """The daemon's refusals of puts on the scene key, seen through `rejected`.

    The callback only parses and records, then sets an event; the waiting is done outside it.
    """

    def __init__(self, session: zenoh.Session, keys: Keys) -> None:
        self._scene_key = keys.scene
        self._lock = threading.Lock()
        self._refusal: DaemonError | None = None
        self.arrived = threading.Event()
        self._sub = session.declare_subscriber(keys.rejected, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            doc = orjson.loads(sample.payload.to_bytes())
        except orjson.JSONDecodeError:
            return
        if not isinstance(doc, dict) or doc.get("key") != self._scene_key:
            return
        error = doc.get("error") if isinstance(doc.get("error"), dict) else {}
        refusal = DaemonError(str(error.get("code", "internal")), str(error.get("message", "")), self._scene_key)
        with self._lock:
            self._refusal = refusal
        self.arrived.set()

    def clear(self) -> None:
        """Forgets refusals so far (of puts made before ours)."""
        with self._lock:
            self._refusal = None
            self.arrived.clear()

    def refusal(self) -> DaemonError | None:
        """The last refusal since `clear`, if any."""
        with self._lock:
            return self._refusal

    def raise_if_refused(self) -> None:
        """Raises `CliError` with the daemon's reason when it refused the scene since `clear`."""
        refusal = self.refusal()
        if refusal is not None:
            raise CliError(f"the daemon refused the scene: {refusal.code}: {refusal.message}")

    def close(self) -> None:
        self._sub.undeclare()


def _confirm_scene(commander: Commander, refusals: _SceneRefusals, before: int, bound: float) -> int | None:
    """Waits up to `bound` s for the daemon to take the scene: its world's new revision, or
    None when it neither took nor refused it in time. Raises `CliError` when it refused it."""
    deadline = time.monotonic() + bound
    while True:
        refusals.arrived.wait(_CONFIRM_POLL)
        refusals.raise_if_refused()
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        try:
            revision = int(commander.world(timeout=left).get("revision", 0))
        except NoReplyError:
            return None
        if revision > before:
            # The daemon handles puts in order: a refusal of ours would have come first.
            refusals.raise_if_refused()
            return revision


def _publish_scene(session: zenoh.Session, commander: Commander, args: argparse.Namespace, scene: Scene) -> None:
    """Publishes `scene` and reports whether the daemon took it (a higher world revision),
    refused it (exit 1), or did not say (a warning: perception may publish with no daemon up)."""
    keys = commander.keys
    bound = min(commander.timeout, SCENE_CONFIRM_BOUND)
    count = len(scene["objects"])
    refusals = _SceneRefusals(session, keys)
    try:
        publisher = PerceptionPublisher(session, keys.robot)
        try:
            before: int | None = None
            silence: NoReplyError | None = None
            try:
                before = int(commander.world(timeout=bound).get("revision", 0))
            except NoReplyError as err:
                silence = err
            refusals.clear()
            publisher.publish_scene(scene)
            if before is None:
                _say(f"warning: published {count} objects on {keys.scene}, but no daemon confirmed it: {silence}")
            else:
                revision = _confirm_scene(commander, refusals, before, bound)
                if revision is None:
                    _say(f"warning: published {count} objects on {keys.scene}, but the daemon neither took "
                         f"nor refused it within {bound:.1f} s (its world was at revision {before})")
                else:
                    print(f"published {count} objects on {keys.scene}: the daemon's world is at revision "
                          f"{revision}", file=sys.stderr)
            if args.serve:
                _wait_for_interrupt()
        finally:
            publisher.close()
    finally:
        refusals.close()


def run(args: argparse.Namespace) -> int:
    """Runs one parsed command line; returns the exit code."""
    # Everything that needs no network is checked before a session is opened.
    try:
        scene = _scene_from_file(args.file) if args.verb == "scene" else None
        command = _command_from_text(args.text) if args.verb == "command" else None
        plot = _plot_path(args.plot) if args.verb in ("command", "explain") else None
        session = _open(args)
    except CliError as err:
        _say(str(err))
        return EXIT_ERROR
    try:
        commander = Commander(session, args.robot, timeout=args.timeout)
        if args.verb == "scene":
            assert scene is not None
            _publish_scene(session, commander, args, scene)
        elif args.verb == "command":
            assert command is not None
            plan = commander.command(command, arms=_arms(args.arms), checks=args.checks)
            _print(plan)
            if plot:
                from clearway import plots

                world = commander.world()
                _draw(lambda: plots.plot_plan(plan, world["objects"], plot, world.get("table")), plot)
        elif args.verb == "world":
            _print(commander.world())
        elif args.verb == "explain":
            reply = commander.explain(args.id, arms=_arms(args.arms), checks=args.checks)
            _print(reply)
            if plot:
                from clearway import plots

                world = commander.world()
                _draw(lambda: plots.plot_explain(reply, world["objects"], plot, world.get("table")), plot)
        elif args.verb == "cancel":
            _print(commander.cancel(args.plan_id, args.reason))
        elif args.verb == "execute":
            failures = [] if args.fail_step is None else [FailureInjection(0, args.fail_step)]
            with ExecutorSim(session, args.robot, failures=failures, step_delay=args.step_delay) as executor:
                _say(f"executing the plans published on {executor.keys.plans_wildcard}; interrupt to stop")
                _report_until_interrupted(executor)
                _say(f"executed {len(executor.records)} plan(s)")
    except ClearwayError as err:
        _say(str(err))
        return EXIT_ERROR
    except zenoh.ZError as err:
        _say(f"zenoh: {_zenoh_message(err)}")
        return EXIT_ERROR
    finally:
        session.close()
    return 0


def _detach_stdout() -> None:
    """Points stdout at /dev/null, so that the interpreter's last flush of what is still
    buffered does not fail again and print `Exception ignored ... BrokenPipeError`."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """The console script's entry point."""
    args = _parser().parse_args(argv)
    try:
        code = run(args)
        # A reader that went away shows up here, while it can still be handled.
        sys.stdout.flush()
        return code
    except KeyboardInterrupt:
        _say("interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _detach_stdout()
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
