"""``python -m coman_drake.cli``: the ``coman-drake`` command."""

import sys

from coman_drake.cli import main

sys.exit(main())
