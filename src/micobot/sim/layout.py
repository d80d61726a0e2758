"""The apartment as a grid: walls, doors, furniture cells, where agents stand, path lengths.

Cell centres sit every ``cell_m`` metres from the apartment's lowest corner, so room
boundaries aligned to the cell size fall on cells, which become walls (doors excepted).
Furniture occupies the cells its footprint covers. Each site (a furniture, or an agent's
start point) has an *access cell*: the free cell where an agent stands to use it. Shortest
paths between access cells are found once per task by breadth-first search.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from micobot.errors import LayoutError
from micobot.task import Point, Task
from micobot.taskcache import BoundedCache, task_key
from micobot.world import World

Cell = tuple[int, int]
_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1))


@dataclass(frozen=True)
class GridLayout:
    """A task's apartment on a grid of ``width`` x ``height`` cells.

    Attributes:
        cell_m: The side of a cell in metres.
        wall: ``(width, height)`` booleans: a wall (or outside every room).
        doors: The door cells.
        furniture: For each furniture, its cells.
        access: For each site, the cell an agent stands on to use it.
        sites: The site names, in the order of ``steps_between``' rows.
        steps_between: ``(S, S)`` shortest path lengths in cells between access cells.
    """

    cell_m: float
    wall: np.ndarray
    doors: tuple[Cell, ...]
    furniture: dict[str, tuple[Cell, ...]]
    access: dict[str, Cell]
    sites: tuple[str, ...]
    steps_between: np.ndarray
    origin: Point

    @property
    def width(self) -> int:
        return int(self.wall.shape[0])

    @property
    def height(self) -> int:
        return int(self.wall.shape[1])

    def cells_between(self, a: str, b: str) -> int:
        """Grid steps from site ``a``'s access cell to ``b``'s."""
        index = self._index
        return int(self.steps_between[index[a], index[b]])

    @property
    def _index(self) -> dict[str, int]:
        return {s: i for i, s in enumerate(self.sites)}

    def walkable(self) -> np.ndarray:
        """``(width, height)`` booleans: cells an agent may stand on or cross."""
        blocked = self.wall.copy()
        for cells in self.furniture.values():
            for x, y in cells:
                blocked[x, y] = True
        for x, y in self.doors:
            blocked[x, y] = False
        return ~blocked

    def cell_position(self, cell: Cell) -> Point:
        """The centre of ``cell`` in metres."""
        return (self.origin[0] + cell[0] * self.cell_m, self.origin[1] + cell[1] * self.cell_m)

    def steps_from(self, site: str) -> dict[Cell, int]:
        """Grid steps from ``site``'s access cell to every reachable cell."""
        return _bfs(self.walkable(), self.access[site])

    def path(self, a: str, b: str) -> list[Cell]:
        """A shortest path of cells from ``a``'s access cell to ``b``'s, both included."""
        return _bfs_path(self.walkable(), self.access[a], self.access[b])


def layout_task(task: Task, cell_m: float = 0.5) -> GridLayout:
    """Lay ``task`` out on a grid (once per task content and cell size in a process: the
    layout is shared, its arrays read-only).

    Raises:
        LayoutError: when a site cannot be reached from the agents' starts (a room with no
            door, furniture blocking a doorway), naming the site and what to do.
    """
    return _LAYOUTS.get((task_key(task), cell_m), lambda: _lay_out(task, cell_m))


_LAYOUTS: BoundedCache[GridLayout] = BoundedCache(32)


def _lay_out(task: Task, cell_m: float) -> GridLayout:
    x0 = min(r.corner[0] for r in task.rooms)
    y0 = min(r.corner[1] for r in task.rooms)
    x1 = max(r.corner[0] + r.size[0] for r in task.rooms)
    y1 = max(r.corner[1] + r.size[1] for r in task.rooms)

    def cell(p: Point) -> Cell:
        return round((p[0] - x0) / cell_m), round((p[1] - y0) / cell_m)

    width, height = cell((x1, y1))[0] + 1, cell((x1, y1))[1] + 1
    wall = np.ones((width, height), dtype=bool)
    for room in task.rooms:
        (ax, ay), (bx, by) = (
            cell(room.corner),
            cell((room.corner[0] + room.size[0], room.corner[1] + room.size[1])),
        )
        wall[ax + 1 : bx, ay + 1 : by] = False
    doors = []
    for door in task.doors:
        x, y = cell(door.position)
        x, y = min(max(x, 0), width - 1), min(max(y, 0), height - 1)
        wall[x, y] = False
        doors.append((x, y))
    furniture: dict[str, tuple[Cell, ...]] = {}
    taken = wall.copy()
    for f in task.furniture:
        (cx, cy), (w, d) = f.position, f.size
        lo, hi = (
            cell((cx - w / 2 + cell_m / 2 - 1e-9, cy - d / 2 + cell_m / 2 - 1e-9)),
            cell((cx + w / 2 - cell_m / 2 + 1e-9, cy + d / 2 - cell_m / 2 + 1e-9)),
        )
        cells = [
            (x, y)
            for x in range(min(lo[0], hi[0]), max(lo[0], hi[0]) + 1)
            for y in range(min(lo[1], hi[1]), max(lo[1], hi[1]) + 1)
            if not wall[x, y] and (x, y) not in doors
        ]
        if not cells:
            centre = cell(f.position)
            if wall[centre] or centre in doors:
                raise LayoutError(
                    f"furniture '{f.name}' at {f.position} falls on a wall or door at this "
                    f"grid's resolution ({cell_m} m): move it at least {cell_m} m into its room"
                )
            cells = [centre]
        cells = [c for c in cells if not taken[c]] or cells
        for c in cells:
            taken[c] = True
        furniture[f.name] = tuple(cells)
    walkable = ~taken
    for door_cell in doors:
        walkable[door_cell] = True
    world = World(task)
    access: dict[str, Cell] = {}
    rooms = {r.name: r for r in task.rooms}
    for site in world.sites:
        spec = task.furniture_named(site)
        if spec is not None:
            # Furniture is used from the side that faces the middle of its room.
            room = rooms[spec.room]
            middle = (room.corner[0] + room.size[0] / 2, room.corner[1] + room.size[1] / 2)
            access[site] = _nearest_free(walkable, furniture[site], middle, cell)
        else:
            point = world.coordinates[site]
            access[site] = _nearest_free(walkable, [cell(point)], point, cell)
    sites = world.sites
    steps = np.full((len(sites), len(sites)), -1, dtype=int)
    for i, a in enumerate(sites):
        distances = _bfs(walkable, access[a])
        for j, b in enumerate(sites):
            steps[i, j] = distances.get(access[b], -1)
    for agent_site in (world.start(a) for a in world._starts):
        unreachable = [sites[j] for j in range(len(sites)) if steps[sites.index(agent_site), j] < 0]
        if unreachable:
            raise LayoutError(
                f"{', '.join(unreachable)} cannot be reached from {agent_site}: add a door "
                "between the rooms, or move furniture out of the way"
            )
    for array in (wall, steps):
        array.setflags(write=False)  # shared by every episode of the process
    return GridLayout(cell_m, wall, tuple(doors), furniture, access, sites, steps, (x0, y0))


def _nearest_free(
    walkable: np.ndarray, cells: Iterable[Cell], centre: Point, to_cell: object
) -> Cell:
    """The free cell next to (or on) ``cells`` closest to ``centre``'s cell."""
    cx, cy = to_cell(centre)  # type: ignore[operator]
    candidates = set()
    for x, y in cells:
        if walkable[x, y]:
            candidates.add((x, y))
        for dx, dy in _NEIGHBOURS:
            nx, ny = x + dx, y + dy
            if 0 <= nx < walkable.shape[0] and 0 <= ny < walkable.shape[1] and walkable[nx, ny]:
                candidates.add((nx, ny))
    if not candidates:
        raise LayoutError(f"no free cell next to the furniture at {centre}: leave space around it")
    return min(candidates, key=lambda c: ((c[0] - cx) ** 2 + (c[1] - cy) ** 2, c))


def _bfs(walkable: np.ndarray, start: Cell) -> dict[Cell, int]:
    distance = {start: 0}
    queue = deque([start])
    w, h = walkable.shape
    while queue:
        x, y = queue.popleft()
        for dx, dy in _NEIGHBOURS:
            n = (x + dx, y + dy)
            if 0 <= n[0] < w and 0 <= n[1] < h and walkable[n] and n not in distance:
                distance[n] = distance[(x, y)] + 1
                queue.append(n)
    return distance


def _bfs_path(walkable: np.ndarray, start: Cell, goal: Cell) -> list[Cell]:
    parent: dict[Cell, Cell | None] = {start: None}
    queue = deque([start])
    w, h = walkable.shape
    while queue:
        c = queue.popleft()
        if c == goal:
            break
        for dx, dy in _NEIGHBOURS:
            n = (c[0] + dx, c[1] + dy)
            if 0 <= n[0] < w and 0 <= n[1] < h and walkable[n] and n not in parent:
                parent[n] = c
                queue.append(n)
    path, node = [], goal if goal in parent else None
    while node is not None:
        path.append(node)
        node = parent[node]
    return path[::-1]
