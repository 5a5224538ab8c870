"""One notation for what every output shows: an output vector, and a window of mate positions.

* :func:`output_vector`: the output neurons' truth values in the circuit's declared order, ``1001``.
* :func:`track_text`: a window as the DSL writes a situation step by step -- ``_`` out of view, else
  the sector and the proximity level, ``R3 C2 L1 _`` -- so a window printed anywhere can be pasted
  into a ``situation`` line.
* :func:`vcd_codes`: the signal identifiers of every VCD file bvverify writes.
* :func:`synapse_lines`: a circuit file's synapse lines, in columns (``.bvm`` files synth and import-nir write).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from verifier.model import Synapse

__all__ = ["output_vector", "output_vector_of", "synapse_lines", "track_text", "vcd_codes"]


def output_vector(values: Iterable[bool]) -> str:
    """``1`` or ``0`` per output, in the order given."""
    return "".join("1" if value else "0" for value in values)


def output_vector_of(values: Mapping[str, bool], outputs: Sequence[str]) -> str:
    """:func:`output_vector` of the named outputs, in the order of ``outputs``."""
    return output_vector(values[name] for name in outputs)


def synapse_lines(synapses: Sequence[Synapse]) -> list[str]:
    """One ``synapse SRC -> DST KIND weight W delay D`` line per synapse, indented, its ends in aligned columns."""
    width_src = max([len(s.source) for s in synapses] + [1])
    width_dst = max([len(s.target) for s in synapses] + [1])
    return [f"  synapse {s.source:<{width_src}} -> {s.target:<{width_dst}} {s.kind.value:<10} "
            f"weight {s.magnitude} delay {s.delay}" for s in synapses]


def track_text(track: Iterable[tuple[str | None, int]]) -> str:
    """The window in situation notation: ``_`` out of view, else sector and level (``C3``)."""
    return " ".join("_" if sector is None else f"{sector}{level}" for sector, level in track)


def vcd_codes() -> Iterator[str]:
    """VCD identifier codes in order: printable ASCII ``!``..``~``, then pairs of them."""
    alphabet = [chr(c) for c in range(33, 127)]
    yield from alphabet
    for a in alphabet:
        for b in alphabet:
            yield a + b
