"""``python -m cambrain.report [run|build|all] ...``: the same as ``cambrain report``."""

import sys

from cambrain.cli import main

sys.exit(main(["report", *sys.argv[1:]]))
