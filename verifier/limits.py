"""Every input limit of bvverify, in one place.

Each limit is a module constant (what the code checks) and a row of :data:`TABLE` (what
spec/README.md lists; ``tests/test_limits.py`` keeps the two in step).  A value exactly at a
limit is accepted; one past it is a located error (``file:line:col: error: ...``, exit 2).
The limits are set so that anything within them finishes in bounded time and memory.
"""

from __future__ import annotations

from verifier.records import record

# Files ---------------------------------------------------------------------------------------
SOURCE_BYTES = 500_000
"""A spec or model file (.spec, .bvm).  Parsing costs about 0.4 ms per statement line (lark, the
transform and the checks of the tree): at 2 MB a file of table rows took 20 s of CPU, so this is
the limit that keeps any accepted file parsing in a few seconds."""
TOTAL_SOURCE_BYTES = 2_500_000
"""A spec and every file it imports, together.  It admits the 10,000-neuron circuit of benchmarks/bench_grid.py
(2.05 MB, issue 30); what bounds their parse is :data:`TOTAL_TOKENS`."""
TOTAL_TOKENS = 500_000
"""Tokens (words, numbers, strings and punctuation marks; comments are none) of a spec and every file it imports,
together.  Parsing costs about 12 to 25 us a token (lark, the tree and its transform), whatever the bytes: a
spec with imports of 2.5 MB of ``output a,b,...`` lines (1.25 million tokens) took 31 s of CPU and 488 MiB to load, the
10,000-neuron circuit of 2.05 MB (381,000 tokens) 4.6 s.  At this limit a hostile spec loads in about the time
of one at the previous 1,000,000-byte limit (benchmarks/results/issue30_status.md)."""
SIM_FILE_BYTES = 1_000_000
"""A body (.vehicle) or mate (.mate) file."""
NIR_BYTES = 64_000_000
"""A NIR graph file read by ``bvverify import-nir`` (HDF5)."""
IMPORTED_FILES = 64
"""Files a spec imports, transitively."""
PATH_CHARS = 1024
"""An ``import``, ``simulate`` or synth ``output`` path, in characters."""
PATH_COMPONENT_BYTES = 255
"""One name between slashes of such a path, in UTF-8 bytes (the usual file-system limit)."""

# Spec language -------------------------------------------------------------------------------
NUMBER_DIGITS = 12
"""Significant digits of an integer literal (every numeric limit below is far smaller)."""
GUARD_DEPTH = 100
"""How deeply a guard nests: each ``not`` and each further operand of an ``and``/``xor``/``or``
chain is one operator deeper."""
GUARD_NAMES = 1000
"""Names (output references) in one guard."""
NEURONS = 10_000
"""What a circuit costs to check is bounded by :data:`NEURON_STEPS` and :data:`SYNAPSE_STEPS` (window x size); the
neuron count bounds the model's size and its loading (10,000 at window 4: benchmarks/bench_grid.py --up)."""
SYNAPSES = 50_000
WINDOW = 64
"""Steps of the stimulus window."""
DELAY = 16
"""Synaptic delay, in steps."""
WEIGHT = 1000
THRESHOLD = 1000
"""Firing threshold and readout level."""
CELL = 1_000_000
"""A table cell's value."""
SECTORS = 32
"""Bearing sectors of a stimulus model."""
INTENSITY = 16
"""A stimulus model's ``intensity max``."""
CLASS_WINDOWS = 4096
"""Windows of one perception class, ``intensity ** sectors``: the ``perception`` obligations and
``synth``'s ``require perception`` enumerate them one solver query each."""
SITUATION_WINDOWS = 4096
"""Windows one situation stands for when ``synth`` enumerates them."""
INTENTS = 64
"""``intent`` declarations of a spec: every pair with different actions is checked for a common window
at load time."""
RATE_LEVELS = 9
"""Range-rate levels of a stimulus model (``rates``)."""
WHEEL_LEVEL = 16
"""Own wheel-speed levels of a stimulus model (``wheels LOW .. HIGH``), in absolute value."""
CARRY = 64
"""The ceiling of a carried neuron (``carry N``)."""
CARRIED_STATES = 4096
"""Carried states (one potential per carried neuron) whose reachability is computed exactly; above it the
obligations quantify over every state up to the ceilings (an over-approximation the message states)."""
NEURON_STEPS = 100_000
"""The unrolled transition system: window × neurons."""
SYNAPSE_STEPS = 1_000_000
"""The unrolled transition system: window × synapses."""
BOUND_STEPS = 256
"""Steps of the run an activity bound (``bounds { steps N }``) is owed on; the unrolling over them
must also stay within :data:`NEURON_STEPS` and :data:`SYNAPSE_STEPS`."""
BOUND_LIMIT = 1_000_000
"""The largest limit an activity bound may declare."""

STATISTICAL_SAMPLES = 10_000
"""``samples N`` of a contract's statistical guarantee: closed-loop runs ``check`` makes for it.  A run
of a contract motion takes about 1 ms (benchmarks/bench_smc.py), so the limit keeps one statistical
obligation, redraws included, within seconds."""
STATISTICAL_DRAWS_PER_SAMPLE = 4
"""Motions drawn per declared sample at most: a draw whose run does not exercise the contract is
redrawn, up to ``STATISTICAL_DRAWS_PER_SAMPLE * samples`` draws in all."""
STATISTICAL_SEED = 2**32 - 1
"""The largest ``seed S`` of a statistical guarantee."""

# Simulation (.vehicle, .mate, sim) -----------------------------------------------------------
MATE_SEGMENTS = 10_000
"""Statements of one mate script."""
MATE_DURATION_S = 10_000.0
"""A mate script's total duration, in seconds."""
LENGTH_M = 1_000_000.0
"""Any position, distance, radius or body length, in metres (absolute value)."""
SPEED_M_S = 1000.0
"""Any speed, in metres per second."""
ANGLE_DEG = 1_000_000.0
"""Any angle or heading, in degrees (absolute value)."""
PROXIMITY_RADII = INTENSITY
"""Proximity radii of a body (one per intensity level)."""
SIM_TICKS = 1_000_000
"""Control ticks of one simulation (``sim``: duration / dt)."""
DT_S = (0.001, 60.0)
"""``sim --dt``, in seconds."""
CONTROL_TICK_RANGE_S = (0.01, 60.0)
"""A body's ``control_tick``, in seconds: at least 0.01 s, so that ``check`` and ``fuzz`` simulate at
most :data:`SIM_TICKS` ticks of the longest mate script (:data:`MATE_DURATION_S`)."""

# Output --------------------------------------------------------------------------------------
ERRORS_SHOWN = 100
"""Diagnostics printed for one input (the count of all follows)."""

# Command line --------------------------------------------------------------------------------
TIMEOUT_S = 86_400.0
"""``--timeout``, in seconds."""
ALTERNATIVES = 64
"""``synth --alternatives N``: optima counted per layer and choice."""
RECONSTRUCTIONS = 256
"""``synth --alternatives``: whole circuits listed (and checked); a count that would give more is cut short."""


@record
class LimitRow:
    """One documented limit: where it applies, the largest value accepted, its unit."""

    what: str
    value: str
    unit: str


TABLE: tuple[LimitRow, ...] = (
    LimitRow("size of a .spec or .bvm file", f"{SOURCE_BYTES:,}", "bytes"),
    LimitRow("size of a spec and its imports together", f"{TOTAL_SOURCE_BYTES:,}", "bytes"),
    LimitRow("tokens of a spec and its imports together", f"{TOTAL_TOKENS:,}", "tokens (words, numbers, strings, marks)"),
    LimitRow("size of a .vehicle or .mate file", f"{SIM_FILE_BYTES:,}", "bytes"),
    LimitRow("files imported, transitively", f"{IMPORTED_FILES}", "files"),
    LimitRow("size of a NIR graph file (import-nir)", f"{NIR_BYTES:,}", "bytes"),
    LimitRow("an import / simulate / synth output path", f"{PATH_CHARS}", "characters, no NUL or control character"),
    LimitRow("one name in such a path", f"{PATH_COMPONENT_BYTES}", "bytes (UTF-8)"),
    LimitRow("digits of an integer literal", f"{NUMBER_DIGITS}", "digits"),
    LimitRow("guard nesting depth", f"{GUARD_DEPTH}", "operators"),
    LimitRow("names in one guard", f"{GUARD_NAMES:,}", "names"),
    LimitRow("neurons", f"{NEURONS:,}", "neurons"),
    LimitRow("synapses", f"{SYNAPSES:,}", "synapses"),
    LimitRow("window", f"1..{WINDOW}", "steps"),
    LimitRow("synaptic delay", f"0..{DELAY}", "steps"),
    LimitRow("synaptic weight", f"1..{WEIGHT}", "(magnitude)"),
    LimitRow("threshold, readout level", f"1..{THRESHOLD}", "(potential)"),
    LimitRow("table cell", f"0..{CELL:,}", "(value)"),
    LimitRow("bearing sectors", f"{SECTORS}", "sectors"),
    LimitRow("intensity max", f"1..{INTENSITY}", "levels"),
    LimitRow("windows of a perception class (intensity ^ sectors)", f"{CLASS_WINDOWS:,}", "windows"),
    LimitRow("windows of a situation (synth)", f"{SITUATION_WINDOWS:,}", "windows"),
    LimitRow("intents of a spec", f"{INTENTS}", "intents"),
    LimitRow("range-rate levels of a stimulus model", f"2..{RATE_LEVELS}", "levels"),
    LimitRow("own wheel-speed levels of a stimulus model", f"-{WHEEL_LEVEL}..{WHEEL_LEVEL}", "levels"),
    LimitRow("ceiling of a carried neuron (carry N)", f"1..{CARRY}", "(potential)"),
    LimitRow("carried states computed exactly", f"{CARRIED_STATES:,}", "states"),
    LimitRow("window × neurons", f"{NEURON_STEPS:,}", "neuron-steps"),
    LimitRow("window × synapses", f"{SYNAPSE_STEPS:,}", "synapse-steps"),
    LimitRow("steps of an activity-bound run (`check --activity K`: K × window)", f"1..{BOUND_STEPS}", "steps"),
    LimitRow("limit of an activity bound", f"0..{BOUND_LIMIT:,}", "(spikes, potential)"),
    LimitRow("samples of a statistical guarantee", f"1..{STATISTICAL_SAMPLES:,}", "closed-loop runs"),
    LimitRow("motions drawn for a statistical guarantee", f"{STATISTICAL_DRAWS_PER_SAMPLE} x samples",
        "motions (redraws included)"),
    LimitRow("seed of a statistical guarantee", f"0..{STATISTICAL_SEED:,}", "(integer)"),
    LimitRow("statements of a mate script", f"{MATE_SEGMENTS:,}", "statements"),
    LimitRow("duration of a mate script", f"{MATE_DURATION_S:,.0f}", "s"),
    LimitRow("positions, distances, radii, body lengths", f"±{LENGTH_M:,.0f}", "m (finite)"),
    LimitRow("speeds", f"{SPEED_M_S:,.0f}", "m/s (finite)"),
    LimitRow("angles, headings", f"±{ANGLE_DEG:,.0f}", "degrees (finite)"),
    LimitRow("proximity radii of a body", f"{PROXIMITY_RADII}", "radii"),
    LimitRow("simulation ticks (sim: duration / dt)", f"{SIM_TICKS:,}", "ticks"),
    LimitRow("sim --dt", f"{DT_S[0]:g}..{DT_S[1]:g}", "s"),
    LimitRow("control_tick of a .vehicle body", f"{CONTROL_TICK_RANGE_S[0]:g}..{CONTROL_TICK_RANGE_S[1]:g}", "s"),
    LimitRow("--timeout", f"{TIMEOUT_S:,.0f}", "s"),
    LimitRow("synth --alternatives N", f"2..{ALTERNATIVES}", "optima per layer"),
    LimitRow("circuits synth --alternatives lists and checks", f"{RECONSTRUCTIONS}", "circuits"),
    LimitRow("errors printed for one input (all are counted)", f"{ERRORS_SHOWN}", "errors"),
)
"""The limits as spec/README.md lists them."""


def markdown_table() -> str:
    """:data:`TABLE` as the Markdown table in spec/README.md."""
    lines = ["| limit | largest accepted | unit |", "|---|---|---|"]
    lines += [f"| {row.what} | {row.value} | {row.unit} |" for row in TABLE]
    return "\n".join(lines) + "\n"
