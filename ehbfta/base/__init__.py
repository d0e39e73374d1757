"""The ground floor: what every stage may import, and which imports none of them.

* :mod:`.errors` — the one exception a command turns into one line and exit code 2;
* :mod:`.files` — output folders written all at once, locks;
* :mod:`.progress` — progress lines and bars;
* :mod:`.processes` — the worker pool;
* :mod:`.cache` — the content-keyed result cache;
* :mod:`.version` — the project's version;
* :mod:`.names` — the registry of names the stages share (strategies, precisions, the
  transient window, the build-folder layout, cache keys).
"""
