"""`clearway`: the command-line client of the clearway daemon."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from clearway.commander import Commander
from clearway.errors import ClearwayError
from clearway.executor import ExecutorSim, FailureInjection
from clearway.perception import PerceptionPublisher
from clearway.session import open_session


def _common(suppress: bool) -> argparse.ArgumentParser:
    """The flags every verb takes; `suppress` leaves them unset so that a value given before
    the verb is not overwritten by the verb's default."""

    def default(value: Any) -> Any:
        return argparse.SUPPRESS if suppress else value

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--robot", default=default("justin"), help="robot name in the keys (default justin)")
    common.add_argument("--connect", action="append", default=default([]), metavar="EP",
                        help="Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    common.add_argument("--listen", action="append", default=default([]), metavar="EP",
                        help="Zenoh endpoint to listen on (repeatable)")
    common.add_argument("--mode", default=default("peer"), choices=["peer", "client"],
                        help="Zenoh mode (default peer)")
    common.add_argument("--multicast", action="store_true", default=default(False),
                        help="turn multicast scouting on (off by default)")
    common.add_argument("--timeout", type=float, default=default(30.0),
                        help="seconds to wait for a reply (default 30)")
    return common


def _parser() -> argparse.ArgumentParser:
    common = _common(suppress=True)
    parser = argparse.ArgumentParser(prog="clearway", description="Client of the clearway task planner",
                                     parents=[_common(suppress=False)])
    sub = parser.add_subparsers(dest="verb", required=True)

    scene = sub.add_parser("scene", help="publish scenes", parents=[common])
    scene_sub = scene.add_subparsers(dest="scene_verb", required=True)
    publish = scene_sub.add_parser("publish", help="publish a scene file", parents=[common])
    publish.add_argument("file", help="a scene JSON file (or a fixture file with a 'scene' field)")
    publish.add_argument("--serve", action="store_true",
                         help="keep running and answer scene gets until interrupted")

    command = sub.add_parser("command", help="send a command and print the plan", parents=[common])
    command.add_argument("text", help='the command, e.g. "grasp the green bottle"')
    command.add_argument("--arms", help="comma-separated arms allowed (right,left)")
    command.add_argument("--checks", choices=["full", "heuristic"], help="checks mode")
    command.add_argument("--plot", metavar="FILE", help="also draw figures 5 and 6 to this PNG")

    sub.add_parser("world", help="print the daemon's world model", parents=[common])

    explain = sub.add_parser("explain", help="histograms and removal tree of an object", parents=[common])
    explain.add_argument("id", help="the object id")
    explain.add_argument("--arms", help="comma-separated arms (right,left)")
    explain.add_argument("--checks", choices=["full", "heuristic"], help="checks mode")
    explain.add_argument("--plot", metavar="FILE", help="draw figures 5 and 6 to this PNG")

    execute = sub.add_parser("execute", help="run the executor simulator until interrupted", parents=[common])
    execute.add_argument("--fail-step", type=int, metavar="K", help="fail step K of the first plan")
    execute.add_argument("--step-delay", type=float, default=0.0, help="seconds per step (default 0)")
    return parser


def _arms(value: str | None) -> list[str] | None:
    return None if value is None else [a.strip() for a in value.split(",") if a.strip()]


def _print(doc: Any) -> None:
    json.dump(doc, sys.stdout, indent=1)
    sys.stdout.write("\n")


def _wait_for_interrupt() -> None:
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        stop.wait()
    except KeyboardInterrupt:
        pass


def run(args: argparse.Namespace) -> int:
    """Runs one parsed command line; returns the exit code."""
    from clearway import plots

    session = open_session(connect=args.connect, listen=args.listen, mode=args.mode, multicast=args.multicast)
    try:
        commander = Commander(session, args.robot, timeout=args.timeout)
        if args.verb == "scene":
            publisher = PerceptionPublisher(session, args.robot)
            try:
                scene = publisher.publish_scene(args.file)
                print(f"published {len(scene['objects'])} objects on {publisher.keys.scene}", file=sys.stderr)
                if args.serve:
                    _wait_for_interrupt()
            finally:
                publisher.close()
        elif args.verb == "command":
            plan = commander.command(args.text, arms=_arms(args.arms), checks=args.checks)
            _print(plan)
            if args.plot:
                world = commander.world()
                plots.plot_plan(plan, world["objects"], args.plot, world.get("table"))
        elif args.verb == "world":
            _print(commander.world())
        elif args.verb == "explain":
            reply = commander.explain(args.id, arms=_arms(args.arms), checks=args.checks)
            _print(reply)
            if args.plot:
                world = commander.world()
                plots.plot_explain(reply, world["objects"], args.plot, world.get("table"))
        elif args.verb == "execute":
            failures = [] if args.fail_step is None else [FailureInjection(0, args.fail_step)]
            with ExecutorSim(session, args.robot, failures=failures, step_delay=args.step_delay) as executor:
                _wait_for_interrupt()
                for record in executor.records:
                    print(f"{record.plan_id}: {record.outcome} after {record.steps_done} step(s)", file=sys.stderr)
    except ClearwayError as err:
        print(f"clearway: {err}", file=sys.stderr)
        return 1
    finally:
        session.close()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """The console script's entry point."""
    args = _parser().parse_args(argv)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
