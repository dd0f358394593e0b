"""scripts/plot_log.py: errors.png of a static and a moving log, and two logs overlaid."""

import importlib.util
import math
import os
import struct
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "scripts", "plot_log.py")

spec = importlib.util.spec_from_file_location("plot_log", SCRIPT)
plot_log = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot_log)
matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def write_static(path, rows=120):
    cols = ["time", "tip_error", "tip_goal_error", "junction1_error", "junction1_goal_error",
            "junction2_error", "junction2_goal_error", "shape_rms", "shape_max", "max_joint_error",
            "max_actuator_force", "failed_modules"]
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(rows):
            t = i * 0.05
            e = 10 * math.exp(-3 * t) + 1e-9
            vals = [t, e, e + 1e-4, 0.0, 0.0, e, e, 0.5 * e, 2 * e, 0.1, 5.0, 0]
            f.write(",".join(repr(v) for v in vals) + "\n")


def write_summary(path):
    with open(path, "w") as f:
        f.write('{"scenario": "synthetic", "description": "a made-up run", '
                '"sim": {"move_time": 1.5, "settle_tol": 0.001}, "settling_time": 3.2, '
                '"tip_moves": [{"start": 4.0, "move_time": 1.0, "end": 5.0}]}\n')


def write_moving(path, rows=80):
    joints = ["j1", "j2"]
    cols = (["time", "solve_seconds", "overrun", "warm", "rechosen", "all_met", "kin_tip_error",
             "kin_shape_rms", "kin_shape_max", "tip_error", "shape_rms", "shape_max",
             "junction1_error", "junction2_error"]
            + ["target_" + j for j in joints] + ["qpos_" + j for j in joints] + ["force_" + j for j in joints])
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(rows):
            t = i * 0.004
            vals = [t, 1e-3, 0, 1, 0, 1, 1e-10, 0.03, 0.1, 0.08 + 0.01 * math.sin(t * 50), 0.05, 0.3,
                    1e-11, 1e-10, 0.1, 0.2, 0.1, 0.2, 3.0, -2.0]
            f.write(",".join(repr(v) for v in vals) + "\n")


def decades(ax):
    """The y axis's major ticks inside its limits, checked to be consecutive decades."""
    lo, hi = ax.get_ylim()
    ticks = [t for t in ax.yaxis.get_majorticklocs() if lo * 0.999 <= t <= hi * 1.001]
    return ticks


def labels(fig):
    return [t.get_text() for lg in fig.legends for t in lg.get_texts()]


def test_static_log(tmp_path):
    log, summary, out = tmp_path / "log.csv", tmp_path / "summary.json", tmp_path / "errors.png"
    write_static(log)
    write_summary(summary)
    fig, ax = plot_log.plot_one(str(log), plot_log.read_summary(str(summary)), "t", str(out), 1200, 700)
    assert png_size(out) == (1200, 700)
    assert ax.get_yscale() == "log"
    ticks = decades(ax)
    assert len(ticks) >= 5
    for a, b in zip(ticks, ticks[1:]):
        assert b / a == pytest.approx(10.0)
    for t in ticks:
        assert math.log10(t) == pytest.approx(round(math.log10(t)))
    assert "time (s)" in ax.get_xlabel()
    assert "model length units" in ax.get_ylabel()
    got = labels(fig)
    # drawn series only: junction1 is all zero (nothing on a log axis), junction2 is the tip's
    assert not any("module 1" in g for g in got), got
    assert any(g.startswith("tip vs kinematic solution") and "module 2" in g for g in got), got
    assert "tip vs goal" in got and any(g.startswith("shape RMS") for g in got)
    assert not any("max_joint" in g or "force" in g for g in got)
    assert "end of the move (t = 1.5 s)" in got
    assert "settling tolerance (0.001)" in got
    assert "tip moves (start to move end)" in got
    # the legend is outside the data
    fig.canvas.draw()
    box = fig.legends[0].get_window_extent()
    assert box.x0 >= ax.get_window_extent().x1


def test_moving_log_and_cli_are_deterministic(tmp_path):
    log, a, b = tmp_path / "log.csv", tmp_path / "a.png", tmp_path / "b.png"
    write_moving(log)
    fig, ax = plot_log.plot_one(str(log), None, "moving", str(a), 1200, 700)
    got = labels(fig)
    assert any(g.startswith("kinematic shape RMS") for g in got), got
    assert any(g.startswith("simulated tip vs kinematic tip") for g in got), got
    assert not any(g.startswith("end of the move") for g in got)  # no summary: no marks
    assert ax.get_yscale() == "log" and len(decades(ax)) >= 3
    # the command line, twice: the same bytes
    for out in (a, b):
        subprocess.run([sys.executable, SCRIPT, str(log), "--out", str(out)], check=True)
    assert png_size(a) == (1200, 700)
    assert a.read_bytes() == b.read_bytes()


def test_two_logs_overlaid(tmp_path):
    a, b, out = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "cmp.png"
    write_static(a)
    write_static(b, rows=100)
    fig, ax = plot_log.plot_two(str(a), str(b), str(out), 1000, 600, "")
    assert png_size(out) == (1000, 600)
    assert ax.get_yscale() == "log"
    got = labels(fig)
    assert any(g.startswith("A: ") for g in got) and any(g.startswith("B: ") for g in got)


def test_bad_input_is_one_line_naming_the_file(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,tip_error\n0,abc\n")
    r = subprocess.run([sys.executable, SCRIPT, str(bad), "--out", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "tip_error" in lines[0], r.stderr
    assert not (tmp_path / "x.png").exists()
