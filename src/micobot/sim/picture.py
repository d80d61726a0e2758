"""The apartment drawn for a person (Pillow): rooms, labelled furniture, objects, both agents.

Two painters draw the apartment, for two readers. :class:`~micobot.sim.render.Renderer`
(MiniGrid's tiles) is the *machine's* picture: the Gymnasium environment's ``image``
observation, and the pixels the shipped RL baseline was trained on, so it must not change.
:class:`Picture` is the *person's*: ``micobot run --render``, the browser demo and the
docs' screenshots. It is drawn with Pillow rather than MiniGrid because a person needs
words (room names, furniture labels, a legend, a caption per turn) and MiniGrid's tile
renderer draws no text; and because MiniGrid puts row 0 at the top, whereas a task file's
y axis points up (a counter at y = 4.4 is at the top of the kitchen here, as in the file).

What a picture shows, in the task file's metres (y up, x to the right, a scale bar and an
axis note in the corner): each room, shaded, with its name; doors as gaps in the walls;
each piece of furniture with its name (and its states, e.g. ``oven: on``); each object as a
lettered marker on what it rests on, its name under it and a ring when one of its states
is true (``package: open``); the robot (a green square, ``R``) and the person (a blue
circle) at the cells they stand on, side by side when they share one; a legend of every
marker; and, given a :class:`Caption`, the turn, who acted and the line spoken.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from micobot.interaction import Event, EventKind
from micobot.sim.layout import GridLayout
from micobot.task import Task
from micobot.world import World, WorldState

_ROOM_FILLS = ((247, 240, 222), (226, 238, 247), (234, 245, 228), (246, 230, 236), (238, 234, 248))
_WALL = (70, 70, 70)
_WOOD = (196, 160, 118)
_WOOD_EDGE = (120, 86, 50)
_INK = (30, 30, 30)
_MUTED = (95, 95, 95)
_ROBOT = (31, 122, 53)
_HUMAN = (42, 63, 168)
_MARKERS = (
    (214, 69, 65),
    (232, 140, 30),
    (142, 68, 173),
    (22, 160, 133),
    (192, 57, 143),
    (41, 128, 185),
    (127, 140, 20),
    (160, 82, 45),
)
MIN_WIDTH = 640
_CAPTION_LINES = 6


@dataclass(frozen=True)
class Caption:
    """What a frame says under the picture.

    Attributes:
        turn: The turn number (0: before anyone moved).
        lines: Who acted and what, one line each (``robot: Could you ...``).
    """

    turn: int
    lines: tuple[str, ...] = ()


@dataclass(frozen=True)
class Marker:
    """One object as the picture and the page's legend show it.

    Attributes:
        name: The object's name in the task file.
        label: Its name in words (``box flap``).
        letter: The letters on its marker.
        colour: The marker's colour, ``#rrggbb``.
        where: What it rests on, in words.
        states: Its states that are true (``open``).
    """

    name: str
    label: str
    letter: str
    colour: str
    where: str
    states: tuple[str, ...]


def words(name: str) -> str:
    """A task-file name as words: ``coffee_table`` becomes ``coffee table``."""
    return name.replace("_", " ")


def caption_for(turn: int, events: Iterable[Event], task: Task, human: str = "person") -> Caption:
    """The caption of one turn from its events: who said or did what.

    Args:
        turn: The turn number.
        events: The turn's events, in order.
        task: The task (for the steps' words).
        human: What to call the person (``you`` in the browser demo).
    """
    world = World(task)
    lines = []
    for e in events:
        who = "robot" if e.speaker.value == "robot" else human
        if e.kind is EventKind.SAY:
            lines.append(f"{who}: {e.text}" if e.text else f"{who} says nothing")
        elif e.step is not None:
            step = task.steps[e.step]
            what = world.skill(step.primitive).describe(step.primitive.args)
            verb = {
                EventKind.DO: "did",
                EventKind.FAIL: "tried and failed",
                EventKind.BLOCKED: "was stopped from doing",
            }[e.kind]
            lines.append(f"{who} {verb} step {step.number}: {what}")
    return Caption(turn, tuple(lines) or ("nobody moved",))


def _overlap(a: Sequence[float], b: Sequence[float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@cache
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _letters(names: Sequence[str]) -> dict[str, str]:
    """Short unique letters for each object: the initials of its words (``B`` bowl, ``BF``
    box flap, ``TC`` toy car), or where two share them, the first letters (``Wi`` wine
    glasses, ``Wa`` water glasses)."""

    def initials(name: str) -> str:
        return "".join(w[:1] for w in name.split("_"))[:2].upper()

    counts: dict[str, int] = {}
    for name in names:
        counts[initials(name)] = counts.get(initials(name), 0) + 1
    out: dict[str, str] = {}
    for i, name in enumerate(names):
        plain = name.replace("_", "")
        candidates = [initials(name)] if counts[initials(name)] == 1 else []
        candidates += [plain[:2].capitalize(), plain[:3].capitalize(), str(i + 1)]
        taken = set(out.values()) | {initials(n) for n in names if counts[initials(n)] == 1}
        taken.discard(initials(name) if counts[initials(name)] == 1 else "")
        out[name] = next(c for c in candidates if c not in taken)
    return out


class Picture:
    """Pictures of a task's apartment, in any symbolic state, for a person to read.

    Args:
        task: The task.
        layout: Its grid (where the agents stand).
        width: The picture's width in pixels (at least :data:`MIN_WIDTH`).
        human: What to call the person (``you`` in the browser demo).
    """

    def __init__(
        self, task: Task, layout: GridLayout, width: int = 800, human: str = "person"
    ) -> None:
        self.task, self.layout, self.world = task, layout, World(task)
        self.width, self.human = max(width, MIN_WIDTH), human
        rooms = task.rooms
        self.x0 = min(r.corner[0] for r in rooms)
        self.y0 = min(r.corner[1] for r in rooms)
        self.x1 = max(r.corner[0] + r.size[0] for r in rooms)
        self.y1 = max(r.corner[1] + r.size[1] for r in rooms)
        self.margin = 18
        self.scale = (self.width - 2 * self.margin) / (self.x1 - self.x0)  # pixels per metre
        self.top = 34
        self.map_bottom = self.top + round((self.y1 - self.y0) * self.scale)
        names = [o.name for o in task.objects]
        letters = _letters(names)
        self.markers = {
            name: (letters[name], _MARKERS[i % len(_MARKERS)]) for i, name in enumerate(names)
        }

    # -- what is where ------------------------------------------------------------------

    def legend(self, state: WorldState) -> tuple[Marker, ...]:
        """Every object's marker, what it rests on and its true states, in task-file order."""
        out = []
        for o in self.task.objects:
            letter, colour = self.markers[o.name]
            on = state.locations.get(o.name, "")
            out.append(
                Marker(
                    o.name,
                    words(o.name),
                    letter,
                    "#{:02x}{:02x}{:02x}".format(*colour),
                    f"on the {words(on)}" if on else "",
                    self._states(state, o.name),
                )
            )
        return tuple(out)

    def _states(self, state: WorldState, entity: str) -> tuple[str, ...]:
        return tuple(sorted(words(flag) for e, flag in state.flags if e == entity))

    def frame(self, state: WorldState, caption: Caption | None = None) -> np.ndarray:
        """An RGB picture (height x width x 3, uint8) of ``state``, with ``caption`` under it."""
        legend = self.legend(state)
        legend_rows = (len(legend) + 2) // 3
        caption_lines = self._caption_lines(caption) if caption is not None else []
        height = self.map_bottom + 34 + 22 * legend_rows + 10
        caption_top = height
        if caption is not None:  # always room for all its lines: a GIF's frames are one size
            height += 12 + 20 * _CAPTION_LINES + 8
        image = Image.new("RGB", (self.width, height), (255, 255, 255))
        draw = ImageDraw.Draw(image)
        draw.text((self.margin, 8), self.task.title, fill=_INK, font=_font(17))
        self._rooms(draw)
        self._furniture(draw, state)
        self._objects(draw, state)
        self._furniture(draw, state, labels=True)  # names over markers, agents over names
        self._agents(draw, state)
        self._axes(draw)
        self._legend(draw, legend, self.map_bottom + 32)
        if caption_lines:
            draw.rectangle(
                (self.margin - 6, caption_top, self.width - self.margin + 6, height - 4),
                fill=(245, 245, 245),
                outline=(200, 200, 200),
            )
            for i, line in enumerate(caption_lines):
                y = caption_top + 8 + 20 * i
                draw.text((self.margin, y), line, fill=_INK, font=_font(14))
        return np.asarray(image, dtype=np.uint8)

    # -- drawing ------------------------------------------------------------------------

    def _xy(self, x: float, y: float) -> tuple[float, float]:
        """Metres (y up, as in the task file) to pixels (y down)."""
        return (self.margin + (x - self.x0) * self.scale, self.top + (self.y1 - y) * self.scale)

    def _box(self, cx: float, cy: float, w: float, d: float) -> tuple[float, float, float, float]:
        (ax, ay), (bx, by) = self._xy(cx - w / 2, cy + d / 2), self._xy(cx + w / 2, cy - d / 2)
        return (ax, ay, bx, by)

    def _rooms(self, draw: ImageDraw.ImageDraw) -> None:
        for i, room in enumerate(self.task.rooms):
            (x, y), (w, d) = room.corner, room.size
            box = self._box(x + w / 2, y + d / 2, w, d)
            draw.rectangle(box, fill=_ROOM_FILLS[i % len(_ROOM_FILLS)], outline=_WALL, width=4)
            draw.text((box[0] + 8, box[3] - 24), words(room.name), fill=_MUTED, font=_font(16))
        door_m = 0.9
        vertical_walls = {r.corner[0] for r in self.task.rooms} | {
            r.corner[0] + r.size[0] for r in self.task.rooms
        }
        for door in self.task.doors:
            x, y = door.position
            if any(abs(x - v) < 1e-6 for v in vertical_walls):
                box = self._box(x, y, 0.14, door_m)
            else:
                box = self._box(x, y, door_m, 0.14)
            draw.rectangle(box, fill=(255, 255, 255))

    def _furniture(
        self, draw: ImageDraw.ImageDraw, state: WorldState, labels: bool = False
    ) -> None:
        for f in self.task.furniture:
            box = self._box(*f.position, *f.size)
            if not labels:
                draw.rectangle(box, fill=_WOOD, outline=_WOOD_EDGE, width=2)
                continue
            label = words(f.name)
            states = self._states(state, f.name)
            if states:
                label += f": {', '.join(states)}"
            font = _font(13)
            tw = draw.textlength(label, font=font)
            cx = (box[0] + box[2]) / 2
            if tw + 6 <= box[2] - box[0] and box[3] - box[1] >= 40:
                draw.text((cx - tw / 2, box[1] + 3), label, fill=_INK, font=font)  # inside, on top
                continue
            # Too small to hold its name: the label sits under it, else above, right or left
            # of it, wherever it is on the map and clear of the agents.
            centred = min(max(cx - tw / 2, self.margin + 2), self.width - self.margin - tw - 2)
            middle = (box[1] + box[3]) / 2 - 7
            candidates = [
                (centred, box[3] + 3),
                (centred, box[1] - 17),
                (box[2] + 5, middle),
                (box[0] - tw - 5, middle),
            ]
            agents = self._agent_boxes(state)
            tx, ty = candidates[0]
            for x, y in candidates:
                label_box = (x - 2, y, x + tw + 2, y + 15)
                on_map = self.top <= y and y + 15 <= self.map_bottom
                on_map = on_map and self.margin <= x and x + tw <= self.width - self.margin
                if on_map and not any(_overlap(label_box, a) for a in agents):
                    tx, ty = x, y
                    break
            draw.rectangle((tx - 2, ty, tx + tw + 2, ty + 15), fill=(255, 255, 255))
            draw.text((tx, ty), label, fill=_INK, font=font)

    def _site_point(self, site: str) -> tuple[float, float]:
        spec = self.task.furniture_named(site)
        if spec is not None:  # objects sit below the furniture's name
            x, y = self._xy(*spec.position)
            return x, y + (8 if spec.size[1] * self.scale >= 40 else 0)
        return self._xy(*self.layout.cell_position(self.layout.access[site]))

    def _objects(self, draw: ImageDraw.ImageDraw, state: WorldState) -> None:
        by_site: dict[str, list[str]] = {}
        for o in self.task.objects:
            by_site.setdefault(self.world.site_of(state, o.name), []).append(o.name)
        for site, objects in by_site.items():
            cx, cy0 = self._site_point(site)
            spec = self.task.furniture_named(site)
            room = spec.size[0] * self.scale if spec is not None else 80.0
            r = 10 if len(objects) <= 4 else 8
            spacing = 2 * r + 6
            per_row = max(3, int(room // spacing))
            for i, name in enumerate(objects):  # in rows as wide as the furniture
                row, col = divmod(i, per_row)
                in_row = min(per_row, len(objects) - row * per_row)
                x = cx - spacing * (in_row - 1) / 2 + col * spacing
                cy = cy0 + row * spacing
                letter, colour = self.markers[name]
                if self._states(state, name):  # a state is true: a ring round the marker
                    draw.ellipse(
                        (x - r - 4, cy - r - 4, x + r + 4, cy + r + 4), outline=_INK, width=2
                    )
                draw.ellipse((x - r, cy - r, x + r, cy + r), fill=colour, outline=(255, 255, 255))
                font = _font(12)
                tw = draw.textlength(letter, font=font)
                draw.text((x - tw / 2, cy - 7), letter, fill=(255, 255, 255), font=font)

    def _agent_points(
        self, state: WorldState, r: int = 12
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """Where the robot and the person are drawn (side by side when they share a cell)."""
        robot = self._xy(*self.layout.cell_position(self.layout.access[state.robot]))
        human = self._xy(*self.layout.cell_position(self.layout.access[state.human]))
        if abs(robot[0] - human[0]) < 2 * r + 4 and abs(robot[1] - human[1]) < 2 * r + 4:
            # One cell, two agents: side by side, so that neither hides the other.
            mid = ((robot[0] + human[0]) / 2, (robot[1] + human[1]) / 2)
            robot, human = (mid[0] - r - 2, mid[1]), (mid[0] + r + 2, mid[1])
        return robot, human

    def _agent_boxes(self, state: WorldState) -> list[tuple[float, float, float, float]]:
        """The pixels the agents and their names cover (labels keep out of them)."""
        (rx, ry), (hx, hy) = self._agent_points(state)
        return [(rx - 60, ry - 14, rx + 14, ry + 16), (hx - 14, hy - 16, hx + 70, hy + 16)]

    def _agents(self, draw: ImageDraw.ImageDraw, state: WorldState) -> None:
        r = 12
        robot, human = self._agent_points(state, r)
        x, y = robot  # a square with an R: unlike any object's round marker
        draw.rounded_rectangle((x - r, y - r, x + r, y + r), radius=4, fill=_ROBOT, outline=_INK)
        draw.text((x - 4, y - 7), "R", fill=(255, 255, 255), font=_font(12))
        self._tag(draw, "robot", x - r - 3, y - 7, _ROBOT, right=False)
        x, y = human  # a figure: a head over shoulders
        draw.ellipse((x - r, y - 2, x + r, y + r + 4), fill=_HUMAN, outline=_INK)
        draw.ellipse((x - 6, y - r - 2, x + 6, y + 2), fill=(250, 210, 170), outline=_INK)
        self._tag(draw, self.human, x + r + 3, y - 7, _HUMAN)

    def _tag(
        self,
        draw: ImageDraw.ImageDraw,
        text: str,
        at: float,
        top: float,
        ink: tuple[int, int, int],
        *,
        right: bool = True,
    ) -> None:
        """A name beside an agent: the robot's on its left, the person's on their right."""
        font = _font(12)
        tw = draw.textlength(text, font=font)
        left = at if right else at - tw
        left = min(max(left, self.margin + 2), self.width - self.margin - tw - 2)
        draw.rectangle((left - 2, top, left + tw + 2, top + 14), fill=(255, 255, 255))
        draw.text((left, top), text, fill=ink, font=font)

    def _axes(self, draw: ImageDraw.ImageDraw) -> None:
        y = self.map_bottom + 8
        x = self.margin
        font = _font(12)
        draw.line((x, y + 14, x + 22, y + 14), fill=_INK, width=2)  # x, to the right
        draw.polygon(((x + 22, y + 10), (x + 28, y + 14), (x + 22, y + 18)), fill=_INK)
        draw.line((x, y + 14, x, y - 2), fill=_INK, width=2)  # y, up
        draw.polygon(((x - 4, y + 2), (x, y - 4), (x + 4, y + 2)), fill=_INK)
        draw.text((x + 32, y + 6), "x", fill=_INK, font=font)
        draw.text((x + 6, y - 6), "y", fill=_INK, font=font)
        note = "as in the task file: x to the right, y up (metres)"
        draw.text((x + 46, y + 4), note, fill=_MUTED, font=font)
        bar = self.scale
        right = self.width - self.margin
        draw.line((right - bar, y + 14, right, y + 14), fill=_INK, width=3)
        draw.text((right - bar / 2 - 10, y), "1 m", fill=_INK, font=font)

    def _legend(self, draw: ImageDraw.ImageDraw, legend: Sequence[Marker], top: int) -> None:
        column = (self.width - 2 * self.margin) / 3
        font = _font(13)
        for i, m in enumerate(legend):
            x = self.margin + (i % 3) * column
            y = top + 22 * (i // 3)
            colour = self.markers[m.name][1]
            draw.ellipse((x, y + 1, x + 16, y + 17), fill=colour)
            lw = draw.textlength(m.letter, font=_font(10))
            draw.text((x + 8 - lw / 2, y + 3), m.letter, fill=(255, 255, 255), font=_font(10))
            text = m.label + (f" ({', '.join(m.states)})" if m.states else "")
            while draw.textlength(text, font=font) > column - 26 and len(text) > 4:
                text = text[:-2] + "…"
            draw.text((x + 22, y + 1), text, fill=_INK, font=font)

    def _caption_lines(self, caption: Caption) -> list[str]:
        font = _font(14)
        per_line = max(20, int((self.width - 2 * self.margin) / (0.52 * 14)))
        out = [f"turn {caption.turn}"]
        for line in caption.lines:
            wrapped = textwrap.wrap(line, per_line) or [""]
            out.extend(wrapped)
        # Keep the frame's height bounded: at most six lines, the last cut with an ellipsis.
        if len(out) > _CAPTION_LINES:
            out = [*out[: _CAPTION_LINES - 1], out[_CAPTION_LINES - 1][: per_line - 1] + "…"]
        image = Image.new("RGB", (1, 1))
        measure = ImageDraw.Draw(image)
        return [
            line
            if measure.textlength(line, font=font) <= self.width - 2 * self.margin
            else line[: per_line - 8] + "…"
            for line in out
        ]
