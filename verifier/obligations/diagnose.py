"""Locations at the cause: the single line that, changed, removes a group of violations.

A violated ``table``, ``action``, ``perception`` or ``robust`` obligation is found where its claim is
written (a table row, a scenario), but the line that is wrong is often elsewhere: the stimulus
model's sector order, a bearing sensor's sector, a scenario's motion, a synapse or threshold in the
circuit file, or two guards of the logic that overlap.  This module looks for that line by
counterfactuals, each decided by the interpreter (:mod:`verifier.concrete.semantics`, the same rules the
solver encodes) on the scenario's tracks:

1. **Overlapping guards.**  In an exclusive logic, a violation that disappears once the logic is read
   as choosing the intended action among the guards that hold is caused by the overlap: it is located
   where ``determinism`` locates an overlap, at the second case whose guard holds on its window.
2. **One changed line.**  For each candidate edit of one line -- another order of the stimulus
   sectors, another order of one ``proximity`` line's levels, another sector for one bearing sensor,
   another motion for one scenario, a synapse's magnitude or delay one step up or down or its sign
   flipped, a threshold moved by 1, 2, 5, 10, 20, 50 or 100 or to one of the six potentials its neuron
   reaches nearest below and above it (:data:`THRESHOLD_STEPS`, :data:`THRESHOLD_LEVELS`), or a synapse
   the spec's ``synth`` template allows and the circuit lacks added at each of the template's signs,
   magnitudes and delays (a deleted line; located where the target neuron's threshold is set) -- the
   diagnosed obligations are re-decided (searched when a table cell or an action is wrong beyond the
   overlap: no edit can explain a row whose every cell is reproduced and only its printed aggregate
   differs).  An edit *explains* the violations it removes provided it violates nothing that held.
   Greedily, the edits that explain the most remaining violations are judged over the whole input
   domain as well (when windows alone decide it and it has at most :data:`DOMAIN_WINDOWS` windows): those
   that also break no intent or situation that held are preferred, and explain the intents and
   situations they repair too.  If they are all on one line, it is the cause; if they are on several
   lines that all set one neuron's numbers (its threshold, the synapses into it), the cause is that
   neuron, located where its threshold is set, and every equal edit is named; edits that change a line
   are preferred to edits that add one; any other tie between lines is no diagnosis.
3. **The logic's answer.**  A violated ``intent`` (decided over the whole domain by an engine) whose
   failing windows give output states that no window needing another action gives -- no scenario's own,
   clearly classified or speed track, and no situation's or other intent's window -- can be fixed in the
   logic alone (the circuit may still be what is wrong: a hint, like every cause).  When one case answers
   them all, it is located at that case (the one the logic selects; the ``otherwise`` line when no guard
   holds; in an overlap, the second case whose guard holds as rule 1, or the first not of the intent's own
   action); when no case has the intent's action, nothing is located.  Only while every action,
   perception and robust obligation holds and every table's neuron cells are reproduced (re-decided here):
   while a track is answered wrongly, a line of the circuit or the stimulus may be what is wrong, and
   rule 2 looks there.
4. **One changed line, for intents and situations** (rule 2b).  Violated intents and situations that
   rules 2 and 3 leave, while every scenario's track is answered right, are searched among the edits of
   rule 2 that change one line of the circuit (none is added: with few claims to hold, an added synapse
   fits too much): screened on the failing windows, then judged over the whole domain; an edit explains
   the claims it repairs provided it breaks no intent, situation or scenario track that held.  Picked as
   rule 2 picks.  After rule 3, so that a wrong answer of the logic is not blamed on the circuit.

Every obligation of these kinds is re-decided, whichever ran, so the causes do not depend on ``--only``
(only the obligations that ran are listed).  A cause never changes a verdict; it moves the location
of the violations it explains to its line and keeps their own location as a note.  It is a hint about
where to look, found by search, not a proof that the line is the only possible fix (the text says
which edit was tried).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import field, replace
from fractions import Fraction

from verifier.concrete import logic
from verifier import model as m
from verifier.records import record
from verifier.results import Cause, Kind, Obligation, Status, obligation_id, table_row_id
from verifier.concrete.semantics import compile_circuit, output_values, run_circuit
from verifier.concrete.stimulus import Track, class_tracks, mate_track, sensor_inputs, speed_samples, speed_track
from verifier.obligations import domain_edits
from verifier.obligations.domain_edits import Domain

__all__ = ["DIAGNOSED", "EDIT_WORK", "Cause", "diagnose", "diagnosed_claims", "diagnosed_ids", "edit_work", "failures", "relocate",
           "tracks_answered"]

DIAGNOSED = frozenset({Kind.TABLE, Kind.ACTION, Kind.PERCEPTION, Kind.ROBUST})
"""The kinds whose violations are diagnosed (each decided here on a few explicit tracks)."""

EDIT_WORK = 1_000_000
"""The single-line edit search runs only when ``edits x (neurons + synapses) x window`` is at most this
(each edit re-runs the interpreter on every diagnosed track).  The Opportunist specs need 1 to 2.5 x 10^5; a
circuit of 100 neurons and 300 synapses at window 8, about 4,000,000 (3 s of search for one cause), and
1,000 neurons, minutes.  Above it the violations stay where their claims are written (only overlapping
guards are diagnosed) and ``check`` says that no edit was searched."""


def edit_work(vehicle: m.Vehicle, edits: int) -> int:
    """The size of the single-line edit search over ``edits`` candidates (see :data:`EDIT_WORK`)."""
    circuit = vehicle.circuit
    window = vehicle.stimulus.window if vehicle.stimulus is not None else 1
    return edits * (len(circuit.neurons) + len(circuit.synapses)) * window


# The obligations, re-decided by the interpreter ---------------------------------------------------

def _selects_exactly(vehicle: m.Vehicle, outputs: tuple[bool, ...], names: tuple[str, ...], action: m.WheelAction,
                     lenient: bool) -> bool:
    cases = logic.select(vehicle.actuation, logic.output_map(names, outputs))
    if lenient:  # the overlap read as choosing the intended action among the guards that hold
        return any(c.action == action for c in cases)
    return len(cases) == 1 and cases[0].action == action


@functools.lru_cache(maxsize=256)
def _tracks(stimulus: m.Stimulus, motion: m.Motion, robust: tuple[Fraction, Fraction] | None) -> tuple[
        Track, tuple[Track, ...], tuple[Track, ...]]:
    """The scenario's own track, its class's clearly classified tracks, and its tracks over the speed range."""
    speeds = speed_samples(stimulus, *robust) if robust else ()
    return (mate_track(stimulus, motion), class_tracks(stimulus, motion),
            tuple(speed_track(stimulus, motion, low) for low, _ in speeds))


def failures(vehicle: m.Vehicle, ids: frozenset[str], lenient: bool = False,
             held: frozenset[str] = frozenset()) -> frozenset[str] | None:
    """Which of the obligations ``ids`` (of the :data:`DIAGNOSED` kinds) fail on ``vehicle``; None as soon
    as one of ``held`` fails (the cheap obligations first: tables, actions, then perception and speed)."""
    stimulus = vehicle.stimulus
    assert stimulus is not None
    compiled = compile_circuit(vehicle.circuit)
    memo: dict[Track, tuple[dict[str, int], tuple[bool, ...]]] = {}

    def run(track: Track) -> tuple[dict[str, int], tuple[bool, ...]]:
        if track not in memo:
            result = run_circuit(compiled, sensor_inputs(stimulus, vehicle.circuit, track), stimulus.window)
            memo[track] = (result.final, output_values(compiled, result))
        return memo[track]

    def exact(track: Track, action: m.WheelAction) -> bool:
        return _selects_exactly(vehicle, run(track)[1], compiled.outputs, action, lenient)

    def wrong_row(table: m.Table, row: m.Row) -> bool:
        final = run(mate_track(stimulus, vehicle.scenario(row.scenario).motion))[0]
        if any(final[c.column] != c.value for c in row.cells):
            return True
        return any(aggregate.value(table.columns, final) != cell.value
                   for aggregate, cell in zip(table.aggregates, row.aggregates))

    robust = (vehicle.robust.low, vehicle.robust.high) if vehicle.robust else None
    checks: list[tuple[str, Callable[[], bool]]] = []
    for table in vehicle.tables:
        for row in table.rows:
            oid = table_row_id(len(vehicle.tables), table.id, row.scenario)
            checks.append((oid, functools.partial(wrong_row, table, row)))
    for kind, which in ((Kind.ACTION, 0), (Kind.PERCEPTION, 1), (Kind.ROBUST, 2)):
        for scenario in vehicle.scenarios:
            def wrong(scenario: m.Scenario = scenario, which: int = which) -> bool:
                own, clear, speeds = _tracks(stimulus, scenario.motion, robust)
                tracks: tuple[Track, ...] = ((own,), clear, speeds)[which]
                return not all(exact(t, scenario.action) for t in tracks)
            checks.append((obligation_id(kind, scenario.id), wrong))
    failed: set[str] = set()
    checks.sort(key=lambda check: check[0] not in held)  # what held first: most edits break it at once
    for oid, is_wrong in checks:
        if oid in ids and is_wrong():
            if oid in held:
                return None
            failed.add(oid)
    return frozenset(failed)


# Candidate edits of one line ------------------------------------------------------------------------

@record
class Edit:
    """One candidate edit of one line, and the vehicle it makes."""

    span: m.Span | None
    what: str
    """What is on that line, e.g. ``the threshold of neuron 3``."""
    change: str
    """The edit, e.g. ``threshold 2 instead of 3``."""
    vehicle: m.Vehicle = field(compare=False)
    neuron: str | None = None
    """The neuron whose numbers the edit changes (its threshold, or a synapse into it); None for other lines."""
    adds: bool = False
    """Whether the edit adds a line (a synapse) rather than changing one: a tie prefers changing a line."""


def _stimulus_edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    stimulus = vehicle.stimulus
    assert stimulus is not None
    for order in itertools.permutations(stimulus.sectors):
        if order != stimulus.sectors:
            yield Edit(stimulus.sectors_span or stimulus.span, "the stimulus model's sector order (right to left)",
                       f"sectors {' '.join(order)} instead of {' '.join(stimulus.sectors)}",
                       replace(vehicle, stimulus=replace(stimulus, sectors=order)))
    for k, (depth, levels) in enumerate(stimulus.proximity):
        span = stimulus.proximity_spans[k] if k < len(stimulus.proximity_spans) else stimulus.span
        for order in sorted(set(itertools.permutations(levels))):
            if order != levels:
                proximity = (*stimulus.proximity[:k], (depth, order), *stimulus.proximity[k + 1:])
                yield Edit(span, f"the stimulus model's proximity levels for {depth.value}",
                           f"proximity {depth.value} {' '.join(map(str, order))} instead of {' '.join(map(str, levels))}",
                           replace(vehicle, stimulus=replace(stimulus, proximity=proximity)))


def _sensor_edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    stimulus = vehicle.stimulus
    assert stimulus is not None
    circuit = vehicle.circuit
    for k, sensor in enumerate(circuit.sensors):
        if sensor.kind is not m.SensorKind.BEARING:
            continue
        for sector in stimulus.sectors:
            if sector != sensor.sector:
                sensors = (*circuit.sensors[:k], replace(sensor, sector=sector), *circuit.sensors[k + 1:])
                yield Edit(sensor.span, f"the sector of bearing sensor {sensor.id}",
                           f"bearing {sector} instead of {sensor.sector}",
                           replace(vehicle, circuit=replace(circuit, sensors=sensors)))


def _scenario_edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    for k, scenario in enumerate(vehicle.scenarios):
        for horizontal, depth in itertools.product(m.Horizontal, m.Depth):
            motion = m.Motion(horizontal, depth)
            if motion != scenario.motion:
                scenarios = (*vehicle.scenarios[:k], replace(scenario, motion=motion), *vehicle.scenarios[k + 1:])
                yield Edit(scenario.span, f"the motion of scenario {scenario.id}",
                           f"motion {horizontal.value} {depth.value} instead of "
                           f"{scenario.motion.horizontal.value} {scenario.motion.depth.value}",
                           replace(vehicle, scenarios=scenarios))


def _synapse_text(synapse: m.Synapse) -> str:
    """The synapse's numbers as the circuit file writes them: ``excitatory weight 3 delay 0``."""
    return f"{synapse.kind.value} weight {synapse.magnitude} delay {synapse.delay}"


THRESHOLD_STEPS = (1, 2, 5, 10, 20, 50, 100)
"""How far up and down a threshold is moved by the candidate edits (a threshold typed ten too high is
found too, not only one off)."""

THRESHOLD_LEVELS = 6
"""Besides :data:`THRESHOLD_STEPS`, a threshold is moved to each of this many of the potentials its neuron
reaches (:func:`verifier.concrete.batched.potential_levels`) nearest below and above it."""


def _nearby(threshold: int, reached: Sequence[int] = ()) -> list[int]:
    """The candidate thresholds of a neuron, at least 1 and not its own: :data:`THRESHOLD_STEPS` down and up,
    then the nearest potentials it reaches on either side (:data:`THRESHOLD_LEVELS`), nearest first."""
    below = [v for v in reached if 1 <= v < threshold][-THRESHOLD_LEVELS:]
    above = [v for v in reached if v > threshold][:THRESHOLD_LEVELS]
    steps = [t for step in THRESHOLD_STEPS for t in (threshold - step, threshold + step) if t >= 1]
    return list(dict.fromkeys(sorted([*steps, *below, *above], key=lambda t: (abs(t - threshold), t))))


def _circuit_edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    circuit = vehicle.circuit
    for k, synapse in enumerate(circuit.synapses):
        other = m.SynapseKind.INHIBITORY if synapse.kind is m.SynapseKind.EXCITATORY else m.SynapseKind.EXCITATORY
        variants = [replace(synapse, magnitude=synapse.magnitude + 1), replace(synapse, kind=other),
                    replace(synapse, delay=synapse.delay + 1)]
        if synapse.magnitude > 1:
            variants.insert(0, replace(synapse, magnitude=synapse.magnitude - 1))
        if synapse.delay > 0:
            variants.append(replace(synapse, delay=synapse.delay - 1))
        for variant in variants:
            synapses = (*circuit.synapses[:k], variant, *circuit.synapses[k + 1:])
            yield Edit(synapse.span, f"the synapse {synapse.source} -> {synapse.target}",
                       f"{_synapse_text(variant)} instead of {_synapse_text(synapse)}",
                       replace(vehicle, circuit=replace(circuit, synapses=synapses)), synapse.target)
    reached = domain_edits.reached(circuit, vehicle.stimulus) if vehicle.stimulus is not None else {}
    for k, neuron in enumerate(circuit.neurons):
        if neuron.threshold is None:
            continue
        for threshold in _nearby(neuron.threshold, reached.get(neuron.id, ())):
            neurons = (*circuit.neurons[:k], replace(neuron, threshold=threshold), *circuit.neurons[k + 1:])
            yield Edit(neuron.threshold_span or neuron.span, f"the threshold of neuron {neuron.id}",
                       f"threshold {threshold} instead of {neuron.threshold}",
                       replace(vehicle, circuit=replace(circuit, neurons=neurons)), neuron.id)


def _addition_edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    """A synapse the spec's ``synth`` template allows and the circuit lacks, added at every sign, magnitude
    and delay of the template (a line deleted from the circuit file), located where the target neuron's
    numbers are set: the deleted line has no place of its own."""
    template = vehicle.synth
    if template is None:
        return
    circuit = vehicle.circuit
    sensors = {s.id for s in circuit.sensors}
    neurons = {n.id: n for n in circuit.neurons}
    taken = {(s.source, s.target) for s in circuit.synapses}
    for allow in template.allows:
        low = template.delays[0] if allow.min_delay is None else allow.min_delay
        high = template.delays[1] if allow.max_delay is None else allow.max_delay
        pairs = [(source, target) for source_group in allow.sources for source in vehicle.group_members(source_group)
                 for target_group in allow.targets for target in vehicle.group_members(target_group)]
        for source, target in pairs:
            if source == target or target in sensors or target not in neurons or (source, target) in taken:
                continue
            taken.add((source, target))
            neuron = neurons[target]
            for kind in m.SynapseKind:
                for magnitude in range(template.magnitudes[0], template.magnitudes[1] + 1):
                    for delay in range(low, high + 1):
                        added = m.Synapse(source, target, kind, magnitude, delay)
                        yield Edit(neuron.threshold_span or neuron.span, f"the synapses into neuron {target}",
                                   f"a synapse {source} -> {target} {_synapse_text(added)} added (the circuit has "
                                   "none: a deleted line?)",
                                   replace(vehicle, circuit=replace(circuit, synapses=(*circuit.synapses, added))),
                                   target, adds=True)


def _edits(vehicle: m.Vehicle) -> Iterator[Edit]:
    yield from _stimulus_edits(vehicle)
    yield from _sensor_edits(vehicle)
    yield from _scenario_edits(vehicle)
    yield from _circuit_edits(vehicle)
    yield from _addition_edits(vehicle)


def _pick(vehicle: m.Vehicle, top: Sequence[Edit]) -> tuple[m.Span | None, str, str, str | None] | None:
    """The one cause among the edits that explain the most: their line when they share one; when they are
    on several lines that all set one neuron's numbers (its threshold, the synapses into it, a synapse
    added), that neuron, located at its threshold's line with every equal edit named; else None (a tie
    between lines is no diagnosis).  Edits that change a line are preferred to edits that add one."""
    changed = [edit for edit in top if not edit.adds]
    top = changed or top
    spans = list(dict.fromkeys(edit.span for edit in top))
    if len(spans) == 1:
        return top[0].span, top[0].what, top[0].change, None
    owners = {edit.neuron for edit in top}
    if len(owners) != 1 or None in owners:
        return None
    (name,) = owners
    assert name is not None
    neuron = vehicle.neuron(name)
    changes = "; or ".join(dict.fromkeys(edit.change + (f" (at {edit.span})" if edit.span else "") for edit in top))
    return (neuron.threshold_span or neuron.span, f"the numbers of neuron {name} (its threshold and the synapses into it)",
            f"any one of {len(top)} equal edits: {changes}", name)


# The diagnosis -----------------------------------------------------------------------------------

def diagnosed_claims(vehicle: m.Vehicle) -> dict[str, tuple[Kind, str]]:
    """Every obligation of the :data:`DIAGNOSED` kinds the spec gives rise to, in the order ``check`` reports:
    its id, and the kind and subject the id was made from (ids are never parsed back)."""
    claims = {table_row_id(len(vehicle.tables), table.id, row.scenario): (Kind.TABLE, row.scenario)
              for table in vehicle.tables for row in table.rows}
    for kind in (Kind.ACTION, Kind.PERCEPTION, *((Kind.ROBUST,) if vehicle.robust else ())):
        claims.update({obligation_id(kind, scenario.id): (kind, scenario.id) for scenario in vehicle.scenarios})
    return claims


def diagnosed_ids(vehicle: m.Vehicle) -> tuple[str, ...]:
    """The ids of :func:`diagnosed_claims`, in order."""
    return tuple(diagnosed_claims(vehicle))


def _wrong_cells(vehicle: m.Vehicle) -> set[str]:
    """The table obligations with a neuron cell (not only an aggregate) that the circuit does not reproduce."""
    assert vehicle.stimulus is not None
    compiled = compile_circuit(vehicle.circuit)
    wrong = set()
    for table in vehicle.tables:
        for row in table.rows:
            track = mate_track(vehicle.stimulus, vehicle.scenario(row.scenario).motion)
            final = run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), vehicle.stimulus.window).final
            if any(final[c.column] != c.value for c in row.cells):
                wrong.add(table_row_id(len(vehicle.tables), table.id, row.scenario))
    return wrong


def _overlap_span(vehicle: m.Vehicle, kind: Kind, name: str) -> m.Span | None:
    """Where the overlap that breaks ``oid`` is: the second case whose guard holds (as ``determinism`` is
    located, :func:`verifier.obligations.explain.overlap_span`) on its first window where several guards hold."""
    assert vehicle.stimulus is not None
    scenario = vehicle.scenario(name)
    robust = (vehicle.robust.low, vehicle.robust.high) if vehicle.robust else None
    own, clear, speeds = _tracks(vehicle.stimulus, scenario.motion, robust)
    compiled = compile_circuit(vehicle.circuit)
    for track in {Kind.ACTION: (own,), Kind.PERCEPTION: clear, Kind.ROBUST: speeds}[kind]:
        run = run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), vehicle.stimulus.window)
        holding = logic.holding_cases(vehicle.actuation, logic.output_map(compiled.outputs, output_values(compiled, run)))
        if len(holding) > 1:
            return holding[1].span
    return vehicle.actuation.span


class _Lazy:
    """The vehicle's :class:`~verifier.obligations.domain_edits.Domain`, built when first asked for (None when
    it cannot be: see :meth:`Domain.of`), so that a diagnosis that never needs it imports no numpy."""

    def __init__(self, vehicle: m.Vehicle, obligations: Sequence[Obligation]):
        self.vehicle, self.obligations = vehicle, obligations
        self.built: tuple[Domain | None] | None = None

    def __call__(self) -> Domain | None:
        if self.built is None:
            self.built = (Domain.of(self.vehicle, self.obligations, _selects),)
        return self.built[0]


def _selects(vehicle: m.Vehicle, outputs: tuple[bool, ...], action: m.WheelAction) -> bool:
    return _selects_exactly(vehicle, outputs, vehicle.circuit.outputs, action, False)


def diagnose(vehicle: m.Vehicle, obligations: Sequence[Obligation],
             skipped: list[str] | None = None) -> tuple[Cause, ...]:
    """The causes of the diagnosable violations among ``obligations`` (module docstring): those of the
    :data:`DIAGNOSED` kinds, then the wrong answers of the logic behind violated intents, then the circuit
    lines behind the intents and situations left (rule 2b), then the intent whose narrowing opened an
    ``exhaustive`` gap (:func:`exhaustive_cause`)."""
    if vehicle.stimulus is None or not any(o.status is Status.VIOLATED for o in obligations):
        return ()
    domain = _Lazy(vehicle, obligations)
    fixed: set[str] = set()
    circuit = _circuit_causes(vehicle, obligations, domain, fixed, skipped)
    answers = _logic_answers(vehicle, obligations, fixed)
    fixed.update(oid for cause in answers for oid in cause.explains)
    searched = _domain_causes(vehicle, obligations, domain, fixed)
    gap = exhaustive_cause(vehicle, obligations)
    return (*circuit, *answers, *searched, *((gap,) if gap is not None else ()))


def tracks_answered(vehicle: m.Vehicle) -> bool:
    """Whether every ``action``, ``perception`` and ``robust`` obligation holds and every table's neuron cells are
    reproduced, by the interpreter on their tracks (a printed aggregate that differs is no track answered
    wrongly): rule 3's condition (the engines collect a violated intent's failing outputs only then)."""
    if vehicle.stimulus is None:
        return False
    claims = diagnosed_claims(vehicle)
    failed = failures(vehicle, frozenset(claims)) or frozenset()
    wrong = _wrong_cells(vehicle) if any(claims[oid][0] is Kind.TABLE for oid in failed) else set()
    return not {oid for oid in failed if claims[oid][0] is not Kind.TABLE or oid in wrong}


def _logic_answers(vehicle: m.Vehicle, obligations: Sequence[Obligation], fixed: set[str]) -> tuple[Cause, ...]:
    """Rule 3 of the module docstring: a violated ``intent/I`` each of whose failing output states no window
    any other obligation needs another action on gives (the engine decided that for situations and other
    intents, ``details['failing_outputs']``; the scenarios' own, clearly classified and speed tracks are run
    here), all answered by one case of the logic, is located at that case."""
    assert vehicle.stimulus is not None
    intents = {obligation_id(Kind.INTENT, i.id): i for i in vehicle.intents}
    if not any(o.id in intents and o.status is Status.VIOLATED for o in obligations) or not tracks_answered(vehicle):
        return ()  # a track answered wrongly: a line of the circuit or the stimulus may be what is wrong (rule 2)
    found: dict[m.Span | None, list[tuple[str, list[str], m.Case | None, m.WheelAction]]] = {}
    demanded: dict[tuple[bool, ...], list[tuple[m.WheelAction, str]]] | None = None
    for o in obligations:
        listed = (o.details or {}).get("failing_outputs")
        if o.id not in intents or o.id in fixed or o.status is not Status.VIOLATED or not isinstance(listed, list) \
                or any(entry["needed_otherwise"] is not None for entry in listed):
            continue
        intent = intents[o.id]
        if not any(c.action == intent.action for c in vehicle.actuation.cases):
            continue  # no case selects the intended action: a case is missing, no line to point at
        demanded = demanded if demanded is not None else _track_demands(vehicle)
        answers: set[tuple[m.Span | None, m.Case | None]] = set()
        for entry in listed:
            state = tuple(b == "1" for b in entry["outputs"])
            if any(action != intent.action for action, _ in demanded.get(state, ())):
                break  # the circuit gives these outputs to a window that needs another action: not the logic
            answers.add(_answering_case(vehicle, state, intent.action))
        else:
            if len(answers) == 1:  # one line answers every failing state: it is the cause
                ((span, case),) = answers
                found.setdefault(span, []).append((o.id, [entry["outputs"] for entry in listed], case, intent.action))
    causes = []
    for span, group in found.items():
        states = sorted({bits for _, listed, _, _ in group for bits in listed})
        _, _, case, _ = group[0]
        answer = "no action" if case is None else f"{case.action}" + ("" if case.guard is not None else " (otherwise)")
        needed = sorted({str(action) for _, _, _, action in group})
        causes.append(Cause(span, f"the wheel logic's answer to outputs {', '.join(states)}",
                            f"{' and '.join(needed)} instead of {answer}: the circuit gives these outputs to no window "
                            "another obligation needs another action on, so the logic alone can answer them",
                            tuple(oid for oid, _, _, _ in group)))
    return tuple(causes)


def _answering_case(vehicle: m.Vehicle, state: tuple[bool, ...],
                    intended: m.WheelAction) -> tuple[m.Span | None, m.Case | None]:
    """The case whose line answers ``state`` wrongly: the one selected; in an exclusive overlap, the second
    whose guard holds (as rule 1), or the first not of the ``intended`` action when that one is the intent's
    own; the actuation block when nothing is selected."""
    values = logic.output_map(vehicle.circuit.outputs, state)
    holding = logic.holding_cases(vehicle.actuation, values)
    selected = logic.select(vehicle.actuation, values)
    if len(holding) > 1 and vehicle.actuation.mode is m.ActuationMode.EXCLUSIVE:
        other = holding[1] if holding[1].action != intended else next(c for c in holding if c.action != intended)
        return other.span, other
    if selected:
        return selected[0].span, selected[0]
    return vehicle.actuation.span, None


def _track_demands(vehicle: m.Vehicle) -> dict[tuple[bool, ...], list[tuple[m.WheelAction, str]]]:
    """Output state -> the actions the scenarios' own, clearly classified and speed tracks giving it need."""
    assert vehicle.stimulus is not None
    compiled = compile_circuit(vehicle.circuit)
    robust = (vehicle.robust.low, vehicle.robust.high) if vehicle.robust else None
    result: dict[tuple[bool, ...], list[tuple[m.WheelAction, str]]] = {}
    for scenario in vehicle.scenarios:
        own, clear, speeds = _tracks(vehicle.stimulus, scenario.motion, robust)
        for track in dict.fromkeys((own, *clear, *speeds)):
            run = run_circuit(compiled, sensor_inputs(vehicle.stimulus, vehicle.circuit, track), vehicle.stimulus.window)
            result.setdefault(output_values(compiled, run), []).append((scenario.action, scenario.id))
    return result


def _circuit_causes(vehicle: m.Vehicle, obligations: Sequence[Obligation], domain: _Lazy,
                    fixed: set[str], skipped: list[str] | None = None) -> tuple[Cause, ...]:
    """Rules 1 and 2 of the module docstring.  Every obligation of the diagnosed kinds is re-decided,
    whichever of them ran, so the causes do not depend on ``--only``; () when the interpreter does not
    reproduce the verdicts given, or when no line explains a violation.  When the edit search is too
    large to run (:data:`EDIT_WORK`), why is appended to ``skipped``.  With ``domain``, an edit must also
    break no intent or situation that held, and the ones it repairs are explained too; every explained id
    is added to ``fixed``."""
    assert vehicle.stimulus is not None
    ids = frozenset(diagnosed_ids(vehicle))
    ran = {o.id: o for o in obligations if o.id in ids and o.status is not Status.UNKNOWN}
    if not any(o.status is Status.VIOLATED for o in ran.values()):
        return ()
    violated = failures(vehicle, ids)
    assert violated is not None
    if any((o.status is Status.VIOLATED) != (oid in violated) for oid, o in ran.items()):
        return ()  # not the verdicts this interpreter gives: no guessing
    claims = diagnosed_claims(vehicle)
    causes: list[Cause] = []
    remaining = set(violated)
    if vehicle.actuation.mode is m.ActuationMode.EXCLUSIVE:
        explained = remaining - (failures(vehicle, ids, lenient=True) or frozenset())
        by_span: dict[m.Span | None, list[str]] = {}
        for oid, (kind, name) in claims.items():
            if oid in explained:
                by_span.setdefault(_overlap_span(vehicle, kind, name), []).append(oid)
        for span, group in by_span.items():
            causes.append(Cause(span, "guards of the exclusive logic that overlap (determinism)",
                                "where both hold the action is ambiguous; read as the intended one, these hold",
                                tuple(group)))
        remaining -= explained
    # single-line edits are searched when a table cell or an action is wrong beyond the overlap: a row
    # whose every cell is reproduced and only its printed aggregate differs can be explained by no edit
    wrong = _wrong_cells(vehicle) | {oid for oid in remaining if claims[oid][0] is Kind.ACTION}
    edits: list[Edit] = []
    if remaining & wrong:
        affordable = EDIT_WORK // max(1, edit_work(vehicle, 1))
        edits = list(itertools.islice(_edits(vehicle), affordable + 1))  # no more built than can be searched
        if len(edits) > affordable:
            if skipped is not None:
                skipped.append(f"more than {affordable} single-line edits of a circuit of {len(vehicle.circuit.neurons)} "
                               f"neurons and {len(vehicle.circuit.synapses)} synapses (over {EDIT_WORK:,} units of "
                               "verifier.obligations.diagnose.EDIT_WORK)")
            edits = []
    held = ids - violated
    claim_ids = [o.id for o in obligations]
    while remaining and edits:
        best: list[tuple[Edit, frozenset[str]]] = []
        for edit in edits:
            try:
                failed = failures(edit.vehicle, ids, held=held)
            except ValueError:  # not a circuit (a delay 0 closing a zero-delay cycle): no candidate
                continue
            if failed is None:
                continue
            explained = frozenset(remaining - failed)
            if explained:
                best.append((edit, explained))
        top = _confirmed(best, domain, fixed)
        if not top:
            break
        if len({explained for _, explained in top}) > 1:  # as many, but not the same ones: no single cause
            break
        picked = _pick(vehicle, [edit for edit, _ in top])
        if picked is None:
            break
        span, what, change, owner = picked
        explained = top[0][1]
        causes.append(Cause(span, what, change, tuple(oid for oid in claim_ids if oid in explained)))
        remaining -= explained
        fixed |= explained
        edits = [edit for edit in edits if edit.span != span and (owner is None or edit.neuron != owner)]
    present = {o.id for o in obligations}  # with --only: the causes of what ran
    shown = [replace(c, explains=tuple(oid for oid in c.explains if oid in present)) for c in causes]
    return tuple(c for c in shown if c.explains)


CONFIRMED = 64
"""At most this many of the edits that explain the most are checked against the whole domain per cause."""


def _confirmed(best: Sequence[tuple[Edit, frozenset[str]]], lazy: _Lazy,
               fixed: set[str]) -> list[tuple[Edit, frozenset[str]]]:
    """The edits that explain the most among ``best``, each with what it explains.  With ``domain``, those
    of them that also break no intent or situation that held are preferred, each then also explaining the
    claims it repairs (of those, the ones explaining the most); when every one breaks one, all of them."""
    if not best:
        return []
    most = max(len(explained) for _, explained in best)
    top = [(edit, explained) for edit, explained in best if len(explained) == most]
    domain = lazy()
    if domain is None:
        return top
    kept = []
    for edit, explained in top[:CONFIRMED]:
        repaired = domain.breaks(edit.vehicle)
        if repaired is not None:
            kept.append((edit, explained | (repaired - fixed)))
    if not kept:
        return top
    most = max(len(explained) for _, explained in kept)
    return [(edit, explained) for edit, explained in kept if len(explained) == most]


def _domain_causes(vehicle: m.Vehicle, obligations: Sequence[Obligation], lazy: _Lazy,
                   fixed: set[str]) -> tuple[Cause, ...]:
    """Rule 2b of the module docstring: violated intents and situations, while every scenario's track is
    answered right, searched among the single-line edits of the circuit (screened on the failing windows,
    confirmed over the whole domain: an edit explains the claims it repairs provided it breaks no claim
    that held, intents, situations and the scenarios' tracks alike)."""
    wanted = {o.id for o in obligations if o.status is Status.VIOLATED and o.kind in (Kind.INTENT, Kind.SITUATION)} - fixed
    if not wanted or not tracks_answered(vehicle):
        return ()
    domain = lazy()
    if domain is None:
        return ()
    targets = set(domain.violated & wanted)
    if not targets:
        return ()
    ids = frozenset(diagnosed_ids(vehicle))
    wrong = failures(vehicle, ids) or frozenset()
    held = ids - wrong
    rows = domain.rows(sorted(targets))
    affordable = EDIT_WORK // max(1, edit_work(vehicle, 1))
    edits = list(itertools.islice(_circuit_edits(vehicle), affordable))  # changed lines only: no line added
    screened: list[Edit] = []
    for edit in edits:
        try:
            if failures(edit.vehicle, ids, held=held) is None:
                continue
            near = domain.repairs(edit.vehicle, rows)  # on the failing windows only: a screen
        except ValueError:
            continue
        if near & targets:
            screened.append(edit)
    repairs: dict[int, frozenset[str]] = {}
    for k, edit in enumerate(screened[:CONFIRMED * 4]):  # the screen passes few; this bounds the domain runs
        repaired = domain.breaks(edit.vehicle)
        if repaired is not None and repaired & targets:
            repairs[k] = frozenset(repaired & targets)
    causes: list[Cause] = []
    order = list(domain.base)
    while targets and repairs:
        scored = {k: found & targets for k, found in repairs.items() if found & targets}
        if not scored:
            break
        most = max(len(found) for found in scored.values())
        top = [k for k, found in scored.items() if len(found) == most]
        if len({scored[k] for k in top}) > 1:
            break
        picked = _pick(vehicle, [screened[k] for k in top])
        if picked is None:
            break
        span, what, change, owner = picked
        explained = scored[top[0]]
        causes.append(Cause(span, what, change, tuple(oid for oid in order if oid in explained)))
        targets -= explained
        fixed |= explained
        repairs = {k: found for k, found in repairs.items()
                   if screened[k].span != span and (owner is None or screened[k].neuron != owner)}
    return tuple(causes)


EXHAUSTIVE_WINDOWS = 100_000
"""Above this many windows the unclassified ones are not enumerated to look for the intent that lost them."""


def exhaustive_cause(vehicle: m.Vehicle, obligations: Sequence[Obligation]) -> Cause | None:
    """The intent whose narrowing opened an ``exhaustive`` gap: when one intent with one of its constraints
    dropped (its ``window`` line, its ``trend`` or its ``sweep``) matches every window left unclassified and
    no other window it did not match before, and no other intent so relaxed does, the violation is located
    at that intent.  A gap no single
    relaxation closes (an intent deleted, or never written) stays at the claim, its message naming each kind
    of window left open with an example.  Windows only: not for intents over the tick's range rate."""
    from verifier.concrete.patterns import general_class, matches
    from verifier.concrete.stimulus import positions, situation_tracks

    found = next((o for o in obligations if o.id == "exhaustive" and o.status is Status.VIOLATED), None)
    stimulus = vehicle.stimulus
    if found is None or stimulus is None or not vehicle.intents or any(i.looming for i in vehicle.intents) \
            or len(positions(stimulus)) ** stimulus.window > EXHAUSTIVE_WINDOWS:
        return None
    seen = [track for track in itertools.product(positions(stimulus), repeat=stimulus.window)
            if any(sector is not None for sector, _ in track)]
    by_motion = {sc.motion: sc.action for sc in vehicle.scenarios}
    situation_action = {t: q.action for q in vehicle.situations if len(q.steps) == stimulus.window
                        for t in situation_tracks(stimulus, q)}

    @functools.cache
    def asked(track: tuple[tuple[str | None, int], ...]) -> frozenset[m.WheelAction | None]:
        """The actions the spec already asks of ``track`` (None: a class no scenario names); empty: a gap."""
        wanted: set[m.WheelAction | None] = {i.action for i in vehicle.intents if matches(stimulus, i, track)}
        motion = general_class(stimulus, track)
        if motion is not None:
            wanted.add(by_motion.get(motion))
        if track in situation_action:
            wanted.add(situation_action[track])
        return frozenset(wanted)

    any_step = m.PatternStep("*", anything=True)
    closing: list[tuple[m.Intent, str]] = []
    for intent in vehicle.intents:
        relaxed = []
        if intent.written:
            relaxed.append((replace(intent, steps=tuple(any_step for _ in intent.steps), written=False),
                            "without its window line"))
        if intent.trend is not m.Trend.ANY:
            relaxed.append((replace(intent, trend=m.Trend.ANY), f"without trend {intent.trend.value}"))
        if intent.sweep is not m.Sweep.ANY:
            relaxed.append((replace(intent, sweep=m.Sweep.ANY), f"without sweep {intent.sweep.value}"))
        for candidate, how in relaxed:
            # the whole gap, and beyond it only windows already asked the same action (first failure ends it)
            fits = all((matches(stimulus, candidate, track) if not asked(track) else
                        asked(track) == {intent.action} or not matches(stimulus, candidate, track)
                        or matches(stimulus, intent, track)) for track in seen)
            if fits:
                closing.append((intent, how))
                break
    if len(closing) != 1:
        return None
    intent, how = closing[0]
    gap = sum(1 for track in seen if not asked(track))
    return Cause(intent.span, f"intent {intent.id}'s pattern ({intent.pattern()})",
                 f"the {gap} window(s) left unclassified are all matched by it {how}: was it narrowed?",
                 ("exhaustive",))


def relocate(obligations: Sequence[Obligation], causes: Sequence[Cause]) -> tuple[Obligation, ...]:
    """``obligations`` with each explained violation located at its cause's line; its own location
    becomes a note, with the edit that removes it."""
    by_id = {oid: cause for cause in causes for oid in cause.explains}
    result = []
    for o in obligations:
        cause = by_id.get(o.id)
        if cause is None or cause.span is None or cause.span == o.span:
            result.append(o)
            continue
        notes = (f"caused by {cause.text()}",
                 *((f"the claim is written at {o.span}",) if o.span is not None else ()))
        result.append(replace(o, span=cause.span, notes=(*o.notes, *notes)))
    return tuple(result)
