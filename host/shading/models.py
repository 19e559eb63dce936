"""Lighting models as data: one GLSL file, its float64 numpy twin, one registry entry.

A model is what is computed at one surface point; where it is computed is
the shading mode's business (``polyshade.shading.modes``). The GLSL file
defines two functions, in the precision type ``real`` (docs/lighting-models.md)::

    real3 model_ambient(real3 Ia, Material m)
    real3 model_light(real3 N, real3 L, real3 V, real3 I, Material m)

and the twin (a Python module or object) their float64 counterparts::

    ambient(Ia, m) -> (K, 3)          light(N, L, V, I, m) -> (K, 3)

The renderer sums ``model_ambient`` and ``model_light`` over the scene's
lights (point lights' attenuation and direction done for the model), clamps
to [0, 1], and does so in every shading mode, precision and backend; the
reference renderer does the same with the twin.

A model names its *terms*: each is present in a scene only where some
object's gating material coefficients are all non-zero (the ambient term
also needs a non-zero ambient light, the others a light), and a term that
is absent is compiled out (its define, the term's name in capitals, is 0).
A term that reads V makes the image depend on the camera's position.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from polyshade.errors import InputError

GLSL_DIR = Path(__file__).resolve().parents[1] / "glsl"
if not GLSL_DIR.is_dir():  # in the repository glsl/ sits beside host/
    GLSL_DIR = Path(__file__).resolve().parents[2] / "glsl"

MATERIAL_KEYS = ("color", "specular_color", "ka", "kd", "ks", "shininess")


@dataclass(frozen=True)
class Term:
    """One term of a model: present where all of ``gates`` (material keys) are non-zero."""

    name: str
    gates: tuple  # material keys whose product with each other must be non-zero somewhere
    per_light: bool = True  # False for the ambient term (no light needed, I_ambient instead)
    view: bool = False  # reads V (then a perspective camera makes it vary across a facet)

    @property
    def define(self) -> str:
        return self.name.upper().replace("-", "_")


PHONG_TERMS = (
    Term("ambient", ("ka", "color"), per_light=False),
    Term("diffuse", ("kd", "color")),
    Term("specular", ("ks", "specular_color"), view=True),
)


@dataclass(frozen=True)
class LightingModel:
    name: str
    glsl: Path  # the GLSL file defining model_ambient and model_light
    twin: object = field(compare=False)  # ambient(Ia, m) and light(N, L, V, I, m) in float64
    terms: tuple = PHONG_TERMS
    description: str = ""

    @property
    def light_terms(self) -> tuple:
        return tuple(t for t in self.terms if t.per_light)

    @property
    def source_hash(self) -> str:
        """SHA-256 of the GLSL file: part of every shader's cache key."""
        return hashlib.sha256(Path(self.glsl).read_bytes()).hexdigest()

    def __repr__(self) -> str:  # scenes are cached by repr: the file's content is part of the identity
        return f"LightingModel({self.name!r}, {str(self.glsl)!r}, {self.source_hash[:16]})"


_REGISTRY: dict[str, LightingModel] = {}


def register(model: LightingModel) -> LightingModel:
    """Make ``model`` available by its name (``[render] lighting = NAME``, ``--lighting NAME``)."""
    check(model)
    _REGISTRY[model.name] = model
    return model


def unregister(name: str) -> None:
    """Forget the model registered as ``name`` (a built-in one too); no error if there is none."""
    _REGISTRY.pop(name, None)


def registered() -> dict[str, LightingModel]:
    """Every registered model by name, the built-in ones first."""
    return dict(_REGISTRY)


def check(model: LightingModel) -> None:
    """InputError unless ``model`` is complete: its GLSL file exists and its twin has both functions."""
    where = f"lighting model {model.name!r}"
    if not Path(model.glsl).is_file():
        raise InputError(f"{where}: GLSL file not found: {model.glsl}")
    for fn in ("ambient", "light"):
        if not callable(getattr(model.twin, fn, None)):
            raise InputError(f"{where}: its numpy twin has no function {fn}(...)")
    names = [t.name for t in model.terms]
    if len(set(names)) != len(names) or not names:
        raise InputError(f"{where}: terms must be named once each, and there must be one")
    for t in model.terms:
        bad = [g for g in t.gates if g not in MATERIAL_KEYS]
        if bad:
            raise InputError(f"{where}: term {t.name!r} is gated by {bad[0]!r}, not a material key "
                             f"({', '.join(MATERIAL_KEYS)})")


def _terms_from(module, where: str) -> tuple:
    spec = getattr(module, "TERMS", None)
    if spec is None:
        return PHONG_TERMS
    try:
        return tuple(Term(name, tuple(d.get("gates", ())), bool(d.get("per_light", True)), bool(d.get("view", False)))
                     for name, d in spec.items())
    except (AttributeError, TypeError) as e:
        raise InputError(f"{where}: TERMS must map each term's name to a dict of gates, per_light, view "
                         f"({e})") from None


def _load_twin(path: Path, where: str) -> ModuleType:
    name = "polyshade_user_model_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"{where}: cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as e:  # the user's code: any error is theirs, told in one line
        raise InputError(f"{where}: importing {path} failed: {type(e).__name__}: {e}".replace("\n", " ")) from None
    sys.modules[name] = module
    return module


_LOADED: dict = {}  # (glsl, twin, their mtimes and sizes, name) -> LightingModel


def _stamp(path: Path) -> tuple:
    st = path.stat()
    return (str(path), st.st_mtime_ns, st.st_size)


def from_files(glsl: str | Path, twin: str | Path | None = None, name: str | None = None) -> LightingModel:
    """A model from a user's GLSL file and its twin (default: the .py file of the same name beside it).

    The twin module defines ``ambient(Ia, m)`` and ``light(N, L, V, I, m)``
    and, optionally, ``TERMS`` ({name: {"gates": [...], "per_light": bool,
    "view": bool}}; default: Phong's ambient, diffuse and specular) and
    ``NAME``.
    """
    glsl = Path(glsl).resolve()
    where = f"lighting {glsl}"
    if not glsl.is_file():
        raise InputError(f"{where}: file not found")
    twin_path = Path(twin).resolve() if twin is not None else glsl.with_suffix(".py")
    if not twin_path.is_file():
        raise InputError(f"{where}: its numpy twin {twin_path} is missing (name it with lighting_twin)")
    key = (_stamp(glsl), _stamp(twin_path), name)
    if key in _LOADED:  # the same files, unchanged: the twin is imported once
        return _LOADED[key]
    module = _load_twin(twin_path, where)
    model = LightingModel(name=name or getattr(module, "NAME", glsl.stem), glsl=glsl, twin=module,
                          terms=_terms_from(module, where), description=(module.__doc__ or "").strip())
    check(model)
    _LOADED[key] = model
    return model


def resolve(spec: "str | LightingModel", base: Path | None = None, twin: str | None = None) -> LightingModel:
    """The model a scene names: a registered name, a GLSL path (relative to ``base``), or ``module:name``.

    ``module:name`` imports ``module`` and takes its attribute ``name``, a
    LightingModel (registered as a side effect if it is not yet).
    """
    if isinstance(spec, LightingModel):
        return spec
    if spec in _REGISTRY:
        return _REGISTRY[spec]
    if spec.endswith(".glsl"):
        path = Path(spec)
        if not path.is_absolute() and base is not None:
            path = base / path
        return from_files(path, twin)
    if ":" in spec and "/" not in spec:
        mod_name, _, attr = spec.partition(":")
        try:
            model = getattr(importlib.import_module(mod_name), attr)
        except Exception as e:
            raise InputError(f"lighting {spec}: cannot import it: {type(e).__name__}: {e}") from None
        if not isinstance(model, LightingModel):
            raise InputError(f"lighting {spec}: is a {type(model).__name__}, not a LightingModel")
        check(model)
        return model
    raise InputError(f"lighting {spec!r}: not a registered model ({', '.join(_REGISTRY)}), "
                     f"a .glsl file or module:name")


def _builtin(name: str, module: str, description: str) -> LightingModel:
    twin = importlib.import_module(f"polyshade.shading.{module}")
    return register(LightingModel(name, GLSL_DIR / "lighting" / f"{name}.glsl", twin, PHONG_TERMS, description))


PHONG = _builtin("phong", "phong", "ka Ia Cd + sum I (kd max(0, N.L) Cd + ks max(0, R.V)^n Cs [N.L > 0])")
BLINN_PHONG = _builtin("blinn-phong", "blinn_phong", "as phong, with the specular base max(0, N.H), H = normalize(L + V)")
