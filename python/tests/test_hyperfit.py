"""Tests of the hyperfit Python module (ctest: python_module, on the build tree's <build>/python).

HYPERFIT_SOURCE_DIR names the source tree (default: this file's), HYPERFIT_CLI the `hyperfit`
binary (default: <build>/hyperfit next to <build>/python); the tests that compare with the CLI
are skipped without it.
"""
import json
import math
import os
import re
import subprocess
import threading
import time

import numpy as np
import pytest

import hyperfit

SRC = os.environ.get("HYPERFIT_SOURCE_DIR") or os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL = os.path.join(SRC, "models", "snake24.xml")
SCENARIOS = os.path.join(SRC, "scenarios")


def _cli():
    cli = os.environ.get("HYPERFIT_CLI")
    if not cli:
        cli = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(hyperfit.__file__))), "hyperfit")
    return cli if os.path.isfile(cli) and os.access(cli, os.X_OK) else None


CLI = _cli()
needs_cli = pytest.mark.skipif(CLI is None, reason="the hyperfit binary is not built (HYPERFIT_CLI)")


def scenario(name):
    return os.path.join(SCENARIOS, name + ".yaml")


def cli_solve(path, *args):
    out = subprocess.run([CLI, "solve", path, *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def cli_error(*args):
    """The CLI's one-line message for bad input (exit code 2), without its 'hyperfit: '."""
    out = subprocess.run([CLI, *args], capture_output=True, text=True)
    assert out.returncode == 2, out
    line = out.stderr.strip()
    assert line.startswith("hyperfit: ") and "\n" not in line
    return line[len("hyperfit: "):]


def arc(radius=10.0, length=37.0, n=2000, z=0.0):
    """A planar arc from the origin, leaving along +x, bending left."""
    t = np.linspace(0.0, length / radius, n)
    return np.column_stack([radius * np.sin(t), radius * (1 - np.cos(t)), np.full(n, z)])


# ---- module ------------------------------------------------------------------------------------


def test_version_is_the_cmake_project_version():
    text = open(os.path.join(SRC, "CMakeLists.txt")).read()
    version = re.search(r"project\(hyperfit VERSION ([0-9.]+)", text).group(1)
    assert hyperfit.__version__ == version


# ---- solve_scenario: the CLI's solve, bit for bit ---------------------------------------------


@needs_cli
@pytest.mark.parametrize("name", ["paper_2d", "paper_3d"])
def test_solve_scenario_q_is_bit_identical_to_the_cli(name):
    cli = cli_solve(scenario(name))
    r = hyperfit.solve_scenario(scenario(name))
    assert isinstance(r.q, np.ndarray) and r.q.dtype == np.float64 and r.q.shape == (24,)
    assert r.q.tolist() == cli["q"]  # exact: the same doubles
    d = r.to_dict()
    assert list(d.keys()) == list(cli.keys())  # the same keys, in the same order
    assert d["q"] == cli["q"]
    assert r.base == cli["base"]
    assert [m["status"] for m in r.modules] == [m["status"] for m in cli["modules"]]
    assert [m["fit_cost"] for m in r.modules] == [m["fit_cost"] for m in cli["modules"]]
    assert [m["wln_iterations"] for m in r.modules] == [m["wln_iterations"] for m in cli["modules"]]
    assert r.shape == cli["shape"]
    assert r.tip_error == cli["tip_error"]
    assert r.all_constraints_met is True and cli["all_constraints_met"] is True
    assert set(r.load) == {"main", "modules"} and len(r.load["modules"]) == 3
    assert set(r.load["main"]) == {"cpu_seconds", "evaluations"}
    assert set(r.time) == set(cli["time"])
    assert r["q"] is r.q and "shape" in r and r.scenario == name


@needs_cli
def test_solve_scenario_overrides_are_the_cli_options():
    path = scenario("paper_2d")
    for kw, args in [({"method": "single"}, ["--method", "single"]),
                     ({"k": 1}, ["--k", "1"]),
                     ({"junctions": "paper"}, ["--junctions", "paper"]),
                     ({"shifts": 0, "rolls": 4}, ["--shifts", "0", "--rolls", "4"]),
                     ({"tip": (14, -21, 0)}, ["--tip", "14,-21,0"])]:
        r = hyperfit.solve_scenario(path, **kw)
        cli = cli_solve(path, *args)
        assert r.q.tolist() == cli["q"], kw
        assert r.method == cli["method"] and r.k == cli["k"]
        if "tip" in kw:
            assert r.tip_move["q"] == cli["tip_move"]["q"] and r.tip_move["status"] == cli["tip_move"]["status"]
    # any thread count gives the same q
    one = hyperfit.solve_scenario(path, threads=1)
    two = hyperfit.solve_scenario(path, threads=2)
    assert one.threads == 1 and two.threads == 2 and one.q.tolist() == two.q.tolist()
    assert hyperfit.solve_scenario(path, method="single").method == "single"


@needs_cli
def test_solve_scenario_bad_input_has_the_cli_message():
    path = scenario("paper_2d")
    with pytest.raises(ValueError) as e:
        hyperfit.solve_scenario(path, k=9)
    assert str(e.value) == cli_error("solve", path, "--k", "9")
    with pytest.raises(ValueError) as e:
        hyperfit.solve_scenario(path, method="fast")
    assert str(e.value) == cli_error("solve", path, "--method", "fast")
    missing = os.path.join(SCENARIOS, "no_such_scenario.yaml")
    with pytest.raises(ValueError) as e:
        hyperfit.solve_scenario(missing)
    assert str(e.value) == cli_error("solve", missing)
    with pytest.raises(ValueError, match="unknown option 'speed'"):
        hyperfit.solve_scenario(path, speed=2)
    with pytest.raises(ValueError, match="--k: expected an integer"):
        hyperfit.solve_scenario(path, k="2")
    with pytest.raises(ValueError, match="--tip"):
        hyperfit.solve_scenario(path, tip=(1, 2))
    with pytest.raises(ValueError, match="--tip"):
        hyperfit.solve_scenario(path, tip=(1, float("nan"), 2))


# ---- Scheme ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scheme():
    return hyperfit.Scheme(MODEL, k=2, threads=1, grid={"min_deg": -70, "max_deg": 70, "step_deg": 5})


def test_scheme_solves_a_numpy_arc(scheme):
    pts = arc()
    r = scheme.solve(pts)
    assert r.q.shape == (24,) and np.all(np.isfinite(r.q))
    assert np.all(np.abs(r.q) <= math.radians(70) + 1e-9)
    assert r.all_constraints_met
    assert [m["status"] for m in r.modules] == ["converged"] * 3
    assert r.shape["rms"] < 0.1 and r.tip_error < 1e-6
    for key in ("rms", "mean", "max", "frechet"):
        assert key in r.shape
    for m in r.modules:
        for key in ("status", "fit_cost", "shape_cost", "wln_iterations", "junction_pos_error"):
            assert key in m
    assert len(r.load["modules"]) == 3 and r.load["modules"][0]["evaluations"] > 0
    assert r.time["total"] > 0
    # the base: at the first point, x along the start tangent (+x), rolled by the main controller
    assert np.allclose(r.base["pos"], pts[0])
    w, x, y, z = r.base["quat"]
    assert abs(math.hypot(w, x) - 1) < 1e-6  # a rotation about x only (the tangent is +x)
    # a planar arc needs no pitch
    assert np.max(np.abs(r.q[1::2])) < 1e-6 or np.max(np.abs(r.q[0::2])) < 1e-6
    # deterministic
    assert scheme.solve(pts).q.tolist() == r.q.tolist()
    assert scheme.joints == 24 and scheme.modules == 3 and len(scheme.joint_names) == 24


def test_scheme_accepts_an_explicit_base_and_integer_points(scheme):
    pts = arc()
    free = scheme.solve(pts)
    fixed = scheme.solve(pts, base={"pos": [0, 0, 0], "quat": [1, 0, 0, 0]})
    assert fixed.base["pos"] == [0, 0, 0] and fixed.base["quat"] == [1, 0, 0, 0]
    assert fixed.all_constraints_met
    again = scheme.solve(pts, base=(np.zeros(3), (1.0, 0.0, 0.0, 0.0)))
    assert again.q.tolist() == fixed.q.tolist()
    # the returned base goes back in: the same base, fixed
    back = scheme.solve(pts, base=free.base).base
    assert np.allclose(back["pos"], free.base["pos"]) and np.allclose(back["quat"], free.base["quat"], atol=1e-12)
    # integer coordinates are numbers too
    line = np.array([[0, 0, 0], [40, 0, 0]])
    r = scheme.solve(line)
    assert r.all_constraints_met and np.max(np.abs(r.q)) < 1e-6


def test_scheme_settings_are_the_scenario_keys():
    s = hyperfit.Scheme(MODEL, method="paper", module_joints=8, epsilon=0.05, k=3, commit=1,
                        grid={"min_deg": -60, "max_deg": 60, "step_deg": 10}, threads=2,
                        candidates={"shifts": 2, "rolls": 6}, refine={"iterations": 5, "starts": 1},
                        wln={"iterations": 100, "tol": 1e-8})
    settings = s.settings
    grid = settings.pop("grid")
    assert settings == {"method": "paper", "module_joints": 8, "epsilon": 0.05, "k": 3, "commit": 1, "threads": 2,
                        "candidates": {"shifts": 2, "rolls": 6}, "refine": {"iterations": 5, "starts": 1},
                        "wln": {"iterations": 100, "tol": 1e-8}}
    assert grid == pytest.approx({"min_deg": -60.0, "max_deg": 60.0, "step_deg": 10.0}, rel=1e-12)
    assert s.solve(arc()).method == "paper"
    # numpy scalars are numbers
    assert hyperfit.Scheme(MODEL, k=np.int64(1), epsilon=np.float32(0.25)).settings["k"] == 1


@pytest.mark.parametrize("points, match", [
    (np.array([[0.0, 0, 0], [np.nan, 1, 0], [2, 0, 0]]), "points: row 1 is not finite"),
    (np.array([[0.0, 0, 0], [1, np.inf, 0]]), "points: row 1 is not finite"),
    (np.zeros((5, 2)), r"points: expected an \(N, 3\) array with N >= 2, got shape \(5, 2\)"),
    (np.zeros(6), r"got shape \(6,\)"),
    (np.zeros((1, 3)), r"got shape \(1, 3\)"),
    (np.zeros((0, 3)), r"got shape \(0, 3\)"),
    (np.zeros((2, 3, 1)), r"got shape \(2, 3, 1\)"),
    (np.full((4, 3), "a"), "points: expected numbers, got an array of dtype <U1"),
    (np.zeros((4, 3), dtype=complex), "points: expected numbers, got an array of dtype complex128"),
    (np.zeros((4, 3), dtype=bool), "points: expected numbers"),
    ([[0, 0, 0], [1, 2]], "points: not an array of numbers"),
    ([[0, 0, 0], [None, 1, 2]], "points: expected numbers, got an array of dtype object"),
    ("a curve", "points: expected numbers"),
    (None, "points: expected numbers"),
    (np.zeros((4, 3)), "points: fewer than two distinct points"),
    (np.array([[0.0, 0, 0], [2e6, 0, 0]]), "hyperfit.Scheme: curve: point 1 lies beyond 1e6 model units"),
    (np.array([[0.0, 0, 0], [1, 0, 0]]), r"hyperfit.Scheme: curve: length 1\.0+ is shorter than one module"),
])
def test_solve_rejects_bad_points(scheme, points, match):
    with pytest.raises(ValueError, match=match):
        scheme.solve(points)


@pytest.mark.parametrize("base, match", [
    ({"pos": [0, 0, 0]}, "base: expected both pos and quat"),
    ({"pos": [0, 0, 0], "quat": [1, 0, 0, 0], "roll": 1}, "base.roll: unknown key"),
    ({"pos": [0, 0], "quat": [1, 0, 0, 0]}, "base.pos: expected 3 numbers"),
    ({"pos": [0, 0, 0], "quat": [0, 0, 0, 0]}, "base.quat: zero quaternion"),
    ({"pos": [0, float("nan"), 0], "quat": [1, 0, 0, 0]}, "base.pos: values must be finite"),
    (([0, 0, 0],), "base: expected"),
    ("tangent", "base: expected None"),
])
def test_solve_rejects_bad_bases(scheme, base, match):
    with pytest.raises(ValueError, match=match):
        scheme.solve(arc(), base=base)


def test_solve_rejects_a_bad_spacing(scheme):
    with pytest.raises(ValueError, match=r"spacing: value 0 out of range \(0, 10\]"):
        scheme.solve(arc(), spacing=0)
    with pytest.raises(ValueError, match="curve.spacing: 0.100000 exceeds scheme.epsilon"):
        scheme.solve(arc(), spacing=0.1)
    with pytest.raises(ValueError, match="spacing: expected a number"):
        scheme.solve(arc(), spacing="fine")


@pytest.mark.parametrize("settings, match", [
    ({"speed": 3}, "hyperfit.Scheme: scheme.speed: unknown key (expected one of: candidates, commit, epsilon"),
    ({"k": "two"}, "hyperfit.Scheme: scheme.k: 'two' is not a number"),
    ({"k": 2.5}, "hyperfit.Scheme: scheme.k: expected an integer, got '2.5'"),
    ({"k": True}, "hyperfit.Scheme: scheme.k: 'true' is not a number"),
    ({"k": [2]}, "hyperfit.Scheme: scheme.k: expected a number"),
    ({"k": None}, "hyperfit.Scheme: scheme.k: expected a number"),
    ({"k": 9}, r"hyperfit.Scheme: scheme.k: value 9 out of range \[1, 6\]"),
    ({"epsilon": float("nan")}, "hyperfit.Scheme: scheme.epsilon: value '.nan' is not finite"),
    ({"grid": 5}, "hyperfit.Scheme: scheme.grid: expected a mapping of keys"),
    ({"grid": {"min": 1}}, "hyperfit.Scheme: scheme.grid.min: unknown key"),
    ({"grid": {"min_deg": 10, "max_deg": -10}}, "hyperfit.Scheme: scheme.grid: empty or inverted range"),
    ({"method": "fast"}, "hyperfit.Scheme: scheme.method: "),
    ({"method": 3}, "hyperfit.Scheme: scheme.method: "),
    ({"wln": {"tol": 0}}, "hyperfit.Scheme: scheme.wln.tol: value 0 out of range"),
    ({"candidates": {"rolls": object()}}, "scheme.candidates.rolls: unsupported value of type object"),
    ({"module_joints": 7}, "hyperfit.Scheme: scheme.module_joints: modules of 7 joints do not tile the 24 joints"),
    ({"epsilon": 50}, "hyperfit.Scheme: scheme.epsilon: 50 is not below a module's length"),
])
def test_scheme_rejects_bad_settings(settings, match):
    with pytest.raises(ValueError, match=re.escape(match) if "\\" not in match else match):
        hyperfit.Scheme(MODEL, **settings)


def test_scheme_rejects_cyclic_deep_and_huge_settings():
    cyclic = []
    cyclic.append(cyclic)
    with pytest.raises(ValueError, match="nested more than 32 levels deep"):
        hyperfit.Scheme(MODEL, k=cyclic)
    deep = {}
    for _ in range(10000):
        deep = {"a": deep}
    with pytest.raises(ValueError, match="nested more than 32 levels deep"):
        hyperfit.Scheme(MODEL, grid=deep)
    with pytest.raises(ValueError, match="larger than 1 MiB"):
        hyperfit.Scheme(MODEL, k=[1.0] * 1000000)
    with pytest.raises(ValueError, match="scheme.grid: a key must be a plain name"):
        hyperfit.Scheme(MODEL, grid={1: 2})


@needs_cli
def test_scheme_settings_errors_are_the_scenario_loaders(tmp_path):
    # the same bad key in a scenario file: the CLI's message after its "<file>:<line>: "
    base = open(scenario("paper_2d")).read().replace("model: ../models/scene.xml", "model: " + MODEL)
    for key, text, kw in [("k", "  k: 9\n", {"k": 9}),
                          ("grid", "  grid: {min_deg: -70, max_deg: 70, step_deg: -5}\n",
                           {"grid": {"min_deg": -70, "max_deg": 70, "step_deg": -5}}),
                          ("threads", "  threads: 300\n", {"threads": 300}),
                          ("speed", "  speed: 1\n", {"speed": 1})]:
        lines = [l for l in base.splitlines(keepends=True) if not l.startswith("  " + key + ":")]
        i = lines.index("scheme:\n") + 1
        lines.insert(i, text)
        path = tmp_path / (key + ".yaml")
        path.write_text("".join(lines))
        cli = cli_error("solve", str(path))
        cli_rest = re.sub(r"^" + re.escape(str(path)) + r":\d+: ", "", cli)
        with pytest.raises(ValueError) as e:
            hyperfit.Scheme(MODEL, **kw)
        assert str(e.value) == "hyperfit.Scheme: " + cli_rest


def test_scheme_rejects_a_missing_or_bad_model(tmp_path):
    with pytest.raises(ValueError, match="model: file '.*no_such_model.xml' does not exist"):
        hyperfit.Scheme(str(tmp_path / "no_such_model.xml"))
    with pytest.raises(ValueError, match="is a folder"):
        hyperfit.Scheme(tmp_path)
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ValueError, match="bad.xml"):
        hyperfit.Scheme(bad)  # os.PathLike
    with pytest.raises(ValueError, match="model_path: expected a path"):
        hyperfit.Scheme(42)


# ---- threads and the GIL ---------------------------------------------------------------------


def test_two_python_threads_solve_side_by_side(scheme):
    curves = [arc(), arc(radius=14.0, z=0.5)]
    serial = [scheme.solve(c).q.tolist() for c in curves]
    scenario_serial = hyperfit.solve_scenario(scenario("paper_3d"), threads=1).q.tolist()
    results, errors = {}, []

    def work(i):
        try:
            results[i] = scheme.solve(curves[i]).q.tolist()
            results["scenario", i] = hyperfit.solve_scenario(scenario("paper_3d"), threads=1).q.tolist()
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert results[0] == serial[0] and results[1] == serial[1]
    assert results["scenario", 0] == scenario_serial and results["scenario", 1] == scenario_serial


def test_the_gil_is_released_while_solving():
    path = scenario("paper_3d")
    t0 = time.perf_counter()
    hyperfit.solve_scenario(path, threads=1)
    one = time.perf_counter() - t0
    done = threading.Event()

    def work():
        for _ in range(3):
            hyperfit.solve_scenario(path, threads=1)
        done.set()

    worker = threading.Thread(target=work)
    last, gap = time.perf_counter(), 0.0
    worker.start()
    while not done.is_set():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
    worker.join()
    # held through a solve, the GIL would stop this loop for a whole solve
    assert gap < 0.5 * one, (gap, one)


# ---- run_scenario ----------------------------------------------------------------------------


def test_run_scenario_writes_the_log(tmp_path):
    out = tmp_path / "run"
    summary, log = hyperfit.run_scenario(scenario("paper_2d"), out=out, render=False)
    assert os.path.isfile(log) and os.path.samefile(os.path.dirname(log), out)
    with open(log) as f:
        header = f.readline()
    assert header.startswith("time,") or "," in header
    assert summary["status"] == "ok" and summary["scenario"] == "paper_2d"
    assert summary["outputs"]["log"] == "log.csv" and summary["outputs"]["frames"] == 0
    assert summary == json.load(open(out / "summary.json"))
    # wall and CPU times are in timing.json beside it, none in the summary
    assert "timings" not in summary and "time" not in summary["solver"]
    assert "cpu_seconds" not in summary["solver"]["load"]["main"]
    timing = json.load(open(out / "timing.json"))
    assert timing["scenario"] == "paper_2d" and timing["timings"]["simulate_seconds"] >= 0
    assert set(timing["solver"]["time"]) == set(hyperfit.solve_scenario(scenario("paper_2d")).time)
    assert summary["final"]["tip_error"] < 1e-3
    assert summary["solver"]["q"] == hyperfit.solve_scenario(scenario("paper_2d")).q.tolist()
    assert not os.path.exists(out / "final.png")


def test_run_scenario_bad_input(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="--out: .*exists and is not a folder"):
        hyperfit.run_scenario(scenario("paper_2d"), out=blocker)
    with pytest.raises(ValueError, match="cannot open scenario file"):
        hyperfit.run_scenario(tmp_path / "none.yaml", out=tmp_path / "o")
    with pytest.raises(ValueError, match="unknown option 'bound'"):
        hyperfit.run_scenario(scenario("paper_2d"), out=tmp_path / "o", bound=3)
    assert not os.path.exists(tmp_path / "o")


# --- hyperfit.Controller: the real-time controller, ticked from Python ---

def _log_targets(log_csv, joints, rows):
    with open(log_csv) as f:
        header = f.readline().strip().split(",")
        cols = [header.index("target_" + j) for j in joints]
        out = []
        for _ in range(rows):
            cells = f.readline().strip().split(",")
            out.append([cells[c] for c in cols])
    return out


def test_controller_gives_the_runs_targets(tmp_path):
    # 200 ticks of the scenario's moving curve, handed over as NumPy arrays, give the targets the
    # same scenario's run logged (log.csv's %.10g text, tick by tick)
    path = scenario("serpenoid")
    _, log_csv = hyperfit.run_scenario(path, out=str(tmp_path / "run"), render=False)
    c = hyperfit.Controller(path)
    names = hyperfit.Scheme(MODEL).joint_names
    logged = _log_targets(log_csv, names, 200)
    for k in range(200):
        t = k * c.period
        points, tangents = c.curve(t)
        assert isinstance(points, np.ndarray) and points.shape[1] == 3
        q, qdot = c.tick(points, t, tangents=tangents)
        assert ["%.10g" % v for v in q] == logged[k], f"tick {k}"
        assert np.all(np.abs(qdot) <= c.speed_limit + 1e-9)
    assert c.ticks == 200


def _numpy_serpenoid(t, amplitude=0.25, wavelength=18.0, frequency=0.125, length=40.0, spacing=0.02):
    # the planar curvature wave kappa(s, t) = a sin(2 pi (f t - s / wavelength)), integrated from
    # the origin along +x
    s = np.arange(0.0, length + 1e-9, spacing)
    kappa = amplitude * np.sin(2 * np.pi * (frequency * t - s / wavelength))
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * np.diff(s))])
    step = np.stack([np.cos(heading), np.sin(heading), np.zeros_like(s)], axis=1)
    points = np.concatenate([[np.zeros(3)], np.cumsum(0.5 * (step[1:] + step[:-1]) * spacing, axis=0)])
    return points


def test_controller_on_a_numpy_curve_keeps_its_limits():
    # a curve of the caller's own: every tick's targets move within the joint speed limit, stay
    # within the joint limits, and the shape follows the wave (the targets change)
    c = hyperfit.Controller(scenario("serpenoid"))
    limit = c.speed_limit * c.period
    base = ((0, 0, 0), (1, 0, 0, 0))
    before, _ = c.tick(_numpy_serpenoid(0), 0.0, base=base)  # the first tick places the robot
    first = None
    for k in range(1, 150):
        q, qdot = c.tick(_numpy_serpenoid(k * c.period), k * c.period, base=base)
        assert np.all(np.isfinite(q))
        assert np.max(np.abs(q - before)) <= limit * (1 + 1e-9), f"tick {k}"
        assert np.allclose(qdot, (q - before) / c.period, rtol=1e-6, atol=1e-9)
        assert np.all(np.abs(q) <= math.radians(70) + 1e-9)
        before = q
        first = q if first is None else first
    assert np.max(np.abs(before - first)) > 0.05  # the wave moved the body


def test_controller_refuses_bad_input():
    with pytest.raises(ValueError, match="needs a moving scenario"):
        hyperfit.Controller(scenario("paper_2d"))  # static: no motion
    c = hyperfit.Controller(scenario("serpenoid"))
    with pytest.raises(ValueError):
        c.tick(np.zeros((1, 3)), 0.0)
    with pytest.raises(ValueError):
        c.tick(_numpy_serpenoid(0), float("nan"))
