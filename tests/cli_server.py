"""Starts ``ehbfta`` commands for the tests (:func:`tests.helpers.run_cli`) by forking.

A fresh ``python -m ehbfta`` spends about a second of CPU starting Python, importing what
``ehbfta.cli`` imports (sympy above all) and tearing it all down again; the suite starts
some eighty commands.  This server imports ``ehbfta.cli`` once, and what its parser imports
(every command imports it before it parses), then forks a child per command.  The child
becomes what ``python -m ehbfta ARGS`` would be at that point: the command's
working folder, its environment (TMPDIR and the tempfile module's choice included), its
argv and ``sys.path[0]``, its stdout and stderr in files, standard input /dev/null; it
then runs ``sys.exit(main())`` and leaves as any Python process does (atexit, the
finalizers, the streams flushed).  Its exit status is the command's.  The server's
objects are frozen out of the garbage collector (``gc.freeze``, as its documentation
advises before a fork): without it, a child's exit touched every page it shares with the
server, and took 0.37 s of CPU, now 0.07 s.  The server also imports matplotlib's pyplot
on the Agg backend (what the figures import first, about half a second of CPU): the one
module imported ahead of the command (rerun is not: its import starts threads, which a
forked child would not have).

Protocol: one JSON request per line on standard input (argv, cwd, env, stdout and stderr
paths); one reply per line on standard output, ``{"status": <waitpid status>}``.  The
server ends at the end of its input.
"""

from __future__ import annotations

import gc
import json
import os
import sys
import tempfile


def _become(request: dict) -> None:
    """In the forked child: the state of a fresh ``python -m ehbfta`` process, then the
    command, then exit (never returns)."""
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    tempfile.tempdir = None  # chosen again from this command's TMPDIR
    for fd, path in ((1, request["stdout"]), (2, request["stderr"])):
        file = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.dup2(file, fd)
        os.close(file)
    import ehbfta
    from ehbfta.cli import main

    sys.argv = [os.path.join(os.path.dirname(ehbfta.__file__), "__main__.py"), *request["argv"]]
    sys.path[0] = os.getcwd()  # as `python -m` puts the working folder first
    sys.exit(main())


def serve() -> None:
    requests = os.fdopen(os.dup(0), "r")
    replies = os.fdopen(os.dup(1), "w")
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)  # a command's standard input; its stdout is its own file
    os.dup2(null, 1)
    import ehbfta.cli  # what `python -m ehbfta` imports before main()

    ehbfta.cli.parser()  # and what main() imports before it parses (no command's own work)
    import matplotlib  # and pyplot, as the figures import it (the module docstring)

    matplotlib.use("Agg")
    import matplotlib.pyplot

    gc.freeze()  # what a child's collections and exit leave alone: its pages stay shared

    for line in requests:
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            _become(json.loads(line))
        _, status = os.waitpid(pid, 0)
        replies.write(json.dumps({"status": status}) + "\n")
        replies.flush()


if __name__ == "__main__":
    serve()
