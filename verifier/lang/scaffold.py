"""``bvverify init NAME``: a new vehicle project that ``bvverify check`` accepts as written.

:func:`skeleton_files` returns the files (pure: relative path -> text); :func:`write_skeleton`
puts them under a new directory.  The skeleton is the smallest vehicle that exercises every kind
of obligation: one requirement, one Table 1 scenario, one partition, one range sensor and one
neuron (its numbers in the project's own circuit model), a logic that backs off from a mate in
view and turns on the spot otherwise, a one-row table, and one simulated mate motion with its own
body, so ``check`` runs the closed loop too.  Each project carries its own ``models/``: a spec
finds ``models/`` in its nearest ancestor directory that has one
(:func:`verifier.lang.loader.models_root`), so the project works anywhere.
"""

from __future__ import annotations

import re
from pathlib import Path

from verifier import limits

NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

SPEC = """\
# {name}: a skeleton vehicle written by `bvverify init {name}`; every obligation holds as written.
# Check it from the directory above {name}/ with:  bvverify check {name}/{stem}.spec
# Grow it phase by phase: requirements, scenarios and situations (behaviour), partitions, sensors,
# neurons and synapses (circuit; the numbers live in models/{stem}/circuit.bvm or come from a
# synth block), guarded cases (actuation) and table rows.  The language: bvverify's spec/README.md.
vehicle {name}

note source "A skeleton: one requirement, one scenario, one neuron. Replace it with your design."

import "models/stimulus/crossing.bvm"
import "models/{stem}/circuit.bvm"

# Phase 1: behaviour definition -----------------------------------------------------------
behaviour {{
  requirement RETREAT "A mate that approaches makes the vehicle back off."
  scenario RLA {{ motion right_to_left approaching action (L-,R-) exercises RETREAT }}
  # the closed loop: contracts judged on the simulated mate motion (body: models/vehicles/)
  contract escape-faster "Whenever the mate approaches, the vehicle backs off faster than it comes."
  {{
    episode approach
    assume ticks >= 5
    assume start-in-view
    assume speed 0.3 .. 0.8
    assume settle 1
    guarantee escape-faster
    exercises RETREAT
  }}
  contract no-collision "The vehicle never touches its mate." {{ episode run  guarantee clearance > 0.2  exercises RETREAT }}
  simulate "models/mates/approach.mate"
}}

# Phase 2: behaviour partitioning ---------------------------------------------------------
partitions {{
  partition depth realizes RETREAT
}}

# Phase 3: partition realization (structure here, numbers in the imported circuit model) --
circuit {{
  sensor rng range
  neuron A in depth
  output A
  readout >= 1   # an output is true when its final potential is at least 1
}}

# Phase 4: actuation (wheel logic) --------------------------------------------------------
actuation exclusive {{
  case (L-,R-) when A    traces RETREAT   # the mate in view: back off
  otherwise (L+,R-)      traces RETREAT   # nothing in view: turn on the spot, looking around
}}

# The published final potentials the circuit must reproduce --------------------------------
table T "final potentials per scenario" {{
  columns A
  row RLA: 6   # range readings 1 + 2 + 3 + 0 of the approaching sweep, integrated by A
}}
"""

CIRCUIT = """\
# The numbers of {name}'s circuit (the structure is in {stem}.spec): thresholds, then synapses.
# Write them by hand or let `bvverify synth` find them from a synth block in the spec.
# A's threshold lies above any sum of range readings over the window (4 steps x intensity 3), so A
# never spikes: it integrates the reading, and its final potential is >= 1 (true) whenever the mate
# was in view during the window.
circuit {{
  set threshold A 13

  synapse rng -> A excitatory weight 1 delay 0
}}
"""

STIMULUS = """\
# Stimulus model: how a mate motion becomes sensor input over the circuit's window (4 steps).
# The mate crosses the field of view one bearing sector per step (right-to-left visits R, C, L);
# at each step it has a proximity level (1 far, 2 middle, 3 near) given by its depth change; a
# bearing sensor reads that level while the mate is in its sector, a range sensor while it is in view.
stimulus crossing {
  window 4
  sectors R C L
  proximity approaching 1 2 3
  proximity straight    2 2 2
  proximity distancing  3 2 1
  intensity max 3
}
"""

BODY = """\
# Kinematic body of {name} for the closed loop (`bvverify sim`, the spec's `simulate` lines).
# One `key = value` per line, every key required; metres, seconds, degrees.
axle_length  = 0.20   # m, distance between the wheels
max_speed    = 0.30   # m/s, each wheel speed stays in [-max_speed, max_speed]
speed_step   = 0.15   # m/s, the change one '+' or '-' of a wheel action makes per control tick
initial_left  = 0.0
initial_right = 0.0
start_x       = 0.0
start_y       = 0.0
start_heading = 90    # degrees counter-clockwise from +x: facing +y
field_of_view = 90    # degrees, split into one equal sector per stimulus sector (R, C, L)
proximity_radii = 0.5 1.0 2.0   # m: level 3 within 0.5, 2 within 1.0, 1 within 2.0, beyond out of view
"""

MATE = """\
# A mate that comes straight at the vehicle, stops, and walks away (the `phase` tags are labels;
# the contracts find the approach by geometry).  The vehicle starts at (0, 0) facing +y.
start 0 1.5 270
line 0.8 speed 0.10 phase approach
pause 1 phase hesitate
turn 180
line 0.8 speed 0.10 phase retreat
"""


def check_name(name: str) -> str | None:
    """Why ``name`` cannot name a vehicle, or None (its longest file name, ``NAME.vehicle``, must fit a
    name of the file system: :data:`verifier.limits.PATH_COMPONENT_BYTES`)."""
    if not NAME.match(name):
        return f"{name!r} is not a vehicle name (a letter, then letters, digits or _)"
    longest = limits.PATH_COMPONENT_BYTES - len(".vehicle")
    if len(name) > longest:
        return f"a vehicle name is at most {longest} characters (its body file is NAME.vehicle), not {len(name)}"
    return None


def skeleton_files(name: str) -> dict[str, str]:
    """The project's files as relative path -> text; the spec is ``<name lower-cased>.spec``."""
    stem = name.lower()
    values = {"name": name, "stem": stem}
    return {
        f"{stem}.spec": SPEC.format(**values),
        f"models/{stem}/circuit.bvm": CIRCUIT.format(**values),
        "models/stimulus/crossing.bvm": STIMULUS,
        f"models/vehicles/{stem}.vehicle": BODY.format(**values),
        "models/mates/approach.mate": MATE,
    }


def write_skeleton(directory: Path, name: str) -> list[Path]:
    """Write :func:`skeleton_files` under ``directory`` (which must not exist or be empty); the paths written."""
    from verifier.lang.files import write_atomically

    written = []
    for relative, text in skeleton_files(name).items():
        path = directory / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, text)
        written.append(path)
    return written
