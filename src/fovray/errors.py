"""One error type for bad input: its message is a single line naming the bad value and what is allowed."""


class FovrayError(ValueError):
    """Raised for bad user input (files, numbers, devices). The CLI prints it as one line and exits 2."""
