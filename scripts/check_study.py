#!/usr/bin/env python3
"""Independent check of a `hyperfit study --shape N --json FILE` report (its random curves).

For every curve it reads only the control points, the joint angles and base poses in the report
and the MJCF robot file (scripts/check_solution.py's own XML parse and forward kinematics, no
hyperfit code), evaluates the exact Bezier curve, and checks:
- every joint within its limit;
- every module end (after joints M, 2M, ...) on the curve within TOL, its last link along the
  curve tangent within TOL rad; the tip at an arc length Eq. 1 allows: between
  modules x (module length - epsilon) and modules x module length;
- the shape RMS (link ends to the curve up to the covered arc length) of the method's, the
  single method's and the bound's configurations, recomputed, agree with the report within
  1e-4, and the verdict recomputed from them: RMS <= 1.1 x single, or the bound > 1.1 x single
  and RMS <= 1.1 x bound.
A curve succeeds when all of that holds. Prints the counts; exits 1 if a curve the report calls a
success fails here, or if fewer than --min curves succeed, or if the median of the recomputed
RMS exceeds --median-rms, or (--eq1) if on a curve where the scheme with Eq. 1's junctions met
them all the recomputed RMS exceeds its reported one.

usage: check_study.py MODEL.xml STUDY.json [--junctions TOL (1e-6)] [--min N] [--median-rms R] [--eq1]
"""
import argparse
import json
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_solution import bezier, bezier_d, dot, forward, load_robot, norm, sub  # noqa: E402

RATIO = 1.1


class Curve:
    """An exact Bezier curve: samples for a coarse search, then a local refinement in t."""

    def __init__(self, ctrl, samples=4000):
        self.ctrl = ctrl
        self.n = samples
        self.t = [i / samples for i in range(samples + 1)]
        self.p = [bezier(ctrl, t) for t in self.t]
        self.arc = [0.0]
        for i in range(samples):
            # Simpson on |B'| over each sample interval
            a, b = self.t[i], self.t[i + 1]
            f = lambda t: norm(bezier_d(ctrl, t))
            self.arc.append(self.arc[-1] + (b - a) / 6 * (f(a) + 4 * f((a + b) / 2) + f(b)))

    def arc_at(self, t):
        i = min(self.n - 1, int(t * self.n))
        a, b = self.t[i], self.t[i + 1]
        f = lambda u: norm(bezier_d(self.ctrl, u))
        return self.arc[i] + (t - a) / 6 * (f(a) + 4 * f((a + t) / 2) + f(t))

    def t_at_arc(self, s):
        lo, hi = 0, self.n
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if self.arc[mid] <= s else (lo, mid)
        t0, t1 = self.t[lo], self.t[hi]
        for _ in range(60):
            tm = (t0 + t1) / 2
            t0, t1 = (tm, t1) if self.arc_at(tm) <= s else (t0, tm)
        return (t0 + t1) / 2

    def nearest(self, x, t_max=1.0):
        """(distance, t) of the point of the curve with t <= t_max nearest x."""
        last = min(self.n, int(math.floor(t_max * self.n)))
        best = min(range(last + 1), key=lambda i: sum((self.p[i][k] - x[k]) ** 2 for k in range(3)))
        lo, hi = self.t[max(0, best - 1)], min(t_max, self.t[min(self.n, best + 1)])
        d2 = lambda t: sum((v - x[k]) ** 2 for k, v in enumerate(bezier(self.ctrl, t)))
        g = (math.sqrt(5) - 1) / 2
        a, b = lo, hi
        for _ in range(80):  # golden section: the distance is unimodal this close
            c, d = b - g * (b - a), a + g * (b - a)
            if d2(c) < d2(d):
                b = d
            else:
                a = c
        t = (a + b) / 2
        cands = [(d2(t), t), (d2(lo), lo), (d2(hi), hi)]
        dd, tt = min(cands)
        return math.sqrt(dd), tt


def rms(robot, base, q, curve, covered):
    ends = forward(robot, base, q)[0]
    t_max = curve.t_at_arc(covered + 1e-9)
    ds = [curve.nearest(e, t_max)[0] for e in ends[1:]]
    return math.sqrt(sum(d * d for d in ds) / len(ds))


def main():
    ap = argparse.ArgumentParser(description="independent check of a hyperfit study report")
    ap.add_argument("model")
    ap.add_argument("study")
    ap.add_argument("--junctions", type=float, default=1e-6, help="junction tolerance (units and rad)")
    ap.add_argument("--min", type=int, default=0, help="curves that must succeed")
    ap.add_argument("--median-rms", type=float, default=math.inf, help="largest median shape RMS")
    ap.add_argument("--eq1", action="store_true", help="never worse than Eq. 1's junctions where they are all met")
    a = ap.parse_args()
    model, study, tol, need = a.model, a.study, a.junctions, a.min
    all_rms, worse_than_eq1, eq1_met = [], [], 0
    d = json.load(open(study))
    st = d["settings"]
    robot = load_robot(model)
    bodies = robot[0]
    n, mj, eps = len(bodies), st["module_joints"], st["epsilon"]
    lengths = [norm(b[0]) for b in bodies[1:]] + [norm(robot[1])]  # link i: body i+1's offset (the last: the tip)
    module_len = [sum(lengths[j * mj:(j + 1) * mj]) for j in range(n // mj)]
    ok_count, disagree, checked = 0, [], 0
    for c in d["curves"]:
        if "q" not in c or "single_q" not in c:
            continue
        checked += 1
        curve = Curve(c["control_points"])
        q = c["q"]
        fails = []
        for i, (_, _, rng, _) in enumerate(bodies):
            if not (rng[0] - 1e-12 <= q[i] <= rng[1] + 1e-12):
                fails.append(f"joint {i + 1} beyond its limit")
        ends, frames, _ = forward(robot, c["base"], q)
        full = 0
        for j in range(n // mj):
            e = ends[(j + 1) * mj]
            # the module's last link: along the x axis of joint (j+1)M's frame (after its rotation)
            R = frames[(j + 1) * mj - 1][1]
            link = [R[k][0] for k in range(3)]
            dist, t = curve.nearest(e)
            tang = bezier_d(curve.ctrl, t)
            ang = math.acos(max(-1.0, min(1.0, dot(link, tang) / norm(tang))))
            if dist > tol or ang > tol:
                fails.append(f"module {j + 1} end {dist:.2e} from the curve, {ang:.2e} rad off the tangent")
                break
            full += 1
            if (j + 1) * mj == n:
                s = curve.arc_at(t)
                lo, hi = sum(module_len[:full]) - full * eps, sum(module_len[:full])
                if not (lo - 1e-6 <= s <= hi + 1e-6):
                    fails.append(f"tip at arc {s:.4f}, outside [{lo:.4f}, {hi:.4f}]")
        r_m = rms(robot, c["base"], q, curve, c["covered_length"])
        r_s = rms(robot, c["single_base"], c["single_q"], curve, c["single_covered_length"])
        r_b = rms(robot, c["base"], c["bound_q"], curve, c["covered_length"])
        for name, mine, theirs in (("rms", r_m, c["shape_rms"]), ("single rms", r_s, c["single_shape_rms"]),
                                   ("bound rms", r_b, c["bound_shape_rms"])):
            if abs(mine - theirs) > 1e-4 * max(1.0, theirs):
                fails.append(f"{name} {mine:.6f} here, {theirs:.6f} in the report")
        all_rms.append(r_m)
        if c.get("eq1_all_met"):
            eq1_met += 1
            if r_m > c["eq1_shape_rms"] * (1 + 1e-6):
                worse_than_eq1.append(c["index"])
        verdict = r_m <= RATIO * r_s or (r_b > RATIO * r_s and r_m <= RATIO * r_b)
        if not verdict:
            fails.append(f"shape: rms {r_m:.4f}, single {r_s:.4f}, bound {r_b:.4f}")
        success = not fails
        ok_count += success
        reported = c["all_met"] and c["shape_ok"]
        if reported and not success:
            disagree.append((c["index"], fails))
        print(f"curve {c['index']}: {'success' if success else 'FAIL ' + '; '.join(fails)} "
              f"(rms {r_m:.4f}, single {r_s:.4f}, bound {r_b:.4f})")
    print(f"independent check: {ok_count} / {checked} curves succeed (every junction within {tol:g} and "
          f"{tol:g} rad, tip within Eq. 1's slack, shape within {RATIO} x single or, where the bound shows "
          f"that impossible, within {RATIO} x the bound)")
    for i, f in disagree:
        print(f"DISAGREES with the report: curve {i}: {'; '.join(f)}")
    median = statistics.median(all_rms) if all_rms else math.inf
    print(f"median shape RMS {median:.4f} (at most {a.median_rms:g}); Eq. 1's junctions all met on {eq1_met} curves, "
          f"the scheme worse there on {len(worse_than_eq1)} {worse_than_eq1}")
    bad_eq1 = a.eq1 and worse_than_eq1
    return 1 if disagree or ok_count < need or checked == 0 or median > a.median_rms or bad_eq1 else 0


if __name__ == "__main__":
    sys.exit(main())
