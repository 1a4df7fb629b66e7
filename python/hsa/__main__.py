"""``python -m hsa``: the ``hsa`` command."""

import sys

from hsa.cli import main

sys.exit(main())
