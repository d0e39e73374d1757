"""The red team's bounds and signals: deep TOML, a full disk, Ctrl-C and SIGTERM in the
benchmark, a sweep's scheduler and size, numeric options, and the viewer's file, ports and
address.  Each ends as the README promises: bad input one line and exit 2 with nothing
written, a bug one line and exit 3, an interrupt "interrupted" and exit 130 at once."""

from __future__ import annotations

import errno
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from ehbfta import cli
from ehbfta.base import processes
from ehbfta.derivation.model import MAX_DEPTH, load_model, preset_path
from ehbfta.validate import montecarlo

from .fuzz import fuzz_options, numeric_options
from .helpers import free_port, served
from .test_robustness import one_line_error, run_main

ACTUATOR = load_model(preset_path("actuator"))


@pytest.fixture
def deadline():
    """In-process commands that must return at once: a hang (work that should not have
    started) fails the test after 30 s instead of stalling the suite."""
    def expired(_signum: int, _frame: object) -> None:
        raise TimeoutError("the command did not return within 30 s")
    before = signal.signal(signal.SIGALRM, expired)
    signal.alarm(30)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, before)


def _view(*args: str | Path) -> subprocess.CompletedProcess:
    """``ehbfta view`` in a subprocess (it replaces its process by the viewer), ended
    after 30 s if it went as far as serving."""
    try:
        return subprocess.run([sys.executable, "-m", "ehbfta", "view", "exp1", *map(str, args)],
                              capture_output=True, text=True, timeout=30, check=False)
    except subprocess.TimeoutExpired:
        pytest.fail(f"ehbfta view {' '.join(map(str, args))} served instead of refusing")


def _leftovers(folder: Path) -> list[str]:
    """Staging folders and temporary files a failed write may leave."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if "-new-" in p.name or "-old-" in p.name or p.name.startswith(".tmp-")
                  or p.name.startswith(".ehbfta-probe-"))


# --- 8: TOML nested hundreds of levels deep -------------------------------------------

DEEP = {
    "arrays": "[plant]\nJ_l = " + "[" * 500 + "]" * 500 + "\n",
    "inline tables": "[plant]\nJ_l = " + "{a = " * 500 + "1" + "}" * 500 + "\n",
    "past the limit": "[plant]\nJ_l = " + "[" * (MAX_DEPTH + 2) + "]" * (MAX_DEPTH + 2) + "\n",
    "dotted keys": "[provenance]\n" + "a." * 3000 + "b = 1\n",
}


@pytest.mark.parametrize("case", DEEP)
def test_a_deeply_nested_model_file_is_one_line(case: str, tmp_path: Path, capsys) -> None:
    model = tmp_path / "deep.toml"
    model.write_text(DEEP[case])
    line = one_line_error(run_main(capsys, "codegen", "--model", model, "--out",
                                   tmp_path / "out"), str(model), "nested")
    assert f"at most {MAX_DEPTH}" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("case", ["arrays", "inline tables", "dotted keys"])
def test_a_deeply_nested_sweep_plan_is_one_line(case: str, tmp_path: Path) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(DEEP[case].replace("[plant]\nJ_l", "seed").replace("[provenance]\n", ""))
    with pytest.raises(montecarlo.SweepError, match=f"--plan {plan}: .*nested"):
        montecarlo.load_sweep(plan, ACTUATOR)


# --- 9: a full disk -----------------------------------------------------------------------

def _no_space(*_args: object, **_kwargs: object) -> None:
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize("where", ["os.replace", "write"])
def test_a_full_disk_under_out_is_one_line_naming_the_folder(where: str, tmp_path: Path,
                                                             capsys, monkeypatch) -> None:
    out = tmp_path / "gen2"
    if where == "os.replace":
        monkeypatch.setattr(os, "replace", _no_space)
    else:
        real = Path.write_text

        def write_text(self: Path, *args: object, **kwargs: object) -> int:
            if out.name in str(self) or out.name in str(self.parent):
                _no_space()
            return real(self, *args, **kwargs)
        monkeypatch.setattr(Path, "write_text", write_text)
    line = one_line_error(run_main(capsys, "codegen", "--out", out), str(out),
                          "no space left on device", "choose another --out")
    assert "internal error" not in line
    assert _leftovers(tmp_path) == []


def test_a_full_file_system_is_named_by_the_option_that_chose_it(tmp_path: Path) -> None:
    import argparse

    args = argparse.Namespace(out=tmp_path / "out", build=tmp_path / "build")
    inside = OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "build" / "x.so"))
    assert cli._full_folder(args, inside) == (str(tmp_path / "build"), "--build")
    beside = OSError(errno.EDQUOT, "quota", str(tmp_path / ".out-new-abc" / "report.md"))
    assert cli._full_folder(args, beside) == (str(tmp_path / "out"), "--out")
    # a worker's error, or a compiler's (only its text says so), is found where it came from
    wrapped = RuntimeError("job failed")
    wrapped.__cause__ = inside
    assert cli._disk_full(wrapped) == ("no space left on device", inside)
    assert cli._disk_full(RuntimeError("cc1: error: No space left on device"))[0] == \
        "no space left on device"
    assert cli._disk_full(RuntimeError("a bug")) is None


# --- 10: Ctrl-C and SIGTERM ---------------------------------------------------------------

def _live(group: int) -> list[str]:
    """The processes of a process group that still run (zombies aside)."""
    ps = subprocess.run(["ps", "-o", "stat=,pid=,args=", "-g", str(group)],
                        capture_output=True, text=True).stdout.splitlines()
    return [line for line in ps if line.strip() and not line.strip().startswith("Z")]


@pytest.mark.parametrize("sig", [signal.SIGINT])  # SIGTERM: test_outputs.py, same path
def test_an_interrupt_in_the_benchmark_ends_at_once(sig: signal.Signals, tmp_path: Path) -> None:
    """``limits`` of the paper preset from a cold build: its workers solve the
    optimal-control benchmarks (casadi and IPOPT, which turn a KeyboardInterrupt into a
    three-line solver error) while the main process simulates (one model: one library to
    compile before the workers start)."""
    command = [sys.executable, "-m", "ehbfta", "limits", "--model",
               str(preset_path("paper")), "--out", str(tmp_path / "out"),
               "--build", str(tmp_path / "build"), "--jobs", "2"]
    (tmp_path / "tmp").mkdir()  # its TMPDIR: what the run and its killed workers leave
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True,
                           env=os.environ | {"TMPDIR": str(tmp_path / "tmp")})
    def pool() -> int:  # the pool's workers: python processes of the group but the main
        return sum("ehbfta" in line or "multiprocessing" in line
                   for line in _live(run.pid)) - 1

    try:
        deadline = time.monotonic() + 120  # until the workers are in the benchmark (a loaded
        while time.monotonic() < deadline and pool() < 2:  # machine takes longer; the
            time.sleep(1)  # compilers before them are not the pool)
            assert run.poll() is None, run.communicate()[1][-2000:]
        time.sleep(2)  # the solvers, not only the pool's start-up, are running
        assert run.poll() is None, run.communicate()[1][-2000:]
        assert pool() >= 2  # the pool's workers are running
        start = time.monotonic()
        run.send_signal(sig)  # to the main process only
        _, err = run.communicate(timeout=15)
        took = time.monotonic() - start
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()
    # the progress lines of the work done before the signal aside, one line: no solver's
    lines = [line for line in err.strip().splitlines() if not line.startswith("[ehbfta] ")]
    assert run.returncode == cli.EXIT_INTERRUPTED, err[-2000:]
    assert lines == [processes.INTERRUPTED_LINE], err[-2000:]
    assert took < 4, took
    time.sleep(0.5)
    assert _live(run.pid) == []  # every worker (and compiler) is gone too
    assert not (tmp_path / "out").exists()
    # nor the workers' compiled knots (a compiler killed mid-run may leave its own files)
    assert not list((tmp_path / "tmp").glob("ehb-ocp-*"))


def test_an_error_a_solver_made_of_the_interrupt_is_the_interrupt(monkeypatch, capsys) -> None:
    """casadi catches the KeyboardInterrupt inside IPOPT and raises its own RuntimeError
    (three lines): the signal still takes the interrupted path."""
    def solve(_args: object) -> int:
        """A solve that the signal interrupts."""
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
        except KeyboardInterrupt:
            raise RuntimeError("Error in Opti::solve [OptiNode]\nSolver failed.\n"
                               "return_status is 'NonIpopt_Exception_Thrown'") from None
        return 0
    monkeypatch.setitem(cli.COMMANDS, "codegen", (solve, lambda p: None))
    result = run_main(capsys, "codegen")
    assert result.returncode == cli.EXIT_INTERRUPTED
    assert result.stderr.strip().splitlines() == [processes.INTERRUPTED_LINE]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_every_error_is_one_line(monkeypatch, capsys) -> None:
    def boom(_args: object) -> int:
        """A bug."""
        raise ValueError("first line\n  second line\n\nthird line")
    monkeypatch.setitem(cli.COMMANDS, "codegen", (boom, lambda p: None))
    result = run_main(capsys, "codegen")
    lines = result.stderr.strip().splitlines()
    assert result.returncode == cli.EXIT_INTERNAL and len(lines) == 1, lines
    assert "first line; second line; third line" in lines[0]


def _sleep(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


def test_a_pool_shut_down_by_an_interrupt_does_not_wait_for_its_jobs() -> None:
    pool = processes.pool(2)
    future = pool.submit(_sleep, 60)
    while not future.running():
        time.sleep(0.01)
    pids = list(pool._processes)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        try:
            raise KeyboardInterrupt
        finally:
            pool.shutdown(cancel_futures=True)  # as the pipeline's `finally` does
    assert time.monotonic() - start < 3
    time.sleep(0.2)
    for pid in pids:
        status = subprocess.run(["ps", "-o", "stat=", "-p", str(pid)], capture_output=True,
                                text=True).stdout.strip()
        assert status in ("", "Z"), (pid, status)


# --- 14: the sweep's scheduler, periods, size and duplicates --------------------------------

def test_an_unreachable_scheduler_is_one_line_at_once(tmp_path: Path) -> None:
    from .helpers import run_cli

    port = free_port()  # nothing listens there
    start = time.monotonic()
    result = run_cli("sweep", "--scheduler", f"tcp://127.0.0.1:{port}", "--out", tmp_path / "o")
    one_line_error(result, f"--scheduler tcp://127.0.0.1:{port}", "unreachable")
    assert time.monotonic() - start < 15
    assert not (tmp_path / "o").exists()


PLANS = {
    "sample_periods = [nan]": "sample_periods = [nan]",
    "sample_periods = [inf]": "sample_periods = [inf]",
    'strategies = ["saturated", "saturated"]': "strategies: 'saturated' is listed twice",
    'precisions = ["double", "float32", "double"]': "precisions: 'double' is listed twice",
    'experiments = ["exp1", "exp1"]': "experiments: 'exp1' is listed twice",
    "sample_periods = [1e-4, 0.0001]": "sample_periods: 0.0001 is listed twice",
    "plants = 100000\nchunk = 1\nsample_periods = [" + ", ".join(
        f"{k}e-5" for k in range(1, 1001)) + "]":
        "plants × experiments × strategies × sensing × precisions × sample_periods = 100000 × "
        "2 × 2 × 2 × 2 × 1000 = 1600000000 runs; allowed at most 1000000 runs",
    "plants = 10000\nchunk = 1": "chunk = 1 gives 640000 tasks; allowed at most 20000",
}


@pytest.mark.parametrize("text", PLANS)
def test_a_bad_or_huge_sweep_plan_is_one_line(text: str, tmp_path: Path) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(text + "\n")
    with pytest.raises(montecarlo.SweepError) as caught:
        montecarlo.load_sweep(plan, ACTUATOR)
    message = str(caught.value)
    assert PLANS[text] in message and "\n" not in message and len(message) < 300, message


def test_a_sweep_says_how_long_it_will_take() -> None:
    from ehbfta.sweep import estimate

    big = montecarlo.Sweep(plants=10000)  # 320000 runs of 5e5 steps
    assert estimate(ACTUATOR, big, 4) == "about 1.1 h on 4 workers (estimated)"
    assert "of work for one worker" in estimate(ACTUATOR, big, None, scheduler=True)


# --- 15: numeric options ----------------------------------------------------------------

def test_every_numeric_option_has_bounds() -> None:
    options = {o for opts in numeric_options().values() for o in opts}
    assert options and options <= set(cli.BOUNDS), options - set(cli.BOUNDS)


@pytest.mark.parametrize("args", [
    ("derive", "--classic-budget", "inf"), ("derive", "--classic-budget", "nan"),
    ("derive", "--classic-budget", "-5"), ("derive", "--classic-budget", "601"),
    ("pipeline", "--jobs", "65"), ("limits", "--jobs", "100000"),
    ("sweep", "--workers", "65"), ("sweep", "--workers", "0"),
    ("tune", "--evaluations", "1000000000"), ("view", "exp1", "--grpc-port", "0"),
])
def test_an_option_out_of_bounds_is_refused_before_any_work(args: tuple[str, ...], deadline,
                                                            tmp_path: Path, capsys) -> None:
    option = next(a for a in args if a.startswith("--"))
    result = run_main(capsys, *args, "--out", tmp_path / "o", "--build", tmp_path / "b") \
        if args[0] in ("pipeline", "limits") else run_main(capsys, *args, "--out", tmp_path / "o")
    one_line_error(result, f"{option} = ", "allowed")
    assert list(tmp_path.iterdir()) == []


def test_the_options_fuzz(tmp_path: Path, deadline) -> None:
    outcomes = fuzz_options(150, seed=15, folder=tmp_path)
    assert outcomes["refused"] > 50 and outcomes["accepted"] > 10, outcomes


def test_a_pool_forks_no_more_workers_than_jobs() -> None:
    pool = processes.pool(40)
    try:
        assert pool.submit(abs, -1).result() == 1
        assert len(pool._processes) == 1
        futures = [pool.submit(_sleep, 0.5) for _ in range(3)]
        assert len({f.result() for f in futures}) == 3  # three at once: three workers
        assert len(pool._processes) == 3
    finally:
        pool.shutdown()


# --- 16: the viewer ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    """An output folder with paper/exp1.rrd, a small valid recording."""
    import numpy as np
    import rerun as rr

    out = tmp_path_factory.mktemp("view") / "out"
    (out / "paper").mkdir(parents=True)
    stream = rr.RecordingStream("ehbfta-test")
    stream.save(str(out / "paper" / "exp1.rrd"))
    for k in range(500):
        stream.set_time("t", duration=k * 1e-3)
        stream.log("e1", rr.Scalars(float(np.sin(k * 1e-2))))
    stream.flush()
    stream.disconnect()
    return out


def test_a_corrupt_recording_is_refused(recording: Path, tmp_path: Path) -> None:
    good = (recording / "paper" / "exp1.rrd").read_bytes()
    for name, content in (("truncated", good[:len(good) // 2]), ("noise", os.urandom(4000)),
                          ("empty", b"")):
        out = tmp_path / name
        (out / "paper").mkdir(parents=True)
        (out / "paper" / "exp1.rrd").write_bytes(content)
        web, grpc = free_port(), free_port()
        one_line_error(_view("--web", "--out", out, "--web-port", web, "--grpc-port", grpc),
                       "not a readable Rerun recording")


def test_bad_busy_or_equal_ports_are_refused(recording: Path) -> None:
    web, grpc = free_port(), free_port()
    one_line_error(_view("--web", "--out", recording, "--web-port", 99999), "--web-port = 99999",
                   "allowed 1 <= web-port <= 65535")
    one_line_error(_view("--web", "--out", recording, "--web-port", web, "--grpc-port", web),
                   "two different ports")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", grpc))
        busy.listen()
        line = one_line_error(_view("--web", "--out", recording, "--web-port", web,
                                    "--grpc-port", grpc),
                              f"--grpc-port {grpc}", "Address already in use")
        assert "choose another --grpc-port" in line


def _listening(ports: set[int]) -> dict[int, str]:
    """port -> the address a socket listens on, from /proc/net/tcp and tcp6."""
    found = {}
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            local, state = row.split()[1], row.split()[3]
            address, port = local.split(":")
            if state == "0A" and int(port, 16) in ports:  # LISTEN
                raw = bytes.fromhex(address)
                shown = socket.inet_ntop(socket.AF_INET if len(raw) == 4 else socket.AF_INET6,
                                         raw[::-1] if len(raw) == 4 else b"".join(
                                             raw[i:i + 4][::-1] for i in range(0, 16, 4)))
                found[int(port, 16)] = shown
    return found


def test_the_web_viewer_listens_on_localhost_only(recording: Path) -> None:
    with served(recording) as (url, grpc, _):
        web = int(url.split("localhost:")[1].split("/")[0])
        deadline, found = time.monotonic() + 12, {}
        while time.monotonic() < deadline and len(found) < 2:
            time.sleep(0.2)
            found = _listening({web, grpc})
    assert found == {web: "127.0.0.1", grpc: "127.0.0.1"}, found


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a running process."""
    times = psutil.Process(pid).cpu_times()
    return times.user + times.system


def _feeders(out: Path) -> list[int]:
    """Pids of the processes feeding a recording of ``out`` to a viewer."""
    return [p.pid for p in psutil.process_iter(["cmdline"])
            if "ehbfta.validate.output.feeder" in (p.info["cmdline"] or [])
            and any(str(out) in part for part in p.info["cmdline"])]


def test_the_web_viewers_server_idles_and_its_feeder_ends_with_it(recording: Path) -> None:
    """Rerun's server, given the recording as a file, keeps a core busy for as long as it
    runs; fed on a pipe that stays open (ehbfta.validate.output.feeder), it idles once it
    has read it: some 2 s in which it uses 0.1 s of CPU or less come within 20 s.  The
    feeder ends when the viewer does, even killed alone."""
    with served(recording) as (_, _, pid):
        deadline, samples, idle = time.monotonic() + 20, [], False
        while time.monotonic() < deadline and not idle:
            time.sleep(0.25)
            samples.append((time.monotonic(), _cpu_seconds(pid)))
            idle = any(samples[-1][0] - t >= 2 and samples[-1][1] - cpu <= 0.1
                       for t, cpu in samples)
        assert idle, [(round(t - samples[0][0], 1), cpu) for t, cpu in samples[::8]]
        feeders = _feeders(recording)
        assert len(feeders) == 1, feeders
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and _feeders(recording):
            time.sleep(0.1)
        assert not _feeders(recording)


def test_a_wake_up_of_a_closed_pool_pipe_prints_nothing() -> None:
    """The race behind one failed interrupt run: at exit, CPython 3.11 wakes each pool's
    manager thread through a pipe that killing the workers may have closed already, and
    prints "Exception ignored ... OSError" after the one line an interrupt promises.  The
    pool's wake-up ignores a closed pipe; the executor's own raises."""
    from concurrent.futures import process

    with processes.pool(1) as pool:
        wakeup = pool._executor_manager_thread_wakeup
        plain = process._ThreadWakeup()
        for pipe in (wakeup, plain):
            pipe._writer.close()  # closed behind the wake-up's back, as at that exit
        wakeup.wakeup()
        with pytest.raises(OSError):
            plain.wakeup()
        plain.close()
