"""Telemetry's cost in two builds of serpens, measured in one run.

    python3 benches/telemetry_ab.py OLD_SERPENS NEW_SERPENS [--pairs 8] [--duration 20] [--scene sidewinding] [--connect]

For each build, in alternating order pair after pair (the load of a shared
machine drifts), `serpens run SCENE --timing` without a recording and with
an `.rrd` at 100 Hz (footer and fsync, as by default): the step loop's time
per step (`timing: X us/step`, the telemetry's sampling included) and how
long finishing the recording took. Prints per build the median ratio
with/without, the median finishing time and the recording's bytes per
simulated second. `--connect` streams to a listening gRPC server
(`rerun --serve-grpc`, started here) instead of writing a file.
"""

import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time


PORT = 9877


def timed(serpens, scene, duration, rrd, connect=False):
    args = [serpens, "run", scene, "--duration", str(duration), "--quiet", "--timing"]
    if rrd and connect:
        args += ["--connect", f"rerun+http://127.0.0.1:{PORT}/proxy", "--no-rrd"]
    else:
        args += ["--rrd", rrd] if rrd else ["--no-rrd"]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    per_step = float(re.search(r"timing: ([0-9.]+) us/step", out).group(1))
    finish = re.search(r"recording finished in ([0-9.]+) ms", out)
    return per_step, float(finish.group(1)) if finish else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--pairs", type=int, default=8)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--scene", default="sidewinding")
    parser.add_argument("--connect", action="store_true")
    args = parser.parse_args()
    server = None
    if args.connect:
        server = subprocess.Popen(
            ["rerun", "--serve-grpc", "--port", str(PORT), "--server-memory-limit", "1GiB"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env={**os.environ, "RERUN_ANALYTICS": "0"},
        )
        time.sleep(3)
    builds = {"old": args.old, "new": args.new}
    ratios = {name: [] for name in builds}
    finishing = {name: [] for name in builds}
    size = {}
    with tempfile.TemporaryDirectory() as work:
        for i in range(args.pairs):
            order = list(builds.items()) if i % 2 == 0 else list(builds.items())[::-1]
            for name, serpens in order:
                rrd = os.path.join(work, f"{name}.rrd")
                runs = [(None, None), (rrd, None)] if i % 2 == 0 else [(rrd, None), (None, None)]
                steps = {}
                for path, _ in runs:
                    steps[path is not None] = timed(serpens, args.scene, args.duration, path, args.connect)
                ratios[name].append(steps[True][0] / steps[False][0])
                finishing[name].append(steps[True][1])
                size[name] = 0 if args.connect else os.path.getsize(rrd)
    if server:
        server.kill()
    for name in builds:
        print(
            f"{name}: recording ×{statistics.median(ratios[name]):.3f} per step "
            f"(pairs {', '.join(f'{r:.3f}' for r in ratios[name])}), "
            f"finishing {statistics.median(finishing[name]):.1f} ms"
            + ("" if args.connect else f", {size[name] / args.duration / 1e3:.1f} kB per simulated second")
        )
    print(f"load: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
