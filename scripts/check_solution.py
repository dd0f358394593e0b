#!/usr/bin/env python3
"""Independent check of a `hyperfit solve` answer for the paper's curves.

Reads only the JSON's "q" and "base", the MJCF robot file (its own XML parse and forward
kinematics, no hyperfit code) and the paper's control points (Eqs. 10 and 11), and checks:
the tip on the curve within 1e-4 at the arc length the segmentation implies (a multiple of
the module length, within epsilon), the last link along the curve tangent within 1e-3 rad,
every junction within 0.05 of the curve, no joint beyond its limit, shape RMS over the link
ends below the limit. Prints the figures and exits 1 if any check fails.

With --junctions TOL, every module end (after
joints 8, 16, ...) must lie on the curve within TOL with its last link along the curve tangent
within TOL rad (the frame's roll about the tangent is the main controller's choice).

With --single SINGLE.json (a `hyperfit solve --method single` answer; SOLVE.json from a solve
with --bound N, which records the bound's configuration), the shape test from the three
configurations: RMS <= 1.1 x single's, or the bound > 1.1 x single's and RMS <= 1.1 x the bound's.

usage: check_solution.py MODEL.xml SOLVE.json paper_2d|paper_3d [--rms LIMIT] [--junctions TOL] [--single SINGLE.json]
"""
import json
import math
import sys
import xml.etree.ElementTree as ET

CURVES = {
    "paper_2d": [(0, 0, 0), (8, 6, 0), (12, 0, 0), (12, -6, 0), (4, -12, 0), (4, -18, 0), (12, -24, 0)],
    "paper_3d": [(0, 0, 0), (12, -6, 0), (16, -12, 0), (8, -18, 2), (8, -24, 2), (12, -18, 4), (22, -12, 6)],
}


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


def main():
    model, solve, curve_name = sys.argv[1], sys.argv[2], sys.argv[3]
    rms_limit = float(sys.argv[sys.argv.index("--rms") + 1]) if "--rms" in sys.argv else None
    junction_tol = float(sys.argv[sys.argv.index("--junctions") + 1]) if "--junctions" in sys.argv else None
    sol = json.load(open(solve))
    q = sol["q"]
    robot = load_robot(model)
    bodies = robot[0]
    ends, frames, R = forward(robot, sol["base"], q)
    tip = ends[-1]
    ctrl = CURVES[curve_name]
    N = 20000
    pts = [bezier(ctrl, i / N) for i in range(N + 1)]
    arc = [0.0]
    for i in range(N):
        arc.append(arc[-1] + norm(sub(pts[i + 1], pts[i])))

    def nearest(x):
        best = (1e18, 0)
        for i in range(N):
            a, b = pts[i], pts[i + 1]
            d = sub(b, a)
            t = max(0.0, min(1.0, dot(sub(x, a), d) / dot(d, d)))
            c = [a[k] + t * d[k] for k in range(3)]
            dist = norm(sub(x, c))
            if dist < best[0]:
                best = (dist, arc[i] + t * (arc[i + 1] - arc[i]), (i + t) / N)
        return best

    failures = []
    n = len(q)
    for i in range(n):
        lo, hi = bodies[i][2]
        if not (lo - 1e-12 <= q[i] <= hi + 1e-12):
            failures.append(f"joint {i + 1} = {q[i]} beyond [{lo}, {hi}]")
    d_tip, s_tip, t_tip = nearest(tip)
    tangent = bezier_d(ctrl, t_tip)
    tangent = [v / norm(tangent) for v in tangent]
    link_dir = [R[k][0] for k in range(3)]
    tip_angle = math.acos(max(-1.0, min(1.0, dot(link_dir, tangent))))
    module_len = 12.0
    print(f"tip distance to curve {d_tip:.3e} at arc {s_tip:.4f} (3 modules: {3 * module_len} - eps..{3 * module_len})")
    print(f"last link vs tangent {tip_angle:.3e} rad")
    if d_tip > (junction_tol if junction_tol is not None else 1e-4): failures.append(f"tip {d_tip} off the curve")
    if junction_tol is not None and tip_angle > junction_tol: failures.append(f"last link {tip_angle} rad off the tangent")
    if not (3 * module_len - 3 * 0.05 - 1e-6 <= s_tip <= 3 * module_len + 1e-6): failures.append(f"tip at arc {s_tip}")
    if tip_angle > 1e-3: failures.append(f"last link {tip_angle} rad off the tangent")
    for j in (8, 16):
        dj, _, tj = nearest(ends[j])
        tangent = bezier_d(ctrl, tj)
        tangent = [v / norm(tangent) for v in tangent]
        link = [frames[j - 1][1][k][0] for k in range(3)]
        aj = math.acos(max(-1.0, min(1.0, dot(link, tangent))))
        print(f"junction after joint {j}: {dj:.3e} from the curve, last link {aj:.3e} rad off its tangent")
        if dj > 0.05: failures.append(f"junction {j} {dj} from the curve")
        if junction_tol is not None and (dj > junction_tol or aj > junction_tol):
            failures.append(f"junction {j}: {dj} from the curve, {aj} rad off the tangent (tolerance {junction_tol})")
    ds = [nearest(e)[0] for e in ends[1:]]
    rms = math.sqrt(sum(d * d for d in ds) / len(ds))
    print(f"shape rms over {len(ds)} link ends {rms:.4f}, max {max(ds):.4f}")
    if rms_limit is not None and rms > rms_limit: failures.append(f"shape rms {rms} > {rms_limit}")
    if "--single" in sys.argv:
        # the shape test: RMS <= 1.1 x the single method's, or, where the bound (the
        # solve's `bound.q`, same base) shows that impossible, RMS <= 1.1 x the bound
        single = json.load(open(sys.argv[sys.argv.index("--single") + 1]))

        def rms_of(base, qq):
            e = forward(robot, base, qq)[0]
            d = [nearest(x)[0] for x in e[1:]]
            return math.sqrt(sum(v * v for v in d) / len(d))

        r_s = rms_of(single["base"], single["q"])
        if "bound" not in sol or "q" not in sol["bound"]:
            failures.append("--single needs a solve with --bound (its bound.q)")
        else:
            r_b = rms_of(sol["base"], sol["bound"]["q"])
            ok = rms <= 1.1 * r_s or (r_b > 1.1 * r_s and rms <= 1.1 * r_b)
            print(f"shape test: rms {rms:.4f}, single {r_s:.4f} (x{rms / r_s:.3f}), bound {r_b:.4f} "
                  f"(x{rms / r_b:.3f}, bound / single {r_b / r_s:.3f}): {'passed' if ok else 'FAILED'}")
            if not ok: failures.append("shape test")
    for f in failures: print("FAIL:", f)
    print("independent check:", "FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
