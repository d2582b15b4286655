"""The Python API against the published values the Rust tests use, and against the CLI."""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest

import gaitlab
from conftest import run_cli


def modulus(floquet):
    return max(math.hypot(a, b) for a, b in floquet)


# ---------------------------------------------------------------------------------------------
# Published values (the same as tests/gaits.rs, to the same tolerances)


def test_simplest_walker_matches_garcia_1998():
    """Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking model: stability,
    complexity, and scaling", J. Biomech. Eng. 120, table / fig. 4 at gamma = 0.009: the stable
    gait (theta, theta_dot) = (0.20031090049483, -0.19983247291764), largest multiplier modulus
    about 0.589 (tests/gaits.rs::simplest_walker_matches_garcia_1998)."""
    r = gaitlab.walk("simplest")
    x = r["fixed_point"]
    assert abs(x["theta"] - 0.20031090049483) < 1e-7
    assert abs(x["theta_dot"] - -0.19983247291764) < 1e-7
    assert abs(x["phi"] - 2 * x["theta"]) < 1e-9, "phi = 2 theta just after heel strike"
    assert abs(modulus(r["floquet"]) - 0.589) < 0.002
    assert r["stable"] and r["period"] == 1


GOSWAMI = dict(M=20, mu=2, beta=1, L=1, R=0, g=9.8, gamma="3deg")


def test_compass_gait_matches_goswami_1998():
    """Goswami, Thuilot & Espiau (1998), "A study of the passive gait of a compass-like biped
    robot", Int. J. Robotics Research 17: mH = 10 kg, m = 5 kg, a = b = 0.5 m, g = 9.8, slope
    3 deg: fixed point (theta_stance, theta_swing, theta_dot_stance, theta_dot_swing) =
    (0.2187, -0.3234, -1.0918, -0.3772) in absolute angles from the vertical, positive
    backwards, just after heel strike. Through specs/pw.toml (M = 20, mu = 2, beta = 1, L = 1,
    R = 0), converted as in tests/gaits.rs, to 1e-3."""
    r = gaitlab.walk("pw", **GOSWAMI)
    gamma = math.radians(3)
    x = r["fixed_point"]
    conv = [
        -(x["theta1"] + gamma),
        -(x["theta1"] + x["theta2"] + gamma),
        -x["theta1_dot"],
        -(x["theta1_dot"] + x["theta2_dot"]),
    ]
    for got, want in zip(conv, [0.2187, -0.3234, -1.0918, -0.3772]):
        assert abs(got - want) < 1e-3, (got, want)
    assert r["stable"] and r["period"] == 1
    # The same gait from the compass spec written in Goswami's parameters, to 1e-9.
    c = gaitlab.walk("compass")
    for a, b in zip(c["fixed_point"].values(), x.values()):
        assert abs(a - b) < 1e-9


# ---------------------------------------------------------------------------------------------
# The same results as the CLI


@pytest.mark.parametrize(
    "spec,sets",
    [("pw", {"mu_B": 4.5}), ("simplest", {}), ("slip", {}), ("pw", {"gamma": "2deg", "R": 0})],
)
def test_walk_equals_cli_json(cli, spec, sets):
    r = gaitlab.walk(spec, **sets)
    args = ["walk", spec, "--json"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    expected = json.loads(run_cli(cli, *args).stdout)
    assert list(r) == list(expected), "the keys of `gaitlab walk --json`, in order"
    assert [list(s) for s in r["steps"]] == [list(s) for s in expected["steps"]]
    assert r == expected, "the same numbers, bit for bit"


def test_walk_keys_are_the_documented_ones():
    r = gaitlab.walk("pw")
    for k in ["model", "parameters", "period", "stable", "floquet", "fixed_point", "steps"]:
        assert k in r
    for k in ["stance_leg", "interleg_angle", "step_time", "stance_time", "step_length",
              "speed", "energy_loss_fraction"]:
        assert k in r["steps"][0]


def test_parameter_values_and_units():
    a = gaitlab.walk("pw", gamma="2deg")
    b = gaitlab.walk("pw", gamma=math.radians(2))
    c = gaitlab.walk("pw", params={"gamma": "2deg"})
    assert a["parameters"]["gamma"] == b["parameters"]["gamma"] == c["parameters"]["gamma"]
    assert a == b == c
    # A per-leg base name sets both legs.
    s = gaitlab.walk("slpw", k="20kN/m")
    assert s["parameters"]["k_A"] == s["parameters"]["k_B"] == 20000.0
    # NumPy scalars are numbers.
    assert gaitlab.walk("pw", mu_B=np.float64(4.5)) == gaitlab.walk("pw", mu_B=4.5)


def test_models():
    ms = {m["name"]: m for m in gaitlab.models()}
    assert set(ms) == {"compass", "kneed", "pw", "roundfoot", "simplest", "slip", "slpw", "torso"}
    pw = ms["pw"]
    assert pw["spec_file"] == "specs/pw.toml" and pw["title"]
    names = [p["name"] for p in pw["parameters"]]
    assert names[:4] == ["L", "M", "mu_A", "mu_B"]
    gamma = next(p for p in pw["parameters"] if p["name"] == "gamma")
    assert gamma["unit"] == "rad" and gamma["doc"] and isinstance(gamma["default"], float)
    mu_b = next(p for p in pw["parameters"] if p["name"] == "mu_B")
    assert mu_b["leg"] == {"base": "mu", "leg": "B"}
    assert "theta1" in pw["state_components"]
    assert ms["slip"]["double_support"] and not pw["double_support"]
    # The defaults are what walk() uses.
    assert gaitlab.walk("pw")["parameters"] == {p["name"]: p["default"] for p in pw["parameters"]}


# ---------------------------------------------------------------------------------------------
# Errors: the CLI's messages, classes by exit code


def cli_error(cli, *args):
    r = run_cli(cli, *args, check=False)
    prefix = "gaitlab: error: "
    assert r.stderr.startswith(prefix), r.stderr
    return r.returncode, r.stderr[len(prefix):].rstrip("\n")


@pytest.mark.parametrize(
    "kwargs,cli_args,cls",
    [
        ({"foo": 1}, ["--set", "foo=1"], gaitlab.ParameterError),
        ({"Mu_B": 1}, ["--set", "Mu_B=1"], gaitlab.ParameterError),
        ({"gamma": "2kg"}, ["--set", "gamma=2kg"], gaitlab.ParameterError),
        ({"gamma": "two"}, ["--set", "gamma=two"], gaitlab.ParameterError),
        ({"M": -1}, ["--set", "M=-1"], gaitlab.ParameterError),
        ({"gamma": "40deg"}, ["--set", "gamma=40deg"], gaitlab.NoGaitError),
        ({"gamma": "-2deg"}, ["--set", "gamma=-2deg"], gaitlab.NoGaitError),
    ],
)
def test_errors_match_the_cli(cli, kwargs, cli_args, cls):
    code, message = cli_error(cli, "walk", "pw", *cli_args)
    with pytest.raises(cls) as e:
        gaitlab.walk("pw", **kwargs)
    assert str(e.value) == message
    assert e.value.exit_code == code
    if cls is gaitlab.NoGaitError:
        assert code == 3 and e.value.reason and e.value.reason in message
    else:
        assert code == 2 and isinstance(e.value, ValueError)


def test_unknown_model_is_a_spec_error(cli):
    code, message = cli_error(cli, "walk", "nope")
    with pytest.raises(gaitlab.SpecError) as e:
        gaitlab.walk("nope")
    assert isinstance(e.value, ValueError)
    assert (str(e.value), e.value.exit_code) == (message, code) == (message, 2)


def test_fall_raises_no_gait_error():
    with pytest.raises(gaitlab.NoGaitError) as e:
        gaitlab.simulate("pw", steps=5, gamma="20deg")
    assert e.value.kind == "fell" and "fell" in e.value.reason
    assert e.value.exit_code == 3


def test_bad_study_arguments():
    with pytest.raises(gaitlab.SpecError, match="expected NAME=START:STOP:COUNT"):
        gaitlab.sweep("pw", "mu_B=1:2", progress=False)
    with pytest.raises(gaitlab.SpecError, match="--shard"):
        gaitlab.sweep("pw", "mu_B=3:4:4", shard=(3, 2), progress=False)
    with pytest.raises(gaitlab.SpecError, match="--method"):
        gaitlab.sweep("pw", "mu_B=3:4:4", method="magic", progress=False)
    with pytest.raises(gaitlab.ParameterError):
        gaitlab.sweep("pw", ("nope", 1, 2, 3), progress=False)
    with pytest.raises(gaitlab.ParameterError):
        gaitlab.walk("pw", gamma=[1, 2])
    with pytest.raises(gaitlab.SpecError, match="two --grid"):
        gaitlab.basin("pw", ["theta1=-0.4:-0.2:4"], progress=False)


# ---------------------------------------------------------------------------------------------
# NumPy columns: names, dtypes, shapes; the CLI's CSV rows


def test_simulate_columns(cli, tmp_path):
    r = gaitlab.simulate("pw", steps=20, dt=0.005)
    csv = tmp_path / "sim.csv"
    run_cli(cli, "simulate", "pw", "--steps", "20", "--dt", "0.005", "--csv", str(csv), "--quiet")
    header = csv.read_text().splitlines()[0].split(",")
    assert list(r) == header
    n = len(csv.read_text().splitlines()) - 1
    assert header[:5] == ["time", "theta1", "theta2", "x", "y"]
    assert header[-6:] == ["kinetic_energy", "potential_energy", "total_energy",
                           "stance_leg", "step", "mode"]
    for k, v in r.items():
        assert v.shape == (n,), k
        if k in ("stance_leg", "mode"):
            assert v.dtype.kind == "U"
        elif k == "step":
            assert v.dtype == np.int64
        else:
            assert v.dtype == np.float64
    assert set(np.unique(r["stance_leg"])) == {"A", "B"}
    assert r["step"][-1] == 19 and np.all(np.diff(r["time"]) > 0)
    assert np.allclose(r["time"][1:4] - r["time"][:3], 0.005)
    cli_cols = gaitlab.read_csv(csv)
    for k in r:
        assert np.array_equal(r[k], cli_cols[k]), k
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(r)
    assert list(df.columns) == header and len(df) == n
    assert df["theta1_dot"].dtype == np.float64


def test_sweep_equals_cli(cli, tmp_path):
    args = dict(method="brute", steps=60, keep=8, seed=3, R=0)
    r = gaitlab.sweep("pw", ("gamma", "4deg", "5.6deg", 6), out=tmp_path / "py", progress=False,
                      **args)
    run_cli(cli, "sweep", "pw", "--vary", "gamma=4deg:5.6deg:6", "--method", "brute",
            "--steps", "60", "--keep", "8", "--seed", "3", "--set", "R=0",
            "--no-progress", "--out", str(tmp_path / "cli"))
    a = (tmp_path / "py" / "sweep.csv").read_bytes()
    b = (tmp_path / "cli" / "sweep.csv").read_bytes()
    assert a == b
    assert r.out == tmp_path / "py"
    assert len(r) == 6 * 8 and set(r.keys()) == {"columns", "manifest"}
    assert r["manifest"]["command"] == "sweep" and r.manifest["complete"]
    cli_manifest = json.loads((tmp_path / "cli" / "manifest.json").read_text())
    for k in ("spec", "spec_hash", "parameters", "seed", "tasks", "total_tasks", "outputs"):
        assert r.manifest[k] == cli_manifest[k], k
    c = r.columns
    assert list(c)[:6] == ["gamma", "branch", "step", "stance_leg", "stable", "period"]
    assert c["gamma"].dtype == np.float64 and c["step"].dtype == np.int64
    assert c["stance_leg"].dtype.kind == "U" and c["status"].dtype.kind == "U"
    assert all(v.shape == (48,) for v in c.values())


def test_sweep_in_a_temporary_directory_and_continuation():
    r = gaitlab.sweep("pw", "mu_B=3.6:4.0:5", progress=False)
    assert r.out is None and r.manifest["settings"]["method"] == "continuation"
    assert np.all(r.columns["stable"] == True)  # noqa: E712
    assert sorted(set(r.columns["mu_B"])) == pytest.approx([3.6, 3.7, 3.8, 3.9, 4.0])
    df = r.to_pandas()
    assert list(df.columns) == list(r.columns) and len(df) == len(r)


def test_domain_and_basin_columns():
    d = gaitlab.domain("slip", ["k=20kN/m:26kN/m:2", "E=840:880:2"], progress=False)
    assert list(d.columns)[:3] == ["k", "E", "status"] and len(d) == 4
    assert d.manifest["command"] == "domain" and d.manifest["total_tasks"] == 4
    assert d.columns["k"].dtype == np.float64 and d.columns["status"].dtype.kind == "U"
    b = gaitlab.basin("pw", [("theta1", -0.35, -0.25, 3), "theta1_dot=1.1:1.3:2"],
                      max_steps=20, progress=False)
    assert list(b.columns) == ["theta1", "theta1_dot", "outcome", "steps", "detail"]
    assert len(b) == 6 and b.manifest["command"] == "basin"
    assert set(b.columns["outcome"]) <= {"converges", "falls", "wanders", "invalid"}


def test_grf_columns():
    g = gaitlab.grf("slip", progress=False)
    assert list(g.columns) == ["time", "t_normalised", "leg", "fx", "fy", "fx_bw", "fy_bw"]
    assert set(g.columns["leg"]) == {"A", "B"}
    assert g.manifest["body_weight"] == pytest.approx(80 * 9.81, rel=1e-6)
    assert 0.3 < g.manifest["stride_time"] < 2
    with pytest.raises(gaitlab.SpecError, match="no double support"):
        gaitlab.grf("pw", progress=False)


def test_shards_merge_to_the_whole_run(tmp_path):
    kw = dict(method="brute", steps=60, keep=8, R=0, progress=False)
    whole = gaitlab.sweep("pw", "gamma=4deg:5.6deg:7", out=tmp_path / "whole", **kw)
    dirs = []
    for k in (1, 2, 3):
        gaitlab.sweep("pw", "gamma=4deg:5.6deg:7", shard=(k, 3), out=tmp_path / f"s{k}", **kw)
        dirs.append(tmp_path / f"s{k}")
    m = gaitlab.merge(dirs[::-1], tmp_path / "merged")
    assert (tmp_path / "merged" / "sweep.csv").read_bytes() == (
        tmp_path / "whole" / "sweep.csv").read_bytes()
    for k in whole.columns:
        assert np.array_equal(whole.columns[k], m.columns[k]), k


# ---------------------------------------------------------------------------------------------
# GIL, progress, Ctrl-C


def test_walk_releases_the_gil():
    """A Python thread keeps running while walk computes: with the GIL held for the whole
    computation it could not take a single step between start and end."""
    ticks: list[float] = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        time.sleep(0.05)
        t0 = time.perf_counter()
        # A slow walk: the thesis's random search on the SLPW, which finds no stable gait in
        # 400 attempts (0.45 s on the project's machine on 2026-12-21; 100 attempts took
        # 0.7 s when this test was written, 0.08 s since the step map got faster).
        with pytest.raises(gaitlab.NoGaitError, match="random search"):
            gaitlab.walk("slpw", search="random", seed=3, attempts=400)
        t1 = time.perf_counter()
    finally:
        stop.set()
        th.join()
    inside = [t for t in ticks if t0 < t < t1]
    assert t1 - t0 > 0.1, f"walk too fast to tell ({t1 - t0:.3f} s)"
    # About one tick per ms if the thread runs freely; demand a tenth of that.
    assert len(inside) >= 0.1 * (t1 - t0) / 0.001, (len(inside), t1 - t0)


def test_progress_false_prints_nothing(capfd):
    gaitlab.sweep("pw", "mu_B=3.6:3.8:3", progress=False)
    gaitlab.walk("pw")
    gaitlab.grf("slip", progress=False)
    gaitlab.simulate("pw", steps=2)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test. A process started in the background by a
    non-interactive shell (`bash -c '... &'`) inherits SIGINT ignored, and Python then installs
    no handler: a Ctrl-C test would see its signal vanish rather than test gaitlab."""
    import signal

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_ctrl_c_raises_keyboard_interrupt_at_once(python_sigint):
    """A real SIGINT during a long study raises KeyboardInterrupt within a fraction of a
    second, and the study's own Ctrl-C handler (which would stop studies for good and exit on a
    second Ctrl-C) never sees it; gaitlab works afterwards."""
    import os
    import signal

    def interrupt():
        time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGINT)

    th = threading.Thread(target=interrupt)
    t0 = time.perf_counter()
    th.start()
    with pytest.raises(KeyboardInterrupt):
        # Seconds of work on one thread (cancelled by the interrupt): 110 values took 0.65 s on
        # the project's machine on 2026-12-21, too close to the interrupt at 0.5 s.
        gaitlab.sweep("pw", "gamma=4deg:5.6deg:440", method="brute", steps=300, R=0,
                      threads=1, progress=False)
    dt = time.perf_counter() - t0
    th.join()
    assert dt < 2.0, f"KeyboardInterrupt after {dt:.2f} s"
    assert gaitlab._native.interrupted("{}") == "false"
    assert gaitlab.walk("simplest")["stable"]


def _wait_for_no_running_job(limit_s: float) -> float:
    """Polls ``running_jobs()`` until no gaitlab thread runs; returns the seconds it took
    (``limit_s`` and more if some still runs then)."""
    t0 = time.perf_counter()
    while gaitlab._native.running_jobs() > 0 and time.perf_counter() - t0 < limit_s:
        time.sleep(0.02)
    return time.perf_counter() - t0


# A brute-force sweep of 2000 values on one thread: minutes of work (110 values take several
# seconds, see test_ctrl_c_raises_keyboard_interrupt_at_once), so a job that ends within a few
# seconds of its cancel was stopped, not finished.
LONG_SWEEP = dict(method="brute", steps=300, R=0, threads=1, progress=False)
LONG_VARY = "gamma=4deg:5.6deg:2000"


def test_ctrl_c_cancels_the_study_and_writes_nothing(tmp_path, python_sigint):
    """KeyboardInterrupt cancels the running study: its thread ends within about one task
    (well before the minutes the whole sweep needs) and leaves no CSV or manifest in `out`
    that could pass for a finished run."""
    import os
    import signal

    assert _wait_for_no_running_job(30) < 30, "a job of an earlier test still runs"
    out = tmp_path / "cancelled"

    def interrupt():
        # During the continuation over the grid (sequential, before the tasks) or the tasks.
        time.sleep(1.5)
        os.kill(os.getpid(), signal.SIGINT)

    th = threading.Thread(target=interrupt)
    th.start()
    with pytest.raises(KeyboardInterrupt):
        gaitlab.sweep("pw", LONG_VARY, out=out, **LONG_SWEEP)
    th.join()
    waited = _wait_for_no_running_job(5)
    assert waited < 5, f"the cancelled sweep still runs after {waited:.1f} s"
    assert not (out / "manifest.json").exists()
    assert not (out / "sweep.csv").exists()
    assert not (out / "sweep.svg").exists()
    assert gaitlab.walk("simplest")["stable"]


def test_abandon_cancels_and_removes_the_temporary_directory(tmp_path):
    """`abandon` (what KeyboardInterrupt calls) cancels a job once its tasks run; the thread
    ends soon after and removes the directory it was given."""
    import json

    assert _wait_for_no_running_job(30) < 30, "a job of an earlier test still runs"
    d = tmp_path / "job"
    # A domain of 2000 cells on one thread (20 cells take 0.2-0.5 s, so 20-50 s of work); its
    # tasks start at once.
    args = {
        "spec": "pw", "sets": [], "tol": 1e-10, "vary": ["mu_B=3:5:50", "gamma=0.01:0.03:40"],
        "seed": 1, "shard": None, "threads": 1, "figure": "domain.svg", "out": str(d),
        "progress": False,
    }
    job = gaitlab._native.start("domain", json.dumps(args))
    assert gaitlab._native.running_jobs() >= 1
    done, total = 0, 0
    t0 = time.perf_counter()
    while done < 2 and time.perf_counter() - t0 < 120:
        assert gaitlab._native.wait(job, 0.05) is None, "the long domain ended by itself"
        done, total = gaitlab._native.progress(job)
    # The tasks are the grid cells.
    assert total == 2000 and 2 <= done < total, (done, total)
    gaitlab._native.abandon(job, str(d))
    waited = _wait_for_no_running_job(5)
    assert waited < 5, f"the abandoned domain still runs after {waited:.1f} s"
    assert not d.exists()
    with pytest.raises(TypeError, match="no job"):
        gaitlab._native.progress(job)


class _FakeTqdm:
    """Records what `_Progress` tells a tqdm bar."""

    bars: list["_FakeTqdm"] = []

    def __init__(self, total=None, desc="", unit="", leave=True):
        self.total, self.desc, self.n = total, desc, 0
        self.totals: list[int | None] = [total]
        self.closed = False
        _FakeTqdm.bars.append(self)

    def update(self, k):
        assert k > 0
        self.n += k
        assert self.total is None or self.n <= self.total

    def refresh(self):
        self.totals.append(self.total)

    def close(self):
        self.closed = True


def test_progress_counts_the_grid_values_in_tqdm(monkeypatch):
    """With tqdm, a study's bar counts its tasks: the grid values, a shard's slice of them."""
    _FakeTqdm.bars = []
    monkeypatch.setattr(gaitlab, "_tqdm", lambda: _FakeTqdm)
    # 48 values, 16 of them in shard 2/3: about a second on one thread.
    gaitlab.sweep("pw", "gamma=4deg:5.6deg:48", method="brute", steps=300, R=0, threads=1,
                  shard=(2, 3))
    assert len(_FakeTqdm.bars) == 1
    bar = _FakeTqdm.bars[0]
    assert bar.desc == "gaitlab sweep" and bar.closed
    assert [t for t in bar.totals if t is not None] and {
        t for t in bar.totals if t is not None
    } == {16}, bar.totals
    assert bar.n == 16


def test_progress_line_without_tqdm(monkeypatch, capfd):
    """Without tqdm the progress is a line on stderr: `label: done/total`."""
    monkeypatch.setattr(gaitlab, "_tqdm", lambda: None)
    # 96 cells: a few tenths of a second at most; the last line comes even if no tick did.
    gaitlab.domain("pw", ["mu_B=3:5:12", "gamma=0.01:0.03:8"], threads=1)
    out, err = capfd.readouterr()
    assert out == ""
    lines = err.replace("\r", "\n").split("\n")
    assert any(l.startswith("gaitlab domain: 96/96, done in ") for l in lines), err
    counts = [l.split(": ")[1].split(",")[0] for l in lines if l.startswith("gaitlab domain: ")]
    assert all(c == "running" or c.endswith("/96") for c in counts), counts


def test_a_study_that_ends_before_the_first_tick_still_shows_its_count(monkeypatch, capfd):
    """The final counts come with the result (`_native.wait`), so a job that ended before the
    first tick (0.1 s) still ends with `label: total/total, done in ...` (or a full bar)."""
    monkeypatch.setattr(gaitlab, "_tqdm", lambda: None)
    bar = gaitlab._Progress("gaitlab domain", True, job=-1)  # never ticked: no native call
    bar.done(True, (0, 7))
    assert capfd.readouterr().err.strip("\r\n").startswith("gaitlab domain: 7/7, done in 0 s")
    _FakeTqdm.bars = []
    monkeypatch.setattr(gaitlab, "_tqdm", lambda: _FakeTqdm)
    bar = gaitlab._Progress("gaitlab basin", True, job=-1)
    bar.done(True, (3, 7))
    assert len(_FakeTqdm.bars) == 1
    b = _FakeTqdm.bars[0]
    assert (b.total, b.n, b.closed) == (7, 7, True)
    # A job without tasks that ends at once shows nothing, and a disabled display nothing.
    monkeypatch.setattr(gaitlab, "_tqdm", lambda: None)
    gaitlab._Progress("gaitlab walk", True, job=-1).done(True, (0, 0))
    gaitlab._Progress("gaitlab domain", False, job=-1).done(True, (0, 7))
    assert capfd.readouterr().err == ""


def test_help_and_docstrings():
    for f in [gaitlab.models, gaitlab.walk, gaitlab.simulate, gaitlab.grf, gaitlab.sweep,
              gaitlab.domain, gaitlab.basin, gaitlab.merge, gaitlab.read_study,
              gaitlab.read_csv, gaitlab.StudyResult]:
        assert f.__doc__ and len(f.__doc__) > 40, f
    assert "walk --json" in gaitlab.walk.__doc__
    assert issubclass(gaitlab.SpecError, ValueError)
    assert issubclass(gaitlab.ParameterError, ValueError)
    assert issubclass(gaitlab.NoGaitError, gaitlab.GaitlabError)
