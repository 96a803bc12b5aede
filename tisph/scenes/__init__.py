"""The scenes: each a declaration (:class:`tisph.scenes.base.Scene`) in a module of its own, named
here.  Adding a scene is one module that declares ``SCENE`` and one line in :data:`SCENES`; the
command line (``tisph <name>``), the Python API (:func:`tisph.scene`) and the tools find it here.
"""
from __future__ import annotations

import importlib

#: Every scene: name -> the module that declares its ``SCENE``, in the order ``tisph --help`` lists them.
SCENES = {"kh": "tisph.scenes.kh", "blob": "tisph.scenes.blob", "square": "tisph.scenes.square",
          "contact": "tisph.scenes.contact", "sod": "tisph.scenes.sod",
          "gamma_sod": "tisph.scenes.gamma_sod", "gamma_contact": "tisph.scenes.gamma_contact",
          "gamma_square": "tisph.scenes.gamma_square", "shock_bubble": "tisph.scenes.shock_bubble",
          "water_air": "tisph.scenes.water_air", "water_drop": "tisph.scenes.water_drop"}


def scene_declaration(name: str):
    """The :class:`~tisph.scenes.base.Scene` that scene ``name`` declares; ValueError naming an
    unknown name and the known ones."""
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r} (choose from {', '.join(SCENES)})")
    return importlib.import_module(SCENES[name]).SCENE
