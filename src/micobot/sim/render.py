"""Drawing the apartment with MiniGrid: walls, doors, furniture, objects and both agents.

MiniGrid's ``WorldObj`` accepts only the eleven types of its ``OBJECT_TO_IDX`` table. We
reuse two of them and keep our own identity on the object: furniture tiles are MiniGrid
``box`` objects and the human is a ``ball``; each carries the name of what it stands
for, and its ``encode()`` folds in what it shows, so that MiniGrid's tile cache tells
apart tiles that look different. The robot is MiniGrid's own agent (the red triangle):
the environment is the robot's point of view.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from minigrid.core.constants import OBJECT_TO_IDX
from minigrid.core.grid import Grid
from minigrid.core.world_object import Door, Wall, WorldObj
from minigrid.utils.rendering import fill_coords, point_in_circle, point_in_rect

from micobot.sim.layout import Cell, GridLayout
from micobot.world import World, WorldState

_WOOD = np.array([150, 105, 60])
_PALETTE = np.array(
    [
        [230, 80, 80],
        [80, 200, 120],
        [250, 200, 60],
        [90, 170, 250],
        [200, 120, 230],
        [250, 150, 60],
        [240, 240, 240],
    ]
)
_SLOTS = ((0.3, 0.3), (0.7, 0.3), (0.3, 0.7), (0.7, 0.7))


class FurnitureTile(WorldObj):
    """One cell of a piece of furniture, with the objects drawn on it (MiniGrid type ``box``)."""

    def __init__(self, name: str) -> None:
        super().__init__("box", "yellow")
        self.name = name
        self.items: tuple[int, ...] = ()  # palette indices of the objects shown here

    def encode(self) -> tuple[int, int, int]:
        code = 1
        for item in self.items[: len(_SLOTS)]:
            code = code * 8 + item + 1
        return (OBJECT_TO_IDX["box"], 4, code)

    def render(self, img: np.ndarray) -> np.ndarray:
        fill_coords(img, point_in_rect(0.04, 0.96, 0.04, 0.96), _WOOD)
        for item, (cx, cy) in zip(self.items, _SLOTS, strict=False):
            fill_coords(img, point_in_circle(cx, cy, 0.16), _PALETTE[item])
        return img


class HumanAvatar(WorldObj):
    """The human partner (MiniGrid type ``ball``), drawn as a blue figure."""

    def __init__(self) -> None:
        super().__init__("ball", "blue")

    def can_overlap(self) -> bool:
        return True

    def render(self, img: np.ndarray) -> np.ndarray:
        fill_coords(img, point_in_circle(0.5, 0.62, 0.3), np.array([40, 90, 230]))
        fill_coords(img, point_in_circle(0.5, 0.24, 0.16), np.array([250, 210, 170]))
        return img


class Renderer:
    """Pictures of a task's apartment in any symbolic state.

    Args:
        world: The task's forward model (for where objects rest).
        layout: Its grid.
        tile_size: Pixels per cell.
    """

    def __init__(self, world: World, layout: GridLayout, tile_size: int = 16) -> None:
        self.world, self.layout, self.tile_size = world, layout, tile_size
        self.grid = Grid(layout.width, layout.height)
        for x in range(layout.width):
            for y in range(layout.height):
                if layout.wall[x, y]:
                    self.grid.set(x, y, Wall())
        for x, y in layout.doors:
            self.grid.set(x, y, Door("grey", is_open=True))
        self.tiles: dict[Cell, FurnitureTile] = {}
        for name, cells in layout.furniture.items():
            for x, y in cells:
                tile = FurnitureTile(name)
                self.grid.set(x, y, tile)
                self.tiles[(x, y)] = tile
        names = sorted(o.name for o in world.task.objects)
        self.colour = {name: i % len(_PALETTE) for i, name in enumerate(names)}
        self.avatar = HumanAvatar()
        self._human_at: Cell | None = None

    def frame(self, state: WorldState, *, robot_dir: int = 3) -> np.ndarray:
        """An RGB picture (height x width x 3, uint8) of ``state``."""
        for tile in self.tiles.values():
            tile.items = ()
        for furniture, objects in self._resting(state).items():
            cells = self.layout.furniture[furniture]
            shown: dict[Cell, list[int]] = {c: [] for c in cells}
            for i, obj in enumerate(objects):
                shown[cells[i % len(cells)]].append(self.colour[obj])
            for c, items in shown.items():
                self.tiles[c].items = tuple(items)
        if self._human_at is not None and self.grid.get(*self._human_at) is self.avatar:
            self.grid.set(*self._human_at, None)
        human = self.layout.access[state.human]
        if self.grid.get(*human) is None:
            self.grid.set(*human, self.avatar)
            self._human_at = human
        robot = self.layout.access[state.robot]
        return np.asarray(self.grid.render(self.tile_size, robot, robot_dir), dtype=np.uint8)

    def _resting(self, state: WorldState) -> Mapping[str, list[str]]:
        out: dict[str, list[str]] = {}
        for obj in sorted(state.locations):
            out.setdefault(self.world.site_of(state, obj), []).append(obj)
        return out
