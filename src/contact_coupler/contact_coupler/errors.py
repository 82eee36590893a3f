"""What every railcat command and node shares about failing: the exit statuses, the error a
user's mistake raises, and the one-line form its message is printed in.

A user's mistake (a bad option, parameter or scenario) is reported by its message alone, never
by a traceback: ``UsageError`` and ``ScenarioError`` (for scenario files) here,
``recording.ObserverError`` for recording and viewer options.
"""

from __future__ import annotations

import sys

# 0 done; 1 the run stopped early or its outputs could not be written; 2 a bad command line,
# parameter or scenario; 130 interrupted (SIGINT or SIGTERM, as a shell reports Ctrl-C)
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class UsageError(Exception):
    """A command-line or parameter mistake other than a scenario's; the message says what
    would be valid."""


class ScenarioError(ValueError):
    """A scenario file (or an override) is invalid; the message names file, key and value.
    (Here, not in ``scenario``, so that the recorder's process need not import the models.)"""


def print_error(message: str, who: str = "railcat") -> None:
    """``WHO: error: MESSAGE`` on stderr, on one line, so that it reads well in logs and under
    a progress display."""
    one_line = "; ".join(part.strip() for part in message.splitlines() if part.strip())
    print(f"{who}: error: {one_line}", file=sys.stderr, flush=True)
