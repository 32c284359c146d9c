"""``python -m api.cli``: the ``credalmap`` command."""

import sys

from api.cli import main

sys.exit(main())
