"""spec/opportunist_follower.spec: the follower design compiled into a spiking circuit.

Equivalence: on the three figure motions, the six written motions below and 24 motions drawn from the
contracts' own distributions, the spec's closed loop (``simulate_closed_loop`` with ``Controller`` and the
follower body, tick = the body's control tick) takes, tick by tick, the action of
``benchmarks/compile_follower.py``'s ``CircuitDesign`` on the same readings, and its carried cells hold
that reference's memory (T and L in unary, the bits).  ``CircuitDesign`` is ``Design``
(benchmarks/follower_design.py) with the five changes its module docstring lists -- the memory bits are
written from the tick's start, the hold/pace parities are realized without the selected case, a tick
with nothing active leaves L and P alone, Table 1's sweeps come first, and (a change of the design, not
a simplification) the lost-far chase whichever side the mate was last seen at -- so the differences
from ``Design`` are those five, by construction of the reference; benchmarks/results/follower_spec.md counts
the ticks on which they change the action.

Closed-loop figures, measured from the Trajectory's poses (not from the tool's verdicts): the vehicle
moves toward a retreating mate, more slowly than it, keeping it in view, and backs off from an approaching
one faster than it comes, and keeps clear.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import compile_follower as cf  # noqa: E402
from follower_design import Reading  # noqa: E402

from verifier import api  # noqa: E402
from verifier.fuzz.families import limits_for  # noqa: E402
from verifier.fuzz.sampling import sampled_motions  # noqa: E402
from verifier.sim.mate import MatePath, load_mate, parse_mate  # noqa: E402
from verifier.sim.run import Controller, Trajectory, simulate_closed_loop  # noqa: E402
from verifier.sim.vehicle import load_body  # noqa: E402

SPEC = ROOT / "spec" / "opportunist_follower.spec"
BODY = ROOT / "models" / "vehicles" / "follower.vehicle"
FIGURES = ("suspicious", "following", "wandering")
WRITTEN = {
    "slow-straight-retreat": "start 0 0.8 90\nline 3 speed 0.12 phase retreat\npause 3\n",
    "arc-retreat": "start 0 0.8 90\narc 2.0 80 speed 0.15 phase retreat\npause 3\n",
    "side-approach": "start 1.0 1.0 -135\nline 1.2 speed 0.2 phase approach\npause 3\n",
    "approach-then-retreat": "start 0 1.4 -90\nline 0.8 speed 0.2 phase approach\nturn 180\n"
                             "line 2.0 speed 0.18 phase retreat\npause 3\n",
    "circling-at-1p5m": "start 1.5 0 90\narc 1.5 360 speed 0.2\n",
    "fast-crossing": "start 1.2 0.9 180\nline 2.4 speed 0.6 phase crossing\npause 3\n",
}
AXLE = 0.20
THRESHOLD = 0.03  # m/s: 0.1 x max_speed, the episode threshold of spec/SEMANTICS.md


@pytest.fixture(scope="module")
def vehicle():
    return api.load(SPEC)


@pytest.fixture(scope="module")
def body():
    return load_body(BODY)


def _run(vehicle, body, mate: MatePath) -> Trajectory:
    return simulate_closed_loop(vehicle, body, mate, mate.duration, body.control_tick, controller=Controller(vehicle))


def _motions(vehicle, body) -> list[MatePath]:
    mates = [load_mate(ROOT / "models" / "mates" / f"{name}.mate") for name in FIGURES]
    mates += [parse_mate(text, name) for name, text in WRITTEN.items()]
    limits = limits_for(body)
    for contract in vehicle.contracts:
        stream = sampled_motions(body, contract, limits, seed=11)
        mates += [parse_mate(next(stream), f"{contract.id}#{k}") for k in range(8)]
    return mates


def _memory(reference: cf.CircuitDesign) -> tuple[int, ...]:
    """The reference's memory in the circuit's carried order: T1..T4, L1..L12, lastL, lastR, lastFar, chase, P."""
    unary = [int(reference.T >= j) for j in range(1, cf.T_MAX + 1)] + [int(reference.L >= j) for j in range(1, cf.L_MAX + 1)]
    return (*unary, *(int(b) for b in (reference.lastL, reference.lastR, reference.lastFar, reference.chase, reference.P)))


def test_the_generated_circuit_and_logic_are_up_to_date() -> None:
    assert (ROOT / "models" / "opportunist_follower" / "circuit.bvm").read_text("utf-8") == cf.circuit_text()
    spec = SPEC.read_text("utf-8")
    assert cf.spec_with_actuation(spec) == spec


def test_the_carried_neurons_are_the_memory_cells_in_order(vehicle) -> None:
    carried = [n.id for n in vehicle.circuit.neurons if n.carry is not None]
    assert carried == [f"T{j}" for j in range(1, 5)] + [f"L{j}" for j in range(1, 13)] + \
        ["lastL", "lastR", "lastFar", "chase", "P"]


def test_the_spec_takes_the_reference_action_and_holds_its_memory_at_every_tick(vehicle, body) -> None:
    assert vehicle.stimulus is not None
    rates = vehicle.stimulus.rates
    ticks = swept = 0
    for mate in _motions(vehicle, body):
        trajectory = _run(vehicle, body, mate)
        reference = cf.CircuitDesign()
        for n, tick in enumerate(trajectory.ticks):
            context = tick.context
            assert context is not None
            assert context.carried == _memory(reference), (mate.name, n)
            reading = Reading(tick.track, None if context.rate is None else rates.index(context.rate),
                              context.left, context.right)
            assert tick.action == reference.decide(reading), (mate.name, n, tick.track, context)
            ticks += 1
            swept += cf.sweep_action(tick.track) is not None
    assert ticks > 2000  # 33 motions
    assert swept == 0  # note sweep: no closed-loop window is one of Table 1's crossings


def test_a_wrong_cell_breaks_the_equivalence(vehicle, body) -> None:
    # the test above is not vacuous: the reference with the chase bit never set disagrees on Fig. 6
    class NoChase(cf.CircuitDesign):
        def decide(self, r: Reading) -> str:
            action = super().decide(r)
            self.chase = False
            return action

    assert vehicle.stimulus is not None
    trajectory = _run(vehicle, body, load_mate(ROOT / "models" / "mates" / "following.mate"))
    reference = NoChase()
    rates = vehicle.stimulus.rates
    differ = 0
    for tick in trajectory.ticks:
        c = tick.context
        assert c is not None
        differ += tick.action != reference.decide(Reading(tick.track, None if c.rate is None else rates.index(c.rate),
                                                          c.left, c.right))
    assert differ > 0


def test_table_1_sweeps_get_the_scenario_actions_in_the_reference() -> None:
    assert cf.sweep_action(((("R", 3)), ("C", 2), ("L", 1), (None, 0))) == cf.TL
    assert cf.sweep_action((("R", 1), ("C", 2), ("L", 3), (None, 0))) == cf.BACK
    assert cf.sweep_action((("L", 2), ("C", 2), ("R", 2), (None, 0))) == cf.TR
    assert cf.sweep_action((("L", 3), ("C", 3), ("R", 3), (None, 0))) == cf.TR  # straight at the near level
    assert cf.sweep_action((("C", 2), ("L", 2), ("R", 2), (None, 0))) is None  # starts in the centre


# Closed-loop figures from the trajectory -----------------------------------------------------------


@dataclass(frozen=True)
class Figures:
    retreat_ticks: int
    following: float  # mean speed toward the mate over the retreating ticks (m/s)
    retreat: float  # the mate's mean speed away over the same ticks
    in_view: float  # share of the retreating ticks with the mate in view at some step
    approach_ticks: int
    escape: float  # mean speed away from the mate over the approaching ticks
    approach: float  # the mate's mean speed toward the vehicle over the same ticks
    gap_change: float  # distance at the end of the approaching ticks minus at their start
    min_distance: float  # at every tick start and end of a tick


def figures(trajectory: Trajectory, skip: int = 0, until: float = math.inf, since: float = 0.0) -> Figures:
    """Per tick from the poses: e the unit vector vehicle -> mate at the tick start, the mate's and the
    vehicle's displacement over the tick along e, per second; ticks within ``skip`` of an episode's start
    (latency and speed steps) are left out of the means, and so are the ticks before ``since`` and from
    ``until`` seconds on."""
    retreat: list[tuple[float, float, bool]] = []
    approach: list[tuple[float, float, float, float]] = []
    run_kind, run_length, dmin = "", 0, math.inf
    dt = trajectory.dt
    for now, nxt in zip(trajectory.ticks, trajectory.ticks[1:]):
        if now.time >= until:
            break
        (px, py, _), (qx, qy, _) = now.pose, nxt.pose
        mx, my, nx, ny = now.mate[0], now.mate[1], nxt.mate[0], nxt.mate[1]
        d = math.hypot(mx - px, my - py)
        ex, ey = (mx - px) / d, (my - py) / d
        mate_radial = ((nx - mx) * ex + (ny - my) * ey) / dt
        toward = ((qx - px) * ex + (qy - py) * ey) / dt
        dmin = min(dmin, d)
        kind = "retreat" if mate_radial > THRESHOLD else "approach" if mate_radial < -THRESHOLD else ""
        run_length = run_length + 1 if kind == run_kind else 0
        run_kind = kind
        if run_length < skip or now.time < since:
            continue
        if kind == "retreat":
            retreat.append((toward, mate_radial, any(s is not None for s, _ in now.track)))
        elif kind == "approach":
            approach.append((-toward, -mate_radial, d, math.hypot(nx - qx, ny - qy)))
    r, a = len(retreat) or 1, len(approach) or 1
    return Figures(len(retreat), sum(x[0] for x in retreat) / r, sum(x[1] for x in retreat) / r,
                   sum(x[2] for x in retreat) / r, len(approach), sum(x[0] for x in approach) / a,
                   sum(x[1] for x in approach) / a, (approach[-1][3] - approach[0][2]) if approach else 0.0, dmin)


def _written(vehicle, body, name: str) -> Figures:
    return figures(_run(vehicle, body, parse_mate(WRITTEN[name], name)), skip=8)


def _follows(f: Figures) -> None:
    assert f.retreat_ticks >= 32, f
    assert 0 < f.following < f.retreat, f
    assert f.min_distance > AXLE, f


@pytest.mark.parametrize("name", ["slow-straight-retreat", "arc-retreat"])
def test_it_follows_a_retreating_mate_more_slowly_keeping_it_in_view(vehicle, body, name: str) -> None:
    f = _written(vehicle, body, name)
    _follows(f)
    assert f.in_view > 0.9, f


def test_it_backs_off_from_a_side_approach_faster_than_the_mate_comes(vehicle, body) -> None:
    f = _written(vehicle, body, "side-approach")
    assert f.approach_ticks >= 8 and f.retreat_ticks == 0, f
    assert f.escape > f.approach and f.gap_change > 0 and f.min_distance > AXLE, f


def test_it_escapes_then_follows_when_the_mate_turns_back(vehicle, body) -> None:
    f = _written(vehicle, body, "approach-then-retreat")
    assert f.approach_ticks >= 4 and f.escape > f.approach and f.gap_change > 0, f
    _follows(f)


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="as Design (follower_design.md): after escaping at full speed the mate leaves the 2 m "
                          "range while the threat decays; it is in view on about 40 % of the retreat")
def test_it_keeps_the_mate_in_view_after_escaping(vehicle, body) -> None:
    assert _written(vehicle, body, "approach-then-retreat").in_view >= 0.6


def test_a_mate_circling_at_1p5m_never_comes_closer(vehicle, body) -> None:
    f = _written(vehicle, body, "circling-at-1p5m")
    assert f.approach_ticks > 0 and f.escape > f.approach, f
    assert f.min_distance >= 1.45, f


def test_a_fast_crossing_in_front_is_kept_clear_of(vehicle, body) -> None:
    f = _written(vehicle, body, "fast-crossing")
    assert f.approach_ticks > 0 and f.escape > 0, f  # it gives way while the mate closes in
    assert f.min_distance > 4 * AXLE, f


def test_figure_6_it_follows_both_retreats_and_escapes_the_approach(vehicle, body) -> None:
    trajectory = _run(vehicle, body, load_mate(ROOT / "models" / "mates" / "following.mate"))
    first = figures(trajectory, skip=8, until=20.0)  # the first retreat, 0-20 s
    _follows(first)
    assert first.in_view > 0.9, first
    f = figures(trajectory, skip=8)
    _follows(f)
    assert f.escape > f.approach and f.gap_change > 0, f
    # the second retreat (24-53.5 s), after the escape: followed since the lost-far chase resumes at any
    # side (CircuitDesign's change 5; without it: following 0.019 m/s, in view 34 % of the episode)
    second = figures(trajectory, skip=8, since=24.0)
    _follows(second)
    assert second.in_view >= 0.6, second


def test_figure_5_it_escapes_faster_than_the_mate_approaches(vehicle, body) -> None:
    f = figures(_run(vehicle, body, load_mate(ROOT / "models" / "mates" / "suspicious.mate")), skip=4)
    assert f.approach_ticks >= 16 and f.escape > f.approach and f.min_distance > AXLE, f


def test_the_figures_on_known_trajectories() -> None:
    from verifier.sim.run import Tick

    def run(poses: list[tuple[float, float, float, float]], seen: bool = True) -> Trajectory:
        track = (("C", 2),) * 4 if seen else ((None, 0),) * 4
        ticks = tuple(Tick(0.25 * n, (x, y, math.pi / 2), (mx, my, math.pi / 2), 0.0, 0.0, "", track, (), "a", ("a",))
                      for n, (x, y, mx, my) in enumerate(poses))
        return Trajectory("v", "b", "m", 0.25, 4, (), ticks, 0.25 * len(ticks), ticks[-1].pose, ticks[-1].mate)

    # the mate walks away at 0.12 m/s, the vehicle follows at 0.10 m/s
    f = figures(run([(0, 0.025 * n, 0, 0.8 + 0.03 * n) for n in range(10)]))
    assert f.retreat_ticks == 9 and math.isclose(f.following, 0.10) and math.isclose(f.retreat, 0.12)
    assert f.in_view == 1.0 and math.isclose(f.min_distance, 0.8)
    # an approaching mate and a vehicle escaping faster: the gap grows
    f = figures(run([(0, -0.05 * n, 0, 1.5 - 0.025 * n) for n in range(6)], seen=False))
    assert f.approach_ticks == 5 and math.isclose(f.escape, 0.2) and math.isclose(f.approach, 0.1)
    assert math.isclose(f.gap_change, 0.125)


@pytest.mark.parametrize("name", ["slow-retreat", "arc-retreat", "side-approach", "approach-and-retreat"])
def test_issue_11s_acceptance_motions(vehicle, body, name: str) -> None:
    # tests/test_follower_acceptance.py's motions, on which the repaired design does not follow
    f = figures(_run(vehicle, body, load_mate(ROOT / "tests" / "data" / "mates" / f"{name}.mate")), skip=8)
    assert f.min_distance > AXLE, f
    if f.approach_ticks:
        assert f.escape > f.approach and f.gap_change > 0, f
    if f.retreat_ticks:
        assert 0 < f.following < f.retreat and f.in_view > 0.9, f
    assert f.approach_ticks + f.retreat_ticks > 16, f


@pytest.mark.parametrize("line, mutant", [
    ("synapse wchase -> chase excitatory weight 2 delay 3", "synapse wchase -> chase excitatory weight 1 delay 3"),
    ("synapse SEEN -> L5 inhibitory weight 100 delay 0", "synapse SEEN -> L5 inhibitory weight 100 delay 1"),
])
def test_a_mutated_circuit_breaks_the_equivalence(tmp_path: Path, body, line: str, mutant: str) -> None:
    # one synapse changed in a copy of the models: the closed loop no longer holds the reference's memory
    for part in ("stimulus/follow.bvm", "vehicles/follower.vehicle", *(f"mates/{m}.mate" for m in FIGURES)):
        (tmp_path / "models" / part).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "models" / part).write_text((ROOT / "models" / part).read_text("utf-8"), "utf-8")
    circuit = (ROOT / "models" / "opportunist_follower" / "circuit.bvm").read_text("utf-8")
    assert line in circuit
    (tmp_path / "models" / "opportunist_follower").mkdir()
    (tmp_path / "models" / "opportunist_follower" / "circuit.bvm").write_text(circuit.replace(line, mutant), "utf-8")
    (tmp_path / "spec.spec").write_text(SPEC.read_text("utf-8"), "utf-8")
    vehicle = api.load(tmp_path / "spec.spec")
    assert vehicle.stimulus is not None
    rates = vehicle.stimulus.rates
    wrong = 0
    for mate in _motions(vehicle, body):
        reference = cf.CircuitDesign()
        for tick in _run(vehicle, body, mate).ticks:
            c = tick.context
            assert c is not None
            wrong += c.carried != _memory(reference)
            reference.decide(Reading(tick.track, None if c.rate is None else rates.index(c.rate), c.left, c.right))
    assert wrong > 0
