"""The command line's commands, one module each: `add_parser(sub)` adds its parser (and every
option it takes: that one place is where an option is added), `run(args)` runs it. cli.py only
dispatches. aov_files.py writes `fovray render`'s files; parsing.py is what the parsers share."""

COMMANDS = ("render", "scenes", "bench", "sweep", "video", "view")  # in `fovray --help`'s order
