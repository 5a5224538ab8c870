"""``no-collision`` over every planar mate motion of a class, by a finite abstraction (issue 28, item 2).

**The class** ``(LO, HI, B, V)``: the mate starts ``LO..HI`` m from the vehicle's start position, at a bearing
within ``±B`` of its start heading, and moves on any path at a speed of at most ``V`` (turning as it likes).

**The abstract state** at a tick's start: the *cell* of the mate's position in the vehicle's own frame (a
polar grid: rings of the distance, sectors of the bearing, whose edges include every proximity radius, every
sector edge of the perception and the start region's edges; beyond sensing, *far* cells by bearing), and the
vehicle's two wheel speeds (the finite set ``apply_action`` reaches).  A circuit that reads the tick context is not abstracted (its
carried state and range rate would multiply the states by the thousands).

**Every concrete tick is over-approximated** (spec/SEMANTICS.md, *Planar abstraction*): with ``e_k = k V dt/W``
the farthest the mate can be at sub-step ``k`` from where it was at the tick's start,

* window step ``k`` can read every perception code whose region (a sector and a level bin, or out of view)
  comes within ``e_k`` of the cell -- an exact distance between two annular sectors of the same frame;
* the tick is *unsafe* when the vehicle's own position at sub-step ``k`` (on its exact arc) comes within
  ``c + e_k`` of the cell;
* the next cell is any cell within ``δ + V dt`` of the image of the cell's covering points (each within ``δ``
  of every point of its patch) under the vehicle's rigid motion over the tick (a far cell's: by its bearings,
  :meth:`Abstraction._far_successors`);
* the next wheel speeds are those of the decision on any window of the step-wise code sets (the interpreter's,
  memoised).

Every closed-loop run of the class is therefore a path of the abstraction from an initial state (a cell that
meets the start region, the body's initial wheels).  When no unsafe state is reachable, the contract holds for
every planar motion of the class and every horizon (*proved*).  Otherwise the shortest abstract paths to unsafe
states are *concretised* (:mod:`verifier.sim.planar_paths`): a motion that realises one is replayed in the
simulator (*violated*, or *unknown, beyond the body* when the flee witness collides too); one that no motion
realises is *spurious*, never a violation.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterator, Sequence

import numpy as np

from verifier.model import Vehicle, WheelAction
from verifier.records import record
from verifier.results import Status
from verifier.sim.perception import make_perception
from verifier.sim.contracts import Sample
from verifier.sim.run import Controller, Trajectory
from verifier.sim.vehicle import Body, advance, apply_action
from verifier.concrete.stimulus import Position

__all__ = ["GRIDS", "Abstraction", "PlanarClass", "PlanarGrid", "PlanarResult", "State", "abstract", "abstract_image", "path_to",
           "reach", "unsound_steps"]

EPSILON = 1e-9
"""Every distance test is widened by this much (m): rounding cannot move a point out of a region it touches."""
FAR = 1e9
"""The far cell's outer radius (m): no mate is this far."""

Wheels = tuple[float, float]
State = tuple[int, Wheels]
"""A cell index and the wheel speeds during the tick."""
Window = tuple[Position, ...]


@record
class PlanarClass:
    """Every planar mate motion starting ``start[0]..start[1]`` m from the start position, within ``±bearing``
    radians of the start heading, at speeds up to ``speed`` m/s."""

    start: tuple[float, float]
    bearing: float
    speed: float

    def text(self) -> str:
        return (f"every planar motion starting {self.start[0]:g}..{self.start[1]:g} m from the start position at "
                f"bearings within ±{math.degrees(self.bearing):g} deg of the start heading, at speeds up to "
                f"{self.speed:g} m/s")


@record
class PlanarGrid:
    """The cells: rings ``ring`` m deep, sectors at most ``arc`` m wide along their outer edge, both refined at
    every perception edge and the start region's; ``patch``: the covering points' patch size (m)."""

    ring: float = 0.05
    arc: float = 0.1
    patch: float = 0.025
    near: float = 0.0
    """Within this distance (m), rings, sectors and patches are halved: where collisions are decided."""


@record
class PlanarResult:
    contract: str
    status: Status
    message: str
    klass: PlanarClass
    cells: int = 0
    states: int = 0
    """Reachable abstract states."""
    mate: str | None = None
    spurious: int = 0
    """Abstract counterexamples no motion realises."""
    seconds: float = 0.0
    searched: int = 0
    """Motions a seeded search simulated (a circuit the abstraction does not cover); 0: the abstraction decided."""


def _angle_edges(cuts: Sequence[float], width: float, radius: float) -> list[float]:
    """Edges in ``[-pi, pi]`` that include ``cuts``, with gaps at most ``width`` m long at ``radius``."""
    base = sorted({-math.pi, math.pi, *(c for c in cuts if -math.pi < c < math.pi)})
    edges = [base[0]]
    for low, high in zip(base, base[1:]):
        pieces = max(1, math.ceil((high - low) * max(radius, 1e-9) / width - 1e-9))
        edges += [low + (high - low) * (k + 1) / pieces for k in range(pieces)]
    edges[-1] = math.pi
    return edges


class Abstraction:
    """The cells, their geometry, and the abstract transitions of one vehicle on one body (memoised)."""

    def __init__(self, vehicle: Vehicle, body: Body, klass: PlanarClass, clearance: float,
                 grid: PlanarGrid | None = None, controller: Controller | None = None):
        grid = grid or PlanarGrid()
        stimulus = vehicle.stimulus
        assert stimulus is not None
        self.vehicle, self.body, self.klass, self.clearance, self.grid = vehicle, body, klass, clearance, grid
        self.perception = perception = make_perception(body, stimulus)
        self.controller = controller or Controller(vehicle)
        self.window = stimulus.window
        self.dt = body.control_tick
        self.reach = klass.speed * self.dt
        half = perception.half_fov
        sectors = len(perception.sectors)
        self.sector_edges = [-half + 2 * half * j / sectors for j in range(sectors + 1)]
        self.far = perception.radii[-1] + self.reach
        starts = [r for r in klass.start if 0 < r < self.far]
        fine = np.arange(0.0, min(grid.near, self.far), grid.ring / 2).tolist() if grid.near > 0 else []
        rings = sorted({*fine, *np.arange(0.0, self.far, grid.ring).tolist(), *perception.radii, *starts, self.far})
        rings = [r for k, r in enumerate(rings) if k == 0 or r - rings[k - 1] > 1e-9]
        cells = []
        for low, high in zip(rings, rings[1:]):
            arc = grid.arc / 2 if high <= grid.near + 1e-9 else grid.arc
            edges = _angle_edges([*self.sector_edges, 0.0, -klass.bearing, klass.bearing], arc, high)
            cells += [(low, high, a, b) for a, b in zip(edges, edges[1:])]
        self.first_far = len(cells)
        outer = _angle_edges([*self.sector_edges, 0.0, -klass.bearing, klass.bearing], grid.arc, self.far)
        cells += [(self.far, FAR, a, b) for a, b in zip(outer, outer[1:])]  # beyond sensing, by bearing
        self.cells = np.array(cells)
        self.trig = np.stack([np.cos(self.cells[:, 2]), np.sin(self.cells[:, 2]), np.cos(self.cells[:, 3]),
                              np.sin(self.cells[:, 3])], axis=1)
        self.rings = np.array(rings)
        self._ring_cells: list[list[int]] = [[] for _ in rings]
        for index, (low, _, _, _) in enumerate(cells):
            self._ring_cells[rings.index(low)].append(index)
        self.ring_first = np.array([cells[0] for cells in self._ring_cells] + [len(cells)])
        """The first cell of each ring (the far ring last), and one past the last cell."""
        self.ring_ends = np.array([*rings[1:], FAR])
        self._cover()
        self.regions = self._regions()
        self._codes: dict[int, tuple[tuple[Position, ...], ...]] = {}
        self._actions: dict[int, dict[WheelAction | None, Window]] = {}
        self._successors: dict[tuple[int, Wheels], np.ndarray] = {}
        self._motion: dict[Wheels, tuple[list[tuple[float, float]], tuple[float, float, float]]] = {}

    # ------------------------------------------------------------------------------------------ geometry
    def _cover(self) -> None:
        """Covering points of every cell and their radius ``δ`` (every point of a patch is within ``δ`` of its
        centre: ``δ² <= (Δρ/2)² + ρ_m ρ_1 (Δφ/2)²``, since ``1 - cos x <= x²/2``)."""
        points, owners, radii = [], [], []
        for index, (r0, r1, a0, a1) in enumerate(self.cells[:self.first_far]):
            patch = self.grid.patch / 2 if r1 <= self.grid.near + 1e-9 else self.grid.patch
            n_r = max(1, math.ceil((r1 - r0) / patch - 1e-9))
            n_a = max(1, math.ceil((a1 - a0) * r1 / patch - 1e-9))
            dr, da = (r1 - r0) / n_r, (a1 - a0) / n_a
            delta = 0.0
            for i in range(n_r):
                outer = r0 + (i + 1) * dr
                middle = outer - dr / 2
                delta = max(delta, math.sqrt((dr / 2) ** 2 + middle * outer * (da / 2) ** 2))
                for j in range(n_a):
                    angle = a0 + (j + 0.5) * da
                    points.append((middle * math.cos(angle), middle * math.sin(angle)))
                    owners.append(index)
            radii.append(delta)
        self.cover_points = np.array(points)
        self.cover_owner = np.array(owners)
        self.cover_start = np.searchsorted(self.cover_owner, np.arange(len(self.cells)))
        self.cover_radius = np.array([*radii, *([0.0] * (len(self.cells) - self.first_far))])

    def distances(self, x: np.ndarray, y: np.ndarray, cells: np.ndarray | None = None) -> np.ndarray:
        """Exact distances from the points ``(x, y)`` (frame of the cells) to the cells (all, or ``cells``):
        inside a cell's angular range (every cell is at most ``pi`` wide) the radial gap, else the nearer of its
        two radial edges."""
        c = self.cells if cells is None else self.cells[cells]
        t = self.trig if cells is None else self.trig[cells]
        r0, r1 = c[:, 0][None, :], c[:, 1][None, :]
        x, y = x[:, None], y[:, None]
        rho = np.hypot(x, y)
        along0 = x * t[:, 0][None, :] + y * t[:, 1][None, :]  # rho cos(phi - a0)
        along1 = x * t[:, 2][None, :] + y * t[:, 3][None, :]
        cross0 = y * t[:, 0][None, :] - x * t[:, 1][None, :]  # rho sin(phi - a0)
        cross1 = x * t[:, 3][None, :] - y * t[:, 2][None, :]  # rho sin(a1 - phi)
        inside = (cross0 >= -1e-12) & (cross1 >= -1e-12)
        radial = np.maximum(np.maximum(r0 - rho, rho - r1), 0.0)
        edge = np.minimum(_to_edge(rho, along0, r0, r1), _to_edge(rho, along1, r0, r1))
        return np.where(inside, radial, edge)  # type: ignore[no-any-return]

    def motion(self, wheels: Wheels) -> tuple[list[tuple[float, float]], tuple[float, float, float]]:
        """The vehicle's position at each sub-step of a tick and its pose at the end, in the tick-start frame."""
        found = self._motion.get(wheels)
        if found is None:
            left, right = wheels
            axle = self.body.axle_length
            steps = [(0.0, 0.0)] + [advance((0.0, 0.0, 0.0), left, right, k * self.dt / self.window, axle)[:2]
                                    for k in range(1, self.window)]
            found = (steps, advance((0.0, 0.0, 0.0), left, right, self.dt, axle))
            self._motion[wheels] = found
        return found

    def _regions(self) -> list[tuple[Position, list[tuple[float, float, float, float]]]]:
        """Each perception code and its region in the vehicle frame, as annular sectors (closed)."""
        p = self.perception
        regions: list[tuple[Position, list[tuple[float, float, float, float]]]] = []
        low = 0.0
        for radius, level in zip(p.radii, p.levels):
            for j, sector in enumerate(p.sectors):
                regions.append(((sector, level), [(low, radius, self.sector_edges[j], self.sector_edges[j + 1])]))
            low = radius
        half = p.half_fov
        regions.append(((None, 0), [(p.radii[-1], FAR, -math.pi, math.pi), (0.0, FAR, half, math.pi),
                                    (0.0, FAR, -math.pi, -half)]))
        return regions

    def codes(self, cell: int) -> tuple[tuple[Position, ...], ...]:
        """Per window step, every code the mate can be read as, starting the tick in ``cell``."""
        found = self._codes.get(cell)
        if found is None:
            box = tuple(float(v) for v in self.cells[cell])
            near_origin = box[0]  # the cell's distance from the vehicle's position at the tick's start
            steps = []
            for k in range(self.window):
                reach = k * self.reach / self.window + EPSILON
                if near_origin <= reach:  # the mate may be at the vehicle's own position, where the bearing is moot
                    steps.append(tuple(code for code, _ in self.regions))
                    continue
                steps.append(tuple(code for code, parts in self.regions
                                   if min(_sector_distance(box, part) for part in parts) <= reach))
            found = tuple(steps)
            self._codes[cell] = found
        return found

    # ------------------------------------------------------------------------------------------ transitions
    def windows(self, cell: int) -> Iterator[Window]:
        return itertools.product(*self.codes(cell))

    def actions(self, cell: int) -> dict[WheelAction | None, Window]:
        """Each decision some window of the cell gives (None: the speeds kept), with the first such window."""
        found = self._actions.get(cell)
        if found is None:
            found = {}
            for window in self.windows(cell):
                found.setdefault(self.controller.decide(window).wheel, window)
            self._actions[cell] = found
        return found

    def decisions(self, cell: int, wheels: Wheels) -> dict[Wheels, Window]:
        """The wheel speeds of the next tick for each window the cell allows, with one window that gives them."""
        found: dict[Wheels, Window] = {}
        for wheel, window in self.actions(cell).items():
            after = wheels if wheel is None else apply_action(wheels[0], wheels[1], wheel, self.body)
            found.setdefault(after, window)
        return found

    def unsafe(self, cell: int, wheels: Wheels) -> int | None:
        """The first sub-step at which the vehicle may come within the clearance of a mate that started the tick
        in ``cell`` (None: none)."""
        steps, _ = self.motion(wheels)
        x = np.array([s[0] for s in steps])
        y = np.array([s[1] for s in steps])
        gaps = self.distances(x, y, np.array([cell]))[:, 0]
        for k, gap in enumerate(gaps):
            if gap <= self.clearance + k * self.reach / self.window + EPSILON:
                return k
        return None

    def successors(self, cell: int, wheels: Wheels) -> np.ndarray:
        """The cells the mate can start the next tick in: within ``δ + V dt`` of the cell's covering points,
        moved into the vehicle's frame at the tick's end."""
        key = (cell, wheels)
        found = self._successors.get(key)
        if found is not None:
            return found
        _, (ex, ey, turn) = self.motion(wheels)
        cos, sin = math.cos(turn), math.sin(turn)
        if cell >= self.first_far:
            found = self._far_successors(cell, ex, ey, turn)
        else:
            points = self.cover_points[self.cover_start[cell]:self.cover_start[cell + 1]]
            dx, dy = points[:, 0] - ex, points[:, 1] - ey
            x, y = cos * dx + sin * dy, -sin * dx + cos * dy
            radius = self.cover_radius[cell] + self.reach + EPSILON
            rho = np.hypot(x, y)
            # only the rings the points can reach (cells are stored ring by ring, the far ones last)
            first = int(np.searchsorted(self.ring_ends, rho.min() - radius, side="left"))
            last = int(np.searchsorted(self.rings, rho.max() + radius, side="right"))
            candidates = np.arange(self.ring_first[first], self.ring_first[min(last, len(self.ring_first) - 1)])
            near = (self.distances(x, y, candidates) <= radius).any(axis=0)
            found = candidates[near]
        self._successors[key] = found
        return found

    def _far_successors(self, cell: int, ex: float, ey: float, turn: float) -> np.ndarray:
        """The cells a mate beyond sensing (``ρ >= R``, bearing in ``[a0, a1]``) can be in after the tick: at least
        ``R - |e| - V dt`` away, at a bearing within the bearings of the sector moved by the vehicle's displacement
        ``e`` and widened by the mate's reach ``V dt``, turned by the vehicle's rotation.  Each edge ``a`` of the
        sector moved and widened is a half-strip capped by the disc of radius ``V dt`` around ``c = R u(a) - e``:
        its bearings lie between ``a`` (at infinity) and ``arg c ± asin(V dt / |c|)`` (the cap), and the bearings
        of the moved arc between its two ends.  A point ``ρ u(a) - e`` is turned from ``a`` by ``asin(s / |q|)``,
        ``s = -e . u⊥(a)``, and the mate's reach widens it by ``asin(V dt / |q|)``: the same denominator, so when
        ``s > V dt`` every bearing of that side is strictly inside ``a`` (the edge is open: a neighbour that only
        touches it is no successor), else the cap is the extreme."""
        r0, _, a0, a1 = (float(v) for v in self.cells[cell])
        shift = math.hypot(ex, ey)
        bound = r0 - shift - self.reach - EPSILON
        if shift + self.reach >= r0 - 1e-9:
            return np.nonzero(self.cells[:, 1] >= bound)[0]
        corners = [math.remainder(math.atan2(r0 * math.sin(a) - ey, r0 * math.cos(a) - ex) - a0, 2 * math.pi)
                   for a in (a0, a1)]
        widen = math.asin(self.reach / (r0 - shift))
        inward = (ex * math.sin(a0) - ey * math.cos(a0), -(ex * math.sin(a1) - ey * math.cos(a1)))
        open_ = tuple(s > self.reach + 1e-9 for s in inward)  # toward the inside of the sector, beyond the reach
        low = a0 + (1e-12 if open_[0] else min(0.0, corners[0] - widen) - 1e-9) - turn
        high = a0 + ((a1 - a0) - 1e-12 if open_[1] else max(a1 - a0, corners[1] + widen) + 1e-9) - turn
        cells = self.cells
        start = np.mod(cells[:, 2] - low, 2 * math.pi)
        overlap = (start <= high - low) | (np.mod(low - cells[:, 2], 2 * math.pi) <= cells[:, 3] - cells[:, 2])
        return np.nonzero((cells[:, 1] >= bound) & overlap)[0]

    def initial(self) -> list[State]:
        """The cells of the class's start region, at the body's initial wheel speeds.  Its radii and bearings are
        cell edges, so the region is the union of the cells inside it (a cell that only touches it holds no point
        that one inside does not)."""
        low, high = self.klass.start
        bearing = self.klass.bearing
        wheels = (self.body.initial_left, self.body.initial_right)
        c = self.cells
        inside = ((c[:, 0] >= low - 1e-9) & (c[:, 1] <= high + 1e-9) & (c[:, 2] >= -bearing - 1e-9)
                  & (c[:, 3] <= bearing + 1e-9))
        return [(int(index), wheels) for index in np.nonzero(inside)[0]]

    def cell_of(self, x: float, y: float) -> int:
        """The cell holding the point ``(x, y)`` of the vehicle frame (one of them, on an edge)."""
        rho = math.hypot(x, y)
        ring = min(int(np.searchsorted(self.rings, rho, side="right")) - 1, len(self.rings) - 1)
        phi = math.atan2(y, x)
        for index in self._ring_cells[ring]:
            if self.cells[index, 2] - 1e-12 <= phi <= self.cells[index, 3] + 1e-12:
                return index
        raise AssertionError(f"no cell holds ({x}, {y})")


def _to_edge(rho: np.ndarray, along: np.ndarray, r0: np.ndarray, r1: np.ndarray) -> np.ndarray:
    """Distance from points at ``rho`` whose projection on a radial edge's direction is ``along`` to the edge's
    segment from ``r0`` to ``r1``."""
    nearest = np.clip(along, r0, r1)
    return np.sqrt(np.maximum(rho * rho + nearest * nearest - 2 * nearest * along, 0.0))  # type: ignore[no-any-return]


def _point_edge(rho: float, phi: float, angle: float, r0: float, r1: float) -> float:
    along = min(max(rho * math.cos(phi - angle), r0), r1)
    return math.sqrt(max(rho * rho + along * along - 2 * rho * along * math.cos(phi - angle), 0.0))


def _sector_distance(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """The exact distance between two closed annular sectors ``(r0, r1, a0, a1)`` of one frame: the radial gap
    when their angular ranges overlap, else the least distance between their radial edges (a point angularly
    outside a sector is nearest to one of its radial edges)."""
    ar0, ar1, aa0, aa1 = a
    br0, br1, ba0, ba1 = b
    if max(aa0, ba0) <= min(aa1, ba1):
        return max(br0 - ar1, ar0 - br1, 0.0)
    best = math.inf
    for angle_a in (aa0, aa1):
        for angle_b in (ba0, ba1):
            for rho in (ar0, ar1):  # the endpoints of one edge against the other edge, both ways
                if rho < FAR:
                    best = min(best, _point_edge(rho, angle_a, angle_b, br0, br1))
            for rho in (br0, br1):
                if rho < FAR:
                    best = min(best, _point_edge(rho, angle_b, angle_a, ar0, ar1))
    return best


# ------------------------------------------------------------------------------------------------------
# reachability


@record
class Reach:
    """The abstract states reachable from the initial ones, in breadth-first order, with how each was reached."""

    order: tuple[State, ...]
    parent: dict[State, tuple[State, Window] | None]
    unsafe: tuple[tuple[State, int], ...]
    """Reachable unsafe states (with their first unsafe sub-step), in breadth-first order."""
    complete: bool
    """False when ``limit`` states were reached before the fixpoint."""


def reach(abstraction: Abstraction, limit: int = 2_000_000) -> Reach:
    """Breadth-first reachability over the abstract transitions."""
    parent: dict[State, tuple[State, Window] | None] = {}
    queue: deque[State] = deque()
    for state in abstraction.initial():
        parent[state] = None
        queue.append(state)
    order: list[State] = []
    unsafe: list[tuple[State, int]] = []
    while queue:
        state = queue.popleft()
        order.append(state)
        cell, wheels = state
        step = abstraction.unsafe(cell, wheels)
        if step is not None:  # a run through it has collided there: its continuations add nothing
            unsafe.append((state, step))
            continue
        if len(parent) >= limit:
            return Reach(tuple(order), parent, tuple(unsafe), False)
        nexts = abstraction.successors(cell, wheels)
        for after, window in abstraction.decisions(cell, wheels).items():
            for target in nexts.tolist():
                successor = (target, after)
                if successor not in parent:
                    parent[successor] = (state, window)
                    queue.append(successor)
    return Reach(tuple(order), parent, tuple(unsafe), True)


def by_the_vehicle_first(abstraction: Abstraction, unsafe: Sequence[tuple[State, int]]) -> list[tuple[State, int]]:
    """The unsafe states, those where the vehicle's own motion brings it within the clearance of a mate that
    stands still (and out of it at rest) first, each group in breadth-first order: a collision the flee witness
    (at rest when it sees nothing) avoids is more likely among them."""
    def own(state: State) -> bool:
        cell, wheels = state
        steps, _ = abstraction.motion(wheels)
        gaps = abstraction.distances(np.array([s[0] for s in steps]), np.array([s[1] for s in steps]), np.array([cell]))
        return bool(gaps.min() <= abstraction.clearance + EPSILON < float(abstraction.cells[cell, 0]))
    return sorted(unsafe, key=lambda item: not own(item[0]))


def path_to(found: Reach, state: State) -> list[tuple[State, Window | None]]:
    """The abstract path from an initial state to ``state``: each state with the window taken from it."""
    steps: list[tuple[State, Window | None]] = [(state, None)]
    link = found.parent[state]
    while link is not None:
        previous, window = link
        steps.append((previous, window))
        link = found.parent[previous]
    return steps[::-1]


def abstract(vehicle: Vehicle, body: Body, klass: PlanarClass, clearance: float,
             grid: PlanarGrid | None = None) -> Abstraction:
    """The abstraction of ``vehicle`` on ``body`` for the class (a circuit whose window alone decides)."""
    return Abstraction(vehicle, body, klass, clearance, grid)


GRIDS = (PlanarGrid(ring=0.1, arc=0.2, patch=0.05), PlanarGrid(ring=0.05, arc=0.1, patch=0.025, near=1.0))
"""The refinement schedule: a coarse grid, then a fine one (halved again within 1 m) when the coarse one neither
proves nor refutes."""


# ------------------------------------------------------------------------------------------------------
# the abstraction against concrete runs


def abstract_image(abstraction: Abstraction, trajectory: Trajectory) -> list[State]:
    """The abstract state of each tick of a concrete run: the mate's cell in the vehicle's frame at the tick's
    start, and the wheel speeds during the tick."""
    states = []
    for tick in trajectory.ticks:
        x, y, heading = tick.pose
        dx, dy = tick.mate[0] - x, tick.mate[1] - y
        cos, sin = math.cos(heading), math.sin(heading)
        states.append((abstraction.cell_of(cos * dx + sin * dy, -sin * dx + cos * dy), (tick.left, tick.right)))
    return states


def unsound_steps(abstraction: Abstraction, trajectory: Trajectory, run_samples: Sequence[Sample]) -> list[str]:
    """Where a concrete run is not a path of the abstraction (empty: it is one): its first state is initial,
    each window reads codes the state allows, each next state is a successor by the decision on that window,
    and each tick with a sample within the clearance is an unsafe state."""
    states = abstract_image(abstraction, trajectory)
    problems = []
    if states and states[0] not in set(abstraction.initial()):
        problems.append(f"tick 0: {states[0]} is not an initial state")
    per_tick = abstraction.window
    for n, (tick, state) in enumerate(zip(trajectory.ticks, states)):
        cell, wheels = state
        allowed = abstraction.codes(cell)
        for k, code in enumerate(tick.track):
            if code not in allowed[k]:
                problems.append(f"tick {n}: window step {k} reads {code}, not among {allowed[k]} of cell {cell}")
        if n + 1 < len(states):
            after_cell, after_wheels = states[n + 1]
            if after_cell not in set(abstraction.successors(cell, wheels).tolist()):
                problems.append(f"tick {n}: cell {after_cell} is not a successor of {state}")
            if after_wheels not in abstraction.decisions(cell, wheels):
                problems.append(f"tick {n}: wheels {after_wheels} are no decision of {state}")
        close = min(s.distance for s in run_samples[n * per_tick:(n + 1) * per_tick])
        if close <= abstraction.clearance and abstraction.unsafe(cell, wheels) is None:
            problems.append(f"tick {n}: a sample within the clearance ({close:.3f} m), but {state} is not unsafe")
    return problems
