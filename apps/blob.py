"""``python -m tisph.apps.blob``: the scene :mod:`tisph.scenes.blob` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.blob import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
