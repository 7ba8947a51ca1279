#!/usr/bin/env python3
"""Each 3D gait on flat, sloped and rough ground, before and after a search
of its parameters on rough ground.

    cargo build --release
    python3 benches/gaits_on_terrain.py [--generations 12] [--threads 2] [--out DIR]

For each gait preset this writes three scenes: the preset (flat), the preset
on `terrain_slope`'s ground (0.1 rad rising towards +y) and on
`terrain_rough`'s (±1.5 cm fractal bumps); runs `serpens optimize` on the
rough one (CMA-ES over the gait's amplitudes, lags and phase bias, the COM
speed over 2 … 10 s); then runs the three scenes for 20 s with the preset's
parameters and with the best found (a `serpens sweep` of one run each, the
speed over the steady window 2 … 20 s) and prints a Markdown table of the
speeds in mm/s. The searches' logs, best scenes and progress charts stay in
`--out` (default runs/gaits_on_terrain).
"""
import argparse
import csv
import io
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERPENS = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "release", "serpens")
GROUNDS = {
    "flat": None,
    "slope": "ground: (surface: Slope(angle: 0.1, direction: 1.5707963267948966)),",
    "rough": "ground: (surface: Rough(seed: 1, amplitude: 0.015, wavelength: 0.4)),",
}
# The parameters searched per gait: (target, range). Amplitudes and lags of
# both units, and the pitch → yaw phase bias, around each preset's values.
GAITS = {
    "sidewinding": [
        ('Unit("pitch", Amplitude)', (0.1, 0.6)),
        ('Unit("yaw", Amplitude)', (0.3, 1.2)),
        ('Unit("pitch", Lag)', (0.3, 1.6)),
        ('Unit("yaw", Lag)', (0.3, 1.6)),
        ('Coupling("pitch", "yaw", PhaseBias)', (0.0, 3.1416)),  # as scenes/optimize/sidewinding_rough.ron
    ],
    "lateral_rolling": [
        ('Unit("pitch", Amplitude)', (0.2, 0.9)),
        ('Unit("yaw", Amplitude)', (0.2, 0.9)),
        ('Unit("pitch", Lag)', (-0.5, 0.5)),
        ('Unit("yaw", Lag)', (-0.5, 0.5)),
        ('Coupling("pitch", "yaw", PhaseBias)', (0.8, 2.4)),
    ],
    "vertical_undulation": [
        ('Unit("pitch", Amplitude)', (0.2, 0.9)),
        ('Unit("pitch", Lag)', (1.0, 3.0)),
    ],
    "circular_travelling_wave": [
        ('Unit("pitch", Amplitude)', (0.2, 0.9)),
        ('Unit("pitch", Lag)', (1.0, 3.0)),
        ('Unit("yaw", Offset)', (0.1, 0.6)),
    ],
}


def serpens(*args):
    out = subprocess.run([SERPENS, *args], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"serpens {' '.join(args)} failed:\n{out.stderr}")
    return out.stdout


def with_ground(text, ground):
    if ground is None:
        return text
    end = text.rstrip().rfind(")")
    return text[:end] + "    " + ground + "\n" + text[end:]


def speed(scene, axes, values):
    """The steady-window speed (mm/s) of a 20 s run of `scene` with the axes at `values`."""
    sweep = scene.replace(".ron", ".sweep.ron")
    lines = ", ".join(f"(target: {t}, values: [{v!r}])" for (t, _), v in zip(axes, values))
    with open(sweep, "w") as f:
        f.write(f'(scene: "{os.path.basename(scene)}", duration: 20.0, axes: [{lines}])\n')
    rows = list(csv.DictReader(io.StringIO(serpens("sweep", sweep, "--quiet", "--threads", "1"))))
    return 1000.0 * float(rows[0]["speed"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=12)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default=os.path.join("runs", "gaits_on_terrain"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    table = []
    for gait, axes in GAITS.items():
        text = open(os.path.join(ROOT, "scenes", gait + ".ron")).read()
        scenes = {}
        for name, ground in GROUNDS.items():
            scenes[name] = os.path.abspath(os.path.join(args.out, f"{gait}_{name}.ron"))
            with open(scenes[name], "w") as f:
                f.write(with_ground(text, ground))
        opt = os.path.join(args.out, f"{gait}.optimize.ron")
        axis_lines = ",\n".join(f"        (target: {t}, range: ({lo!r}, {hi!r}))" for t, (lo, hi) in axes)
        with open(opt, "w") as f:
            f.write(
                f'(\n    scenes: ["{os.path.basename(scenes["rough"])}"],\n    duration: 10.0,\n'
                f"    axes: [\n{axis_lines},\n    ],\n    objective: [(Speed, 1.0)],\n"
                f"    generations: {args.generations},\n    sigma: 0.25,\n    seed: 1,\n)\n"
            )
        searched = os.path.join(args.out, gait)
        serpens("optimize", opt, "--out", searched, "--threads", str(args.threads), "--quiet")
        log = list(csv.DictReader(open(os.path.join(searched, "log.csv"))))
        labels = list(log[0].keys())[3 : 3 + len(axes)]
        best = max((r for r in log if r["score"] != "NaN"), key=lambda r: float(r["score"]))
        start, found = [float(log[0][c]) for c in labels], [float(best[c]) for c in labels]
        before = [speed(scenes[g], axes, start) for g in GROUNDS]
        after = [speed(scenes[g], axes, found) for g in GROUNDS]
        table.append((gait, before, after, dict(zip(labels, found))))
        print(f"{gait}: before {before}, after {after}", file=sys.stderr)
    print("| gait | flat | slope | rough | flat, optimized | slope, optimized | rough, optimized |")
    print("|---|---|---|---|---|---|---|")
    for gait, before, after, _ in table:
        cells = [f"{v:.1f}" for v in before] + [f"{v:.1f}" for v in after]
        print(f"| {gait.replace('_', ' ')} | " + " | ".join(cells) + " |")
    print()
    for gait, _, _, found in table:
        print(f"- {gait}: " + ", ".join(f"{k} {v:.3f}" for k, v in found.items()))


if __name__ == "__main__":
    main()
