#!/usr/bin/env python3
"""A planar gait against the quasi-static Coulomb model of slithering, which
shares no code with either physics engine.

    cargo build --release
    python3 benches/coulomb_slithering.py [SCENE] [--duration S]

The model (Hu, Nirody, Scott & Shelley, "The mechanics of slithering
locomotion", PNAS 2009; Guo & Mahadevan, PNAS 2008): a snake on the ground at
a fraction of a hertz has negligible inertia, so at every instant the total
friction force and torque on it vanish. Its shape comes from the joint
commands (each link's heading the sum of the yaw angles before it, the link
boxes `length` long, joined at their faces); the rigid velocity
`V = (vx, vy, ω)` of the shape's frame is the one whose friction balances,
each link `i` (normal force `N = m g`, all equal on flat ground) sliding with
its velocity `vᵢ = (vx, vy) + ω × rᵢ + ṙᵢ` against the elliptic cone of
snake scales, `Fᵢ = −N (μ∥² v∥ e∥ + μ⊥² v⊥ e⊥) / ‖(μ∥ v∥, μ⊥ v⊥)‖`.
That `V` minimises the convex dissipation `Σ N ‖(μ∥ v∥, μ⊥ v⊥)‖`, found by
iteratively reweighted least squares; the frame is moved by `V` over each
sample. The speed (net COM displacement over the window from 2 s) is
compared with serpens' on the same commands. Only the ratio `μ⊥/μ∥` matters
to the model; a planar scene only (every pitch command zero).
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy

STEADY_AFTER = 2.0


def robot(serpens, scene, tmp):
    """Link length, the yaw joints' CSV columns in chain order (None for pitch) and the
    anisotropic coefficients `(μ⊥, μ∥)`, from the scene's MJCF export."""
    xml = os.path.join(tmp, "robot.xml")
    subprocess.run([serpens, "export-mjcf", scene, "-o", xml], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    text = open(xml).read()
    length = 2.0 * float(re.search(r'<geom type="box" size="([^ ]+) ', text).group(1))
    joints = re.findall(r'<joint name="([^"]+)" type="hinge" axis="([^"]+)"', text)
    column = lambda name: "out.%s.%s" % tuple(name.rsplit("_", 1))
    columns = [column(name) if axis == "0 0 1" else None for name, axis in joints]
    pitches = [column(name) for name, axis in joints if axis != "0 0 1"]
    match = re.search(r"anisotropic friction \(normal ([^,]+), tangential ([^)]+)\)", text)
    if not match:
        sys.exit("%s: the model needs anisotropic friction (with isotropic friction it predicts no progress)" % scene)
    return length, columns, pitches, (float(match.group(1)), float(match.group(2)))


def shape(row, length, columns):
    """Link centres (m) and headings (rad) in the head's frame, the chain along −x."""
    heading = [0.0]
    for column in columns:
        heading.append(heading[-1] + (float(row[column]) if column else 0.0))
    heading = numpy.array(heading)
    half = 0.5 * length * numpy.stack([-numpy.cos(heading), -numpy.sin(heading)], 1)
    centres = numpy.concatenate([numpy.zeros((1, 2)), numpy.cumsum(half[:-1] + half[1:], 0)])
    return centres, heading


def balancing_velocity(centres, heading, shape_velocity, mu_across, mu_along, guess):
    """The rigid `V = (vx, vy, ω)` at which the links' friction has no net force or torque."""
    along = numpy.stack([numpy.cos(heading), numpy.sin(heading)], 1)
    across = numpy.stack([-numpy.sin(heading), numpy.cos(heading)], 1)
    jacobians = [numpy.array([[1.0, 0.0, -y], [0.0, 1.0, x]]) for x, y in centres]
    metrics = [numpy.stack([mu_along * a, mu_across * c]) for a, c in zip(along, across)]
    v = guess
    for _ in range(100):
        lhs, rhs = numpy.zeros((3, 3)), numpy.zeros(3)
        for jac, metric, u in zip(jacobians, metrics, shape_velocity):
            weight = 1.0 / max(numpy.linalg.norm(metric @ (jac @ v + u)), 1e-12)
            lhs += weight * jac.T @ metric.T @ metric @ jac
            rhs -= weight * jac.T @ metric.T @ metric @ u
        new = numpy.linalg.solve(lhs, rhs)
        if numpy.abs(new - v).max() < 1e-12:
            return new
        v = new
    return v


def coulomb_speed(rows, length, columns, mu_across, mu_along):
    """The model's COM speed (m/s) over the steady window."""
    theta, origin, v = 0.0, numpy.zeros(2), numpy.zeros(3)
    times, coms = [], []
    for now, nxt in zip(rows, rows[1:]):
        dt = float(nxt["t"]) - float(now["t"])
        centres, heading = shape(now, length, columns)
        ahead, _ = shape(nxt, length, columns)
        v = balancing_velocity(centres, heading, (ahead - centres) / dt, mu_across, mu_along, v)
        turn = numpy.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
        times.append(float(now["t"]))
        coms.append(origin + turn @ centres.mean(0))
        origin = origin + turn @ v[:2] * dt
        theta += v[2] * dt
    i0 = next(i for i, t in enumerate(times) if t >= STEADY_AFTER - 1e-9)
    return numpy.linalg.norm(coms[-1] - coms[i0]) / (times[-1] - times[i0])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", nargs="?", default="scenes/lateral_undulation.ron")
    p.add_argument("--serpens", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "release", "serpens"))
    p.add_argument("--duration", type=float)
    p.add_argument("--sample-hz", type=float, default=60.0, help="the model's time step (default 60 Hz)")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        length, columns, pitches, (mu_across, mu_along) = robot(a.serpens, a.scene, tmp)
        trace = os.path.join(tmp, "run.csv")
        cmd = [a.serpens, "run", a.scene, "--csv", trace, "--sample-hz", repr(a.sample_hz), "--no-rrd", "--quiet"]
        subprocess.run(cmd + (["--duration", str(a.duration)] if a.duration else []), check=True)
        rows = list(csv.DictReader(open(trace)))
    if any(float(r[c]) != 0.0 for r in rows for c in pitches):
        sys.exit("%s: the model is planar, but the scene commands its pitch joints" % a.scene)
    i0 = next(i for i, r in enumerate(rows) if float(r["t"]) >= STEADY_AFTER - 1e-9)
    window = float(rows[-1]["t"]) - float(rows[i0]["t"])
    ours = math.hypot(*(float(rows[-1][k]) - float(rows[i0][k]) for k in ("com.x", "com.y"))) / window
    model = coulomb_speed(rows, length, columns, mu_across, mu_along)
    print("%s: serpens %.1f mm/s, quasi-static Coulomb model %.1f mm/s (μ⊥ %g, μ∥ %g): ratio %.3f"
          % (os.path.basename(a.scene), 1e3 * ours, 1e3 * model, mu_across, mu_along, ours / model))


if __name__ == "__main__":
    main()
