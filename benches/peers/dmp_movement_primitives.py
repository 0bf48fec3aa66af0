#!/usr/bin/env python3
"""Peer comparison: DMP roll-out throughput of `handover rollout --goals` vs. Python
movement_primitives (DMP and CartesianDMP with its compiled "rk4-cython" step function).

Same run, same machine, same inputs: the KTH baton demonstration preprocessed by
`handover learn-dmp --demo-csv` (both learn from exactly these samples), 50 basis functions
per dimension, execution time 1.5 s, dt 0.01 s (151 points), and the same goals.
movement_primitives integrates internally at its default int_dt = 0.001 s; the ratio with
int_dt = dt is printed too (its accuracy then drops, ours does not: our step is a 3-stage
scheme with the phase solved exactly).

    python3 -m pip install -r benches/peers/requirements.txt
    python3 benches/peers/dmp_movement_primitives.py [--goals 200] [--seed 1]
"""
import argparse
import csv
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HANDOVER = os.path.join(REPO, "target", "release", "handover")
BAG = os.path.join(REPO, "..", "shared", "bags", "kth_handover_demo")
EXEC_TIME, DT, BASIS = 1.5, 0.01, 50


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
    return r.stdout + r.stderr


def ours(dmp_file, goals_csv, out_csv, position_only, independent, repeats):
    rates = []
    for _ in range(repeats):
        cmd = [HANDOVER, "rollout", "--dmp", dmp_file, "--goals", goals_csv,
               "--tau", str(EXEC_TIME), "--dt", str(DT), "-o", out_csv]
        if position_only:
            cmd.append("--position-only")
        if independent:
            cmd.append("--independent")
        m = re.search(r"([0-9.]+) roll-outs/s", run(cmd))
        rates.append(float(m.group(1)))
    with open(out_csv) as f:
        rows = list(csv.DictReader(f))
    return float(np.median(rates)), rows


def theirs(kind, T, Y, Q, goals, q_goal, int_dt):
    from movement_primitives.dmp import DMP, CartesianDMP
    Ts = T * EXEC_TIME / T[-1]  # the demonstration stretched to the execution time
    if kind == "position":
        dmp = DMP(n_dims=3, execution_time=EXEC_TIME, dt=DT, n_weights_per_dim=BASIS, int_dt=int_dt)
        dmp.imitate(Ts, Y)
        t0 = time.perf_counter()
        finals = []
        for g in goals:
            dmp.configure(start_y=Y[0], goal_y=g)
            _, y = dmp.open_loop()
            finals.append(y[-1])
    else:
        dmp = CartesianDMP(execution_time=EXEC_TIME, dt=DT, n_weights_per_dim=BASIS, int_dt=int_dt)
        P = np.hstack([Y, Q])
        dmp.imitate(Ts, P)
        t0 = time.perf_counter()
        finals = []
        for g in goals:
            dmp.configure(start_y=P[0], goal_y=np.hstack([g, q_goal]))
            _, y = dmp.open_loop()
            finals.append(y[-1, :3])
    dt = time.perf_counter() - t0
    steps = len(y)
    return len(goals) / dt, np.array(finals), steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goals", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if not os.path.exists(HANDOVER):
        run(["cargo", "build", "--release", "--bin", "handover", "--manifest-path",
             os.path.join(REPO, "Cargo.toml")])
    with tempfile.TemporaryDirectory() as d:
        dmp_file, demo_csv = os.path.join(d, "dmp.yaml"), os.path.join(d, "demo.csv")
        run([HANDOVER, "learn-dmp", "--bag", BAG, "--basis", str(BASIS), "-o", dmp_file,
             "--demo-csv", demo_csv])
        demo = np.loadtxt(demo_csv, delimiter=",", skiprows=1)
        T, Y = demo[:, 0], demo[:, 1:4]
        Q = demo[:, [7, 4, 5, 6]]  # pytransform3d: (w, x, y, z)
        rng = np.random.default_rng(a.seed)
        goals = Y[-1] + rng.uniform(-0.15, 0.15, size=(a.goals, 3))
        goals_csv = os.path.join(d, "goals.csv")
        np.savetxt(goals_csv, goals, delimiter=",", header="x,y,z", comments="", fmt="%.6f")
        out_csv = os.path.join(d, "out.csv")

        print(f"{a.goals} goals, {BASIS} basis functions/dim, {EXEC_TIME} s at dt {DT} s; "
              f"demonstration: {len(T)} samples of the KTH baton path\n")
        print("ours: `handover rollout --goals` (batch: the position roll-out as an affine function\n"
              "of the goal, the orientation rolled out once, as it does not depend on the position\n"
              "goal) and with --independent (every goal integrated from scratch); peer:\n"
              "movement_primitives, configure() + open_loop() per goal.\n")
        print(f"{'':22} {'ours':>6} {'ours':>12} {'peer /s':>14} {'peer /s':>11} "
              f"{'ratio':>8} {'ratio':>13}")
        print(f"{'':22} {'batch/s':>6} {'independent/s':>12} {'int_dt 0.001':>14} "
              f"{'int_dt=dt':>11} {'batch':>8} {'independent':>13}")
        errors = []
        for kind in ("position", "cartesian"):
            batch, rows = ours(dmp_file, goals_csv, out_csv, kind == "position", False, 3)
            indep, _ = ours(dmp_file, goals_csv, out_csv, kind == "position", True, 3)
            last = {}
            for r in rows:
                last[int(r["goal"])] = [float(r["x"]), float(r["y"]), float(r["z"])]
            our_err = np.linalg.norm(np.array([last[i] for i in range(a.goals)]) - goals, axis=1)
            peer, finals, steps = theirs(kind, T, Y, Q, goals, Q[-1], 0.001)
            peer_coarse, _, _ = theirs(kind, T, Y, Q, goals, Q[-1], DT)
            err = np.linalg.norm(finals - goals, axis=1)
            print(f"{kind + f' ({steps} steps)':22} {batch:7.0f} {indep:12.0f} {peer:14.1f} "
                  f"{peer_coarse:11.1f} {batch / peer:7.0f}x {indep / peer:12.0f}x")
            errors.append((kind, our_err.max(), err.max()))
        print("\n(ratios against the peer's default int_dt 0.001)")
        for kind, o, p in errors:
            print(f"{kind}: largest distance to the goal at t = {EXEC_TIME} s: ours {1e3 * o:.2f} mm "
                  f"(still converging: phase 0.01 at t = tau), peer {1e3 * p:.2f} mm")

if __name__ == "__main__":
    main()
