"""``python -m tisph.apps.sod``: the scene :mod:`tisph.scenes.sod` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.sod import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
