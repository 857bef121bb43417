"""The boundary for paths a user names: every check written once, worded alike.

Input files are read with :func:`read_user_text`; output directories and files are checked
with :func:`output_dir` and :func:`output_file` before any work starts, so a run never
fails at its end for a path it could have refused at its start. Each failure is a
:class:`~manipulation.errors.ConfigError` naming the option, the path and what is valid.
"""

from __future__ import annotations

from pathlib import Path

from manipulation.errors import ConfigError


def read_user_text(path, what: str, valid: str = "an existing YAML file") -> str:
    """The text of a file the user named, or a ConfigError naming ``what`` and the path:
    missing, a directory, unreadable, or not UTF-8 text."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(what, str(path), f"{valid}, not a directory")
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(what, str(path), valid) from None
    except PermissionError:
        raise ConfigError(what, str(path), f"{valid} you can read") from None
    except (UnicodeDecodeError, OSError) as err:
        raise ConfigError(what, str(path), f"{valid} ({type(err).__name__})") from None


def _blocking_file(path: Path) -> Path | None:
    """The nearest existing ancestor of ``path`` (itself excluded) if it is not a directory."""
    for parent in path.absolute().parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def output_dir(path, option: str) -> Path:
    """``path`` as a directory a run may create and write into (it is not created here)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(option, str(path), "a directory (or a path to create), not a file")
    blocker = _blocking_file(path)
    if blocker is not None:
        raise ConfigError(option, str(path), f"a directory path; {blocker} is a file")
    return path


def output_file(path, option: str) -> Path:
    """``path`` as a file a run may write (its directory is created when it is written)."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(option, str(path), "a file path, not a directory")
    blocker = _blocking_file(path)
    if blocker is not None:
        raise ConfigError(option, str(path), f"a file path; {blocker} is a file")
    return path
