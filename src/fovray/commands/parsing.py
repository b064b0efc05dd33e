"""What every command's parser shares: one-line errors, the option names it knows (for refusals,
typo suggestions and negative values), and the notices a command prints.

The parser records each option as it is added (`add_argument`, also through its groups), so a
command's module adding an option is the whole change: the refusal of options a command does not
use, the nearest-name suggestion and the negative-value joining all follow from that record.
"""

from __future__ import annotations

import argparse
import re
import sys

from ..errors import nearest

EXIT_BAD_INPUT, EXIT_INTERRUPTED = 2, 130
NO_VALUE_ACTIONS = ("store_true", "store_false", "store_const", "count", "help", "version", "append_const")

# names a newcomer tries for an option that exists under another name
ALIASES = {"--headset": "--preset", "--hmd": "--preset", "--resolution": "--width", "--size": "--width",
           "--output": "--out", "-o": "--out", "--fov": "--vfov", "--samples": "--spp", "--gpu": "--device"}
ALIAS_HINT = {"--preset": "--preset NAME or --preset FILE.json"}


class _Recorder:
    """An argument group (or mutually exclusive group) whose options the parser records."""

    def __init__(self, group, parser: "Parser"):
        self._group, self._parser = group, parser

    def add_argument(self, *names, **kw):
        action = self._group.add_argument(*names, **kw)
        self._parser.record(names, kw)
        return action

    def add_mutually_exclusive_group(self, **kw):
        return _Recorder(self._group.add_mutually_exclusive_group(**kw), self._parser)

    def __getattr__(self, name):  # the rest of a group's API (title, set_defaults, ...)
        return getattr(self._group, name)


class Parser(argparse.ArgumentParser):
    """argparse, but its errors are one line (no usage block) and exit 2, no abbreviated options
    (`--ratio` must not silently mean `--ratios`), and a record of the options it takes."""

    def __init__(self, *a, **kw):
        kw.setdefault("allow_abbrev", False)
        self.option_names: list[str] = []  # before argparse adds --help
        self.value_options: set[str] = set()
        self.ready = False  # argparse's own groups (positionals, options) stay its own objects
        super().__init__(*a, **kw)
        self.ready = True

    def record(self, names, kw) -> None:
        flags = [n for n in names if n.startswith("-")]
        self.option_names += flags
        if flags and kw.get("action") not in NO_VALUE_ACTIONS and kw.get("nargs") is None:
            self.value_options.update(flags)

    def add_argument(self, *names, **kw):
        action = super().add_argument(*names, **kw)
        self.record(names, kw)
        return action

    def add_argument_group(self, *a, **kw):
        group = super().add_argument_group(*a, **kw)
        return _Recorder(group, self) if self.ready else group

    def add_mutually_exclusive_group(self, **kw):
        return _Recorder(super().add_mutually_exclusive_group(**kw), self)

    def error(self, message):
        fail(f"{message} (see `{self.prog} --help`)")

    def refuse(self, option: str, others: dict | None = None) -> None:
        """One line for an option this command does not take: the nearest one it does, or the
        commands that take it (`others`: every command's parser, by name)."""
        flag = option.split("=")[0]
        command = self.prog.split()[-1]
        if not flag.startswith("-"):
            fail(f"{command} does not use the argument {option!r}: allowed the arguments in `{self.prog} --help`")
        takers = [name for name, p in (others or {}).items() if flag in p.option_names]
        who = f" ({', '.join(takers)} {'does' if len(takers) == 1 else 'do'})" if takers else ""
        alias = ALIASES.get(flag)
        if alias in self.option_names:
            hint = f"; did you mean {ALIAS_HINT.get(alias, alias)}?"
        else:  # compared without the dashes: '--out' is not near '--up'
            names = {n.lstrip("-"): n for n in self.option_names}
            got = nearest(flag.lstrip("-"), names)
            hint = f"; did you mean {names[got]}?" if got else ""
        fail(f"{command} does not use {flag!r}{who}: allowed the options in `{self.prog} --help`{hint}")


def fail(message: str) -> None:
    print(f"fovray: error: {message}", file=sys.stderr)
    raise SystemExit(EXIT_BAD_INPUT)


_NEGATIVE = re.compile(r"-(\.?\d|inf|nan)", re.IGNORECASE)


def join_negative_values(argv: list[str], value_options: set[str]) -> list[str]:
    """['--fixate', '-1.1,0.5,-1.2'] -> ['--fixate=-1.1,0.5,-1.2']: argparse takes a value that
    starts with '-' and is not a plain number for an option, so it never reaches our parsing."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            return out + argv[i:]
        if a in value_options and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def notice(args):
    """Where a command's notices go: stderr, or nowhere with --quiet."""
    return None if getattr(args, "quiet", False) else sys.stderr


def say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)
