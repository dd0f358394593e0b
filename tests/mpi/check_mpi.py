#!/usr/bin/env python3
"""The module controllers in MPI ranks (hyperfit --mpi) against the threads, and their faults
(384 joints: mpi_chain_check.cc, the robot is longer than an MJCF can nest).

    check_mpi.py HYPERFIT MPIRUN SOURCE_DIR WORK_DIR CHECK

CHECK is one of:
  solve      the paper's curves (2-D, 3-D): `q` of `mpirun -n 4 ... solve --mpi` equals the
             threaded solve's bit for bit; the mpi block counts every rank's calls and messages
  moving     the short serpenoid run: every target_ column of the log equals the threaded run's
  wholebody  the same with --method wholebody: the paper curves' q and the short run's targets
             and summary equal the threads' bit for bit, every module rank answering calls
  late       a module rank delayed past its deadline: the run goes on, exit 0, the log flags
             the module on that tick and its targets there are the previous tick's
  killed     a module rank killed mid-run: rank 0 says so in one line and ends the job with
             exit code 1 (mpirun: 1, or 137 from the killed rank), log.csv and summary.json of
             the ticks so far kept (summary "stopped")
  study      `hyperfit study` of 4 curves: the same results with --mpi on 3 ranks
  nompi      --mpi without mpirun (one rank): a one-line error, exit 2
Exit 0 if the check holds, 1 (with the reason) if not.
"""
import csv
import json
import os
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def mpirun_cmd(mpirun, n):
    cmd = [mpirun, "-n", str(n), "--oversubscribe"]
    if os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    return cmd


def run(cmd, env=None, timeout=300):
    e = dict(os.environ)
    e.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
              "OMPI_MCA_rmaps_base_oversubscribe": "1"})
    e.pop("HYPERFIT_MPI_FAULT", None)
    if env:
        e.update(env)
    p = subprocess.run(cmd, capture_output=True, text=True, env=e, timeout=timeout)
    return p


def solve_json(cmd, what):
    p = run(cmd)
    if p.returncode != 0:
        fail("%s: exit %d: %s" % (what, p.returncode, p.stderr.strip()[-2000:]))
    try:
        return json.loads(p.stdout)
    except ValueError as e:
        fail("%s: stdout is not JSON (%s): %s" % (what, e, p.stdout[:500]))


def check_mpi_block(j, ranks, what):
    m = j.get("mpi")
    if not isinstance(m, dict):
        fail(what + ": no mpi block")
    if m["ranks"] != ranks or len(m["per_rank"]) != ranks:
        fail("%s: mpi block for %s ranks, expected %d" % (what, m["ranks"], ranks))
    for r in m["per_rank"][1:]:
        if r["modules"] and (r["calls"] <= 0 or r["messages_sent"] <= 0 or r["bytes_sent"] <= 0):
            fail("%s: rank %d with modules %s counted no calls or messages" % (what, r["rank"], r["modules"]))
        if r["cpu_seconds"] <= 0 or r["ping_median_seconds"] <= 0:
            fail("%s: rank %d without CPU time or ping" % (what, r["rank"]))
    if m["per_rank"][0]["messages_sent"] != sum(r["messages_received"] for r in m["per_rank"][1:]):
        fail(what + ": rank 0's messages sent are not the others' received")


def first_solve_calls(hyperfit, mpirun, short, work, rank):
    """The calls `rank` answers in the short run's first solve (a fault-free run's timing.json):
    a fault on a later call falls on a control tick."""
    out = os.path.join(work, "clean_for_faults")
    p = run(mpirun_cmd(mpirun, 4) + [hyperfit, "run", short, "--no-render", "--out", out, "--mpi"])
    if p.returncode != 0:
        fail("fault-free --mpi run: exit %d: %s" % (p.returncode, p.stderr))
    timing = json.load(open(os.path.join(out, "timing.json")))
    return timing["mpi_first_solve"]["per_rank"][rank]["calls"]


def read_log(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def targets(header, rows):
    cols = [i for i, c in enumerate(header) if c.startswith("target_")]
    return [header[i] for i in cols], [[r[i] for i in cols] for r in rows]


def main():
    if len(sys.argv) != 6:
        print(__doc__)
        sys.exit(2)
    hyperfit, mpirun, src, work, check = sys.argv[1:]
    os.makedirs(work, exist_ok=True)
    short = os.path.join(src, "tests", "mpi", "serpenoid_short.yaml")

    if check == "solve":
        for curve in ("paper_2d", "paper_3d"):
            scenario = os.path.join(src, "scenarios", curve + ".yaml")
            threaded = solve_json([hyperfit, "solve", scenario], curve + " threaded")
            ranked = solve_json(mpirun_cmd(mpirun, 4) + [hyperfit, "solve", scenario, "--mpi"], curve + " --mpi")
            # the JSON numbers are printed to round trip: equal text is equal bits
            if json.dumps(threaded["q"]) != json.dumps(ranked["q"]):
                fail(curve + ": q differs between the threads and 4 ranks")
            if "mpi" in threaded:
                fail(curve + ": the threaded solve has an mpi block")
            check_mpi_block(ranked, 4, curve)
            print("%s: q equal (%d joints), %d messages, %d bytes" %
                  (curve, len(ranked["q"]), ranked["mpi"]["messages"], ranked["mpi"]["bytes"]))

    elif check == "moving":
        a, b = os.path.join(work, "moving_threads"), os.path.join(work, "moving_mpi")
        p = run([hyperfit, "run", short, "--no-render", "--out", a])
        if p.returncode != 0:
            fail("threaded run: exit %d: %s" % (p.returncode, p.stderr))
        p = run(mpirun_cmd(mpirun, 4) + [hyperfit, "run", short, "--no-render", "--out", b, "--mpi"])
        if p.returncode != 0:
            fail("--mpi run: exit %d: %s" % (p.returncode, p.stderr))
        ha, ra = read_log(os.path.join(a, "log.csv"))
        hb, rb = read_log(os.path.join(b, "log.csv"))
        na, ta = targets(ha, ra)
        nb, tb = targets(hb, rb)
        if na != nb or not na:
            fail("the target columns differ: %s vs %s" % (na[:3], nb[:3]))
        if len(ta) != len(tb):
            fail("%d ticks threaded, %d with --mpi" % (len(ta), len(tb)))
        for k, (x, y) in enumerate(zip(ta, tb)):
            if x != y:
                fail("tick %d: the targets differ" % k)
        for c in ("mpi_messages", "mpi_bytes", "mpi_round_trip", "mpi_late", "mpi_cpu_rank1"):
            if c not in hb:
                fail("the --mpi log has no column " + c)
        msgs = [float(r[hb.index("mpi_messages")]) for r in rb]
        if min(msgs) <= 0:
            fail("a tick without messages")
        if any(float(r[hb.index("mpi_late")]) != 0 for r in rb):
            fail("a late module without a fault")
        timing = json.load(open(os.path.join(b, "timing.json")))
        if "mpi" not in timing:
            fail("timing.json has no mpi block")
        p = run([hyperfit, "compare", os.path.join(a, "summary.json"), os.path.join(b, "summary.json"), "--tol", "0"])
        if p.returncode != 0:
            fail("summary.json differs from the threaded run's: " + p.stdout[-1500:])
        print("moving: %d ticks, %d target columns equal; %g messages per tick (median)" %
              (len(tb), len(nb), sorted(msgs)[len(msgs) // 2]))

    elif check == "wholebody":
        # the whole-body method's module controllers in the ranks: the threads' q bit for bit,
        # every module rank answering, cold solves and a moving run alike
        for curve in ("paper_2d", "paper_3d"):
            scenario = os.path.join(src, "scenarios", curve + ".yaml")
            cmd = ["solve", scenario, "--method", "wholebody"]
            threaded = solve_json([hyperfit] + cmd, curve + " wholebody threaded")
            ranked = solve_json(mpirun_cmd(mpirun, 4) + [hyperfit] + cmd + ["--mpi"], curve + " wholebody --mpi")
            if json.dumps(threaded["q"]) != json.dumps(ranked["q"]):
                fail(curve + ": the whole-body q differs between the threads and 4 ranks")
            check_mpi_block(ranked, 4, curve + " wholebody")
            calls = [r.get("calls", 0) for r in ranked["mpi"]["per_rank"][1:]]
            if min(calls) <= 0:
                fail(curve + ": a module rank answered no whole-body call: %s" % calls)
            print("%s wholebody: q equal, calls per rank %s" % (curve, calls))
        a, b = os.path.join(work, "wholebody_threads"), os.path.join(work, "wholebody_mpi")
        args = [short, "--no-render", "--method", "wholebody", "--out"]
        p = run([hyperfit, "run"] + args + [a])
        if p.returncode != 0:
            fail("threaded whole-body run: exit %d: %s" % (p.returncode, p.stderr))
        p = run(mpirun_cmd(mpirun, 4) + [hyperfit, "run"] + args + [b, "--mpi"])
        if p.returncode != 0:
            fail("--mpi whole-body run: exit %d: %s" % (p.returncode, p.stderr))
        ha, ra = read_log(os.path.join(a, "log.csv"))
        hb, rb = read_log(os.path.join(b, "log.csv"))
        if targets(ha, ra) != targets(hb, rb) or len(ra) != 101:
            fail("the whole-body run's targets differ between the threads and the ranks")
        p = run([hyperfit, "compare", os.path.join(a, "summary.json"), os.path.join(b, "summary.json"), "--tol", "0"])
        if p.returncode != 0:
            fail("the whole-body summary.json differs from the threaded run's: " + p.stdout[-1500:])
        print("wholebody moving: %d ticks, targets equal" % len(rb))

    elif check == "late":
        out = os.path.join(work, "late")
        # rank 2 runs module 2; its call on the 20th tick (one a tick) sleeps 3 s against a
        # deadline of 1 s: room for a sanitizer build's first calls on a loaded machine
        call = first_solve_calls(hyperfit, mpirun, short, work, 2) + 20
        p = run(mpirun_cmd(mpirun, 4) + [hyperfit, "run", short, "--no-render", "--out", out, "--mpi",
                                          "--mpi-deadline", "1", "--mpi-lost", "20"],
                env={"HYPERFIT_MPI_FAULT": "delay:2:%d:3" % call})
        if p.returncode != 0:
            fail("exit %d (expected 0): %s" % (p.returncode, p.stderr))
        if "missed its deadline" not in p.stderr:
            fail("no warning about the late module on stderr: " + p.stderr)
        h, rows = read_log(os.path.join(out, "log.csv"))
        flag = h.index("mpi_late_module2")
        late = [k for k, r in enumerate(rows) if float(r[flag]) != 0]
        if not late:
            fail("no tick flags module 2 as late")
        k = late[0]
        if k == 0:
            fail("the first tick is late: no previous targets to keep")
        # module 2's answer is its previous one (Scheme.AFailedModuleKeepsItsPreviousTarget); its
        # targets follow that held answer smoothly, within the joint speed limit
        cols = [i for i, c in enumerate(h) if c.startswith("target_")][8:16]  # module 2's joints
        period = float(rows[1][0]) - float(rows[0][0])
        step = max(abs(float(rows[k][i]) - float(rows[k - 1][i])) for i in cols)
        if step > 3.0 * period * (1 + 1e-6):
            fail("tick %d: module 2's targets jump by %g rad" % (k, step))
        if len(rows) != 101:
            fail("%d ticks, expected 101 (the run went on)" % len(rows))
        summary = json.load(open(os.path.join(out, "summary.json")))
        if not summary.get("mpi_late"):
            fail("summary.json does not name the late module")
        print("late: module 2 late on %d tick(s) from tick %d, targets kept, %d ticks" % (len(late), k, len(rows)))

    elif check == "killed":
        out = os.path.join(work, "killed")
        call = first_solve_calls(hyperfit, mpirun, short, work, 2) + 40  # about the 40th tick
        p = run(mpirun_cmd(mpirun, 4) + [hyperfit, "run", short, "--no-render", "--out", out, "--mpi",
                                          "--mpi-deadline", "2", "--mpi-lost", "10"],
                env={"HYPERFIT_MPI_FAULT": "kill:2:%d" % call}, timeout=120)
        # rank 0 ends with MPI_Abort(..., 1); mpirun passes on the status of the first rank
        # that failed: 137 (128 + SIGKILL) for the killed one (docs/distributed.md)
        if p.returncode not in (1, 137):
            fail("exit %d (expected 1, or mpirun's 137 for the killed rank): %s" % (p.returncode, p.stderr))
        ours = [l for l in p.stderr.splitlines() if l.startswith("hyperfit: ")]
        if len(ours) != 1 or "rank 2" not in ours[0]:
            fail("expected one line naming rank 2 on stderr, got: %s" % ours)
        for f in ("log.csv", "summary.json"):
            if not os.path.isfile(os.path.join(out, f)):
                fail(f + " was not kept")
        summary = json.load(open(os.path.join(out, "summary.json")))
        if "rank 2" not in summary.get("stopped", ""):
            fail("summary.json has no stopped reason naming rank 2")
        h, rows = read_log(os.path.join(out, "log.csv"))
        if not 0 < len(rows) < 101:
            fail("%d ticks logged (expected some, not all)" % len(rows))
        print("killed: exit 1, %d ticks kept: %s" % (len(rows), ours[0]))

    elif check == "study":
        a, b = os.path.join(work, "study_threads.json"), os.path.join(work, "study_mpi.json")
        base = ["study", "--curves", "4", "--seed", "7"]
        p = run([hyperfit] + base + ["--json", a])
        if p.returncode != 0:
            fail("threaded study: exit %d: %s" % (p.returncode, p.stderr))
        p = run(mpirun_cmd(mpirun, 3) + [hyperfit] + base + ["--json", b, "--mpi"])
        if p.returncode != 0:
            fail("study --mpi: exit %d: %s" % (p.returncode, p.stderr))
        strip = lambda c: {k: v for k, v in c.items() if not k.endswith("seconds")}  # wall times
        ca, cb = json.load(open(a))["curves"], json.load(open(b))["curves"]
        if len(ca) != 4 or [strip(c) for c in ca] != [strip(c) for c in cb]:
            fail("study: the curves' results differ between the threads and 3 ranks")
        print("study: %d curves, the same results on 3 ranks" % len(cb))

    elif check == "nompi":
        p = run([hyperfit, "solve", os.path.join(src, "scenarios", "paper_2d.yaml"), "--mpi"])
        lines = p.stderr.strip().splitlines()
        if p.returncode != 2 or len(lines) != 1 or "--mpi" not in lines[0]:
            fail("expected exit 2 and one line about --mpi, got %d: %s" % (p.returncode, p.stderr))
        print("nompi: " + lines[0])

    else:
        print(__doc__)
        sys.exit(2)


if __name__ == "__main__":
    main()
