"""Figures of spec/opportunist_follower.spec for benchmarks/results/follower_spec.md.

    nice -n 5 .venv/bin/python benchmarks/follower_spec_figures.py

* per figure motion and written motion: the spec's closed loop (``simulate_closed_loop``, the follower body,
  tick 0.25 s) per geometric episode (``follower_design.episode_figures``: ticks per action, share in view,
  mean retreat and following speeds), and the same for ``Design``'s own closed loop;
* the tick-by-tick comparison: ticks on which the spec's action differs from the compiled reference
  (``CircuitDesign``), and from ``Design`` fed the same readings (with its own memory);
* Fig. 6 under the other starting phases of Design's hold and pace bits.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

import follower_design as fd  # noqa: E402
from compile_follower import CircuitDesign, sweep_action  # noqa: E402

from verifier import api  # noqa: E402
from verifier.sim.mate import load_mate, parse_mate  # noqa: E402
from verifier.sim.run import Controller, simulate_closed_loop  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402


def main() -> None:
    vehicle = api.load(ROOT / "spec" / "opportunist_follower.spec")
    body = load_body(ROOT / "models" / "vehicles" / "follower.vehicle")
    _, ext = fd.candidate(body)
    assert vehicle.stimulus is not None
    rates = vehicle.stimulus.rates
    mates = [load_mate(ROOT / "models" / "mates" / f"{m}.mate") for m in ("suspicious", "following", "wandering")]
    mates += [parse_mate(text, name) for name, text in fd.WRITTEN.items()]
    total = wrong = differ = swept = 0
    for mate in mates:
        trajectory = simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick,
                                          controller=Controller(vehicle))
        reference, design = CircuitDesign(), fd.Design()
        mismatch = other = 0
        for tick in trajectory.ticks:
            c = tick.context
            assert c is not None
            reading = fd.Reading(tick.track, None if c.rate is None else rates.index(c.rate), c.left, c.right)
            mismatch += tick.action != reference.decide(reading)
            other += tick.action != design.decide(reading)
            swept += sweep_action(tick.track) is not None
        total, wrong, differ = total + len(trajectory.ticks), wrong + mismatch, differ + other
        print(f"{mate.name}: {len(trajectory.ticks)} ticks; spec vs CircuitDesign {mismatch} differ; "
              f"spec vs Design on the same readings {other} differ")
        for line in fd.episode_figures(trajectory, mate, body):
            print("    spec   " + line)
        for line in fd.episode_figures(fd.simulate(fd.Design(), mate, body, ext, vehicle), mate, body):
            print("    Design " + line)
    print(f"all: {total} ticks, {wrong} differ from CircuitDesign, {differ} from Design, {swept} sweep windows")
    following = load_mate(ROOT / "models" / "mates" / "following.mate")
    for hold in (False, True):
        for pace in (False, True):
            design = fd.Design()
            design.reset = lambda d=design, h=hold, p=pace: (fd.Design.reset(d), setattr(d, "hold", h),  # type: ignore[method-assign]
                                                                  setattr(d, "pace", p))
            lines = fd.episode_figures(fd.simulate(design, following, body, ext, vehicle), following, body)
            print(f"Fig. 6, Design with hold={hold} pace={pace} at the start: " + " | ".join(lines))


if __name__ == "__main__":
    main()
