"""``python -m tisph.apps.water_air``: the scene :mod:`tisph.scenes.water_air` on the shared command line."""
import sys

from tisph.apps._cli import main
from tisph.scenes.water_air import SCENE

if __name__ == "__main__":
    sys.exit(main(SCENE))
