"""The apartment drawn for a person: size, orientation, labels, both agents, states, captions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from micobot.dialog.acts import Speaker
from micobot.interaction import Event, EventKind
from micobot.sim.layout import layout_task
from micobot.sim.picture import MIN_WIDTH, Caption, Picture, _letters, caption_for
from micobot.taskfile import builtin_tasks, load_task
from micobot.world import World

TASK = load_task("pour_package")
LAYOUT = layout_task(TASK)
ROBOT_GREEN = (31, 122, 53)
HUMAN_BLUE = (42, 63, 168)


def count(image: np.ndarray, colour: tuple[int, int, int]) -> int:
    return int(np.all(image == np.array(colour, dtype=np.uint8), axis=-1).sum())


def where(image: np.ndarray, colour: tuple[int, int, int]) -> tuple[float, float]:
    ys, xs = np.nonzero(np.all(image == np.array(colour, dtype=np.uint8), axis=-1))
    return float(xs.mean()), float(ys.mean())


@pytest.mark.parametrize("name", builtin_tasks())
def test_every_task_is_drawn_at_least_640_wide_with_unique_marker_letters(name: str):
    task = load_task(name)
    picture = Picture(task, layout_task(task), width=300)
    image = picture.frame(World(task).initial_state())
    assert image.shape[1] >= MIN_WIDTH
    assert image.dtype == np.uint8
    letters = [m.letter for m in picture.legend(World(task).initial_state())]
    assert len(set(letters)) == len(letters) == len(task.objects)


def test_the_picture_is_the_right_way_up_y_up_as_in_the_task_file():
    state = World(TASK).initial_state()
    picture = Picture(TASK, LAYOUT)
    counter = TASK.furniture_named("kitchen_counter")
    assert counter is not None
    _, counter_y = picture._xy(*counter.position)  # y = 4.4, near the top of the file's rooms
    _, robot_y = picture._xy(*LAYOUT.cell_position(LAYOUT.access[state.robot]))  # y = 1.2
    assert counter_y < picture.top + (picture.map_bottom - picture.top) / 3
    assert robot_y > counter_y
    image = picture.frame(state)
    _, drawn_robot_y = where(image, ROBOT_GREEN)
    assert drawn_robot_y > (picture.top + picture.map_bottom) / 2  # low y is low on the page


def test_both_agents_are_visible_when_they_share_a_cell():
    start = World(TASK).initial_state()
    together = dataclasses.replace(start, human=start.robot)
    picture = Picture(TASK, LAYOUT)
    apart, same = picture.frame(start), picture.frame(together)
    assert count(same, ROBOT_GREEN) > 200
    assert count(same, HUMAN_BLUE) > 200
    assert count(same, ROBOT_GREEN) == pytest.approx(count(apart, ROBOT_GREEN), rel=0.2)
    assert count(same, HUMAN_BLUE) == pytest.approx(count(apart, HUMAN_BLUE), rel=0.2)
    (rx, _), (hx, _) = where(same, ROBOT_GREEN), where(same, HUMAN_BLUE)
    assert abs(rx - hx) > 15  # side by side, not one over the other


def test_a_state_change_shows_in_the_picture_and_the_legend():
    world = World(TASK)
    state = world.initial_state()
    opened = dataclasses.replace(state, flags=state.flags | {("package", "open")})
    picture = Picture(TASK, LAYOUT)
    assert not np.array_equal(picture.frame(state), picture.frame(opened))
    legend = {m.name: m for m in picture.legend(opened)}
    assert legend["package"].states == ("open",)
    assert legend["package"].where == "on the kitchen counter"
    moved = dataclasses.replace(state, locations={**state.locations, "bowl": "coffee_table"})
    assert {m.name: m for m in picture.legend(moved)}["bowl"].where == "on the coffee table"
    assert not np.array_equal(picture.frame(state), picture.frame(moved))


def test_captions_keep_every_frame_the_same_size_and_say_who_did_what():
    picture = Picture(TASK, LAYOUT)
    state = World(TASK).initial_state()
    events = [
        Event(0.0, 3, Speaker.ROBOT, EventKind.DO, "pickplace(bowl, coffee_table)", step=0),
        Event(1.0, 3, Speaker.HUMAN, EventKind.SAY, "no " * 200, act="reject"),
    ]
    caption = caption_for(3, events, TASK)
    assert caption.turn == 3
    assert caption.lines[0] == "robot did step 1: bring the bowl to the coffee table"
    assert caption.lines[1].startswith("person: no no")
    short = picture.frame(state, Caption(1, ("robot: hello",)))
    long = picture.frame(state, caption)
    assert short.shape == long.shape
    assert not np.array_equal(short, long)
    assert picture.frame(state).shape[0] < short.shape[0]  # no caption, no caption box


def test_marker_letters_are_initials_and_stay_unique():
    assert _letters(["bowl", "package", "box_flap"]) == {
        "bowl": "B",
        "package": "P",
        "box_flap": "BF",
    }
    letters = _letters(["wine_glasses", "water_glasses", "salad_bowl", "snack_bowl"])
    assert len(set(letters.values())) == 4


names = st.lists(
    st.from_regex(r"[a-z]{1,8}(_[a-z]{1,8}){0,2}", fullmatch=True),
    min_size=1,
    max_size=40,
    unique=True,
)


@given(names)
def test_any_objects_get_unique_short_marker_letters(objects: list[str]):
    letters = _letters(objects)
    assert set(letters) == set(objects)
    assert len(set(letters.values())) == len(objects)
    assert all(1 <= len(v) <= 3 for v in letters.values() if not v.isdigit())
