"""`fovray` command line: a dispatcher over fovray.commands (one module per command).

Bad input, an output that cannot be written, or Ctrl-C -> one line on stderr and exit 2 (130 for
Ctrl-C), never a traceback; any other exception is a bug and shows one. Each command takes only the
options it uses: the rest are refused, in one line naming the nearest it takes, before any work.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .commands import COMMANDS
from .commands.parsing import EXIT_BAD_INPUT, EXIT_INTERRUPTED, Parser, fail, join_negative_values
from .errors import FovrayError, did_you_mean


def versions_line() -> str:
    """What a bug report needs first; read from the installed metadata, so Warp is not imported."""
    from importlib.metadata import PackageNotFoundError, version

    from ._version import __version__

    try:
        warp = version("warp-lang")
    except PackageNotFoundError:
        warp = "not installed"
    return f"fovray {__version__} (warp-lang {warp}, Python {sys.version.split()[0]})"


def command_module(name: str):
    return importlib.import_module(f".commands.{name}", __package__)


def build_parsers() -> tuple[Parser, dict[str, Parser]]:
    """The top-level parser and each command's, by name."""
    parser = Parser(prog="fovray", description="Foveated stereo ray tracing for VR (NVIDIA Warp)")
    parser.add_argument("--version", action="version", version=versions_line(),
                        help="print fovray's, Warp's and Python's versions and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    commands = {}
    for name in COMMANDS:
        module = command_module(name)
        commands[name] = module.add_parser(sub)
        commands[name].set_defaults(func=module.run)
    return parser, commands


def build_parser() -> argparse.ArgumentParser:
    return build_parsers()[0]


def check_command(argv: list[str]) -> None:
    """A command name that is not one: the nearest that is (argparse would list them all)."""
    word = next((a for a in argv if not a.startswith("-")), None)
    if word is not None and word not in COMMANDS:
        fail(f"{word!r} is not a fovray command: allowed {', '.join(COMMANDS)}{did_you_mean(word, COMMANDS)} "
             "(see `fovray --help`)")


def parse_args(argv=None) -> argparse.Namespace:
    argv = list(sys.argv[1:] if argv is None else argv)
    check_command(argv)
    parser, commands = build_parsers()
    value_options = set().union(*(p.value_options for p in commands.values()))
    args, extra = parser.parse_known_args(join_negative_values(argv, value_options))
    if extra:
        commands[args.command].refuse(next((a for a in extra if a.startswith("-")), extra[0]), commands)
    return args


def main(argv=None) -> int:
    from .interrupts import handled, install

    install()  # first: a Ctrl-C from here on is one line, even one during the imports below
    try:
        from .options import import_libraries

        args = parse_args(argv)
        import_libraries()
        if args.command != "view":  # the viewer starts Warp itself, after its display check
            from .render.device import init_warp

            init_warp(silence_native=True)  # Warp's native no-driver warning: fovray says it in one line
        return args.func(args)
    except BrokenPipeError:  # `fovray ... | head`: the reader has gone, nothing left to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except SystemExit as exc:  # argparse: --help (0) or a bad option (2, already said)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except FovrayError as exc:
        print(f"fovray: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output that failed late (disk full, permissions changed mid-run)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fovray: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        handled()
        print("fovray: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        handled()  # the command is over: a Ctrl-C still repeating has nothing left to end


if __name__ == "__main__":
    sys.exit(main())
