"""The Kelvin-Helmholtz scene from a script: both formulations to t = 1.5 on step interfaces,
their mode amplitudes M(1.5) and a density image of the energy form (kh_script.png).

    python examples/kh_script.py [n] [image.png]
"""
import sys

import tisph
from tisph.output.colour import colourise


def main(n: int = 32, image_path: str = "kh_script.png") -> dict:
    with tisph.scene("kh", n=n, compare=True, set={"kh.variant": "sharp"}) as run:
        run.advance(1.5)
        amplitude = {f: series[-1][1] for f, series in run.series("M").items()}
        image = run.render("density", 256, formulation="energy")
    import imageio.v3 as iio

    iio.imwrite(image_path, colourise(image, 0.9, 2.1))
    for formulation, m in amplitude.items():
        print(f"{formulation}: M(1.5) = {m:.4f}")
    return amplitude


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 32, *sys.argv[2:3])
