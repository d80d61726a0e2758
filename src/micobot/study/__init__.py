"""The user study: design files, the database, the server's participant path and
experimenter view, simulated participants, export and the paper's analysis (docs/study.md).

The server (:mod:`micobot.study.server`) needs the ``web`` extra; export and analysis need
the ``study`` extra (SQLAlchemy, Alembic, pyarrow).
"""

from __future__ import annotations

from micobot.study.design import (
    Assignment,
    Condition,
    Design,
    LikertItem,
    LoadedDesign,
    OrderScheme,
    assign,
    load_design,
    orders,
    parse_design,
)

__all__ = [
    "Assignment",
    "Condition",
    "Design",
    "LikertItem",
    "LoadedDesign",
    "OrderScheme",
    "assign",
    "load_design",
    "orders",
    "parse_design",
    "write_designs",
]


def write_designs(folder: str) -> list[str]:
    """Write the two ready designs, ``paper.yaml`` and ``offline.yaml``, into ``folder``
    (an existing file is never overwritten); return the paths written."""
    from importlib import resources
    from pathlib import Path

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("paper.yaml", "offline.yaml"):
        target = out / name
        if target.exists():
            continue
        text = (resources.files("micobot.study") / "designs" / name).read_text("utf-8")
        target.write_text(text, encoding="utf-8")
        written.append(str(target))
    return written
