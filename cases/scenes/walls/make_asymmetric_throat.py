"""Writes asymmetric_throat.csv beside this script: a synthetic asymmetric pore throat in the
layout of a measured profile (docs/SCENES.md "Wall profiles"). Run with Debian's interpreter:

    /usr/bin/python3 cases/scenes/walls/make_asymmetric_throat.py
"""

from pathlib import Path

import numpy as np

HS, H0, XT = 0.5e-3, 0.215e-3, 1.9e-3  # m: inlet half height, throat, throat position


def height(x):
    """H = Hs − (Hs − H0) exp(−((x − xt)/w)²), w = 0.55 mm upstream and 1.1 mm downstream."""
    w = np.where(x < XT, 0.55e-3, 1.1e-3)
    return HS - (HS - H0) * np.exp(-((x - XT) / w) ** 2)


def main():
    rng = np.random.default_rng(7)
    # Irregular rows, denser in the throat, like a profile digitised from an image.
    base = np.concatenate([np.linspace(0, 1.2e-3, 7), np.linspace(1.2e-3, 2.8e-3, 25)[1:],
                           np.linspace(2.8e-3, 4.5e-3, 10)[1:]])
    x = base + rng.uniform(-0.25, 0.25, base.size) * np.gradient(base)
    x[0], x[-1] = 0.0, 4.5e-3
    x = np.round(x * 1e6) / 1e6
    x[np.argmin(np.abs(x - XT))] = XT
    h = np.round(height(x) * 1e7) / 1e7
    lines = ["# A synthetic asymmetric pore throat, in the layout of a measured profile: rows at",
             "# irregular x (rounded to 1 µm), H rounded to 0.1 µm. The wall converges over about",
             "# 0.55 mm and diverges over 1.1 mm: H = Hs − (Hs − H0) exp(−((x − xt)/w)²), Hs = 0.5 mm,",
             "# H0 = 0.215 mm at xt = 1.9 mm, w = 0.55 mm upstream and 1.1 mm downstream of it.",
             "# Not a measurement: written by make_asymmetric_throat.py beside this file.",
             "x_m, H_m"]
    lines += [f"{a:.6e}, {b:.7e}" for a, b in zip(x, h)]
    out = Path(__file__).with_name("asymmetric_throat.csv")
    out.write_text("\n".join(lines) + "\n")
    print(f"{out}: {len(x)} rows, min H = {h.min():.4e} m at x = {x[np.argmin(h)]:.4e} m")


if __name__ == "__main__":
    main()
