"""``python -m polyshade`` is the ``polyshade`` command."""

import sys

from .cli import main

sys.exit(main())
