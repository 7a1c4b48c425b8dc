"""``python -m stickslip.cli``: the command line."""

import sys

from stickslip.cli.main import main

sys.exit(main())
