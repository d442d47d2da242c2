"""The CLI's console and tables, for a terminal, a pipe or a log alike: a table fits the width
or folds its cells, never cutting a name, and a line printed as one line stays one line."""

from __future__ import annotations

import os

from rich.console import Console, ConsoleRenderable, RenderableType, RenderHook, RichCast
from rich.table import Table
from rich.text import Text

#: Columns a console writing to a pipe or a file takes (unless COLUMNS says): wide enough for
#: every table at its natural width, as nothing wraps a line there but the reader's viewer.
PIPE_WIDTH = 400


class FoldTables(RenderHook):
    """Every table printed folds instead of cutting: its first column (the row's name: a
    scenario, a case, a target) wraps nowhere and the others wrap at their spaces, and no
    cell is ever ended by an ellipsis."""

    def process_renderables(
            self, renderables: list[ConsoleRenderable]) -> list[ConsoleRenderable]:
        for renderable in renderables:
            if isinstance(renderable, Table):
                fold(renderable)
        return renderables


def console(stderr: bool = False) -> Console:
    """A console for a command's output: a terminal's width, or for a pipe or a log file
    ``PIPE_WIDTH`` (COLUMNS, if set, rules both); lines are not wrapped (soft wrap: a
    terminal wraps them, a log keeps them whole) and tables fold (``FoldTables``)."""
    out = Console(stderr=stderr, soft_wrap=True)
    if not out.is_terminal and not os.environ.get("COLUMNS"):
        out = Console(stderr=stderr, soft_wrap=True, width=PIPE_WIDTH)
    out.push_render_hook(FoldTables())
    return out


def fold(table: Table) -> Table:
    """``table`` set to fold rather than cut when it is wider than the console (see
    ``FoldTables``): the first column whole, every other one wrapping at its spaces whatever
    the table set (a wide table fits 120 columns only so); returned for chaining."""
    for index, column in enumerate(table.columns):
        column.overflow = "fold"
        column.no_wrap = index == 0
    return table


def whole_lines(table: Table) -> Table:
    """``table`` at least as wide as the longest line of its title and caption (the console
    allowing), so that a phrase there is not wrapped in the middle while there is room."""
    lines = [
        line for annotation in (table.title, table.caption)
        for line in _plain(annotation).splitlines()]
    widest = max((len(line) for line in lines), default=0)
    table.min_width = max(table.min_width or 0, widest)
    # wrapped at words when the console is narrower still: a live display crops a line
    # that is not wrapped (soft wrap is for lines printed once)
    table.title, table.caption = _wrapping(table.title), _wrapping(table.caption)
    return fold(table)


def _wrapping(annotation: RenderableType | None) -> RenderableType | None:
    """A title or caption as text that wraps at its words whatever the print asks."""
    if not isinstance(annotation, str | Text):
        return annotation
    text = Text.from_markup(annotation) if isinstance(annotation, str) else annotation.copy()
    text.no_wrap, text.overflow = False, "fold"
    return text


def _plain(annotation: RenderableType | RichCast | None) -> str:
    """The text of a title or caption, its markup taken out."""
    if annotation is None:
        return ""
    if isinstance(annotation, Text):
        return annotation.plain
    return Text.from_markup(annotation).plain if isinstance(annotation, str) else ""
