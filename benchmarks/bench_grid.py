"""Benchmark: `check` (both engines), `report` and `synth --no-minimise` over a grid of synthetic vehicles,
with the import floor (`python -c "import z3, lark, networkx"`) measured in the same run, and a log-scale plot.

Run:  nice -n 10 .venv/bin/python benchmarks/bench_grid.py [--quick] [--repeats 3] [--limit 60]
          [--budget 1500] [--neurons 11,30,100,300,1000] [--windows 4,8,16,32] [--sectors 3,5,8]
          [--save grid.json] [--plot grid.png]
      .venv/bin/python benchmarks/bench_grid.py --replot grid.json --plot grid.png

Each cell (N neurons, window W, S sectors, L levels = 3, or fewer where 3 ** S > 4,096) is a spec
directory from benchmarks/generate.py (seed 1, no recurrent synapses unless --recurrent); cells
outside the spec limits (S > W) are left out.  Per cell, each command is a whole process:

* ``check SPEC --json --engine smt`` and ``--engine enumerate`` (every kind; the synthetic specs have
  no simulated motions, so this is the solver work);
* ``report SPEC -o DIR``;
* ``synth SPEC --no-minimise -o FILE`` on the same vehicle with its table published exactly (so a
  circuit exists), only for N <= --synth-neurons and S in --synth-sectors (synth is slow).

Printed: median wall and CPU seconds (CPU of the child process) of the runs, x floor (CPU), the peak
resident memory of the child (largest over the runs), the exit code and obligation counts.  ``--up`` runs
the cells one size up (issue 30): N = 3000 and 10000 at W = 4, N = 1000 at W = 8 and 16; a cell outside
verifier/limits.py is marked ``outside limits`` (N = 10000 was, before issue 30 raised the neuron and source-size
limits and bounded the tokens instead).
A run past --limit seconds is killed and marked ``timeout``; a command
that timed out at a cell is not run at the cells that are larger in N or W (same S), marked
``skipped``.  A command whose first run takes more than --repeat-below seconds is not repeated (its
run count says so).  Cells are run from the smallest N x W up, those of the smallest S (the plotted
ones) first; once --budget seconds have passed the remaining cells are marked ``not run``.  The
floor is run before every cell; its median over the whole run is the floor.  Children get an
address-space limit of --memory-gib GiB.

No unit test times anything; this prints figures and saves a plot (log-log, smallest S of the grid):
per command, CPU time vs N with one line per W, and vs W with one line per N.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from generate import Shape, default_levels, generate  # noqa: E402

from verifier.errors import SpecError  # noqa: E402

COMMANDS = ("check smt", "check enumerate", "report", "synth")
FLOOR = "floor"
FLOOR_CODE = "import z3, lark, networkx"


@dataclass
class Result:
    """The runs of one command at one cell."""

    neurons: int
    window: int
    sectors: int
    levels: int
    command: str
    walls: list[float] = field(default_factory=list)
    cpus: list[float] = field(default_factory=list)
    outcome: str = ""
    state: str = "done"  # done | timeout | skipped | not run | outside limits
    peaks: list[float] = field(default_factory=list)
    """Peak resident memory of each run (MiB, the child's own maximum RSS)."""

    def wall(self) -> float | None:
        return statistics.median(self.walls) if self.walls and self.state == "done" else None

    def cpu(self) -> float | None:
        return statistics.median(self.cpus) if self.cpus and self.state == "done" else None

    def peak(self) -> float | None:
        return max(self.peaks) if self.peaks and self.state == "done" else None


def _limit_memory(gib: float) -> None:
    limit = int(gib * 2 ** 30)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def timed(command: list[str], cwd: Path, limit: float, memory_gib: float) -> tuple[float, float, int | None, str, float]:
    """Wall seconds, CPU seconds, exit code (None: killed at ``limit``), stdout and peak resident memory (MiB) of
    one run (CPU and memory from the child's own resource usage, ``wait4``)."""
    started = time.perf_counter()
    with tempfile.TemporaryFile("w+") as sink:
        child = subprocess.Popen(command, cwd=cwd, stdout=sink, stderr=subprocess.DEVNULL, text=True,
                                 preexec_fn=lambda: _limit_memory(memory_gib))
        code: int | None = None
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.perf_counter() - started > limit:
                child.kill()
                _, status, usage = os.wait4(child.pid, 0)
                break
            time.sleep(0.005)
        child.returncode = code if code is not None else -9  # reaped here: Popen must not wait for it again
        wall = time.perf_counter() - started
        sink.seek(0)
        out = sink.read()
    return wall, usage.ru_utime + usage.ru_stime, code, out, usage.ru_maxrss / 1024


def outcome_of(command: str, code: int, out: str) -> str:
    if command.startswith("check") and out.startswith("{"):
        summary = json.loads(out)["summary"]
        return f"exit {code}: {summary['proved']}p {summary['violated']}v {summary['unknown']}u"
    if command == "report":
        tail = [line for line in out.split("\n") if "proved," in line]
        if tail:
            counts = [int(word) for word in tail[0].split(":")[-1].replace(",", " ").split() if word.isdigit()]
            if len(counts) == 3:
                return f"exit {code}: {counts[0]}p {counts[1]}v {counts[2]}u"
    if command == "synth":
        first = out.split("\n", 1)[0]
        return f"exit {code}: " + first.removeprefix("synthesis: ").split(" (")[0]
    return f"exit {code}"


def cells_of(args: argparse.Namespace) -> list[Shape]:
    shapes = []
    pairs = args.cells or [(n, w) for n in args.neurons for w in args.windows]
    for n, w in pairs:
        for s in args.sectors:
            shape = Shape(neurons=n, window=w, sectors=s, levels=default_levels(s), recurrent=args.recurrent,
                          seed=args.seed)
            if not shape.problems():
                shapes.append(shape)
    return sorted(shapes, key=lambda c: (c.sectors != min(args.sectors), c.neurons * c.window, c.neurons, c.sectors))


def command_line(name: str, spec: Path, work: Path) -> list[str]:
    python = [sys.executable, "-m", "verifier"]
    if name.startswith("check"):
        return [*python, "check", str(spec), "--json", "--engine", name.split()[1]]
    if name == "report":
        return [*python, "report", str(spec), "-o", str(work / "report")]
    return [*python, "synth", str(spec), "--no-minimise", "-o", str(work / "synth.bvm")]


def blocked(result: Result, timed_out: list[Result]) -> bool:
    """A smaller-or-equal cell (in N and W, same S) already timed out for this command."""
    return any(t.command == result.command and t.sectors == result.sectors and t.neurons <= result.neurons
               and t.window <= result.window for t in timed_out)


def run_grid(args: argparse.Namespace) -> tuple[list[Result], list[float]]:
    python = sys.executable
    results: list[Result] = []
    floors: list[float] = []
    timed_out: list[Result] = []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for shape in cells_of(args):
            names = [c for c in args.commands
                     if c != "synth" or (shape.neurons <= args.synth_neurons and shape.sectors in args.synth_sectors)]
            row = [Result(shape.neurons, shape.window, shape.sectors, shape.levels, c) for c in names]
            results.extend(row)
            if time.perf_counter() - started > args.budget:
                for r in row:
                    r.state = "not run"
                continue
            work = Path(tmp) / f"N{shape.neurons}-W{shape.window}-S{shape.sectors}"
            try:
                spec = generate(work / "vehicle", shape)
                exact = generate(work / "exact", Shape(**{**asdict(shape), "exact": True}))
            except SpecError as error:  # e.g. more neurons or source bytes than verifier/limits.py allows
                for r in row:
                    r.state, r.outcome = "outside limits", str(error).split("\n")[0]
                print(f"  {shape.label():<22} outside the language's limits: {str(error).splitlines()[0]}",
                      file=sys.stderr, flush=True)
                continue
            for _ in range(args.repeats):
                floors.append(timed([python, "-c", FLOOR_CODE], ROOT, args.limit, args.memory_gib)[1])
            for r in row:
                if blocked(r, timed_out):
                    r.state = "skipped"
                    continue
                command = command_line(r.command, exact if r.command == "synth" else spec, work)
                for k in range(args.repeats):
                    wall, cpu, code, out, peak = timed(command, ROOT, args.limit, args.memory_gib)
                    r.peaks.append(peak)
                    if code is None:
                        r.state, r.outcome = "timeout", f"timeout > {args.limit:g} s"
                        timed_out.append(r)
                        break
                    r.walls.append(wall)
                    r.cpus.append(cpu)
                    r.outcome = outcome_of(r.command, code, out)
                    if k == 0 and wall > args.repeat_below:
                        break
                print(f"  {shape.label():<22} {r.command:<16} {r.state:<8} "
                      + (f"{statistics.median(r.cpus):8.2f} s cpu  {max(r.peaks):7.0f} MiB  " if r.cpus else "")
                      + r.outcome, file=sys.stderr, flush=True)
    return results, floors


def print_table(results: list[Result], floors: list[float], header: str) -> None:
    floor = statistics.median(floors)
    print(header)
    print(f"floor (python -c '{FLOOR_CODE}'): CPU median {floor:.3f} s over {len(floors)} runs")
    print(f"{'N':>5} {'W':>3} {'S':>2} {'L':>2}  {'command':<16} {'runs':>4} {'wall s':>8} {'cpu s':>8} "
          f"{'x floor':>8} {'peak MiB':>8}   outcome")
    for r in results:
        if r.state == "not run":
            continue
        wall, cpu, peak = r.wall(), r.cpu(), r.peak()
        figures = (f"{wall:>8.2f} {cpu:>8.2f} {cpu / floor:>8.1f} {peak or 0:>8.0f}"
                   if wall is not None and cpu is not None else f"{'-':>8} {'-':>8} {'-':>8} {'-':>8}")
        print(f"{r.neurons:>5} {r.window:>3} {r.sectors:>2} {r.levels:>2}  {r.command:<16} {len(r.cpus):>4} "
              f"{figures}   {r.outcome if r.state in ('done', 'timeout', 'outside limits') else r.state}")
    left = sorted({(r.neurons, r.window, r.sectors) for r in results if r.state == "not run"})
    if left:
        print(f"not run (past --budget): {len(left)} cells: " + ", ".join(f"N={n} W={w} S={s}" for n, w, s in left))
    print()
    commands = [c for c in COMMANDS if any(r.command == c for r in results)]
    print("CPU seconds (median; T = timeout, s = skipped after a smaller cell timed out, - = not run, "
          "u = some obligation unknown)")
    print(f"{'N':>5} {'W':>3} {'S':>2}  {'floor':>7} " + " ".join(f"{c:>16}" for c in commands))
    cells = sorted({(r.neurons, r.window, r.sectors) for r in results if r.state != "not run"})
    for n, w, s in cells:
        line = f"{n:>5} {w:>3} {s:>2}  {floor:>7.3f} "
        for c in commands:
            match = [r for r in results if (r.neurons, r.window, r.sectors, r.command) == (n, w, s, c)]
            if not match:
                line += f"{'':>16} "
                continue
            r = match[0]
            cpu = r.cpu()
            mark = {"timeout": "T", "skipped": "s", "not run": "-", "outside limits": "L"}.get(r.state, "")
            if cpu is not None:
                mark = f"{cpu:.2f}" + (" u" if r.outcome.endswith("u") and not r.outcome.endswith(" 0u") else "")
            line += f"{mark:>16} "
        print(line.rstrip())


def _series(ax, points: list[tuple[int, Result]], colour: str, label: str, limit: float) -> None:  # type: ignore[no-untyped-def]
    """One line: finished runs joined, unknown verdicts ringed, timeouts as crosses at the limit."""
    done = [(x, r.cpu()) for x, r in points if r.cpu() is not None]
    if done:
        ax.plot([x for x, _ in done], [c for _, c in done], "-o", color=colour, label=label, markersize=5)
    rings = [(x, r.cpu()) for x, r in points if r.cpu() is not None and _has_unknown(r)]
    if rings:
        ax.plot([x for x, _ in rings], [c for _, c in rings], "o", markersize=12, markerfacecolor="none",
                markeredgecolor=colour, markeredgewidth=1.5)
    crosses = [x for x, r in points if r.state == "timeout"]
    if crosses:
        if not done:
            ax.plot([], [], "-o", color=colour, label=label, markersize=5)
        ax.plot(crosses, [limit] * len(crosses), "x", color=colour, markersize=11, markeredgewidth=2.5)


def _has_unknown(r: Result) -> bool:
    return r.command != "synth" and r.outcome.endswith("u") and not r.outcome.endswith(" 0u") or (
        r.command == "synth" and "unknown" in r.outcome)


def plot(results: list[Result], floors: list[float], limit: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter

    floor = statistics.median(floors)
    sectors = min(r.sectors for r in results)
    mine = [r for r in results if r.sectors == sectors]
    windows = sorted({r.window for r in mine})
    neurons = sorted({r.neurons for r in mine})
    palette = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#a6761d")
    commands = [c for c in COMMANDS if any(r.command == c for r in mine)]
    figure, axes = plt.subplots(2, len(commands), figsize=(4.0 * len(commands), 8.0), sharey=True, squeeze=False)
    for column, command in enumerate(commands):
        top, bottom = axes[0][column], axes[1][column]
        rows = [r for r in mine if r.command == command]
        single = len(neurons) > 1 and len({r.neurons for r in rows}) == 1  # synth: small N only
        for k, w in enumerate(windows):
            points = sorted(((r.neurons, r) for r in rows if r.window == w), key=lambda p: p[0])
            if points and not single:
                _series(top, points, palette[k % len(palette)], f"W={w}", limit)
        for k, n in enumerate(neurons):
            points = sorted(((r.window, r) for r in rows if r.neurons == n), key=lambda p: p[0])
            if points:
                _series(bottom, points, palette[k % len(palette)], f"N={n}", limit)
        title = "synth --no-minimise" if command == "synth" else command
        top.set_title(f"{title}: vs N", fontsize=11)
        bottom.set_title(f"{title}: vs W", fontsize=11)
        panels = [(top, neurons, "neurons N (log)"), (bottom, windows, "window W (log)")]
        if single:
            top.set_axis_off()
            top.text(0.5, 0.5, f"{title}\nrun at N = {rows[0].neurons} only\n(see below)", ha="center",
                     va="center", fontsize=11, transform=top.transAxes)
            panels = panels[1:]
        for ax, ticks, name in panels:
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.xaxis.set_major_locator(FixedLocator(ticks))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_locator(NullLocator())
            ax.set_xlim(ticks[0] / 1.3, ticks[-1] * 1.3)
            ax.set_xlabel(name)
            ax.axhline(floor, color="grey", linestyle="--", linewidth=1)
            ax.text(0.02, floor * 1.15, f"import floor {floor:.2f} s", transform=ax.get_yaxis_transform(),
                    color="grey", fontsize=8)
            ax.axhline(limit, color="black", linestyle=":", linewidth=1)
            ax.text(0.02, limit * 1.12, f"limit {limit:g} s (x: timeout)", transform=ax.get_yaxis_transform(),
                    fontsize=8)
            ax.grid(True, which="major", alpha=0.3)
        if command == "check enumerate":
            for ax in (top, bottom):
                ax.text(0.98, 0.97, "ringed: gives up (unknown)\nabove 10^6 windows", transform=ax.transAxes,
                        ha="right", va="top", fontsize=8)
    axes[0][0].set_ylim(floor / 2, limit * 2.5)
    for row in axes:
        row[0].set_ylabel("CPU seconds, median of runs (log)")
    figure.suptitle(f"bvverify on synthetic vehicles (S={sectors} sectors, {mine[0].levels} levels): CPU time vs size, log-log; "
                    "ringed: some verdict unknown; x: killed at the limit", fontsize=11)
    figure.tight_layout(rect=(0, 0, 0.91, 1))
    for row, what in zip(axes, ("window", "neurons")):
        best = max(row, key=lambda ax: len(ax.get_legend_handles_labels()[1]))
        handles, labels = best.get_legend_handles_labels()
        box = row[-1].get_position()
        figure.legend(handles, labels, loc="center left", bbox_to_anchor=(0.915, (box.y0 + box.y1) / 2),
                      fontsize=9, title=what, title_fontsize=9, frameon=False)
    figure.savefig(path, dpi=100)
    plt.close(figure)


def main() -> int:
    def numbers(text: str) -> list[int]:
        return [int(x) for x in text.split(",") if x]

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="a small subset: N 11,100,1000; W 4,16; S 3; 1 repeat; 30 s limit")
    parser.add_argument("--neurons", type=numbers, default=[11, 30, 100, 300, 1000])
    parser.add_argument("--cells", type=lambda t: [tuple(int(x) for x in c.split(":")) for c in t.split(",") if c],
                        help="N:W,N:W,...: exactly these cells (at each --sectors) instead of --neurons x --windows")
    parser.add_argument("--up", action="store_true",
                        help="the grid one size up (issue 30): N 3000 and 10000 at W 4, N 1000 at W 8 and 16; S 3")
    parser.add_argument("--windows", type=numbers, default=[4, 8, 16, 32])
    parser.add_argument("--sectors", type=numbers, default=[3, 5, 8])
    parser.add_argument("--commands", type=lambda t: t.split(","), default=list(COMMANDS),
                        help="comma-separated, of: " + ", ".join(COMMANDS))
    parser.add_argument("--recurrent", action="store_true")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--repeat-below", type=float, default=10.0, help="repeat only runs faster than this (s)")
    parser.add_argument("--limit", type=float, default=60.0, help="per-run time limit (s)")
    parser.add_argument("--budget", type=float, default=1500.0, help="start no cell after this many seconds")
    parser.add_argument("--synth-neurons", type=int, default=11, help="run synth only up to this N")
    parser.add_argument("--synth-sectors", type=numbers, default=[3], help="run synth only at these S")
    parser.add_argument("--memory-gib", type=float, default=4.0)
    parser.add_argument("--save", help="write the raw results as JSON")
    parser.add_argument("--plot", default="bench_grid.png", help="where to save the PNG")
    parser.add_argument("--replot", metavar="JSON", help="plot and print saved results instead of running")
    args = parser.parse_args()
    if args.up:
        args.cells, args.sectors = [(3000, 4), (10000, 4), (1000, 8), (1000, 16)], [3]
    if args.quick:
        args.neurons, args.windows, args.sectors, args.repeats, args.limit = [11, 100, 1000], [4, 16], [3], 1, 30.0
    unknown = set(args.commands) - set(COMMANDS)
    if unknown:
        parser.error(f"--commands: unknown {', '.join(sorted(unknown))}")
    if args.replot:
        saved = json.loads(Path(args.replot).read_text("utf-8"))
        results = [Result(**r) for r in saved["results"]]
        floors, header, limit = saved["floors"], saved["header"], saved["limit"]
    else:
        header = (f"bench_grid: {' '.join(sys.argv[1:]) or '(defaults)'}; repeats {args.repeats}, limit "
                  f"{args.limit:g} s, seed {args.seed}" + (", recurrent" if args.recurrent else ""))
        results, floors = run_grid(args)
        limit = args.limit
        if args.save:
            Path(args.save).write_text(json.dumps({"header": header, "limit": limit, "floors": floors,
                                                   "results": [asdict(r) for r in results]}, indent=1), "utf-8")
    print_table(results, floors, header)
    plot(results, floors, limit, Path(args.plot))
    print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
