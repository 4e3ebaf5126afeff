"""``becca new-world NAME [--from blank|mural|reach] [--dir DIR]``: start a world that works out of the box.

:func:`new_world` writes three files into ``DIR`` (default ``./becca_worlds``, where
the registry looks; see :mod:`worlds`):

- ``NAME.py``: the world module, registering ``NAME`` (from ``templates/<template>.py.tmpl``);
- ``NAME.xml``: its MJCF scene, composed of :mod:`worlds.parts` and exported (with
  any texture files beside it): the mural scene, the reach scene, or for ``blank``
  a slider on a rail (:func:`blank_scene`);
- ``test_NAME.py``: its tests, which pass as written (they run :func:`worlds.check`);
  plain Python, so ``python DIR/test_NAME.py`` runs them where pytest is not installed, and
  ``pytest DIR/test_NAME.py`` collects them where it is.

Then ``becca run NAME`` runs it from the directory holding ``becca_worlds/`` (or
from anywhere with ``BECCA_WORLDS_DIR=DIR``), ``becca check-world NAME`` checks it
and ``python DIR/test_NAME.py`` tests it. The guide to writing a world,
docs/authoring-worlds.md in the repository, comes with the package:
``becca new-world --guide`` prints it (:func:`guide_path`).
"""

from __future__ import annotations

import keyword
import re
import sys
from pathlib import Path
from string import Template

TEMPLATES = ("blank", "mural", "reach")
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
GUIDE = "authoring-worlds.md"
# A world name is also a module name and a file name.
NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]*")
# Device names Windows reserves, whatever the extension: a file 'con.py' cannot be made there.
WINDOWS_RESERVED = frozenset(
    ["con", "prn", "aux", "nul", *(f"{d}{i}" for d in ("com", "lpt") for i in range(10))]
)


def guide_path() -> Path:
    """The world authoring guide: the installed package's copy (``testbed/guides/``, put there by
    setup.py's build step), else the repository's ``docs/authoring-worlds.md``."""
    packaged = Path(__file__).resolve().parent / "guides" / GUIDE
    return packaged if packaged.is_file() else Path(__file__).resolve().parents[1] / "docs" / GUIDE


def class_name(name: str) -> str:
    """``my_world`` -> ``MyWorld``, ``tracker`` -> ``TrackerWorld``: the world class of a module."""
    camel = "".join(part[:1].upper() + part[1:] for part in name.split("_"))
    return camel if camel.endswith("World") else camel + "World"


def blank_scene(name: str):
    """The blank template's scene (:mod:`worlds.parts`): a slider on a 1 m rail along x, a target disc, a side camera.

    Names: slide joint and position servo ``slider`` (range [-0.5, 0.5] m, critically
    damped at 50 rad/s), body ``slider``, geom ``rail``, mocap body and geom
    ``target``, camera ``side``.
    """
    from worlds import parts

    root = parts.scene(name, timestep=0.01, gravity=False, contact=False, offscreen=256)
    parts.light(root, pos=(0, 0, 2), direction=(0, 0, -1))
    root.worldbody.add(
        "camera", name="side", pos=(0, -1.0, 0.55), xyaxes=(1, 0, 0, 0, 0.5, 1), fovy=60
    )
    floor = parts.material(
        root, "floor", checker=((0.15, 0.2, 0.25), (0.2, 0.25, 0.3)), texrepeat=(8, 8)
    )
    parts.floor(root, half_size=1.0, material=floor)
    root.worldbody.add(
        "geom",
        name="rail",
        type="capsule",
        fromto=(-0.55, 0, 0.03, 0.55, 0, 0.03),
        size=(0.01,),
        rgba=(0.5, 0.5, 0.55, 1),
        **parts.VISUAL_ONLY,
    )
    slider = root.worldbody.add("body", name="slider", pos=(0, 0, 0.06))
    joint = slider.add(
        "joint", name="slider", type="slide", axis=(1, 0, 0), range=(-0.5, 0.5), limited=True
    )
    slider.add(
        "geom",
        name="slider",
        type="box",
        size=(0.03, 0.03, 0.03),
        mass=0.1,
        rgba=(0.9, 0.4, 0.2, 1),
        **parts.VISUAL_ONLY,
    )
    root.actuator.add(
        "position",
        name="slider",
        joint=joint,
        kp=0.1 * 50**2,
        dampratio=1,
        ctrllimited=True,
        ctrlrange=(-0.5, 0.5),
    )
    parts.target_marker(
        root, pos=(0.2, 0, 0.002), type="cylinder", size=(0.05, 0.001), rgba=(0.2, 0.8, 0.3, 0.9)
    )
    return root


def _scene(template: str, name: str):
    if template == "blank":
        return blank_scene(name)
    if template == "mural":
        from worlds.mural import scene
    else:
        from worlds.reach import scene
    root = scene()
    root.model = name
    return root


def check_name(name: str, *, rewriting: Path | None = None) -> None:
    """``ValueError`` unless ``name`` can name a new world: a lower-case identifier not taken in
    the registry, not the name of a module Python can import (``numpy``, ``becca``, ``json``:
    the world's module would shadow it beside its test) nor a device name Windows reserves.

    ``rewriting``: the module file being overwritten; the name may be taken by the world it defines.
    """
    import worlds

    if not NAME_PATTERN.fullmatch(name) or keyword.iskeyword(name):
        raise ValueError(
            f"world name {name!r}: expected lower-case letters, digits and '_', starting with a letter (it names the module and its files)"
        )
    if name.startswith("test_"):
        raise ValueError(
            f"world name {name!r}: must not start with 'test_' (those files are tests)"
        )
    if name in WINDOWS_RESERVED:
        raise ValueError(
            f"world name {name!r} is a device name Windows reserves "
            "(con, prn, aux, nul, com0-com9, lpt0-lpt9); choose another"
        )
    entry = {entry.name: entry for entry in worlds.entries()}.get(name)
    if entry is not None:
        defined_in = getattr(sys.modules.get(entry.factory.__module__), "__file__", None)
        if (
            rewriting is None
            or defined_in is None
            or Path(defined_in).resolve() != rewriting.resolve()
        ):
            where = entry.source if entry.source != "worlds" else entry.factory.__module__
            raise ValueError(f"world name {name!r} is taken (by {where}); choose another")
    shadowed = _importable(name)
    if shadowed is not None and (rewriting is None or shadowed != str(rewriting.resolve())):
        raise ValueError(
            f"world name {name!r} would shadow the importable module {name!r} ({shadowed}), "
            "breaking imports of it beside the world; choose another"
        )


def _importable(name: str) -> str | None:
    """Where the top-level module ``name`` would be imported from (its path, or 'the standard
    library'), or None when nothing of that name can be imported."""
    import importlib.util

    if name in sys.stdlib_module_names or name in sys.builtin_module_names:
        return "the standard library"
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if spec.has_location and spec.origin:
        return str(Path(spec.origin).resolve())
    return next(iter(spec.submodule_search_locations or []), None) or "a namespace package"


def new_world(
    name: str,
    *,
    template: str = "blank",
    directory: str | Path = "becca_worlds",
    force: bool = False,
) -> list[Path]:
    """Write the world ``name`` from ``template`` into ``directory``; return the paths written, module first.

    Raises ``ValueError`` for a bad or taken name, an unknown template, or files that
    exist already (unless ``force``), before writing anything.
    """
    if template not in TEMPLATES:
        raise ValueError(f"unknown template {template!r}; templates: {', '.join(TEMPLATES)}")
    directory = Path(directory)
    module, scene_file, test = (
        directory / f"{name}.py",
        directory / f"{name}.xml",
        directory / f"test_{name}.py",
    )
    existing = [str(path) for path in (module, scene_file, test) if path.exists()]
    if existing and not force:
        raise ValueError(
            f"{', '.join(existing)} already exist{'s' * (len(existing) == 1)}; pass --force to overwrite"
        )
    check_name(name, rewriting=module)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"--dir {str(directory)!r} is a file, expected a directory")

    from worlds import parts

    values = {"name": name, "class_name": class_name(name), "test_file": str(test)}
    module_text = Template((TEMPLATE_DIR / f"{template}.py.tmpl").read_text()).substitute(values)
    test_text = Template((TEMPLATE_DIR / "test_world.py.tmpl").read_text()).substitute(values)
    written = [parts.export(_scene(template, name), directory, scene_file.name)]
    module.write_text(module_text)
    test.write_text(test_text)
    return [module, *written, test]
