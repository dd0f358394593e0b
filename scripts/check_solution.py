#!/usr/bin/env python3
"""Independent check of a `hyperfit solve` answer for the paper's curves (or any polyline).

Reads only the JSON's "q" and "base", the MJCF robot file (its own XML parse and forward
kinematics, no hyperfit code) and the paper's control points (Eqs. 10 and 11), and checks:
the tip on the curve within 1e-4 at the arc length the segmentation implies (a multiple of
the module length, within epsilon), the last link along the curve tangent within 1e-3 rad,
every junction within 0.05 of the curve, no joint beyond its limit, shape RMS over the link
ends below the limit. Prints the figures and exits 1 if any check fails. The curve is a
polyline of 20001 samples of the Bezier curve; distances are to its nearest point.

With --junctions TOL, every module end (after
joints 8, 16, ...) must lie on the curve within TOL with its last link along the curve tangent
within TOL rad (the frame's roll about the tangent is the main controller's choice).

With --free-junctions (for whole-body answers: their module ends are link ends like the others,
counted in the shape RMS, and no method placed them), the module ends are printed but not held
within 0.05 of the curve; it excludes --junctions.

With --single SINGLE.json (a `hyperfit solve --method single` answer; SOLVE.json from a solve
with --bound N, which records the bound's configuration), the shape test from the three
configurations: RMS <= 1.1 x single's, or the bound > 1.1 x single's and RMS <= 1.1 x the bound's.

With --curve-json CURVE.json ({"points": [[x, y, z], ...]}, a dense polyline), the curve is that
polyline instead of the paper's (the curve argument is then a label, e.g. `custom`); its tangent
is the direction of the nearest segment (at a vertex, the mean of its two segments').

With --tip-on-curve (for solvers whose tip slides along the curve), the tip must lie on the
curve within 1e-6 anywhere along it, and neither the arc length nor the last link's tangent
is checked: a whole-body optimum need not put the last link along the curve tangent.

With --optimality MAXGAIN (needs numpy and scipy), an independent whole-body polish: from the
answer's q and base, scipy's least_squares (method 'trf', bounds the MJCF joint ranges) moves
every joint to minimise the offsets of all link ends (the anchors after the first joint and the
tip) from their nearest points on the polyline (continuous, its squared length C1; it switches
from a segment's projection to a vertex only in the thin wedge as wide as the polyline's turn per
sample), with an analytic Jacobian, the tip held where the answer put it by a residual of weight
1e4. The polish is local: it descends from the answer's q. The answer's RMS, the polished RMS
(both the shape RMS above) and the gain 1 - polished / answer (0 for an answer within 1e-9 RMS of
the curve) are printed on one line; the check fails when the gain exceeds MAXGAIN.

usage: check_solution.py MODEL.xml SOLVE.json paper_2d|paper_3d|custom [--rms LIMIT]
       [--junctions TOL] [--single SINGLE.json] [--curve-json CURVE.json] [--tip-on-curve]
       [--optimality MAXGAIN] [--free-junctions]
"""
import json
import math
import sys
import time
import xml.etree.ElementTree as ET

CURVES = {
    "paper_2d": [(0, 0, 0), (8, 6, 0), (12, 0, 0), (12, -6, 0), (4, -12, 0), (4, -18, 0), (12, -24, 0)],
    "paper_3d": [(0, 0, 0), (12, -6, 0), (16, -12, 0), (8, -18, 2), (8, -24, 2), (12, -18, 4), (22, -12, 6)],
}
BEZIER_SAMPLES = 20000  # polyline segments of the paper's curve: chord error ~1e-7
MODULE_LEN = 12.0  # snake24's module: 8 links of 1.5
TIP_ON_CURVE_TOL = 1e-6  # --tip-on-curve: the tip's distance to the curve
TIP_WEIGHT = 1e4  # --optimality: a tip move of 1e-4 costs as much as a unit link-end offset
RMS_FLOOR = 1e-9  # --optimality: an answer this close to the curve has nothing left to gain
POLISH_EVALUATIONS = 10000  # --optimality: paper_3d's polish converges (ftol) after ~2400


def bezier(ctrl, t):
    n = len(ctrl) - 1
    return [sum(math.comb(n, r) * t**r * (1 - t) ** (n - r) * ctrl[r][k] for r in range(n + 1)) for k in range(3)]


def bezier_d(ctrl, t):
    n = len(ctrl) - 1
    d = [[n * (ctrl[i + 1][k] - ctrl[i][k]) for k in range(3)] for i in range(n)]
    return bezier(d, t)


def sub(a, b): return [a[i] - b[i] for i in range(3)]
def norm(a): return math.sqrt(sum(x * x for x in a))
def dot(a, b): return sum(a[i] * b[i] for i in range(3))
def matmul(A, B): return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def matvec(A, v): return [sum(A[i][k] * v[k] for k in range(3)) for i in range(3)]


def quat_mat(w, x, y, z):
    s = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / s, x / s, y / s, z / s
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def axis_rot(u, a):
    c, s, t = math.cos(a), math.sin(a), 1 - math.cos(a)
    x, y, z = u
    return [[c + t * x * x, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, c + t * z * z]]


def load_robot(model):
    """The MJCF chain: per body (pos along the parent, joint axis, joint range, element), tip site."""
    root = ET.parse(model).getroot()
    # walk the nested bodies: joint at each body origin, body pos along the parent
    bodies = []
    default_joint = root.find("default").find("default").find("joint")  # the robot's class
    body = root.find("worldbody").find("body")
    while body is not None:
        j = body.find("joint")
        rng = [float(v) for v in (j.get("range") or default_joint.get("range")).split()]
        bodies.append((([float(v) for v in body.get("pos", "0 0 0").split()]), [float(v) for v in j.get("axis").split()], rng, body))
        body = body.find("body")
    tip_site = [s for s in bodies[-1][3].findall("site") if s.get("name") == "tip"][0]
    return bodies, [float(v) for v in tip_site.get("pos").split()]


def forward(robot, base, q):
    """Joint positions then the tip (ends), each joint's frame after its rotation, and the tip frame."""
    bodies, tip_pos = robot
    R = quat_mat(*base["quat"])
    p = list(base["pos"])
    ends, frames = [p[:]], []
    for i, (pos, axis, rng, _) in enumerate(bodies):
        if i > 0:
            p = [p[k] + matvec(R, pos)[k] for k in range(3)]
            ends.append(p[:])
        R = matmul(R, axis_rot(axis, q[i]))
        frames.append((p[:], R))
    tip = [p[k] + matvec(R, tip_pos)[k] for k in range(3)]
    ends.append(tip)
    return ends, frames, R


class Curve:
    """The curve as a polyline (points, arc length at each) and its unit tangent at u in [0, 1]."""

    def __init__(self, pts, tangent=None):
        self.pts = pts
        self.arc = [0.0]
        for i in range(len(pts) - 1):
            self.arc.append(self.arc[-1] + norm(sub(pts[i + 1], pts[i])))
        self._tangent = tangent

    def nearest(self, x):
        """(distance, arc length, u = (segment + fraction) / segments) of the nearest point to x."""
        pts, arc, n = self.pts, self.arc, len(self.pts) - 1
        best = (1e18, 0, 0)
        for i in range(n):
            a, b = pts[i], pts[i + 1]
            d = sub(b, a)
            t = max(0.0, min(1.0, dot(sub(x, a), d) / dot(d, d)))
            c = [a[k] + t * d[k] for k in range(3)]
            dist = norm(sub(x, c))
            if dist < best[0]:
                best = (dist, arc[i] + t * (arc[i + 1] - arc[i]), (i + t) / n)
        return best

    def tangent(self, u):
        """The unit tangent at u: the Bezier's derivative, or the polyline segment's direction."""
        if self._tangent is not None:
            d = self._tangent(u)
            return [v / norm(d) for v in d]
        n = len(self.pts) - 1
        i = round(u * n)
        if 0 < i < n and abs(u * n - i) < 1e-9:
            # at a vertex: the mean of the two segments' directions
            a, b = self.tangent((i - 0.5) / n), self.tangent((i + 0.5) / n)
            d = [a[k] + b[k] for k in range(3)]
        else:
            i = max(0, min(n - 1, int(u * n)))
            d = sub(self.pts[i + 1], self.pts[i])
        return [v / norm(d) for v in d]

    def rms(self, ends):
        """Shape RMS and max over the link ends (ends[1:]: joint anchors after the first, tip)."""
        ds = [self.nearest(e)[0] for e in ends[1:]]
        return math.sqrt(sum(d * d for d in ds) / len(ds)), max(ds), len(ds)


def paper_curve(name):
    """The paper's Bezier curve sampled as a fine polyline, its tangent exact."""
    ctrl = CURVES[name]
    N = BEZIER_SAMPLES
    return Curve([bezier(ctrl, i / N) for i in range(N + 1)], lambda u: bezier_d(ctrl, u))


def json_curve(path):
    """A curve given as a dense polyline {"points": [[x, y, z], ...]}."""
    return Curve([[float(v) for v in p] for p in json.load(open(path))["points"]])


def option(name, convert=float):
    """The value after --name on the command line, or None."""
    return convert(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else None


def link_angle(link_dir, tangent):
    """The angle between a link's direction and the curve's unit tangent."""
    return math.acos(max(-1.0, min(1.0, dot(link_dir, tangent))))


def check_joints(bodies, q, failures):
    for i in range(len(q)):
        lo, hi = bodies[i][2]
        if not (lo - 1e-12 <= q[i] <= hi + 1e-12):
            failures.append(f"joint {i + 1} = {q[i]} beyond [{lo}, {hi}]")


def check_tip(curve, tip, R, junction_tol, tip_on_curve, failures):
    """The tip on the curve (at the segmentation's arc length) with the last link along the tangent."""
    d_tip, s_tip, t_tip = curve.nearest(tip)
    tip_angle = link_angle([R[k][0] for k in range(3)], curve.tangent(t_tip))
    if tip_on_curve:
        # a sliding tip: anywhere along the curve, the last link free
        print(f"tip distance to curve {d_tip:.3e} at arc {s_tip:.4f} (anywhere on the curve)")
        print(f"last link vs tangent {tip_angle:.3e} rad (not checked)")
        if d_tip > TIP_ON_CURVE_TOL: failures.append(f"tip {d_tip} off the curve")
        return
    module_len = MODULE_LEN
    print(f"tip distance to curve {d_tip:.3e} at arc {s_tip:.4f} (3 modules: {3 * module_len} - eps..{3 * module_len})")
    print(f"last link vs tangent {tip_angle:.3e} rad")
    if d_tip > (junction_tol if junction_tol is not None else 1e-4): failures.append(f"tip {d_tip} off the curve")
    if junction_tol is not None and tip_angle > junction_tol: failures.append(f"last link {tip_angle} rad off the tangent")
    if not (3 * module_len - 3 * 0.05 - 1e-6 <= s_tip <= 3 * module_len + 1e-6): failures.append(f"tip at arc {s_tip}")
    if tip_angle > 1e-3: failures.append(f"last link {tip_angle} rad off the tangent")


def check_junctions(curve, ends, frames, junction_tol, free, failures):
    for j in (8, 16):
        dj, _, tj = curve.nearest(ends[j])
        aj = link_angle([frames[j - 1][1][k][0] for k in range(3)], curve.tangent(tj))
        print(f"junction after joint {j}: {dj:.3e} from the curve, last link {aj:.3e} rad off its tangent"
              + (" (not checked: free junctions)" if free else ""))
        if free: continue
        if dj > 0.05: failures.append(f"junction {j} {dj} from the curve")
        if junction_tol is not None and (dj > junction_tol or aj > junction_tol):
            failures.append(f"junction {j}: {dj} from the curve, {aj} rad off the tangent (tolerance {junction_tol})")


def check_single(robot, curve, sol, rms, single_path, failures):
    """The shape test: RMS <= 1.1 x the single method's, or, where the bound (the solve's
    `bound.q`, same base) shows that impossible, RMS <= 1.1 x the bound."""
    single = json.load(open(single_path))
    r_s = curve.rms(forward(robot, single["base"], single["q"])[0])[0]
    if "bound" not in sol or "q" not in sol["bound"]:
        failures.append("--single needs a solve with --bound (its bound.q)")
        return
    r_b = curve.rms(forward(robot, sol["base"], sol["bound"]["q"])[0])[0]
    ok = rms <= 1.1 * r_s or (r_b > 1.1 * r_s and rms <= 1.1 * r_b)
    print(f"shape test: rms {rms:.4f}, single {r_s:.4f} (x{rms / r_s:.3f}), bound {r_b:.4f} "
          f"(x{rms / r_b:.3f}, bound / single {r_b / r_s:.3f}): {'passed' if ok else 'FAILED'}")
    if not ok: failures.append("shape test")


def end_jacobians(robot, ends, frames):
    """d end / d q for the link ends (ends[1:]): w_j x (end - anchor_j) for the joints j before it."""
    import numpy as np
    bodies = robot[0]
    n = len(bodies)
    E = np.array(ends[1:])
    anchors = np.array([f[0] for f in frames])
    axes = np.array([np.array(f[1]) @ np.array(b[1]) for f, b in zip(frames, bodies)])
    J = np.zeros((n, 3, n))
    for j in range(n):
        # ends[1 + k] hangs from joints 0..k
        J[j:, :, j] = np.cross(axes[j], E[j:] - anchors[j])
    return J


class PolylineOffsets:
    """Each point's offset from its nearest point on a polyline, and the offset's Jacobian.

    The nearest point is exact: it lies on a segment with an end within d + L / 2 of the point
    (d <= the nearest vertex's distance, L the longest segment), so only the segments at the
    vertices a k-d tree finds in that ball are projected on."""

    def __init__(self, pts):
        import numpy as np
        from scipy.spatial import cKDTree
        P = np.array(pts, dtype=float)
        self.a, self.d = P[:-1], P[1:] - P[:-1]
        self.dd = np.einsum("nk,nk->n", self.d, self.d)
        self.half = 0.5 * np.sqrt(self.dd.max())
        self.tree = cKDTree(P)

    def nearest(self, x):
        """(segment, fraction along it) of the polyline point nearest x."""
        import numpy as np
        dv, _ = self.tree.query(x)
        v = np.array(self.tree.query_ball_point(x, dv + self.half + 1e-12))
        seg = np.unique(np.clip(np.concatenate([v - 1, v]), 0, len(self.a) - 1))
        xa = x - self.a[seg]
        t = np.clip(np.einsum("nk,nk->n", xa, self.d[seg]) / self.dd[seg], 0.0, 1.0)
        c = xa - t[:, None] * self.d[seg]
        k = np.einsum("nk,nk->n", c, c).argmin()
        return seg[k], t[k]

    def __call__(self, X, J):
        """Offsets (m x 3) of the points X and their Jacobians (m x 3 x n) from J = dX/dq."""
        import numpy as np
        i, ti = (np.array(v) for v in zip(*(self.nearest(x) for x in X)))
        di = self.d[i]
        offsets = X - (self.a[i] + ti[:, None] * di)
        # inside a segment the offset drops the motion along it; at a vertex it is the motion
        along = np.where((ti > 0) & (ti < 1), 1.0, 0.0)[:, None, None]
        u = di / np.sqrt(self.dd[i])[:, None]
        jac = J - along * np.einsum("mi,mj,mjn->min", u, u, J)
        return offsets, jac


def polish(robot, curve, base, q):
    """The whole-body least-squares fit from q (tip held by a heavy residual): polished q, solver result."""
    import numpy as np
    from scipy.optimize import least_squares
    bodies = robot[0]
    lo = np.array([b[2][0] for b in bodies])
    hi = np.array([b[2][1] for b in bodies])
    offsets = PolylineOffsets(curve.pts)
    tip0 = np.array(forward(robot, base, list(q))[0][-1])
    cache = {}

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            ends, frames, _ = forward(robot, base, list(x))
            J = end_jacobians(robot, ends, frames)
            r, jr = offsets(np.array(ends[1:]), J)
            tip_r = TIP_WEIGHT * (np.array(ends[-1]) - tip0)
            cache[key] = (np.concatenate([r.ravel(), tip_r]), np.vstack([jr.reshape(-1, len(x)), TIP_WEIGHT * J[-1]]))
        return cache[key]

    x0 = np.clip(np.array(q, dtype=float), lo, hi)
    res = least_squares(lambda x: evaluate(x)[0], x0, jac=lambda x: evaluate(x)[1], bounds=(lo, hi),
                        method="trf", x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=POLISH_EVALUATIONS)
    return list(res.x), res


def check_optimality(robot, curve, base, q, rms, max_gain, failures):
    """Polish the answer with a whole-body least squares; fail when it gains more than max_gain."""
    start = time.time()
    q_p, res = polish(robot, curve, base, q)
    ends_p = forward(robot, base, q_p)[0]
    rms_p = curve.rms(ends_p)[0]
    drift = norm(sub(ends_p[-1], forward(robot, base, q)[0][-1]))
    gain = 1 - rms_p / rms if rms > RMS_FLOOR else 0.0
    print(f"optimality: answer rms {rms:.6f}, polished {rms_p:.6f}, gain {gain:.4f} (max {max_gain}), "
          f"tip moved {drift:.1e}, {res.nfev} evaluations ({'converged' if res.status > 0 else 'at the limit'}), "
          f"{time.time() - start:.1f} s")
    if gain > max_gain: failures.append(f"whole-body polish gains {gain:.4f} > {max_gain} (rms {rms} -> {rms_p})")


def main():
    model, solve, curve_name = sys.argv[1], sys.argv[2], sys.argv[3]
    rms_limit, junction_tol, max_gain = option("--rms"), option("--junctions"), option("--optimality")
    curve_path = option("--curve-json", str)
    sol = json.load(open(solve))
    q = sol["q"]
    robot = load_robot(model)
    ends, frames, R = forward(robot, sol["base"], q)
    curve = json_curve(curve_path) if curve_path else paper_curve(curve_name)
    failures = []
    check_joints(robot[0], q, failures)
    check_tip(curve, ends[-1], R, junction_tol, "--tip-on-curve" in sys.argv, failures)
    free_junctions = "--free-junctions" in sys.argv
    if free_junctions and junction_tol is not None:
        print("--free-junctions excludes --junctions", file=sys.stderr)
        return 2
    check_junctions(curve, ends, frames, junction_tol, free_junctions, failures)
    rms, worst, count = curve.rms(ends)
    print(f"shape rms over {count} link ends {rms:.4f}, max {worst:.4f}")
    if rms_limit is not None and rms > rms_limit: failures.append(f"shape rms {rms} > {rms_limit}")
    if "--single" in sys.argv:
        check_single(robot, curve, sol, rms, option("--single", str), failures)
    if max_gain is not None:
        check_optimality(robot, curve, sol["base"], q, rms, max_gain, failures)
    for f in failures: print("FAIL:", f)
    print("independent check:", "FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
