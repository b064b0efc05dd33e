"""One error type for bad input: its message is a single line naming the bad value and what is allowed."""


class FovrayError(ValueError):
    """Raised for bad user input (files, numbers, devices). The CLI prints it as one line and exits 2."""


def nearest(word: str, allowed, cutoff: float = 0.6) -> str | None:
    """The allowed name closest to `word` (difflib's ratio), or None when none is close."""
    import difflib

    got = difflib.get_close_matches(str(word), [str(a) for a in allowed], n=1, cutoff=cutoff)
    return got[0] if got else None


def did_you_mean(word: str, allowed, cutoff: float = 0.6) -> str:
    """'; did you mean X?' for the allowed name nearest a typo, or '': the tail of an error's line."""
    got = nearest(word, allowed, cutoff)
    return f"; did you mean {got}?" if got else ""
