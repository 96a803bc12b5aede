"""``python -m tisph.apps.water_drop``: the scene :mod:`tisph.scenes.water_drop` on the shared
command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.water_drop import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
