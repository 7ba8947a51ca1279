#!/usr/bin/env python3
"""serpens next to MuJoCo: the same robot, the same joint commands.

    pip install mujoco==4.0.1
    cargo build --release
    python3 benches/mujoco_compare.py gaits [SCENE ...] [--variant LABEL=FIELDS] [--csv FILE]
                                             [--serpens-dt 2,4] [--mujoco-substeps 4,16] [--mujoco-rigid 16]
                                             [--mujoco-cone elliptic] [--mujoco-from T]
    python3 benches/mujoco_compare.py table FILE                # a `gaits --csv FILE` as Markdown
    python3 benches/mujoco_compare.py timing [SCENE] [--pairs 8]
    python3 benches/mujoco_compare.py instructions [SCENE]      # needs valgrind

Both modes export the scene's robot with `serpens export-mjcf` and run the
scene in serpens writing a CSV row at every step (`--sample-hz 1/dt`); MuJoCo
then replays those joint commands on the exported model at the same dt. The
motor law is the same in both: serpens' `τ = clamp(k·(u − q) + d·(u̇ − q̇), ±τmax)`
is MuJoCo's position actuator (kp = k, kv = d, the same force range) driven
by `ctrl = u + (d/k)·u̇`, with `u̇` the central difference of the commands.

`gaits` prints, per scene, the gait metrics of both simulators computed by
the same code from the same kind of trace (COM = mean of the link centres,
heading = angle of head − tail in the ground plane, steady window from 2 s):
mean speed (net COM displacement / time), heading rate, direction of travel
relative to the body, and the worst per-joint tracking RMS `u − q`.
`--variant 'LABEL=FIELDS'` also runs serpens with those fields added to the
scene's `body` (the convergence check: `--variant 'sub2=solver_iterations: 2,'
--variant 'pgs8=pgs_iterations: 8,'`; a converged metric does not move when
they double).

A scene with anisotropic friction (lateral undulation) has no MJCF
equivalent: its replay gives MuJoCo's own contact solver serpens' elliptic
cone, each link contact's frame turned along the link and its two
coefficients set between collision detection and the constraints
(`AnisotropicCone`; with the contacts left as they are, that cut-open step is
bit for bit `mj_step`). `--mujoco-rigid 16` also replays at dt/16 with
MuJoCo's contacts near their rigid limit (`RIGID`), as serpens' are.
`--serpens-dt 2,4` also runs serpens at dt/2 and dt/4. `--mujoco-from T`
starts every MuJoCo replay from serpens' state at T s (`serpens run
--csv-links`: the head's pose and twist on the free joint, every hinge's
angle and velocity), not from rest: what differs then is the engines' step,
not how each got there.

`timing` alternates, pair by pair, serpens' step loop alone (`serpens run
--timing`: CPG, physics, writeback and metrics, without process start-up,
scene loading or output) and MuJoCo's `mj_step` alone (each call timed; the
commands are set outside the timed region), and prints both in µs per step
and their ratio (> 1: serpens is faster). Both run on one CPU (`--cpu`,
default the last one this process may use; `--cpu all` leaves them to the
scheduler): each serpens run is a new process, and one started on the
other core of a 2-core VM ran anywhere from 26 to 60 µs a step while the
long-lived MuJoCo process stayed put, so unpinned pairs compared the
placement more than the engines.

`instructions` counts, with callgrind, the instructions of serpens' whole
step (`Simulation::step`, what `--timing` times) and of MuJoCo's `mj_step`
on the replay, each over the steady steps from 1 s to 4 s (the difference
of a 1 s and a 4 s run, so start-up and the first contacts drop out), and
prints both per step and their ratio (> 1: serpens executes fewer). Unlike
wall time it does not move with the machine's load; it is not a time (the
two engines' instructions per cycle differ), but it shows which way a
change goes on a machine too noisy to time.
"""
import argparse
import csv
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy

STEADY_AFTER = 2.0
PRESETS = [
    "sidewinding", "lateral_rolling", "spinning", "circular_travelling_wave",
    "vertical_undulation", "lateral_undulation", "rolling_to_sidewinding",
    "sidewinding_2x10", "three_units",
]


def with_body(scene_text, extra):
    """The scene with `extra` fields added to its `body: (...)` section (a
    field the section already names, as in the scenes `serpens optimize`
    writes, is replaced)."""
    for field, value in re.findall(r"(\w+):\s*([^,]+),", extra):
        scene_text, n = re.subn(r"^(\s*)%s: [^,\n]+,$" % field, r"\g<1>%s: %s," % (field, value), scene_text,
                                count=1, flags=re.M)
        if n:
            extra = extra.replace("%s: %s," % (field, value), "")
    if not extra.strip():
        return scene_text
    if re.search(r"^\s*body: \($", scene_text, re.M):
        return re.sub(r"^(\s*body: \()$", r"\1 " + extra, scene_text, count=1, flags=re.M)
    end = scene_text.rstrip().rfind(")")
    return scene_text[:end] + "    body: (" + extra + "),\n" + scene_text[end:]


def with_step_divided(scene_text, n):
    """The scene with its simulation step `dt` divided by `n`."""
    def divided(match):
        return "dt: %r" % (float(match.group(1)) / n)
    text, count = re.subn(r"\bdt: ([0-9.eE+-]+)", divided, scene_text, count=1)
    if not count:
        sys.exit("no `dt:` in the scene's simulation settings")
    return text


def serpens_trace(serpens, scene, duration, tmp, name, links=False):
    """Run `scene` in serpens with a CSV row at every step (with `links`, the links' states
    too: `--csv-links`); return the rows."""
    xml = os.path.join(tmp, name + ".xml")
    subprocess.run([serpens, "export-mjcf", scene, "-o", xml], check=True, stdout=subprocess.DEVNULL)
    model = mujoco.MjModel.from_xml_path(xml)
    rows = os.path.join(tmp, name + ".csv")
    cmd = [serpens, "run", scene, "--csv", rows, "--sample-hz", repr(1.0 / model.opt.timestep),
           "--no-rrd", "--quiet"] + (["--csv-links"] if links else [])
    if duration:
        cmd += ["--duration", str(duration)]
    subprocess.run(cmd, check=True)
    with open(rows) as f:
        table = list(csv.DictReader(f))
    return model, table


def joint_names(model):
    """The hinge joints (actuator order), as `(unit, k)`."""
    return [tuple(model.actuator(i).name.rsplit("_", 1)) for i in range(model.nu)]


def commands(model, table):
    """Per step n ≥ 1, MuJoCo's ctrl: u + (kv/kp)·u̇ per actuator."""
    names = joint_names(model)
    u = [[float(r["out.%s.%s" % n]) for n in names] for r in table]
    dt = model.opt.timestep
    gain = [-model.actuator_biasprm[i][2] / model.actuator_gainprm[i][0] for i in range(model.nu)]
    ctrl = []
    for n in range(1, len(u)):
        nxt = u[min(n + 1, len(u) - 1)]
        rate = [(a - b) / ((min(n + 1, len(u) - 1) - (n - 1)) * dt) for a, b in zip(nxt, u[n - 1])]
        ctrl.append([c + g * r for c, g, r in zip(u[n], gain, rate)])
    return u, ctrl


def metrics(times, com, heading, commanded, angles):
    """Speed (m/s), heading rate (°/s), travel angle (°) and worst tracking RMS (rad)
    over the steady window."""
    i0 = next(i for i, t in enumerate(times) if t >= STEADY_AFTER - 1e-9)
    window = times[-1] - times[i0]
    vx, vy = ((com[-1][k] - com[i0][k]) / window for k in range(2))
    travel = math.atan2(vy, vx) - heading[i0]
    rms = max(
        math.sqrt(statistics.fmean((u[k] - q[k]) ** 2 for u, q in zip(commanded[i0:], angles[i0:])))
        for k in range(len(angles[0]))
    )
    return {
        "speed": math.hypot(vx, vy),
        "heading_rate": math.degrees((heading[-1] - heading[i0]) / window),
        "travel_angle": math.degrees(math.atan2(math.sin(travel), math.cos(travel))),
        "tracking_rms": rms,
    }


def unwrap(previous, raw):
    return raw + round((previous - raw) / (2 * math.pi)) * 2 * math.pi


def serpens_metrics(model, table):
    names = joint_names(model)
    times = [float(r["t"]) for r in table]
    com = [(float(r["com.x"]), float(r["com.y"])) for r in table]
    heading = [float(r["heading"]) for r in table]
    u = [[float(r["out.%s.%s" % n]) for n in names] for r in table]
    q = [[float(r["joint.%s.%s.angle" % n]) for n in names] for r in table]
    return metrics(times, com, heading, u, q)


CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}

# MuJoCo's contacts are soft by design: a contact is a spring–damper of time constant
# `solref[0]` (default 0.02 s) whose impedance `solimp` (default 0.9–0.95) also lets a
# sticking contact creep. serpens' (rapier's) contacts are rigid velocity constraints. These
# settings take MuJoCo near its rigid limit (metrics move < 0.3 % from a time constant of
# 0.002 s to 0.001 s); MuJoCo clamps the time constant to at least 2 steps, so use them at
# dt/16 (0.26 ms).
RIGID = {"solref": (0.002, 1.0), "solimp": (0.99, 0.999, 0.001)}


def anisotropic_friction(xml):
    """The scene's anisotropic friction `(normal, tangential)`, from the export's comment, or None."""
    with open(xml) as f:
        match = re.search(r"anisotropic friction \(normal ([^,]+), tangential ([^)]+)\)", f.read())
    return (float(match.group(1)), float(match.group(2))) if match else None


class AnisotropicCone:
    """serpens' anisotropic friction inside MuJoCo's own contact solver. MuJoCo's elliptic cone
    takes a coefficient per tangent direction of a contact's frame (`contact.friction[0..2]`),
    but its box–plane collider orients that frame by the world axes, not by the geom (MJCF
    cannot say "along the link"). So each step is MuJoCo's `mj_step` cut open at the one
    place that matters: after collision detection, every contact of a link with the ground or
    an obstacle gets the frame `(n, e∥, e⊥)` — `e∥` the link's axis projected onto the
    contact plane, `e⊥ = n × e∥` — and the coefficients `(μ∥, μ⊥)` (each the smaller of the
    link's and the other geom's, as serpens combines them; `μ⊥` both ways when the axis
    points along the normal), and the constraints are built from those contacts. The cone is
    then the same as serpens': `‖(f∥/μ∥, f⊥/μ⊥)‖ ≤ fₙ`, with stiction, solved implicitly."""

    def __init__(self, model, coefficients):
        self.normal, self.tangential = coefficients
        self.links = {model.body("link%d" % i).id for i in range(model.nbody - 1)}
        self.model = model

    def step(self, data):
        """One `mj_step` with the links' contacts turned into the anisotropic cone (MuJoCo's
        `mj_step` is `mj_forward` then the integrator; `mj_forward` is the position stage,
        whose last parts — constraints, islands, projection — are redone here on the edited
        contacts, then the velocity, actuation, acceleration and constraint stages)."""
        model = self.model
        mujoco.mj_fwdPosition(model, data)
        if self.edit(data):
            mujoco.mj_makeConstraint(model, data)
            mujoco.mj_island(model, data)
            mujoco.mj_projectConstraint(model, data)
        mujoco.mj_forwardSkip(model, data, mujoco.mjtStage.mjSTAGE_POS, 0)
        if model.opt.integrator in (mujoco.mjtIntegrator.mjINT_IMPLICIT, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
            mujoco.mj_implicit(model, data)
        else:
            mujoco.mj_Euler(model, data)

    def edit(self, data):
        """Give every link contact its frame along the link and its two coefficients; whether
        any contact was edited."""
        model = self.model
        edited = False
        for i in range(data.ncon):
            contact = data.contact[i]
            b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
            if (b1 in self.links) == (b2 in self.links):
                continue
            link, other = (b1, contact.geom2) if b1 in self.links else (b2, contact.geom1)
            n = contact.frame[0:3].copy()
            axis = data.xmat[link].reshape(3, 3)[:, 0]
            along = axis - n * numpy.dot(axis, n)
            # The other geom's own coefficient in serpens (the export's user datum; −1: none).
            mu_other = float(model.geom_user[other][0]) if model.nuser_geom else -1.0
            if mu_other < 0.0:
                mu_other = math.inf
            mu_along, mu_across = min(self.tangential, mu_other), min(self.normal, mu_other)
            if numpy.linalg.norm(along) < 1e-3:
                # The axis along the normal: no direction in the plane, μ⊥ both ways.
                mu_along = mu_across
                seed = numpy.array([1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
                along = seed - n * numpy.dot(seed, n)
            e1 = along / numpy.linalg.norm(along)
            contact.frame[3:6] = e1
            contact.frame[6:9] = numpy.cross(n, e1)
            contact.friction[0] = mu_along
            contact.friction[1] = mu_across
            edited = True
        return edited


def serpens_state(model, data, row):
    """MuJoCo's state set to serpens' at a CSV row with the links' states (`--csv-links`): the
    head's pose and twist on the free joint (MuJoCo's free-joint angular velocity is in the
    body's frame), every hinge's angle and velocity; then `mj_forward`."""
    value = lambda column: float(row[column])
    data.qpos[0:3] = [value("link.0." + q) for q in ("x", "y", "z")]
    data.qpos[3:7] = [value("link.0." + q) for q in ("qw", "qx", "qy", "qz")]
    data.qvel[0:3] = [value("link.0." + q) for q in ("vx", "vy", "vz")]
    turn = numpy.zeros(9)
    mujoco.mju_quat2Mat(turn, data.qpos[3:7])
    data.qvel[3:6] = turn.reshape(3, 3).T @ [value("link.0." + q) for q in ("wx", "wy", "wz")]
    for unit, k in joint_names(model):
        joint = model.joint("%s_%s" % (unit, k)).id
        data.qpos[model.jnt_qposadr[joint]] = value("joint.%s.%s.angle" % (unit, k))
        data.qvel[model.jnt_dofadr[joint]] = value("joint.%s.%s.velocity" % (unit, k))
    mujoco.mj_forward(model, data)


def mujoco_replay(model, table, substeps=1, cone="pyramidal", anisotropic=None, rigid=False, start=0):
    """Replay the commands in MuJoCo (each held for `substeps` MuJoCo steps of dt/substeps,
    with its `cone` friction cone, with `anisotropic = (normal, tangential)` serpens'
    anisotropic cone in MuJoCo's contact solver, see `AnisotropicCone`, with `rigid`
    MuJoCo's contacts near their rigid limit, see `RIGID`, and from row `start` > 0 on from
    serpens' state at that row, see `serpens_state`); its metrics, and the wall time of each
    step (s)."""
    u, ctrl = commands(model, table)
    dt = model.opt.timestep
    model.opt.timestep = dt / substeps
    model.opt.cone = CONES[cone]
    soft = (model.geom_solref.copy(), model.geom_solimp.copy())
    if rigid:
        model.geom_solref[:] = RIGID["solref"]
        model.geom_solimp[:, :3] = RIGID["solimp"]
    cone_in_solver = AnisotropicCone(model, anisotropic) if anisotropic else None
    data = mujoco.MjData(model)
    links = [model.body("link%d" % i).id for i in range(model.nbody - 1)]
    qadr = [model.jnt_qposadr[model.joint("%s_%s" % n).id] for n in joint_names(model)]

    def state():
        c = [sum(data.xpos[b][k] for b in links) / len(links) for k in range(2)]
        head, tail = data.xpos[links[0]], data.xpos[links[-1]]
        return c, math.atan2(head[1] - tail[1], head[0] - tail[0]), [data.qpos[a] for a in qadr]

    if start:
        serpens_state(model, data, table[start])
    else:
        mujoco.mj_forward(model, data)
    c, h, q = state()
    times, com, heading, angles, walls = [start * dt], [c], [h], [q], []
    for n in range(start + 1, len(table)):
        data.ctrl[:] = ctrl[n - 1]
        for _ in range(substeps):
            began = time.perf_counter()
            if cone_in_solver:
                cone_in_solver.step(data)
            else:
                mujoco.mj_step(model, data)
            walls.append(time.perf_counter() - began)
        c, h, q = state()
        times.append(n * dt)
        com.append(c)
        heading.append(unwrap(heading[-1], h))
        angles.append(q)
    model.opt.timestep = dt
    model.geom_solref[:], model.geom_solimp[:] = soft
    return metrics(times, com, heading, u[start:], angles), walls


def mujoco_runs(a):
    """The MuJoCo replays `gaits` makes: (label, substeps, rigid contacts)."""
    substeps = [int(s) for s in a.mujoco_substeps.split(",")] if a.mujoco_substeps else []
    rigid = [int(s) for s in a.mujoco_rigid.split(",")] if a.mujoco_rigid else []
    return ([("mujoco", 1, False)] + [("mujoco_%d" % n, n, False) for n in substeps]
            + [("mujoco_rigid_%d" % n, n, True) for n in rigid])


def gaits(a):
    scenes = a.scenes or ["scenes/%s.ron" % p for p in PRESETS]
    # Each variant: (label, the scene text → the variant's text).
    variants = [(label, lambda text, fields=fields: with_body(text, fields))
                for label, fields in (v.split("=", 1) for v in a.variant)]
    variants += [("dt/%d" % n, lambda text, n=n: with_step_divided(text, n))
                 for n in ([int(s) for s in a.serpens_dt.split(",")] if a.serpens_dt else [])]
    replays = mujoco_runs(a)
    results = []
    links = a.mujoco_from is not None
    with tempfile.TemporaryDirectory() as tmp:
        for scene in scenes:
            name = os.path.splitext(os.path.basename(scene))[0]
            model, table = serpens_trace(a.serpens, scene, a.duration, tmp, name, links)
            entry = {"scene": name, "serpens": serpens_metrics(model, table)}
            anisotropic = anisotropic_friction(os.path.join(tmp, name + ".xml"))
            start = round(a.mujoco_from / model.opt.timestep) if links else 0
            for label, substeps, rigid in replays:
                entry[label], _ = mujoco_replay(model, table, substeps, a.mujoco_cone, anisotropic, rigid, start)
            for label, transform in variants:
                file = "%s_%s" % (name, label.replace("/", "_"))
                variant = os.path.join(tmp, file + ".ron")
                with open(scene) as f, open(variant, "w") as out:
                    out.write(transform(f.read()))
                # The variant lives in tmp: its relative paths must not matter (presets have none).
                m, t = serpens_trace(a.serpens, variant, a.duration, tmp, file)
                entry[label] = serpens_metrics(m, t)
            results.append(entry)
            print(render(entry, [v[0] for v in variants], replays), flush=True)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(["scene", "run", "speed_m_s", "heading_rate_deg_s", "travel_angle_deg", "tracking_rms_rad"])
            for entry in results:
                for run, m in entry.items():
                    if run != "scene":
                        out.writerow([entry["scene"], run, repr(m["speed"]), repr(m["heading_rate"]),
                                      repr(m["travel_angle"]), repr(m["tracking_rms"])])


def render(entry, variants, replays):
    def fmt(m):
        return "%6.1f mm/s %+7.2f °/s %+7.1f° rms %.3f" % (
            1e3 * m["speed"], m["heading_rate"], m["travel_angle"], m["tracking_rms"])
    lines = ["%s" % entry["scene"], "  %-16s " % "serpens" + fmt(entry["serpens"])]
    for label in variants:
        lines.append("  %-16s " % label + fmt(entry[label]))
    for label, substeps, rigid in replays:
        name = "MuJoCo" + (" rigid" if rigid else "") + (" ×%d" % substeps if substeps > 1 else "")
        lines.append("  %-16s " % name + fmt(entry[label]))
    s, m = entry["serpens"]["speed"], entry["mujoco"]["speed"]
    lines.append("  speed serpens / MuJoCo: %.3f" % (s / m if m > 0 else float("nan")))
    return "\n".join(lines)


def table(a):
    """The results of `gaits --csv FILE` as a Markdown table: a row per scene, a column per
    run in the order run (speed in mm/s and heading rate in °/s), and the ratio of serpens'
    speed to each MuJoCo replay at a divided step (the converged references)."""
    rows = {}
    with open(a.csv) as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["scene"], {})[r["run"]] = (1e3 * float(r["speed_m_s"]), float(r["heading_rate_deg_s"]))
    runs = list(next(iter(rows.values())))
    names = {"serpens": "serpens", "mujoco": "MuJoCo"}

    def heading(run):
        if run in names:
            return names[run]
        match = re.fullmatch(r"mujoco(_rigid)?_(\d+)", run)
        return ("MuJoCo%s dt/%s" % (" rigid" if match.group(1) else "", match.group(2))) if match else run
    references = [r for r in runs if re.fullmatch(r"mujoco(_rigid)?_\d+", r)]
    print("| scene | " + " | ".join(heading(r) for r in runs)
          + "".join(" | serpens / %s" % heading(r) for r in references) + " |")
    print("|---" * (len(runs) + len(references) + 1) + "|")
    for scene, results in rows.items():
        cells = ["%.1f mm/s, %+.2f °/s" % results[r] for r in runs]
        cells += ["%.3f" % (results["serpens"][0] / results[r][0]) for r in references]
        print("| %s | %s |" % (scene.replace("_", " "), " | ".join(cells)))


def pin(cpu):
    """Run this process, and the serpens processes it starts, on `cpu` ('last', a number or 'all')."""
    if cpu == "all":
        return "not pinned"
    allowed = sorted(os.sched_getaffinity(0))
    chosen = allowed[-1] if cpu == "last" else int(cpu)
    if chosen not in allowed:
        sys.exit("--cpu %s: this process may run on CPUs %s" % (cpu, allowed))
    os.sched_setaffinity(0, {chosen})
    return "both on CPU %d" % chosen


def timing(a):
    placement = pin(a.cpu)
    with tempfile.TemporaryDirectory() as tmp:
        model, table = serpens_trace(a.serpens, a.scene, a.duration, tmp, "timed")
        steps = len(table) - 1
        cmd = [a.serpens, "run", a.scene, "--timing", "--no-rrd", "--quiet"]
        if a.duration:
            cmd += ["--duration", str(a.duration)]
        print("scene %s, %d steps of %.6f s; %d alternating pairs, %s"
              % (a.scene, steps, model.opt.timestep, a.pairs, placement))
        print("%4s %14s %14s %8s" % ("pair", "serpens µs", "mj_step µs", "ratio"))
        ratios, ours, theirs = [], [], []
        for pair in range(a.pairs):
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            match = re.search(r"timing: ([0-9.]+) us/step", out)
            if not match:
                sys.exit("no timing line in serpens' output:\n" + out)
            s = float(match.group(1))
            _, walls = mujoco_replay(model, table)
            m = 1e6 * sum(walls) / len(walls)
            ours.append(s)
            theirs.append(m)
            ratios.append(m / s)
            print("%4d %14.2f %14.2f %8.3f" % (pair + 1, s, m, m / s), flush=True)
        print("median: serpens %.2f µs/step (%.0f× real time), mj_step %.2f µs/step, ratio %.3f (min %.3f, max %.3f)"
              % (statistics.median(ours), model.opt.timestep * 1e6 / statistics.median(ours),
                 statistics.median(theirs), statistics.median(ratios), min(ratios), max(ratios)))
        # Noise on a shared machine only ever adds time: the fastest of each is the steadier figure.
        print("fastest: serpens %.2f µs/step, mj_step %.2f µs/step, ratio %.3f"
              % (min(ours), min(theirs), min(theirs) / min(ours)))


def callgrind_count(cmd, function):
    """Instructions executed inside `function` (and what it calls) by `cmd`."""
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(["valgrind", "--tool=callgrind", "--toggle-collect=" + function,
                              "--callgrind-out-file=" + os.path.join(tmp, "out")] + cmd,
                             check=True, capture_output=True, text=True)
    match = re.search(r"Collected : (\d+)", out.stderr)
    if not match:
        sys.exit("no callgrind total in:\n" + out.stderr)
    return int(match.group(1))


def instructions(a):
    with tempfile.TemporaryDirectory() as tmp:
        model, table = serpens_trace(a.serpens, a.scene, 4.0, tmp, "counted")
        xml, rows = os.path.join(tmp, "counted.xml"), os.path.join(tmp, "counted.csv")
        dt = model.opt.timestep
        steps = [round(d / dt) for d in (1.0, 4.0)]
        ours = [callgrind_count([a.serpens, "run", a.scene, "--no-rrd", "--quiet", "--duration", str(d)],
                                "*Simulation::step") for d in (1.0, 4.0)]
        theirs = [callgrind_count([sys.executable, os.path.abspath(__file__), "replay", xml, rows, str(n)],
                                  "mj_step") for n in steps]
    per = lambda counts: (counts[1] - counts[0]) / (steps[1] - steps[0])
    s, m = per(ours), per(theirs)
    print("scene %s, steps %d..%d of %.6f s" % (a.scene, steps[0], steps[1], dt))
    print("instructions per step: serpens %.1f k (whole step), mj_step %.1f k; ratio %.3f"
          % (s / 1e3, m / 1e3, m / s))


def replay(a):
    """Replay the first `steps` commands of a serpens trace (for `instructions`)."""
    model = mujoco.MjModel.from_xml_path(a.xml)
    with open(a.rows) as f:
        _, ctrl = commands(model, list(csv.DictReader(f)))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for command in ctrl[:a.steps]:
        data.ctrl[:] = command
        mujoco.mj_step(model, data)


def selfcheck(a):
    """The replay's own checks (run by `tests/mujoco_crosscheck.rs`): the cut-open step of
    `AnisotropicCone` with its contacts left alone is `mj_step` bit for bit, and one link
    with the cone, launched along and across its axis at two headings, decelerates at
    `μ∥g` and `μ⊥g` (within 2 %, MuJoCo's rigid-limit creep) with less than 0.5 % of its speed
    across the launch (in the ground plane)."""
    with tempfile.TemporaryDirectory() as tmp:
        model, table = serpens_trace(a.serpens, "scenes/sidewinding.ron", 1.0, tmp, "selfcheck")
        _, ctrl = commands(model, table)
        model.opt.cone = CONES["elliptic"]
        final = []
        for cut_open in (False, True):
            data = mujoco.MjData(model)
            cone = AnisotropicCone(model, (0.6, 0.1))
            cone.edit = lambda data: False
            for command in ctrl:
                data.ctrl[:] = command
                cone.step(data) if cut_open else mujoco.mj_step(model, data)
            final.append(numpy.concatenate([data.qpos, data.qvel]))
        if not numpy.array_equal(*final):
            sys.exit("the cut-open step differs from mj_step by %g" % numpy.abs(final[0] - final[1]).max())
    link = """<mujoco><option timestep="0.00026" cone="elliptic"/><size nuser_geom="1"/>
      <worldbody><geom type="plane" size="5 5 .1" priority="1" user="-1"/>
      <body name="link0" pos="0 0 0.025"><freejoint/><geom type="box" size="0.035 0.025 0.025" mass="0.15"/>
      </body></worldbody></mujoco>"""
    for heading in (0.0, 0.7):
        for across, mu in ((0.0, 0.1), (math.pi / 2, 0.4)):
            model = mujoco.MjModel.from_xml_string(link)
            model.geom_solref[:] = RIGID["solref"]
            model.geom_solimp[:, :3] = RIGID["solimp"]
            cone = AnisotropicCone(model, (0.4, 0.1))
            data = mujoco.MjData(model)
            data.qpos[3:7] = [math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2)]
            for _ in range(400):
                cone.step(data)
            launch = numpy.array([math.cos(heading + across), math.sin(heading + across), 0.0])
            data.qvel[0:3] = launch
            for _ in range(400):
                cone.step(data)
            v = data.qvel[0:3] * [1.0, 1.0, 0.0]
            deceleration = (1.0 - numpy.dot(v, launch)) / (400 * model.opt.timestep)
            sideways = numpy.linalg.norm(v - launch * numpy.dot(v, launch))
            print("heading %.1f, %s: deceleration %.4f g (μ %.1f), %.5f m/s sideways" % (
                heading, "across" if across else "along", deceleration / 9.81, mu, sideways))
            if abs(deceleration / (mu * 9.81) - 1.0) > 0.02 or sideways > 0.005:
                sys.exit("the anisotropic cone in MuJoCo is not the one stated")
    print("selfcheck ok")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--serpens", default=os.path.join(
        os.environ.get("CARGO_TARGET_DIR", "target"), "release", "serpens"))
    sub = p.add_subparsers(dest="mode", required=True)
    g = sub.add_parser("gaits", help="gait metrics of serpens and of MuJoCo's replay")
    g.add_argument("scenes", nargs="*")
    g.add_argument("--duration", type=float)
    g.add_argument("--variant", action="append", default=[], metavar="LABEL=FIELDS",
                   help="also run serpens with these body fields, e.g. 'substeps2=solver_iterations: 2,'")
    g.add_argument("--serpens-dt", help="also run serpens at dt/N, e.g. 2,4")
    g.add_argument("--mujoco-substeps", help="also replay in MuJoCo at dt/N, e.g. 4,16")
    g.add_argument("--mujoco-rigid", help="also replay in MuJoCo at dt/N with rigid contacts (RIGID), e.g. 16")
    g.add_argument("--mujoco-from", type=float, metavar="T",
                   help="start every MuJoCo replay from serpens' state at T s (its links' poses and "
                        "velocities, its joints'), not from rest; the metrics' window from max(T, 2 s)")
    g.add_argument("--mujoco-cone", choices=sorted(CONES), default="pyramidal",
                   help="MuJoCo's friction cone (its default: pyramidal; elliptic is Coulomb's disc)")
    g.add_argument("--csv", help="write the results to this file, one row per scene and run")
    t = sub.add_parser("timing", help="µs per step, alternating pairs")
    t.add_argument("scene", nargs="?", default="scenes/sidewinding.ron")
    t.add_argument("--duration", type=float)
    t.add_argument("--pairs", type=int, default=8)
    t.add_argument("--cpu", default="last",
                   help="the CPU both engines run on: a number, 'last' (default) or 'all' (not pinned)")
    i = sub.add_parser("instructions", help="instructions per step (callgrind), steady steps 1 s to 4 s")
    i.add_argument("scene", nargs="?", default="scenes/sidewinding.ron")
    m = sub.add_parser("table", help="a `gaits --csv` file as a Markdown table")
    m.add_argument("csv")
    sub.add_parser("selfcheck", help="check the replay's cut-open step and anisotropic cone")
    r = sub.add_parser("replay")  # internal: what `instructions` counts in MuJoCo
    r.add_argument("xml")
    r.add_argument("rows")
    r.add_argument("steps", type=int)
    a = p.parse_args()
    {"gaits": gaits, "timing": timing, "instructions": instructions, "replay": replay, "selfcheck": selfcheck,
     "table": table}[a.mode](a)


if __name__ == "__main__":
    sys.exit(main())
