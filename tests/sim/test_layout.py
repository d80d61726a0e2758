"""Laying tasks out on the grid: access cells, path lengths, connectivity errors."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from micobot.errors import LayoutError
from micobot.sim import layout_task
from micobot.taskfile import builtin_task_text, builtin_tasks, load_task, parse_task
from micobot.world import World

BUILTINS = builtin_tasks()


def test_there_are_builtin_tasks():
    assert {"pour_package", "assemble_car", "pack_gift_box", "serve_dinner"} <= set(BUILTINS)


@pytest.mark.parametrize("name", BUILTINS)
def test_each_builtin_lays_out_with_walkable_access_cells(name):
    task = load_task(name)
    layout = layout_task(task)
    world = World(task)
    assert set(layout.sites) == set(world.sites)
    assert set(layout.furniture) == {f.name for f in task.furniture}
    assert layout.wall.shape == (layout.width, layout.height)
    walkable = layout.walkable()
    assert walkable.shape == layout.wall.shape
    # The grid is closed: its border is wall (doors lie inside the outline).
    for border in (layout.wall[0, :], layout.wall[-1, :], layout.wall[:, 0], layout.wall[:, -1]):
        assert border.all()
    for site, (x, y) in layout.access.items():
        assert 0 <= x < layout.width, site
        assert 0 <= y < layout.height, site
        assert walkable[x, y], site
        assert not layout.wall[x, y], site
    for name_, cells in layout.furniture.items():
        assert cells, name_
        for x, y in cells:
            assert not walkable[x, y]
        # Furniture is used from a cell next to it (or on it).
        ax, ay = layout.access[name_]
        assert min(abs(ax - x) + abs(ay - y) for x, y in cells) <= 1, name_
    for x, y in layout.doors:
        assert walkable[x, y]


@pytest.mark.parametrize("name", BUILTINS)
def test_steps_between_is_a_symmetric_metric_of_reachable_sites(name):
    layout = layout_task(load_task(name))
    d = layout.steps_between
    s = len(layout.sites)
    assert d.shape == (s, s)
    assert np.array_equal(d, d.T)
    assert np.all(np.diag(d) == 0)
    assert np.all(d >= 0)
    off = d[~np.eye(s, dtype=bool)]
    distinct = {layout.access[a] for a in layout.sites}
    if len(distinct) == s:
        assert np.all(off > 0)
    for i, j, k in itertools.product(range(s), repeat=3):
        assert d[i, k] <= d[i, j] + d[j, k]
    for a, b in itertools.product(layout.sites, repeat=2):
        (ax, ay), (bx, by) = layout.access[a], layout.access[b]
        assert layout.cells_between(a, b) >= abs(ax - bx) + abs(ay - by)


@pytest.mark.parametrize("name", BUILTINS)
def test_paths_are_shortest_and_made_of_neighbouring_walkable_cells(name):
    layout = layout_task(load_task(name))
    walkable = layout.walkable()
    for a, b in itertools.product(layout.sites, repeat=2):
        path = layout.path(a, b)
        assert len(path) == layout.cells_between(a, b) + 1, (a, b)
        assert path[0] == layout.access[a]
        assert path[-1] == layout.access[b]
        for (x0, y0), (x1, y1) in itertools.pairwise(path):
            assert abs(x0 - x1) + abs(y0 - y1) == 1
        for x, y in path:
            assert walkable[x, y]
        assert len(set(path)) == len(path)


def test_rooms_are_separated_by_walls_except_at_doors():
    task = load_task("pour_package")
    layout = layout_task(task)
    # The kitchen/living-room boundary (x = 4 m) is wall except at the door.
    column = round(4.0 / layout.cell_m)
    doors = {(x, y) for x, y in layout.doors if x == column}
    assert len(doors) == 1
    for y in range(layout.height):
        assert layout.wall[column, y] != ((column, y) in doors)


def test_two_rooms_without_a_door_cannot_be_laid_out():
    text = builtin_task_text("pour_package")
    kept = [
        line
        for line in text.splitlines()
        if line.strip() != "doors:" and "rooms: [kitchen, living_room]" not in line
    ]
    task = parse_task("\n".join(kept) + "\n", "no_door.yaml")
    assert task.doors == ()
    assert len(task.rooms) == 2
    with pytest.raises(LayoutError, match="add a door") as raised:
        layout_task(task)
    assert "kitchen_counter" in str(raised.value)


def test_furniture_blocking_the_only_door_is_reported():
    text = builtin_task_text("pour_package")
    blocker = "  - {name: cabinet, room: living_room, position: [4.3, 2.5], size: [0.5, 0.5]}\n"
    text = text.replace("objects:\n", blocker + "\nobjects:\n", 1)
    task = parse_task(text, "blocked.yaml")
    with pytest.raises(LayoutError, match="add a door"):
        layout_task(task)
