"""`python -m demol_compiler.cli`: the `demol` command."""

import sys

from . import main

sys.exit(main())
