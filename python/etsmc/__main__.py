"""``python -m etsmc``: the ``etsmc`` command."""

import sys

from etsmc.cli import main

sys.exit(main())
