"""``python -m femhotspot.cli``: the ``femhotspot`` command."""

import sys

from . import main

sys.exit(main())
