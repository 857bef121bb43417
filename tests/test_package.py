"""The import packages are this project's, and the package works when installed."""

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_manipulation_is_bitesims_not_pypis():
    import manipulation

    assert getattr(manipulation, "BITESIM", False) is True
    assert Path(manipulation.__file__).resolve().parent.name == "manipulation"
    from manipulation import scene_spec, station  # noqa: F401  (ours has these modules)

    dist_files = {str(f) for f in metadata.files("bitesim") or []}
    assert any(f.startswith("manipulation") or "__editable__" in f for f in dist_files)


def test_every_subcommand_parses_to_its_own_handler():
    """Each subcommand is registered under its name, with a help line of its own, and its
    defaults parse to a handler of its own module (not just a name in the help text)."""
    import argparse

    from learning.cli import SUBCOMMANDS, build_parser

    parser = build_parser()
    choices = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(choices.choices) == SUBCOMMANDS
    helps = {a.dest: a.help for a in choices._choices_actions}
    for name in SUBCOMMANDS:
        assert helps[name] and len(helps[name].split()) >= 3, name
        assert choices.choices[name].format_usage().startswith(f"usage: bitesim {name}")
    one_trial = ["--food", "carrot", "--action", "VS-0"]
    required = {"plan": one_trial, "trial": one_trial, "sweep": ["--action", "VS-0"]}
    required["dataset"] = ["--out", "x"]
    for name in SUBCOMMANDS:
        args = parser.parse_args([name, *required.get(name, [])])
        assert args.command == name
        assert args.func.__module__ == f"learning.cli.{name}", (name, args.func.__module__)


@pytest.mark.parametrize("argv", [["--help"], ["foods", "--help"], ["smoke", "--help"]])
def test_cli_help_exits_cleanly(argv):
    out = subprocess.run(
        [sys.executable, "-m", "learning.cli", *argv], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert "usage: bitesim" in out.stdout


def test_non_editable_install_finds_models_and_scenes(tmp_path):
    """``pip install .`` (not editable) into a target dir; run it from elsewhere."""
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    code = (
        "import manipulation, models, scenes\n"
        "from manipulation.assets import models_dir, scenes_dir\n"
        "from manipulation.scene_spec import load_scene, scene_names\n"
        "from manipulation.foods import food_names\n"
        f"assert str(models_dir()).startswith({str(target)!r}), models_dir()\n"
        "assert (models_dir() / 'package.xml').is_file()\n"
        "assert scene_names() == ['isolated', 'lettuce', 'wall'], scene_names()\n"
        "assert len(food_names()) == 16\n"
        "load_scene('wall')\n"
        "from learning.cli import main\n"
        "raise SystemExit(main(['foods', '--format', 'csv']))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("\n") == 17  # header + 16 foods


def _project_imports(package: str) -> dict[str, set[str]]:
    """module -> the project modules it imports anywhere in its file (module level or in a
    function), from the source."""
    import ast

    graph: dict[str, set[str]] = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        targets = graph.setdefault(module, set())
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            targets.update(n for n in names if n.split(".")[0] == package)
    modules = set(graph)
    return {m: {t for t in ts if t in modules and t != m} for m, ts in graph.items()}


def test_manipulation_has_no_import_cycle():
    """Not even through function-level imports: depth-first search for a back edge."""
    graph = _project_imports("manipulation")
    state: dict[str, int] = {}

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                raise AssertionError(" -> ".join([*path, module, target]))
            if target not in state:
                visit(target, [*path, module])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


def _function_level_imports(package: str) -> set[tuple[str, str]]:
    """(module, imported project module) for every import inside a function."""
    import ast

    found = set()
    for path in sorted((ROOT / package).rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        for fn in ast.walk(ast.parse(path.read_text())):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(package):
                    found.add((module, node.module))
    return found


def test_manipulation_imports_its_own_modules_at_module_level():
    """No cycle forces a function-level import; the two left load Drake in a pool worker, so
    that a parent that only validates its input does not (~0.4 s)."""
    assert _function_level_imports("manipulation") == {
        ("manipulation.parallel", "manipulation.execute"),
        ("manipulation.dataset.generate", "manipulation.execute"),
    }


def test_the_replay_is_a_leaf_of_the_core():
    """Meshcat and the replay are imported by nothing in manipulation but the replay."""
    graph = _project_imports("manipulation")
    importers = sorted(m for m, targets in graph.items() if "manipulation.replay" in targets)
    assert importers == [], importers
