"""``python -m mi20.services.cli``: the ``mi20`` command, as the supervisor starts modules."""

import sys

from mi20.services.cli import main

sys.exit(main())
