"""``python -m tisph.apps.contact``: the scene :mod:`tisph.scenes.contact` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.contact import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
