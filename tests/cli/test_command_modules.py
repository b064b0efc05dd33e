"""Issue 29 items 4 and 5 on the command line: a thin cli.py over one module per command, no
argparse internals, an option added in one place, and one clip loop, gaze source and progress bar."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

from cli_checks import one_error
from fovray.cli import build_parsers, main
from fovray.commands import COMMANDS
from fovray.commands.parsing import Parser

SRC = Path(__file__).resolve().parents[2] / "src" / "fovray"


def test_cli_is_a_thin_dispatcher():
    assert len((SRC / "cli.py").read_text().splitlines()) <= 150
    tree = ast.parse((SRC / "cli.py").read_text())
    # no command's work in it: its functions build parsers and dispatch
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert not [n for n in names if n.startswith("cmd_")], names


@pytest.mark.parametrize("name", COMMANDS)
def test_every_command_is_a_module_with_add_parser_and_run(name):
    m = importlib.import_module(f"fovray.commands.{name}")
    assert callable(m.add_parser) and callable(m.run)
    _, parsers = build_parsers()
    assert isinstance(parsers[name], Parser)  # view and video too: one way to build a parser
    assert parsers[name].get_default("func") is m.run


def test_no_argparse_internals_anywhere():
    pattern = re.compile(r"\._actions\b|_SubParsersAction|_option_string_actions|\._subparsers\b|"
                         r"\._registries\b|\._positionals\b|\._optionals\b|argparse\._")
    bad = [f"{p.relative_to(SRC)}:{i}" for p in SRC.rglob("*.py")
           for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert bad == []


def test_an_option_added_in_one_place_is_refused_suggested_and_joined_everywhere(monkeypatch, capsys):
    """What the engineer adding an option does: one add_argument in the command's module
    (--sparkle and --glow: hypothetical; --shading and --exposure, the examples here first, have since
    become real)."""
    import fovray.commands.render as render

    real = render.add_parser

    def with_shading(sub):
        p = real(sub)
        p.add_argument_group("sparkle").add_argument("--sparkle", help="a new option")
        p.add_argument("--glow", type=float, help="a value that may be negative")
        return p

    monkeypatch.setattr(render, "add_parser", with_shading)
    one_error(main(["render", "--sparkel", "x"]), capsys.readouterr().err, "did you mean --sparkle?")
    one_error(main(["bench", "--sparkle", "x"]), capsys.readouterr().err, "bench does not use '--sparkle' (render does)")
    from fovray.cli import parse_args

    assert parse_args(["render", "--glow", "-1.5"]).glow == -1.5
    assert parse_args(["render", "--sparkle", "pbr"]).sparkle == "pbr"


def test_one_clip_loop_one_gaze_source_one_progress_bar():
    text = {p: p.read_text() for p in SRC.rglob("*.py")}

    def defining(name):
        return sorted(str(p.relative_to(SRC)) for p, t in text.items() if re.search(rf"^def {name}\(", t, re.M))

    assert defining("render_clip") == ["motion/clip.py"] and defining("render_clip_frames") == []
    assert defining("gaze_source") == ["options.py"]
    assert sorted(str(p.relative_to(SRC)) for p, t in text.items() if "from tqdm import" in t) == ["progress.py"]
    for user in ("commands/video.py", "temporal/motion_sweep.py"):
        assert "render_clip(" in text[SRC / user]
    for user in ("commands/bench.py", "commands/video.py", "sweep/run.py", "temporal/options.py"):
        assert "Progress(" in text[SRC / user], user


def test_progress_resumes_and_stays_quiet_when_asked():
    import io

    from fovray.progress import Progress

    f = io.StringIO()
    p = Progress(4, "sweep", "task", file=f, initial=2, plain=False)
    p.step("a")
    p.step("b")
    p.close()
    assert p.done == 4 and f.getvalue() == ""
    f = io.StringIO()
    t = [0.0]
    p = Progress(4, "sweep", "task", file=f, initial=2, clock=lambda: t[0])
    t[0] = 10.0
    p.step()
    assert p.estimate_left() == pytest.approx(10.0)  # one step in 10 s, one left: the resumed two not counted
