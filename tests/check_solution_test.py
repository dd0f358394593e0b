"""scripts/check_solution.py: --curve-json, --tip-on-curve, --free-junctions and the --optimality polish on
synthetic answers for models/snake24.xml whose curve passes through their own link ends."""

import importlib.util
import json
import math
import os
import random
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "scripts", "check_solution.py")
MODEL = os.path.join(HERE, "..", "models", "snake24.xml")
BASE = {"pos": [0.0, 0.0, 0.0], "quat": [1.0, 0.0, 0.0, 0.0]}  # snake24's link1: at the origin, unrotated
SPREAD = math.radians(25)  # the synthetic answer's joints: uniform within +-25 deg
NUDGE = math.radians(3)  # the perturbed answer: each joint moved by up to +-3 deg
SAMPLES_PER_LINK = 200  # curve points between two link ends

spec = importlib.util.spec_from_file_location("check_solution", SCRIPT)
check_solution = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_solution)
ROBOT = check_solution.load_robot(MODEL)


def synthetic_q(seed):
    rng = random.Random(seed)
    return [rng.uniform(-SPREAD, SPREAD) for _ in ROBOT[0]]


def perturbed(q, seed):
    rng = random.Random(seed)
    return [v + rng.uniform(-NUDGE, NUDGE) for v in q]


def spline_through(ends):
    """A dense polyline of a chord-length cubic spline through the points, the points included."""
    P = np.array(ends)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    spline = CubicSpline(s, P)
    pts = []
    for i in range(len(s) - 1):
        pts.append(P[i].tolist())
        for f in np.linspace(0, 1, SAMPLES_PER_LINK, endpoint=False)[1:]:
            pts.append(spline(s[i] + f * (s[i + 1] - s[i])).tolist())
    pts.append(P[-1].tolist())
    return pts


def write(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)
    return str(path)


def run(answer, curve, *flags):
    out = subprocess.run([sys.executable, SCRIPT, MODEL, answer, "custom", "--curve-json", curve, *flags],
                         capture_output=True, text=True)
    assert "Traceback" not in out.stderr, out.stderr
    return out.returncode, out.stdout


def gain_of(stdout):
    m = re.search(r"optimality: answer rms (\S+), polished (\S+), gain (\S+) ", stdout)
    assert m, stdout
    return float(m.group(1)), float(m.group(2)), float(m.group(3))


@pytest.fixture
def case(tmp_path):
    q = synthetic_q(7)
    ends = check_solution.forward(ROBOT, BASE, q)[0]
    curve = write(tmp_path / "curve.json", {"points": spline_through(ends)})
    return tmp_path, q, curve


def test_exact_answer_has_nothing_to_gain(case):
    tmp, q, curve = case
    rc, out = run(write(tmp / "a.json", {"q": q, "base": BASE}), curve, "--tip-on-curve", "--optimality", "0.03")
    rms, polished, gain = gain_of(out)
    assert rc == 0, out
    assert rms < 1e-9 and polished < 1e-9 and abs(gain) < 1e-6, out
    assert "anywhere on the curve" in out and "independent check: passed" in out


def test_perturbed_answer_fails_the_optimality_check(case):
    tmp, q, curve = case
    rc, out = run(write(tmp / "b.json", {"q": perturbed(q, 8), "base": BASE}), curve,
                  "--tip-on-curve", "--optimality", "0.03")
    rms, polished, gain = gain_of(out)
    assert rc == 1, out
    assert rms > 0.05 and gain > 0.3, out
    assert "FAIL: whole-body polish gains" in out
    # the tip is off the curve, checked anywhere along it
    assert "FAIL: tip" in out and "FAIL: tip at arc" not in out


def test_polished_answer_is_its_own_optimum(tmp_path, case):
    # an optimum away from the curve (the tip held off it): a second polish gains nothing
    tmp, q, curve = case
    answer = {"q": perturbed(q, 8), "base": BASE}
    q_p, res = check_solution.polish(ROBOT, check_solution.json_curve(curve), BASE, answer["q"])
    assert res.status > 0
    rc, out = run(write(tmp / "c.json", {"q": q_p, "base": BASE}), curve, "--optimality", "0.003")
    rms, polished, gain = gain_of(out)
    assert rms > 0.01 and abs(gain) < 1e-4, out
    assert "whole-body polish" not in out


def test_arc_and_tangent_checks_stay_without_tip_on_curve(case):
    # the spline is longer than the chain (arc > 36) and bends away from the last link
    tmp, q, curve = case
    rc, out = run(write(tmp / "a.json", {"q": q, "base": BASE}), curve)
    assert rc == 1 and "FAIL: tip at arc" in out and "rad off the tangent" in out, out


def test_chain_polyline_passes_the_default_checks(tmp_path):
    # the curve is the chain itself: tip at arc 36 and the last link along the last segment
    q = synthetic_q(9)
    ends = check_solution.forward(ROBOT, BASE, q)[0]
    curve = write(tmp_path / "chain.json", {"points": ends})
    rc, out = run(write(tmp_path / "a.json", {"q": q, "base": BASE}), curve)
    assert rc == 0, out
    assert "at arc 36.0000" in out and "last link vs tangent 0.000e+00 rad" in out


def test_free_junctions_are_reported_not_checked(case):
    # an answer held off the curve (the polish of a perturbed one, tip off it): its module ends
    # miss the 0.05 band, which only --free-junctions lets pass
    tmp, q, curve = case
    q_p, _ = check_solution.polish(ROBOT, check_solution.json_curve(curve), BASE, perturbed(q, 8))
    answer = write(tmp / "d.json", {"q": q_p, "base": BASE})
    rc, out = run(answer, curve, "--tip-on-curve")
    assert rc == 1 and "FAIL: junction" in out, out
    rc, out = run(answer, curve, "--tip-on-curve", "--free-junctions")
    assert "FAIL: junction" not in out and out.count("(not checked: free junctions)") == 2, out
    rc, out = run(answer, curve, "--free-junctions", "--junctions", "1e-6")
    assert rc == 2, out
