"""Python clients of the clearway daemon.

`Commander` sends commands and queries the world, `PerceptionPublisher` publishes scenes,
`ExecutorSim` executes plans against its own copy of the world; `clearway.plots` draws the
paper's figures 5 and 6 from plans and explain replies; `clearway.cli` is the console script.
"""

from clearway.commander import Commander
from clearway.errors import ClearwayError, DaemonError, NoReplyError
from clearway.executor import ExecutorSim, FailureInjection
from clearway.keys import Keys
from clearway.perception import PerceptionPublisher
from clearway.session import open_session, session_config

__all__ = [
    "ClearwayError",
    "Commander",
    "DaemonError",
    "ExecutorSim",
    "FailureInjection",
    "Keys",
    "NoReplyError",
    "PerceptionPublisher",
    "open_session",
    "session_config",
]
