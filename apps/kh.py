"""``python -m tisph.apps.kh``: the scene :mod:`tisph.scenes.kh` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.kh import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
