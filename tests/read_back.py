"""A recording read back by name with the Rerun SDK's own reader.

    python3 tests/read_back.py RUN.rrd RUN.csv

For every joint command series of the recording (`cpg/out/U`, one series per
joint named `U.k`), the CSV of the same run has the column `out.U.k`: the
values must be the same, sample by sample, at the same `sim_time`. Exit 0 and
a line per unit when they are; exit 1 with what differs otherwise. Needs
`rerun-sdk[datafusion]` (the reader builds a DataFusion frame).
"""

import csv
import sys

import rerun.experimental as rrx


def series_by_name(rrd):
    """{series name: (sim_time in s, values)} of every `cpg/out/U` entity."""
    store = rrx.RrdReader(rrd).stream().collect()
    names = store.reader(index=None, contents="/cpg/out/**").to_arrow_table().to_pylist()[0]
    table = store.reader(index="sim_time", contents="/cpg/out/**").to_arrow_table()
    times = [t.total_seconds() for t in table.column("sim_time").to_pylist()]
    series = {}
    for column in table.column_names:
        if not column.endswith(":Scalars:scalars"):
            continue
        entity = column.removesuffix(":Scalars:scalars")
        rows = table.column(column).to_pylist()
        for i, name in enumerate(names[f"{entity}:SeriesLines:names"]):
            kept = [(t, row[i]) for t, row in zip(times, rows) if row is not None]
            series[name] = ([t for t, _ in kept], [v for _, v in kept])
    return series


def main(rrd, run_csv):
    with open(run_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    csv_times = [float(r["t"]) for r in rows]
    series = series_by_name(rrd)
    commands = sorted(c for c in rows[0] if c.startswith("out."))
    problems = []
    for column in commands:
        name = column.removeprefix("out.")
        if name not in series:
            problems.append(f"{column}: no series `{name}` in the recording")
            continue
        times, values = series[name]
        expected = [float(r[column]) for r in rows]
        if len(values) != len(expected) or any(abs(a - b) > 1e-9 for a, b in zip(times, csv_times)):
            problems.append(f"{name}: {len(values)} samples at other times than the CSV's {len(expected)}")
        elif any(a != b for a, b in zip(values, expected)):
            worst = max(abs(a - b) for a, b in zip(values, expected))
            problems.append(f"{name}: values differ from the CSV's (worst {worst:.3g} rad)")
    if problems:
        print("\n".join(problems))
        return 1
    units = sorted({c.split(".")[1] for c in commands})
    for unit in units:
        joints = [c for c in commands if c.split(".")[1] == unit]
        print(f"{unit}: {len(joints)} command series, {len(rows)} samples each, equal to the CSV's")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
