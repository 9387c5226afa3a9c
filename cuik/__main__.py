"""``python -m cuik`` and the ``cuik`` console script."""

import sys

from cuik.app.cli import main

if __name__ == "__main__":
    sys.exit(main())
