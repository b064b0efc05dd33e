"""What every CLI refusal looks like: exit 2, one line `fovray: error: ...` naming the bad value;
and how a test starts a CLI it will interrupt."""

import signal


def one_error(code, err, token):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fovray: error: "), lines
    assert token.lower() in lines[0].lower(), (token, lines[0])
    assert "Traceback" not in err


def interruptible():
    """preexec_fn for a child the test sends SIGINT: a shell without job control starts background
    jobs (a suite run with `&`) with SIGINT ignored, and Python then installs no handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
