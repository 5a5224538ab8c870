"""The circuit semantics as z3 terms, by bounded unrolling over the window.

The rules are those of :mod:`verifier.concrete.semantics` (``spec/SEMANTICS.md``); this is
their symbolic execution. Only the sensor inputs are z3 variables: every
potential, residual and spike is a term over the inputs, built by direct
substitution step by step (let-style), with ``z3.If`` for ``max(0, .)`` and for
the reset. With concrete inputs, ``z3.simplify`` turns every term into a
constant. The arithmetic is linear integer arithmetic because weights and
thresholds are concrete.

Symbolic inputs are unconstrained integers: add :func:`input_bounds` or
:func:`verifier.smt.domain.domain_constraints` to keep them in the sensors' range
(the interpreter rejects negative intensities).

Every function takes an explicit :class:`z3.Context`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import z3

from verifier.model import Circuit
from verifier.concrete.semantics import CompiledCircuit, Run, compile_circuit

__all__ = [
    "Encoding",
    "StateLiterals",
    "conjunction",
    "disjunction",
    "encode_circuit",
    "input_bounds",
    "run_from_model",
    "step_name",
    "symbolic_inputs",
]

INPUT_TAG = "s!"
"""Tag of sensor-input variables: sensor ``bR`` at step 2 is ``s!bR@2``."""


@dataclass(frozen=True)
class Encoding:
    """The unrolled circuit: one term per (node, step), keys are ``(id, t)`` with ``t`` in ``1..window``."""

    window: int
    inputs: dict[tuple[str, int], z3.ArithRef]
    """(sensor, t) -> s(t); every sensor at every step (silent ones are the constant 0)."""
    potentials: dict[tuple[str, int], z3.ArithRef]
    """(neuron, t) -> u(t), before the spike test."""
    residuals: dict[tuple[str, int], z3.ArithRef]
    """(neuron, t) -> v(t), after the reset."""
    spikes: dict[tuple[str, int], z3.BoolRef]
    """(neuron, t) -> spike(t)."""
    final: dict[str, z3.ArithRef]
    """Neuron -> v(T) (the constant 0 for an empty window)."""
    outputs: dict[str, z3.BoolRef]
    """Output neuron -> final >= readout."""


def conjunction(ctx: z3.Context, terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """``z3.And(*terms)`` built by the constructor it calls, without the Python-side coercion of every operand
    (about a millisecond per conjunction of twenty terms, which dominates a query built from thousands)."""
    if len(terms) == 1:
        return terms[0]
    array = (z3.Ast * len(terms))(*[t.as_ast() for t in terms])  # the terms stay referenced by ``terms``
    return z3.BoolRef(z3.Z3_mk_and(ctx.ref(), len(terms), array), ctx)


def disjunction(ctx: z3.Context, terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """``z3.Or(*terms)``, built as :func:`conjunction` is."""
    if len(terms) == 1:
        return terms[0]
    array = (z3.Ast * len(terms))(*[t.as_ast() for t in terms])
    return z3.BoolRef(z3.Z3_mk_or(ctx.ref(), len(terms), array), ctx)


class StateLiterals:
    """A vector of integer terms equal to a vector of values, as the conjunction of one literal per term and
    value, each literal built once (the carried states: hundreds of states over the same few literals)."""

    def __init__(self, ctx: z3.Context, terms: Sequence[z3.ArithRef]):
        self.ctx = ctx
        self.terms = list(terms)
        self._literals: list[dict[int, z3.BoolRef]] = [{} for _ in self.terms]

    def equals(self, state: Sequence[int]) -> z3.BoolRef:
        """``terms == state``."""
        for values, term, v in zip(self._literals, self.terms, state):
            if v not in values:
                values[v] = term == z3.IntVal(v, self.ctx)
        return conjunction(self.ctx, [values[v] for values, v in zip(self._literals, state)])


def step_name(name: str, t: int, prefix: str = "") -> str:
    """The name of the copy of variable ``name`` at step ``t``: ``f"{prefix}{name}@{t}"``."""
    return f"{prefix}{name}@{t}"


def symbolic_inputs(circuit: Circuit, window: int, ctx: z3.Context, prefix: str = "") -> dict[tuple[str, int], z3.ArithRef]:
    """Fresh z3 Int variables for every sensor at every step ``1..window``.

    Sensor ``bR`` at step 2 is named ``step_name("bR", 2, prefix + "s!")``, i.e.
    ``s!bR@2`` with the default prefix; use distinct prefixes for several runs in
    one solver. The variables are unconstrained (see :func:`input_bounds`).
    """
    return {
        (sensor.id, t): z3.Int(step_name(sensor.id, t, prefix + INPUT_TAG), ctx)
        for sensor in circuit.sensors
        for t in range(1, window + 1)
    }


def input_bounds(
    inputs: Mapping[tuple[str, int], z3.ArithRef],
    ctx: z3.Context,
    upper: int | None = None,
) -> list[z3.BoolRef]:
    """Constraints ``0 <= s`` (and ``s <= upper`` if given) on every input term."""
    constraints: list[z3.BoolRef] = []
    for term in inputs.values():
        constraints.append(term >= z3.IntVal(0, ctx))
        if upper is not None:
            constraints.append(term <= z3.IntVal(upper, ctx))
    return constraints


def _input_term(key: tuple[str, int], value: z3.ArithRef | int, ctx: z3.Context) -> z3.ArithRef:
    if not isinstance(value, (int, z3.ArithRef)):
        raise TypeError(f"input {key}: expected an int or a z3 Int term, got {value!r}")
    if isinstance(value, int):
        if value < 0:
            raise ValueError(f"input {key}: negative intensity {value}")
        return z3.IntVal(value, ctx)
    if not value.is_int():
        raise TypeError(f"input {key}: z3 term {value} is not of sort Int")
    if value.ctx != ctx:
        raise ValueError(f"input {key}: z3 term belongs to another context")
    return value


def _is_zero(term: z3.ArithRef) -> bool:
    return bool(z3.is_int_value(term)) and term.as_long() == 0


def encode_circuit(
    circuit: Circuit | CompiledCircuit,
    window: int,
    inputs: Mapping[tuple[str, int], z3.ArithRef | int],
    ctx: z3.Context,
    initial: Mapping[str, z3.ArithRef | int] | None = None,
) -> Encoding:
    """Unroll ``circuit`` over steps ``1..window`` on ``inputs``.

    ``initial`` gives ``v(0)`` of some neurons (a carried neuron's potential from the
    previous tick; a term the caller constrains to be >= 0, or an int >= 0), as
    :func:`verifier.concrete.semantics.run_circuit`'s ``initial``; every other neuron starts at 0.

    ``inputs`` maps ``(sensor, t)`` to a z3 Int term (of ``ctx``) or a concrete
    non-negative int; a missing key is silent (0), as in
    :func:`verifier.concrete.semantics.run_circuit`. Raises :class:`ValueError` for a key
    outside the circuit's sensors or the window, and for an invalid circuit (same
    checks as :func:`verifier.concrete.semantics.compile_circuit`).
    """
    compiled = circuit if isinstance(circuit, CompiledCircuit) else compile_circuit(circuit)
    circuit = compiled.circuit
    if window < 0:
        raise ValueError(f"negative window {window}")
    sensors = set(compiled.sensors)
    for key in inputs:
        name, t = key
        if name not in sensors or not 1 <= t <= window:
            raise ValueError(f"input {key}: not a sensor of the circuit at a step in 1..{window}")

    zero = z3.IntVal(0, ctx)
    terms: dict[tuple[str, int], z3.ArithRef] = {}
    for name in compiled.sensors:
        for t in range(1, window + 1):
            value = inputs.get((name, t))
            terms[(name, t)] = zero if value is None else _input_term((name, t), value, ctx)

    incoming: dict[str, list[tuple[str, int, int]]] = {name: [] for name in compiled.order}
    for synapse in circuit.synapses:
        if synapse.weight != 0:
            incoming[synapse.target].append((synapse.source, synapse.weight, synapse.delay))
    thresholds = dict(zip(compiled.order, compiled.thresholds))

    # The terms are made by the C API's constructors that z3.If, z3.Sum and the arithmetic operators of
    # the Python API call (Z3_mk_ite, Z3_mk_add, Z3_mk_mul, Z3_mk_sub, Z3_mk_gt/lt, Z3_mk_ge/le), without
    # their per-argument checks and coercions (every operand here is already an Int or Bool term of
    # ctx), and wrapped as those wrap them: the same terms, several times faster (an unrolling of the
    # whole window is built for every check over the input domain).  One subtlety is kept: ``a > b``
    # with ``a`` a plain ArithRef and ``b`` a numeral (IntNumRef, a subclass) is Python's reflected
    # ``b < a``, so z3 gets ``(< b a)``.  Each term is wrapped at once: z3 frees an unreferenced term at
    # its next call.  tests/test_agreement.py checks the unrolling against the interpreter.
    ref = ctx.ref()
    numbers: dict[int, z3.ArithRef] = {0: zero}

    def number(value: int) -> z3.ArithRef:
        if value not in numbers:
            numbers[value] = z3.IntVal(value, ctx)
        return numbers[value]

    def ite(condition: z3.BoolRef, then: z3.ArithRef, otherwise: z3.ArithRef) -> z3.ArithRef:
        term: z3.ArithRef = z3.z3._to_expr_ref(z3.Z3_mk_ite(ref, condition.as_ast(), then.as_ast(), otherwise.as_ast()), ctx)
        return term

    def apply(make: Callable[[z3.ContextObj, int, z3.Ast], z3.Ast], operands: Sequence[z3.ArithRef]) -> z3.ArithRef:
        array = (z3.Ast * len(operands))(*[a.as_ast() for a in operands])
        return z3.ArithRef(make(ref, len(operands), array), ctx)

    def compare(make: Callable[[z3.ContextObj, z3.Ast, z3.Ast], z3.Ast],
                reflected: Callable[[z3.ContextObj, z3.Ast, z3.Ast], z3.Ast],
                left: z3.ArithRef, right: z3.ArithRef) -> z3.BoolRef:
        if type(left) is z3.ArithRef and type(right) is z3.IntNumRef:  # Python calls right's reflected method
            return z3.BoolRef(reflected(ref, right.as_ast(), left.as_ast()), ctx)
        return z3.BoolRef(make(ref, left.as_ast(), right.as_ast()), ctx)

    potentials: dict[tuple[str, int], z3.ArithRef] = {}
    residuals: dict[tuple[str, int], z3.ArithRef] = {}
    spikes: dict[tuple[str, int], z3.BoolRef] = {}
    start: dict[str, z3.ArithRef] = {}
    for name, value in (initial or {}).items():
        if name not in thresholds:
            raise ValueError(f"initial potential for unknown neuron {name!r}")
        start[name] = number(value) if isinstance(value, int) else value
    for t in range(1, window + 1):
        for name in compiled.order:
            current: list[z3.ArithRef] = []
            for source, weight, delay in incoming[name]:
                tau = t - delay
                if tau < 1:
                    continue  # x(tau) = 0 before step 1
                if source in sensors:
                    signal = terms[(source, tau)]
                    if not _is_zero(signal):  # weight * signal, as IntVal(weight) * signal makes it
                        current.append(signal if weight == 1 else apply(z3.Z3_mk_mul, [number(weight), signal]))
                else:  # If(spike, IntVal(weight), 0)
                    current.append(ite(spikes[(source, tau)], number(weight), zero))
            previous = residuals[(name, t - 1)] if t > 1 else start.get(name, zero)
            if current:
                total = current[0] if len(current) == 1 else apply(z3.Z3_mk_add, current)  # z3.Sum
                before = total if t == 1 and name not in start else apply(z3.Z3_mk_add, [previous, total])
                potential = ite(compare(z3.Z3_mk_gt, z3.Z3_mk_lt, before, zero), before, zero)  # before > 0
            else:
                potential = previous  # v(t-1) >= 0 always, so max(0, v(t-1)) is v(t-1)
            threshold = number(thresholds[name])
            spike = compare(z3.Z3_mk_ge, z3.Z3_mk_le, potential, threshold)  # potential >= threshold
            potentials[(name, t)] = potential
            spikes[(name, t)] = spike
            residuals[(name, t)] = ite(spike, apply(z3.Z3_mk_sub, [potential, threshold]), potential)

    final = {neuron.id: (residuals[(neuron.id, window)] if window >= 1 else start.get(neuron.id, zero))
             for neuron in circuit.neurons}
    readout = z3.IntVal(circuit.readout, ctx)
    outputs = {name: final[name] >= readout for name in circuit.outputs}
    return Encoding(
        window=window,
        inputs=terms,
        potentials=potentials,
        residuals=residuals,
        spikes=spikes,
        final=final,
        outputs=outputs,
    )


def run_from_model(encoding: Encoding, model: z3.ModelRef | None = None) -> Run:
    """Read an :class:`Encoding` back as a concrete :class:`verifier.concrete.semantics.Run`.

    With a ``model``, every term is evaluated in it (with model completion); with
    ``None``, every term is simplified and must become a constant (concrete
    inputs). Raises :class:`ValueError` if a term does not become a constant.
    For ``window == 0`` the run has no sensor entries (the encoding has no input terms).
    """

    def number(term: z3.ArithRef) -> int:
        value = model.eval(term, model_completion=True) if model is not None else z3.simplify(term)
        if not z3.is_int_value(value):
            raise ValueError(f"term does not evaluate to an integer constant: {value}")
        return int(value.as_long())

    def truth(term: z3.BoolRef) -> bool:
        value = model.eval(term, model_completion=True) if model is not None else z3.simplify(term)
        if not (z3.is_true(value) or z3.is_false(value)):
            raise ValueError(f"term does not evaluate to a Boolean constant: {value}")
        return bool(z3.is_true(value))

    steps = range(1, encoding.window + 1)
    sensors = dict.fromkeys(name for name, _ in encoding.inputs)
    neurons = dict.fromkeys(name for name in encoding.final)
    return Run(
        window=encoding.window,
        inputs={s: tuple(number(encoding.inputs[(s, t)]) for t in steps) for s in sensors},
        potentials={n: tuple(number(encoding.potentials[(n, t)]) for t in steps) for n in neurons},
        residuals={n: tuple(number(encoding.residuals[(n, t)]) for t in steps) for n in neurons},
        spikes={n: tuple(truth(encoding.spikes[(n, t)]) for t in steps) for n in neurons},
    )
