"""What a new user meets on the command line: validate checks all that run checks, one run per
output directory (a lock), Dask address mistakes, an --out that is not ours or not writable, a run
that raises, a broken third-party plugin, numbers such as 1e9, plugin modules beside the config
file, and progress lines when stderr is not a terminal.

A fresh venv is covered by tests/test_core_entrypoint.py and tests/test_plugin_template.py, which
install their fixtures on a fresh venv's own tools.
"""
from __future__ import annotations

import re

import http.server
import io
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment, parse_yaml
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import RUNS_FILE, read_runs, run_experiment
from arbiter_core.experiments.progress import LineProgress, NoProgress, make_progress
from arbiter_core.experiments.output import LOCK_FILE, META_FILE, OutputLock, prepare_output

TESTS = Path(__file__).resolve().parent
ONE_DOOR = TESTS / "fixtures" / "worlds" / "one_door.yaml"

SMALL = """\
name: small
seed: 7
robot: fakebot
plugins: [experiment_fakes]
time_limit: 5
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  FR1: {arbiter: fake-random, params: {p: 0.2}}
stages:
  - name: s1
    world: fake-line
    systems: [I_D, FR1]
    runs: {D1: 2}
report: {plots: false}
"""


def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def one_line(err: str, *parts: str) -> None:
    assert re.match(r"arbiter [a-z]+: error: ", err), err   # one prefix: arbiter CMD: error:
    assert err.count("\n") == 1 and "Traceback" not in err and "Exception ignored" not in err, err
    for part in parts:
        assert part in err, err


def env(**extra: str) -> dict[str, str]:
    e = {k: v for k, v in os.environ.items() if k not in ("ARBITER_DEBUG", "ARBITER_DISABLE_PLUGIN_AUTOLOAD")}
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(TESTS), e.get("PYTHONPATH")]))
    e.setdefault("MPLBACKEND", "Agg")
    e.update(extra)
    return e


def arbiter(*args, timeout=120, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arbiter_core.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=kwargs.pop("env", None) or env(), **kwargs)


# -- validate makes every check run makes; an output directory without runs never blocks -----------

@pytest.mark.parametrize("case", ["delta", "world_options", "world_file"])
def test_delta_not_a_multiple_of_dt_fails_validate_at_its_position(tmp_path, capsys, case):
    text = SMALL
    if case == "delta":
        text = text.replace("time_limit: 5\n", "time_limit: 5\ndelta: 0.25\n")   # fake-line dt is 0.1
        where = "small.yaml:6:8: delta: delta 0.25 s"
    elif case == "world_options":
        text = text.replace("    world: fake-line\n", "    world: fake-line\n    world_options: {dt: 0.3}\n")
        where = "small.yaml:12:25: stages[0].world_options.dt: delta 0.5 s"
    else:
        world = write(tmp_path / "slow.yaml", ONE_DOOR.read_text().replace("dt: 0.1", "dt: 0.3"))
        text = (text.replace("robot: fakebot\n", "robot: pioneer3dx\n").replace("plugins: [experiment_fakes]\n", "")
                .replace("FR1: {arbiter: fake-random, params: {p: 0.2}}", "R8: {arbiter: R8}")
                .replace("[I_D, FR1]", "[I_D, R8]").replace("world: fake-line", f"world: {world}"))
        where = "small.yaml:10:12: stages[0].world: delta 0.5 s"
    cfg = write(tmp_path / "small.yaml", text)
    code, _, err = run_cli(capsys, "validate", cfg)
    assert code == 2
    one_line(err, where, "is not a multiple of the dt=")
    out = tmp_path / "out"
    code, _, err2 = run_cli(capsys, "run", cfg, "--out", out, "--workers", 1)
    assert (code, err2.replace("arbiter run:", "arbiter validate:", 1)) == (2, err) and not out.exists()  # the same error, nothing written


def test_a_directory_without_finished_runs_never_blocks_a_corrected_config(tmp_path, capsys):
    wrong = load_experiment(write(tmp_path / "wrong.yaml", SMALL.replace("seed: 7", "seed: 8")))
    out = tmp_path / "out"
    prepare_output(wrong, out)                        # what a run that failed at its first run left
    assert json.loads((out / META_FILE).read_text())["fingerprint"] == wrong.fingerprint
    cfg = write(tmp_path / "fixed.yaml", SMALL)
    code, _, err = run_cli(capsys, "run", cfg, "--out", out, "--workers", 1, "--no-report")
    assert code == 0, err
    assert json.loads((out / META_FILE).read_text())["fingerprint"] == load_experiment(cfg).fingerprint
    assert len(read_runs(out / RUNS_FILE)) == 4
    # ... but one holding finished runs still does
    code, _, err = run_cli(capsys, "run", tmp_path / "wrong.yaml", "--out", out, "--workers", 1)
    assert code == 2
    one_line(err, "holds results of a different configuration", "seed: 7 -> 8", "--force")


def test_validate_checks_the_executor_options(tmp_path, capsys):
    cfg = write(tmp_path / "e.yaml", SMALL + "executor: {kind: dask, address: notanaddress}\n")
    code, _, err = run_cli(capsys, "validate", cfg)
    assert code == 2
    one_line(err, "e.yaml:", "executor", "expected a dask scheduler address like tcp://HOST:8786",
             "'notanaddress'")
    cfg = write(tmp_path / "l.yaml", SMALL + "executor: {kind: local, timeout: 5}\n")
    code, _, err = run_cli(capsys, "validate", cfg)                     # run would refuse it: so does validate
    assert code == 2
    one_line(err, "l.yaml:15:", "executor 'local': unknown parameter 'timeout'")
    cfg = write(tmp_path / "t.yaml", SMALL + "executor: {timeout: -1}\n")
    code, _, err = run_cli(capsys, "validate", cfg)
    assert code == 2
    one_line(err, "t.yaml:15:21: executor.timeout: expected a number > 0, got -1")


# -- an exclusive lock on the output directory -----------------------------------------------------

HOLD = """\
import sys, time
from pathlib import Path
from arbiter_core.experiments.output import OutputLock
lock = OutputLock(Path(sys.argv[1])).acquire()
print("locked", flush=True)
time.sleep(120)
"""


def test_a_lock_held_names_the_pid_and_dies_with_a_killed_holder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True,
                              env=env())
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert (out / LOCK_FILE).read_text().strip() == str(holder.pid)
        with pytest.raises(ArbiterInputError, match=rf"{out}: in use by another arbiter run \(pid {holder.pid}\)"):
            OutputLock(out).acquire()
        holder.send_signal(signal.SIGKILL)
        holder.wait(10)
    finally:
        if holder.poll() is None:
            holder.kill()
    with OutputLock(out):                      # the killed holder's lock went with it
        assert (out / LOCK_FILE).read_text().strip() == str(os.getpid())
    with OutputLock(out):                      # and a released lock can be taken again
        pass


def test_two_concurrent_runs_on_one_out(tmp_path):
    slow = SMALL.replace("    world: fake-line\n", "    world: fake-line\n    world_options: {sleep: 0.002}\n")
    cfg = write(tmp_path / "slow.yaml", slow.replace("runs: {D1: 2}", "runs: {D1: 3, D2: 3}"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "arbiter_core.cli", "run", str(cfg), "--out", str(out), "--workers", "1",
           "--no-report"]
    first = subprocess.Popen(cmd, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while not ((out / LOCK_FILE).exists() and (out / LOCK_FILE).read_text().strip()):
            assert first.poll() is None, first.stderr.read()
            assert time.time() < deadline
            time.sleep(0.01)
        second = arbiter(*cmd[3:], timeout=60)
        first_rc = first.wait(120)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 2
    one_line(second.stderr, f"{out}: in use by another arbiter run (pid {first.pid})")
    assert first_rc == 0, first.stderr.read()
    lines = (out / RUNS_FILE).read_text().splitlines()
    assert len(lines) == len({json.loads(x)["run_id"] for x in lines}) == 12   # nothing run twice


# -- dask address mistakes -------------------------------------------------------------------------

class _Quiet(http.server.BaseHTTPRequestHandler):
    def do_GET(self):  # noqa: N802 - the http.server API
        self.send_response(200)
        self.end_headers()
        self.wfile.write(b"not a scheduler")

    def log_message(self, *args):
        pass


@pytest.fixture
def http_port():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture
def silent_port():
    """A port that accepts connections and never says anything."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(8)
    held = []
    stop = threading.Event()

    def accept():
        sock.settimeout(0.1)
        while not stop.is_set():
            try:
                held.append(sock.accept()[0])
            except OSError:
                pass
    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        yield sock.getsockname()[1]
    finally:
        stop.set()
        thread.join(5)
        for c in held:
            c.close()
        sock.close()


def test_a_non_dask_port_fails_within_the_bound(tmp_path, capsys, http_port, silent_port):
    cfg = write(tmp_path / "small.yaml", SMALL)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", cfg, "--out", out, "--scheduler", f"tcp://127.0.0.1:{http_port}",
                           "--connect-timeout", 1)
    assert code == 1           # an HTTP server mostly waits for a request line that never comes
    one_line(err, "8786")
    address = f"tcp://127.0.0.1:{http_port}"
    assert (f"no dask scheduler answered at {address} within 1 s" in err
            or f"{address} answered, but not as a dask scheduler" in err), err
    code, _, err = run_cli(capsys, "run", cfg, "--out", out, "--scheduler", f"tcp://127.0.0.1:{silent_port}",
                           "--connect-timeout", 0.5)
    assert code == 1
    one_line(err, f"no dask scheduler answered at tcp://127.0.0.1:{silent_port} within 0.5 s",
             "--connect-timeout")
    assert not out.exists()


def test_not_an_address_is_exit_2_at_once_without_a_leaked_traceback(tmp_path):
    cfg = write(tmp_path / "small.yaml", SMALL)
    done = arbiter("run", cfg, "--out", tmp_path / "out", "--scheduler", "notanaddress", timeout=60)
    assert done.returncode == 2
    one_line(done.stderr, "expected a dask scheduler address like tcp://HOST:8786, got 'notanaddress'")
    assert not (tmp_path / "out").exists()


def test_a_real_scheduler_passes_the_probe_and_the_timeout_is_configurable():
    from distributed import LocalCluster
    from arbiter_executors.dask_executor import DEFAULT_TIMEOUT, DaskExecutor
    assert DEFAULT_TIMEOUT == 10.0
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with DaskExecutor(address=cluster.scheduler_address, timeout=4) as ex:
            assert ex.timeout == 4.0
            assert sorted(ex.map_unordered(abs, [-2, -1, 3])) == [1, 2, 3]
        with DaskExecutor(address=cluster.scheduler_address) as ex:
            assert ex.timeout == DEFAULT_TIMEOUT


@pytest.mark.parametrize("value", ["0", "-0.5", "nan"])
def test_connect_timeout_must_be_positive_and_the_error_names_the_option(tmp_path, capsys, value):
    cfg = write(tmp_path / "small.yaml", SMALL)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as stop:
        cli.main(["run", str(cfg), "--out", str(out), "--scheduler", "tcp://127.0.0.1:8786",
                  "--connect-timeout", value])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err == (f"arbiter run: error: argument --connect-timeout: expected a number of seconds > 0, "
                   f"got {value} (see arbiter run --help)\n")
    assert not out.exists()


def test_a_client_that_cannot_start_is_a_connection_error_without_a_traceback_at_exit(tmp_path):
    """The public Client, started after the probe: a failure names the address and leaves nothing
    for the interpreter to report at exit."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    script = (f"from arbiter_executors.dask_executor import _connect\n"
              f"try:\n    _connect('tcp://127.0.0.1:{port}', 0.5)\n"
              f"except ConnectionError as exc:\n    print(exc)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, env=env())
    assert done.returncode == 0
    assert done.stdout.startswith(f"cannot reach the dask scheduler at tcp://127.0.0.1:{port}: "), done.stdout
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr, done.stderr


@pytest.mark.parametrize("address", ["tcp://h:8786", "h:8786", "tls://10.0.0.1:1", "tcp://[::1]:8786",
                                      "inproc://10.0.0.1/1/2"])
def test_scheduler_address_forms_accepted(address):
    from arbiter_executors.dask_executor import check_address
    assert check_address(address) == address


@pytest.mark.parametrize("address", ["notanaddress", "tcp://h", "tcp://h:0", "tcp://h:70000", "http://h:8786",
                                     "tcp://h: 8786", "", 8786])
def test_scheduler_address_forms_refused(address):
    from arbiter_executors.dask_executor import check_address
    with pytest.raises(ArbiterInputError, match="expected a dask scheduler address"):
        check_address(address)


# -- --out at a directory that is not ours ---------------------------------------------------------

def test_out_at_a_foreign_directory_is_refused_untouched(tmp_path, capsys):
    cfg = write(tmp_path / "small.yaml", SMALL)
    foreign = tmp_path / "docs"
    foreign.mkdir()
    (foreign / "report.md").write_text("my notes\n")
    code, _, err = run_cli(capsys, "run", cfg, "--out", foreign, "--workers", 1, "--force")
    assert code == 2
    one_line(err, f"{foreign}: is not an arbiter results directory (no experiment.json, and it holds report.md)")
    assert sorted(p.name for p in foreign.iterdir()) == ["report.md"]
    assert (foreign / "report.md").read_text() == "my notes\n"
    empty = tmp_path / "empty"
    empty.mkdir()
    code, _, err = run_cli(capsys, "run", cfg, "--out", empty, "--workers", 1, "--no-report")
    assert code == 0, err                       # an empty directory is fine, and then it is ours
    code, _, err = run_cli(capsys, "run", cfg, "--out", empty, "--workers", 1, "--no-report")
    assert code == 0 and "4 already" in err


# -- a run that raises names the run ---------------------------------------------------------------

BOOM = """\
from arbiter_core import Arbiter, Selection, hookimpl


class BoomArbiter(Arbiter):
    \"\"\"Raises at its third selection (test fixture).\"\"\"

    name = "boom"

    def __init__(self):
        self.calls = 0

    def select(self, network, presentation, rng):
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError(f"boom at select {self.calls}")
        return Selection(chosen=0, alpha=0)


@hookimpl
def arbiter_register(register):
    register.add_arbiter(BoomArbiter)
"""


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_that_raises_is_named_and_the_others_are_kept(tmp_path, capsys, workers):
    module = f"boom_plugin_{workers}"
    write(tmp_path / f"{module}.py", BOOM)
    text = (SMALL.replace("plugins: [experiment_fakes]", f"plugins: [experiment_fakes, {module}]")
            .replace("  FR1:", "  B: boom\n  FR1:")
            .replace("    runs: {D1: 2}\n", "    runs: {D1: 2}\n  - name: s2\n    world: fake-line\n"
                     "    systems: [B]\n    runs: {D2: 1}\n"))
    cfg = write(tmp_path / "boom.yaml", text)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", cfg, "--out", out, "--workers", workers, "--no-report")
    assert code == 1
    err = "".join(line for line in err.splitlines(True) if not line.startswith("runs: "))  # progress lines
    exp = load_experiment(cfg)
    from arbiter_core.experiments import plan
    task = next(t for t in plan(exp, [])[0] if t.system == "B")
    one_line(err, f"run {task.run_id} (stage s2, system B, paratope D2, seed {task.seed}) failed: "
                  "RuntimeError: boom at select 3",
             f"finished runs are kept in {out / RUNS_FILE}", "rerunning the same command resumes")
    kept = read_runs(out / RUNS_FILE)
    assert all(r["system"] != "B" for r in kept)
    assert f"the {len(kept)} finished runs" in err


# -- a broken third-party plugin -------------------------------------------------------------------

RAISING = """\
from arbiter_core import hookimpl


@hookimpl
def arbiter_register(register):
    raise RuntimeError("half-installed")
"""


@pytest.fixture
def broken_plugins(tmp_path):
    """Two installed (dist-info on the path) plugins found through entry points: one whose
    module is missing, one whose hook raises."""
    site = tmp_path / "site"
    for dist, ep, module in [("broken_import", "broken-import", "no_such_module_for_arbiter"),
                             ("broken_hook", "broken-hook", "raising_arbiter_plugin")]:
        info = site / f"{dist}-0.1.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist.replace('_', '-')}\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(f"[arbiter]\n{ep} = {module}\n")
    (site / "raising_arbiter_plugin.py").write_text(RAISING)
    return env(PYTHONPATH=os.pathsep.join([str(site), str(TESTS), os.environ.get("PYTHONPATH", "")]))


def test_a_broken_plugin_is_listed_as_failed_and_the_rest_works(tmp_path, broken_plugins):
    done = arbiter("plugins", env=broken_plugins)
    assert done.returncode == 0, done.stderr
    assert "idiotypic" in done.stdout and "R8" in done.stdout
    failed = done.stdout[done.stdout.index("failed plugins"):]
    assert "ARBITER_DISABLE_PLUGIN_AUTOLOAD=1" in failed.splitlines()[0]
    assert "broken-import  broken-import  ModuleNotFoundError: No module named 'no_such_module_for_arbiter'" \
        in failed
    assert "broken-hook  broken-hook  arbiter_register raised RuntimeError: half-installed" in failed
    assert all(line.startswith("arbiter: warning: plugin ") for line in done.stderr.splitlines())
    rows = json.loads(arbiter("plugins", "--json", env=broken_plugins).stdout)
    assert {r["name"] for r in rows if r["kind"] == "failed-plugin"} == {"broken-import", "broken-hook"}

    cfg = write(tmp_path / "small.yaml", SMALL)
    ok = arbiter("validate", cfg, env=broken_plugins)                 # needs nothing they provide
    assert ok.returncode == 0, ok.stderr
    needs = write(tmp_path / "needs.yaml", SMALL.replace("fake-random, params: {p: 0.2}}", "constant}"))
    bad = arbiter("validate", needs, env=broken_plugins)
    assert bad.returncode == 2
    last = bad.stderr.splitlines()[-1]
    assert last.startswith("arbiter validate: error: ") and "unknown arbiter 'constant'" in last
    assert "plugin 'broken-import'" in last and "'broken-hook'" in last
    assert "ARBITER_DISABLE_PLUGIN_AUTOLOAD=1" in last

    quiet = arbiter("plugins", env={**broken_plugins, "ARBITER_DISABLE_PLUGIN_AUTOLOAD": "1"})
    assert quiet.returncode == 0 and "failed plugins" not in quiet.stdout and quiet.stderr == ""


# -- an unwritable --out ---------------------------------------------------------------------------

def test_unwritable_out_is_exit_2_one_line(tmp_path, capsys):
    cfg = write(tmp_path / "small.yaml", SMALL)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cases = [(Path("/proc/arbiter-test-out"), "cannot create the output directory"),
             (a_file, "exists and is not a directory"),
             (a_file / "sub", "cannot create the output directory")]
    for out, message in cases:
        code, _, err = run_cli(capsys, "run", cfg, "--out", out, "--workers", 1)
        assert code == 2, (out, err)
        one_line(err, str(out), message)
    assert not Path("/proc/arbiter-test-out").exists() and a_file.read_text() == "x"


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_missing_parent_without_permission(tmp_path, capsys):
    cfg = write(tmp_path / "small.yaml", SMALL)
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        code, _, err = run_cli(capsys, "run", cfg, "--out", locked / "a" / "b", "--workers", 1)
    finally:
        locked.chmod(0o700)
    assert code == 2
    one_line(err, "cannot create the output directory", "is not writable")


# -- 1e9 is a number -------------------------------------------------------------------------------

def test_exponent_numbers_without_a_dot_are_numbers(tmp_path, capsys):
    data, _ = parse_yaml("a: 1e9\nb: 1E+9\nc: -2.5e-3\nd: '1e9'\ne: 1e\nf: e9\ng: 1_000e3\nh: .5e1\n")
    assert data == {"a": 1e9, "b": 1e9, "c": -2.5e-3, "d": "1e9", "e": "1e", "f": "e9", "g": 1e6, "h": 5.0}
    cfg = write(tmp_path / "big.yaml", SMALL.replace("time_limit: 5", "time_limit: 5e0"))
    assert load_experiment(cfg).stages[0].time_limit == 5.0
    code, out, err = run_cli(capsys, "validate", write(tmp_path / "huge.yaml",
                                                        SMALL.replace("time_limit: 5", "time_limit: 1e9")))
    assert code == 0, err and "time limit 1e+09 s" in out


@settings(max_examples=200, deadline=None)
@given(st.integers(-10**6, 10**6), st.integers(-300, 300), st.sampled_from(["e", "E"]),
       st.sampled_from(["", "+"]))
def test_any_integer_mantissa_and_exponent_reads_as_that_float(mantissa, exponent, e, plus):
    sign = plus if exponent >= 0 else ""
    text = f"{mantissa}{e}{sign}{exponent}"
    data, _ = parse_yaml(f"x: {text}\n")
    assert isinstance(data["x"], float) and data["x"] == float(text)


# -- plugin modules beside the config file ---------------------------------------------------------

MYREC = """\
from arbiter_core import hookimpl
from experiment_fakes import FakeRandomArbiter


class Beside(FakeRandomArbiter):
    \"\"\"A fake-random arbiter from a module beside the config (test fixture).\"\"\"

    name = "beside-{tag}"


@hookimpl
def arbiter_register(register):
    register.add_arbiter(Beside)
"""


def _beside(tmp_path: Path, tag: str) -> Path:
    conf_dir = tmp_path / "study"
    conf_dir.mkdir()
    write(conf_dir / f"myrec_{tag}.py", MYREC.format(tag=tag))
    return write(conf_dir / "exp.yaml", SMALL.replace("plugins: [experiment_fakes]", f"plugins: [experiment_fakes, myrec_{tag}]")
                 .replace("fake-random, params: {p: 0.2}}", f"beside-{tag}}}"))


def test_validate_and_run_find_a_plugin_beside_the_config(tmp_path, capsys, monkeypatch):
    cfg = _beside(tmp_path, "cli")
    monkeypatch.chdir(tmp_path)                             # not the config's directory
    code, out, err = run_cli(capsys, "validate", cfg)
    assert code == 0, err
    code, _, err = run_cli(capsys, "run", cfg, "--out", tmp_path / "out", "--workers", 1, "--no-report")
    assert code == 0, err
    assert {r["arbiter"] for r in read_runs(tmp_path / "out" / RUNS_FILE)} == {"idiotypic", "beside-cli"}


def test_spawned_workers_get_the_directory_through_the_task(tmp_path):
    from arbiter_executors.local import LocalExecutor
    cfg = _beside(tmp_path, "spawn")
    exp = load_experiment(cfg)
    from arbiter_core.experiments import plan
    assert {t.settings.plugin_dir for t in plan(exp, [])[0]} == {str(cfg.parent.resolve())}
    # spawned (not forked) workers start from nothing: they import the module through the task
    with LocalExecutor(workers=2, start_method="spawn") as ex:
        run_experiment(exp, tmp_path / "out", executor=ex, progress=False, log=lambda m: None)
    assert {r["arbiter"] for r in read_runs(tmp_path / "out" / RUNS_FILE)} == {"idiotypic", "beside-spawn"}


def test_a_missing_plugin_names_both_places(tmp_path, capsys):
    cfg = write(tmp_path / "x.yaml", SMALL.replace("plugins: [experiment_fakes]",
                                                   "plugins: [nowhere_to_be_found]"))
    code, _, err = run_cli(capsys, "validate", cfg)
    assert code == 2
    one_line(err, "x.yaml:4:", "cannot import 'nowhere_to_be_found'", f"(nor in {tmp_path.resolve()})")
    write(tmp_path / "needs_more.py", "import not_installed_anywhere_xyz\n")   # found, but its import fails
    cfg = write(tmp_path / "y.yaml", SMALL.replace("plugins: [experiment_fakes]", "plugins: [needs_more]"))
    code, _, err = run_cli(capsys, "validate", cfg)
    assert code == 2
    one_line(err, "y.yaml:4:", "cannot import 'needs_more'", "No module named 'not_installed_anywhere_xyz'")
    assert "nor in" not in err


# -- progress when stderr is not a terminal --------------------------------------------------------

class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_plain_lines_at_the_interval_with_rate_and_time_left():
    clock, stream = Clock(), io.StringIO()
    p = LineProgress(10, 2, interval=5.0, stream=stream, clock=clock)
    for _ in range(4):                         # 4 runs in 4 s: one line, at 5 s
        clock.t += 1.0
        p.update()
    clock.t += 1.0
    p.update()                                 # 5 s since the first line, 7/10 done, 1 run/s
    clock.t += 1.0
    p.update()
    p.close(True)
    assert stream.getvalue().splitlines() == [
        "runs: 2/10 done",
        "runs: 7/10 done, 1 runs/s, about 3 s left",
        "runs: 8/8 done, 1 runs/s, about 0 s left",      # finished: fewer than planned (a chosen system ran once)
    ]


def test_the_time_left_leaves_out_the_start_up_before_the_first_run():
    """A first run that takes a minute (workers starting, kernels compiling) before runs come at
    10 per second: the time left is the remaining runs at 10 per second, not at 1 a minute."""
    clock, stream = Clock(), io.StringIO()
    p = LineProgress(100, 0, interval=0.0, stream=stream, clock=clock)
    clock.t += 60.0
    p.update()
    for _ in range(10):
        clock.t += 0.1
        p.update()
    last = stream.getvalue().splitlines()
    assert last[1] == "runs: 1/100 done"                        # no rate from one run
    assert last[-1] == "runs: 11/100 done, 10 runs/s, about 9 s left"


def test_interval_zero_is_a_line_per_run_and_a_terminal_gets_the_bar():
    stream = io.StringIO()
    p = make_progress(3, 0, None, interval=0, stream=stream)
    assert isinstance(p, LineProgress)
    for _ in range(3):
        p.update()
    p.close(True)
    assert [line.split(",")[0] for line in stream.getvalue().splitlines()] == [
        "runs: 0/3 done", "runs: 1/3 done", "runs: 2/3 done", "runs: 3/3 done"]
    assert isinstance(make_progress(3, 0, False, stream=stream), NoProgress)

    class Tty(io.StringIO):
        def isatty(self):
            return True
    tty = Tty()
    bar = make_progress(3, 0, None, stream=tty)
    bar.update(3)
    bar.close(True)
    assert "3/3" in tty.getvalue() and "\r" in tty.getvalue()


def test_the_cli_prints_progress_lines_to_a_captured_stderr(tmp_path, capsys):
    cfg = write(tmp_path / "small.yaml", SMALL)
    code, _, err = run_cli(capsys, "run", cfg, "--out", tmp_path / "out", "--workers", 1, "--no-report",
                           "--progress-interval", 0)
    assert code == 0, err
    lines = [line for line in err.splitlines() if line.startswith("runs: ")]
    assert lines[:2] == ["runs: 0/4 done", "runs: 1/4 done"] and lines[-1].startswith("runs: 4/4 done, ")
    assert len(lines) == 5 and all("left" in line for line in lines[2:])   # the rate from the first run on
