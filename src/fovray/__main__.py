"""`python -m fovray ...`: the same command line as `fovray ...`, for environments without the script."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
