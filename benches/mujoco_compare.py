#!/usr/bin/env python3
"""Side by side: the same robot and joint commands in serpens and in MuJoCo.

    pip install mujoco
    cargo build --release
    python3 benches/mujoco_compare.py [scenes/sidewinding.ron] [--duration 20]

Exports the scene's robot with `serpens export-mjcf`, runs the scene in
serpens with `--csv` (the masked joint commands `out.U.k` at every step),
replays those commands as MuJoCo position targets at the same dt, and reports
for each simulator the steps per second and the COM speed over the steady
window (from 2 s). serpens' steps/s is timed from outside, for the run that
writes the CSV and for a second run of the same scene with no output (CPG +
physics, what a sweep runs); MuJoCo's is `mj_step` alone.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

import mujoco

STEADY_AFTER = 2.0


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scene", nargs="?", default="scenes/sidewinding.ron")
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--serpens", default="target/release/serpens")
    a = p.parse_args()
    tmp = tempfile.mkdtemp()
    xml, rows = os.path.join(tmp, "robot.xml"), os.path.join(tmp, "run.csv")
    subprocess.run([a.serpens, "export-mjcf", a.scene, "-o", xml], check=True, stdout=subprocess.DEVNULL)

    model = mujoco.MjModel.from_xml_path(xml)
    dt = model.opt.timestep
    # serpens at every step: sample rate = 1/dt.
    t0 = time.perf_counter()
    subprocess.run([a.serpens, "run", a.scene, "--duration", str(a.duration), "--csv", rows,
                    "--sample-hz", str(1.0 / dt), "--no-rrd", "--quiet"], check=True)
    serpens_wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run([a.serpens, "run", a.scene, "--duration", str(a.duration), "--no-rrd", "--quiet"], check=True)
    serpens_sim_wall = time.perf_counter() - t0
    with open(rows) as f:
        table = list(csv.DictReader(f))
    steps = len(table) - 1

    names = [model.actuator(i).name for i in range(model.nu)]  # "<unit>_<k>"
    columns = ["out.%s.%s" % tuple(n.rsplit("_", 1)) for n in names]
    data = mujoco.MjData(model)
    links = [model.body("link%d" % i).id for i in range(model.nbody - 1)]
    com = lambda: [sum(data.xpos[b][k] for b in links) / len(links) for k in range(2)]
    start = None
    wall = 0.0
    for n in range(steps):
        row = table[n + 1]
        data.ctrl[:] = [float(row[c]) for c in columns]
        t = time.perf_counter()
        mujoco.mj_step(model, data)
        wall += time.perf_counter() - t
        if start is None and (n + 1) * dt >= STEADY_AFTER:
            start = ((n + 1) * dt, com())
    end = (steps * dt, com())
    mujoco_speed = math.dist(start[1], end[1]) / (end[0] - start[0])

    at = lambda r: [float(r["com.x"]), float(r["com.y"])]
    first = next(r for r in table[1:] if float(r["t"]) >= STEADY_AFTER)
    serpens_speed = math.dist(at(first), at(table[-1])) / (float(table[-1]["t"]) - float(first["t"]))

    print("scene %s, %d steps of %.6f s" % (a.scene, steps, dt))
    print("%-22s %12s %14s" % ("", "steps/s", "COM speed"))
    print("%-22s %12.0f %11.1f mm/s" % ("serpens, with the CSV", steps / serpens_wall, 1e3 * serpens_speed))
    print("%-22s %12.0f" % ("serpens, no output", steps / serpens_sim_wall))
    print("%-22s %12.0f %11.1f mm/s" % ("MuJoCo, mj_step", steps / wall, 1e3 * mujoco_speed))
    print("ratio serpens / MuJoCo steps/s: %.2f with the CSV, %.2f without"
          % (wall / serpens_wall, wall / serpens_sim_wall))


if __name__ == "__main__":
    sys.exit(main())
