"""`fovray sweep`'s method axis and iso-quality targets on the command line."""

from __future__ import annotations

from ..errors import FovrayError
from .iso import DEFAULT_TARGETS, TARGET_METRICS, IsoTarget, check_targets, measured_targets, parse_iso_targets
from .settings import METHODS, available_optional, chosen_metrics, parse_alphas, parse_methods

DEFAULT_ALPHAS = "1,2,4"
METHOD_ALPHAS = "mar"  # with --methods: the maps are compared as a user gets them
# the foveation options a method sets: (flag, attribute, default)
_METHOD_OPTIONS = (("--no-inset", "no_inset", False), ("--map", "map", "annular"), ("--shape", "shape", "isotropic"),
                   ("--filter", "filter", "bilinear"))


def add_method_arguments(s) -> None:
    m = s.add_argument_group("methods and iso-quality")
    m.add_argument("--methods",
                   help="comma-separated foveation methods, each swept over --ratios (the ray budget): "
                        f"{', '.join(METHODS)}. kfr: KFR's map, no inset; classic: KFR's map with the inset; "
                        "annular: the map beyond the inset, display-aspect buffer; shaped: annular, isotropic "
                        "texels (the default foveation); +catmull-rom / +gaussian: its reconstruction filter. "
                        "Sets inset, map, shape and filter; writes the iso-quality table")
    m.add_argument("--iso-targets",
                   help="comma-separated METRIC=VALUE targets of the iso-quality table (rays per display pixel "
                        f"each method needs), METRIC one of {', '.join(TARGET_METRICS)} "
                        f"(default {DEFAULT_TARGETS}, those measured)")


def methods_from_args(args) -> list[str] | None:
    """--methods as names, None without it; the foveation options a method sets may not be given too."""
    if getattr(args, "methods", None) is None:
        return None
    methods = parse_methods(args.methods)
    for flag, attr, default in _METHOD_OPTIONS:
        value = getattr(args, attr, default)
        if value != default:
            shown = flag if isinstance(value, bool) else f"{flag} {value}"
            raise FovrayError(f"{shown} is not usable with --methods: allowed one of the two (each method sets "
                              "inset, map, shape and filter)")
    return methods


def alphas_text(args, methods) -> str:
    """--alphas, or its default: 'mar' with --methods, else 1,2,4."""
    return args.alphas if args.alphas is not None else (METHOD_ALPHAS if methods else DEFAULT_ALPHAS)


def iso_targets_from_args(args, methods, metrics) -> list[IsoTarget] | None:
    """The iso-quality targets, None when neither --methods nor --iso-targets is given (no iso table).
    The default targets keep those whose metric this sweep measures; a target given whose metric is
    not measured is an error. `metrics`: --metrics parsed (None: every installed one)."""
    given = getattr(args, "iso_targets", None)
    if given is None and methods is None:
        return None
    targets = parse_iso_targets(DEFAULT_TARGETS if given is None else given)
    measured = chosen_metrics(available_optional(None, progress=False, metrics=metrics), metrics)
    if given is None:
        return measured_targets(targets, measured)
    check_targets(targets, measured)
    return targets


def method_axis_from_args(args, metrics) -> tuple[list[str] | None, list, list[IsoTarget] | None]:
    """(methods or None, alphas, iso targets or None) of the command line; `metrics`: --metrics parsed."""
    methods = methods_from_args(args)
    return methods, parse_alphas(alphas_text(args, methods)), iso_targets_from_args(args, methods, metrics)
