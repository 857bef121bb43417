"""One line describing the machine and package versions, and the printing of a report,
for benchmark scripts."""

from __future__ import annotations

import datetime
import os
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo ("unknown" elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def describe(packages: tuple[str, ...] = ()) -> str:
    """nproc, CPU, Python, the given packages' versions and the UTC date and time."""
    parts = [f"nproc {os.cpu_count()}", f"CPU {cpu_model()}", f"Python {platform.python_version()}"]
    for name in packages:
        try:
            parts.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            parts.append(f"{name} (not installed)")
    now = datetime.datetime.now(datetime.timezone.utc)
    return ", ".join(parts) + f", {now:%Y-%m-%d %H:%M} UTC"


def publish(lines: list[str], write: Path | None) -> None:
    """Print a report's Markdown lines, and write them to ``write`` when it is given."""
    report = "\n".join(lines) + "\n"
    print(report)
    if write:
        Path(write).write_text(report)
