"""Feed a recording (.rrd) to the viewer on its standard input, and hold the pipe open.

``ehbfta view --web`` runs Rerun's server on ``-`` (stdin) fed by this, not on the file:
Rerun 0.41's server keeps one core busy, from the moment a source it reads itself ends
(a path, a URL, a closed stdin) for as long as it runs (5 s of CPU in every 5 s, idle, no
viewer connected).  Fed from a pipe that stays open, it reads the same bytes through the
same loader (the recording, its blueprint, their ids) and stays idle (0 s).

Run as ``python -m ehbfta.validate.output.feeder RRD FD``, FD the pipe's write end: it
detaches at once (the caller waits only for a fork, and the viewer that execs in its place
has no child to reap), writes the file, then waits until the viewer closes the pipe.  It
stays in the caller's process group: a SIGTERM to the group ends it with the viewer; it
ignores SIGINT (Ctrl-C ends the viewer, whose exit closes the pipe).
"""

from __future__ import annotations

import os
import select
import shutil
import signal
import sys


def feed(path: str, fd: int) -> None:
    """Write the file at ``path`` to ``fd``, then block until its reader closes it."""
    with open(path, "rb") as source, os.fdopen(fd, "wb", closefd=False) as pipe:
        shutil.copyfileobj(source, pipe)
    poll = select.poll()
    poll.register(fd, 0)  # a pipe's write end reports POLLERR once no reader holds it
    poll.poll()


def main(argv: list[str]) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.fork():  # the caller's child returns at once; this process is adopted by init
        os._exit(0)
    path, fd = argv
    try:
        feed(path, int(fd))
    except BrokenPipeError:  # the viewer ended before it read the whole file
        return 0
    except OSError as exc:
        print(f"ehbfta view: could not feed {path} to the viewer ({exc.strerror})",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
