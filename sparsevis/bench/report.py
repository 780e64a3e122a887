"""A small table of seconds that the benches print (Markdown, so it pastes into the README)."""

from __future__ import annotations


class Table:
    def __init__(self, command: str, caption: str):
        self.command, self.caption = command, caption
        self.rows: list[tuple[str, float, str]] = []
        self.notes: list[str] = []

    def row(self, label: str, seconds: float, *, share: float | None = None, rate: str = "") -> None:
        extra = rate or (f"{share:.0%} of collection" if share is not None else "")
        self.rows.append((label, float(seconds), extra))

    def note(self, text: str) -> None:
        self.notes.append(text)

    def seconds(self, label_start: str) -> float:
        """The seconds of the first row whose label starts with ``label_start``."""
        for label, value, _ in self.rows:
            if label.startswith(label_start):
                return value
        raise KeyError(label_start)

    def __str__(self) -> str:
        lines = [f"`{self.command}` -- {self.caption}", "", "| part | seconds | |", "|---|---:|---|"]
        lines += [f"| {label} | {value:.3f} | {extra} |" for label, value, extra in self.rows]
        lines += [""] + [f"- {n}" for n in self.notes]
        return "\n".join(lines)
