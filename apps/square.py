"""``python -m tisph.apps.square``: the scene :mod:`tisph.scenes.square` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.square import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
