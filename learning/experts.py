"""Who answers the robot's queries in an online episode: the oracle or a real person.

* :class:`OracleExpert` answers the best action of the food in a success table (pooled over
  the scenes, ties to the first action in canonical order: the rule of ``bitesim report``
  and ``BanditDataset.best_actions``). The table is the shipped dataset's
  (``learning.report.SHIPPED_DATASET``) unless another is given (:func:`load_success_table`).
* :class:`HumanExpert` asks the person at the terminal: it shows the observation (its PNG
  path and a small preview in the terminal), lists the six actions with a one-line
  description each, and reads an index (0-5), a name (``TV-90``, any case) or ``skip``
  (the robot then acts on its own); anything else is refused and the question repeated.

An expert's ``answer(query)`` returns an action index, or None for "skip".
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS

# One line per action (method.md, "Action geometry"; manipulation/primitives.yaml).
ACTION_DESCRIPTIONS = {
    "VS-0": "vertical skewer: fork straight down, tines across the food's long axis",
    "VS-90": "vertical skewer: fork straight down, tines along the food's long axis",
    "TV-0": "tilted vertical: fork tilted 0.5 rad (29 deg), moving straight down, tines across",
    "TV-90": "tilted vertical: fork tilted 0.5 rad (29 deg), moving straight down, tines along",
    "TA-0": "tilted angled: fork tilted 22.5 deg the other way, slanted approach, tines across",
    "TA-90": "tilted angled: fork tilted 22.5 deg the other way, slanted approach, tines along",
}
SKIP_WORDS = ("skip", "s")


@dataclass(frozen=True)
class Query:
    """What the expert is shown."""

    t: int  # step of the episode (0-based)
    n_steps: int
    item: int  # item index (0-based)
    attempt: int  # attempt within the item (0-based)
    attempts: int
    food: str
    scene: str
    image: Path | None  # the observation as PNG
    rgb: np.ndarray  # H x W x 3 uint8


class Expert(Protocol):
    name: str

    def answer(self, query: Query) -> int | None: ...


# --------------------------------------------------------------------- success tables
@dataclass(frozen=True, eq=False)
class SuccessTable:
    """Pooled success rate per (food, action): ``rates[i]`` is food ``foods[i]``'s row in
    ACTIONS order (NaN: never tried)."""

    foods: tuple[str, ...]
    rates: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        if self.rates.shape != (len(self.foods), len(ACTIONS)):
            raise BitesimError(f"success table: {self.rates.shape} rates for {len(self.foods)}")

    def row(self, food: str) -> np.ndarray:
        if food not in self.foods:
            raise BitesimError(
                f"food {food!r} is not in the success table {self.source} "
                f"(it has: {', '.join(self.foods)})"
            )
        return self.rates[self.foods.index(food)]

    def best(self, food: str) -> int:
        """The best action (highest rate, ties to the lowest index)."""
        row = self.row(food)
        if np.all(np.isnan(row)):
            raise BitesimError(f"the success table {self.source} has no rate for {food!r}")
        return int(np.nanargmax(row))

    def rate(self, food: str, action: int) -> float:
        return float(self.row(food)[action])

    def validation_foods(self) -> tuple[str, ...]:
        """D_v: the foods whose best pitch is VS (the split of ``BanditDataset.split``)."""
        return tuple(f for f in self.foods if ACTIONS[self.best(f)].startswith("VS-"))

    def fingerprint(self) -> str:
        import hashlib

        text = json.dumps([list(self.foods), np.round(self.rates, 12).tolist()])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @classmethod
    def from_long(cls, table, source: str = "") -> SuccessTable:
        """From ``learning.report.success_table`` output (or its ``success_rates.csv``)."""
        from learning.calibration import POOLED, rate_matrix

        if "rate" not in table.columns or POOLED not in set(table["scene"]):
            raise BitesimError(f"{source}: not a success table (no pooled 'rate' rows)")
        matrix = rate_matrix(table)
        return cls(tuple(map(str, matrix.index)), matrix.to_numpy(dtype=float), source)

    @classmethod
    def from_trials(cls, trials, source: str = "") -> SuccessTable:
        from learning.report import success_table

        return cls.from_long(success_table(trials), source)


def load_success_table(path: str | Path | None = None) -> SuccessTable:
    """A dataset directory (default: the shipped ``data/dataset``), a trial table
    (.parquet/.csv with food, scene, action, success), ``bitesim report``'s
    ``success_rates.csv``, or its ``pooled_rates.json`` ({food: {action: rate}})."""

    from learning.bandit_data import read_table
    from learning.report import SHIPPED_DATASET

    shipped = path is None
    path = Path(SHIPPED_DATASET if path is None else path)
    if path.is_dir():
        from manipulation.dataset import load_dataset

        try:
            data = load_dataset(path)
        except BitesimError as err:
            hint = " (make it with `bitesim dataset --out data/dataset`)" if shipped else ""
            raise BitesimError(f"no success table for the oracle: {err}{hint}") from None
        return SuccessTable.from_trials(data.trials, str(path))
    if not path.is_file():
        what = "the shipped dataset" if shipped else "no such file or directory"
        raise BitesimError(f"no success table for the oracle: {what}: {path}")
    if path.suffix == ".json":
        try:
            raw = json.loads(path.read_text())
            foods = tuple(sorted(raw))
            rates = np.array(
                [[float(raw[f].get(a, np.nan)) for a in ACTIONS] for f in foods], dtype=float
            ).reshape(len(foods), len(ACTIONS))
        except (ValueError, AttributeError, TypeError) as err:
            raise BitesimError(
                f"{path}: not a {{food: {{action: rate}}}} JSON file ({err})"
            ) from None
        return SuccessTable(foods, rates, str(path))
    frame = read_table(path, "a dataset directory, .parquet, .csv or .json")
    if "rate" in frame.columns:
        return SuccessTable.from_long(frame, str(path))
    return SuccessTable.from_trials(frame, str(path))


# --------------------------------------------------------------------- experts
class OracleExpert:
    """The best action for the food from a success table (ignores the observation)."""

    name = "oracle"

    def __init__(self, table: SuccessTable):
        self.table = table

    def answer(self, query: Query) -> int:
        return self.table.best(query.food)

    def likely_answer(self, food: str) -> int:
        """The answer to a query about ``food``, known before it is asked (the online
        loop's speculative trials use it; an expert without this method is not guessed)."""
        return self.table.best(food)


def parse_answer(text: str) -> int | None | str:
    """An action index, None for skip, or the string "invalid"."""
    word = text.strip()
    if word.lower() in SKIP_WORDS:
        return None
    if word.isdigit() and int(word) < len(ACTIONS):
        return int(word)
    for i, name in enumerate(ACTIONS):
        if word.upper() == name:
            return i
    return "invalid"


def terminal_preview(rgb: np.ndarray, width: int = 24, color: bool = True) -> list[str]:
    """A small picture of ``rgb``: ``width`` columns; in color, each character cell shows
    two pixels (upper half block, 24-bit foreground and background), else an ASCII ramp
    of brightness with one character per two rows."""
    rgb = np.asarray(rgb, dtype=np.float64)
    h, w = rgb.shape[:2]
    rows = 2 * max(1, round(width * h / w / 2))
    ys = (np.arange(rows) + 0.5) * h / rows
    xs = (np.arange(width) + 0.5) * w / width
    small = rgb[ys.astype(int)][:, xs.astype(int)].round().astype(int)
    lines = []
    if color:
        for r in range(0, rows, 2):
            cells = []
            for c in range(width):
                (r1, g1, b1), (r2, g2, b2) = small[r, c], small[r + 1, c]
                cells.append(f"\x1b[38;2;{r1};{g1};{b1}m\x1b[48;2;{r2};{g2};{b2}m\u2580")
            lines.append("".join(cells) + "\x1b[0m")
        return lines
    ramp = " .:-=+*#%@"
    grey = small.mean(axis=2)
    for r in range(0, rows, 2):
        pair = (grey[r] + grey[r + 1]) / 2
        lines.append("".join(ramp[min(int(v / 256 * len(ramp)), len(ramp) - 1)] for v in pair))
    return lines


class HumanExpert:
    """A person at the terminal (see the module docstring). ``preview``: "color", "ascii",
    "none" or "auto" (color on a terminal that is not TERM=dumb, else ascii)."""

    name = "human"

    def __init__(
        self,
        read: Callable[[str], str] = input,
        write: Callable[[str], None] | None = None,
        preview: str = "auto",
    ):
        self.read = read
        self.write = write or (lambda text: print(text, flush=True))
        if preview == "auto":
            tty = sys.stdout.isatty() and os.environ.get("TERM", "") != "dumb"
            preview = "color" if tty else "ascii"
        if preview not in ("color", "ascii", "none"):
            raise BitesimError(f"preview: got {preview!r}; valid: auto, color, ascii, none")
        self.preview = preview

    def question(self, query: Query) -> str:
        lines = [
            "",
            "=== The robot asks you: how should it pick up this food? ===",
            f"step {query.t + 1}/{query.n_steps}, item {query.item + 1} (attempt "
            f"{query.attempt + 1} of {query.attempts}): {query.food}, scene {query.scene}",
        ]
        if query.image is not None:
            lines.append(f"observation: {query.image}")
        if self.preview != "none":
            lines += terminal_preview(query.rgb, color=self.preview == "color")
        lines += [f"  {i}  {a:6s} {ACTION_DESCRIPTIONS[a]}" for i, a in enumerate(ACTIONS)]
        lines.append(
            'answer with an index (0-5) or a name (e.g. TV-90), or "skip" to let the robot '
            "choose on its own"
        )
        return "\n".join(lines)

    def answer(self, query: Query) -> int | None:
        self.write(self.question(query))
        while True:
            try:
                text = self.read("action> ")
            except EOFError:
                raise BitesimError(
                    "no answer (end of input); the episode stopped after the last finished "
                    "step: continue it with --resume"
                ) from None
            choice = parse_answer(text)
            if choice != "invalid":
                return choice
            self.write(
                f"not an action: {text.strip()!r}; type 0-5, a name such as {ACTIONS[3]}, or skip"
            )
