"""``python -m polyshade`` is the ``polyshade`` command."""

import sys

from polyshade.cli.main import main

sys.exit(main())
