"""`python -m erg_drake.sweep SPEC.yaml --out DIR ...`: the same as `erg-drake sweep`."""

import sys

from erg_drake.sweep.runner import main

sys.exit(main())
