"""Hostile inputs for the fuzz test (tests/test_fuzz.py) and the long fuzz run (bench/fuzz.py).

Hypothesis strategies: scene files written as TOML text from the keys the
schema names (polyshade.scene.schema), each value either plausible (in its
range, one of its choices) or hostile (huge, tiny, negative, NaN and inf,
the wrong type, deeply nested), the text sometimes damaged; and mesh files
(OBJ, PLY ascii and binary, OFF) made valid and then mutated byte by byte
or token by token. ``run_case`` renders one input through
``polyshade.cli.main.main`` in this process and names its outcome's class:
"image", "exit 2: <kind of message>", or anything else (a failure).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import struct
import warnings
from pathlib import Path

from hypothesis import strategies as st

from polyshade.scene.schema import schema

S = schema()["properties"]

HOSTILE_NUMBERS = [0, -0.0, -1, 1, 2, 3, -3, 0.5, 1e-300, -1e-300, 5e-324, 1e-45, 1e-19, 1e-18, 1e18, 1e19, 1e38,
                   3.4e38, 3.5e38, 1e300, 1e308, -1e308, 2 ** 31, 2 ** 53 + 1, 2 ** 63 - 1, -(2 ** 63),
                   math.inf, -math.inf, math.nan, 65504.0, 65520.0, 1e6, 1e7, 16384, 16385, 4096, 65536]
WORDS = ["", "phong", "flat", "gouraud", "auto", "fp16", "fp32", "fp64", "point", "directional", "box", "torus",
         "icosphere", "none", "back", "y", "z", "file", "1 steps", "nan steps", "x" * 300, "../../etc/passwd",
         "/dev/zero", "missing.obj", "m.obj", "a.glsl", "module:name", "\u00e9", "\\\\"]


def _toml(v) -> str:
    """A TOML value (inline); floats keep nan and inf, which TOML spells so."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # ASCII with \u escapes: a TOML basic string too
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def nested(depth: int, kind: str):
    v = 1.0
    for _ in range(depth):
        v = [v] if kind == "array" else {"a": v}
    return v


scalar = st.one_of(st.sampled_from(HOSTILE_NUMBERS), st.floats(allow_nan=True, allow_infinity=True),
                   st.integers(min_value=-(2 ** 63), max_value=2 ** 63 - 1), st.sampled_from(WORDS), st.booleans())
hostile = st.one_of(
    scalar,
    st.lists(scalar, max_size=5),
    st.builds(nested, st.sampled_from([1, 2, 5, 31, 32, 33, 300]), st.sampled_from(["array", "table"])),
    st.dictionaries(st.sampled_from(["a", "x", "width", "type"]), scalar, max_size=2),
)


def plausible(p: dict):
    """A value the schema's description of a key allows (or nearly)."""
    if "enum" in p:
        return st.sampled_from(p["enum"])
    if "const" in p:
        return st.just(p["const"])
    if "oneOf" in p:
        return st.one_of(*[plausible(q) for q in p["oneOf"]])
    t = p.get("type")
    if t == "boolean":
        return st.booleans()
    if t == "integer":
        lo, hi = p.get("minimum", 0), min(p.get("maximum", 64), 64)
        return st.integers(lo, max(lo, hi))
    if t == "number":
        lo = p.get("minimum", p.get("exclusiveMinimum", -10.0))
        hi = p.get("maximum", p.get("exclusiveMaximum", 10.0))
        return st.floats(float(lo), float(hi), allow_nan=False).filter(
            lambda x: x != p.get("exclusiveMinimum") and x != p.get("exclusiveMaximum"))
    if t == "array":
        return st.lists(plausible(p["items"]), min_size=p.get("minItems", 3), max_size=p.get("maxItems", 3))
    if t == "string":
        return st.sampled_from(WORDS)
    return hostile


def extreme(p: dict):
    """A value of the right type at an extreme: huge, tiny, negative, zero, inf or NaN."""
    t = p.get("type")
    numbers = st.sampled_from(HOSTILE_NUMBERS)
    if t == "integer":
        return st.sampled_from([int(x) for x in HOSTILE_NUMBERS if isinstance(x, int) or x.is_integer()])
    if t == "number":
        return numbers
    if t == "array":
        return st.lists(st.one_of(numbers, plausible(p["items"])), min_size=3, max_size=3)
    if "oneOf" in p:
        return st.one_of(*[extreme(q) for q in p["oneOf"]])
    return plausible(p)


def value_for(p: dict):
    return st.one_of(plausible(p), plausible(p), plausible(p), extreme(p), extreme(p), hostile)


def plausible_for(key: str, p: dict):
    if key == "lighting":
        return st.sampled_from(["phong", "blinn-phong"])
    if key == "name":
        return st.sampled_from(["a", "teapot", "x" * 300])
    return plausible(p)


@st.composite
def table_for(draw, props: dict, required=(), hostility: str = "none"):
    """A dict of some of ``props``' keys (the ``required`` ones always): plausible values, or with
    ``hostility`` "many" any value; now and then an unknown key."""
    keys = [k for k in props if k not in required and k != "lighting_twin"]
    chosen = draw(st.lists(st.sampled_from(keys), unique=True, max_size=min(4, len(keys)))) if keys else []
    d = {k: draw(value_for(props[k]) if hostility == "many" else plausible_for(k, props[k]))
         for k in [*required, *chosen]}
    if draw(st.integers(0, 29)) == 29:
        d[draw(st.sampled_from(["colour", "widht", "x", "lighting_twin"]))] = draw(scalar)
    return d


def _object(hostility):
    props = S["object"]["items"]["properties"]
    shape = st.one_of(
        st.sampled_from(["icosphere", "uv_sphere", "box", "cylinder", "torus", "plane"]).map(lambda p: {"primitive": p}),
        st.sampled_from(["m.obj", "m.off", "m.ply"]).map(lambda m: {"mesh": m}),
        st.sampled_from(["missing.obj", ".", "/dev/zero", "s.toml", "m.stl", ""]).map(lambda m: {"mesh": m}),
        st.just({}))
    rest = {k: v for k, v in props.items() if k not in ("mesh", "primitive", "material")}
    return st.tuples(shape, table_for(rest, hostility=hostility),
                     st.one_of(st.just(None), table_for(props["material"]["properties"], hostility=hostility))).map(
        lambda t: {**t[0], **t[1], **({"material": t[2]} if t[2] is not None else {})})


def _light(hostility):
    variants = S["light"]["items"]["oneOf"]
    return st.sampled_from(variants).flatmap(
        lambda v: table_for({k: p for k, p in v["properties"].items() if k != "type"}, hostility=hostility).map(
            lambda d, v=v: {"type": v["properties"]["type"]["const"], **d}))


def _spoil(draw, doc: dict) -> None:
    """One value of ``doc`` (a table's key, a light's or an object's) replaced by an extreme or hostile one."""
    places = [(section, None, k) for section in ("image", "camera", "render") for k in doc.get(section, {})]
    places += [(section, i, k) for section in ("light", "object") for i, t in enumerate(doc.get(section, []))
               for k in t if k != "material"]
    if not places:
        return
    section, i, key = draw(st.sampled_from(places))
    if section == "light":
        p = next((v["properties"].get(key) for v in S["light"]["items"]["oneOf"] if key in v["properties"]), {})
    elif section == "object":
        p = S["object"]["items"]["properties"].get(key, {})
    else:
        p = S[section]["properties"].get(key, {})
    value = draw(st.one_of(extreme(p), extreme(p), extreme(p), hostile))
    if i is None:
        doc[section][key] = value
    else:
        doc[section][i][key] = value


@st.composite
def scene_texts(draw) -> str:
    """A scene file's text: sections from the schema with plausible values, then none, one or many of them
    made extreme or hostile, and now and then the text damaged."""
    hostility = draw(st.sampled_from(["none", "one", "one", "one", "many"]))
    doc = {}
    for section in ("image", "camera", "render"):
        if draw(st.booleans()):
            doc[section] = draw(table_for(S[section]["properties"], hostility=hostility))
    if draw(st.integers(0, 4)) == 4:
        p = S["ambient"]["properties"]["intensity"]
        doc["ambient"] = {"intensity": draw(value_for(p) if hostility == "many" else plausible(p))}
    doc["light"] = draw(st.lists(_light(hostility), max_size=2))
    doc["object"] = draw(st.lists(_object(hostility), min_size=1, max_size=2))
    if hostility == "one":
        _spoil(draw, doc)
    if draw(st.integers(0, 29)) == 29:
        doc[draw(st.sampled_from(["imgae", "x", "object"]))] = draw(hostile)
    lines = [f"{json.dumps(k)} = {_toml(v)}" for k, v in doc.items() if v != []]
    text = "\n".join(lines) + "\n"
    damage = draw(st.sampled_from(["none"] * 14 + ["byte", "cut"]))
    if damage == "byte":
        i = draw(st.integers(0, len(text) - 1))
        text = text[:i] + draw(st.sampled_from(list("[]{}=\"'#\n\\,.0e-") + ["\x00", "\u00e9"])) + text[i + 1:]
    elif damage == "cut":
        text = text[:draw(st.integers(0, len(text)))]
    return text


# -- meshes ------------------------------------------------------------------------

_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
_F = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (2, 3, 7), (2, 7, 6), (1, 2, 6), (1, 6, 5),
      (0, 4, 7), (0, 7, 3)]


def valid_mesh(kind: str) -> bytes:
    """A unit cube (12 triangles) in one of polyshade's own formats."""
    if kind == "obj":
        return ("".join(f"v {x} {y} {z}\n" for x, y, z in _V) + "vn 0 0 1\n"
                + "".join(f"f {a + 1}//1 {b + 1}//1 {c + 1}//1\n" for a, b, c in _F)).encode()
    if kind == "off":
        return (f"OFF\n{len(_V)} {len(_F)} 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in _V)
                + "".join(f"3 {a} {b} {c}\n" for a, b, c in _F)).encode()
    head = (f"ply\nformat {'ascii' if kind == 'ply_ascii' else 'binary_little_endian'} 1.0\n"
            f"element vertex {len(_V)}\nproperty float x\nproperty float y\nproperty float z\n"
            f"element face {len(_F)}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    if kind == "ply_ascii":
        return head + ("".join(f"{x} {y} {z}\n" for x, y, z in _V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in _F)).encode()
    return head + b"".join(struct.pack("<3f", *v) for v in _V) + b"".join(struct.pack("<B3i", 3, *f) for f in _F)


MESH_TOKENS = [b"0", b"-1", b"1e308", b"nan", b"inf", b"-inf", b"4294967296", b"99999999999999999999", b"f", b"v",
               b"vn", b"/", b"//", b"\n", b" ", b"\x00", b"\xff", b"3", b"255", b"end_header\n", b"element face 1e9\n",
               b"property list uchar int vertex_indices\n", b"OFF", b"1e-320", b"-0", b"2147483648"]


@st.composite
def mesh_files(draw) -> tuple[str, bytes]:
    """(extension, bytes): a valid cube file with a few mutations (or random bytes now and then)."""
    kind = draw(st.sampled_from(["obj", "off", "ply_ascii", "ply_binary"]))
    data = valid_mesh(kind)
    if draw(st.integers(0, 9)) == 0:
        data = draw(st.binary(max_size=300))
    for _ in range(draw(st.integers(0, 4))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "token", "truncate", "repeat"]))
        i = draw(st.integers(0, max(0, len(data) - 1)))
        if op == "flip" and data:
            data = data[:i] + bytes([draw(st.integers(0, 255))]) + data[i + 1:]
        elif op == "insert":
            data = data[:i] + draw(st.sampled_from(MESH_TOKENS)) + data[i:]
        elif op == "delete":
            data = data[:i] + data[i + draw(st.integers(1, 20)):]
        elif op == "token":  # a number replaced by a hostile one
            nums = list(re.finditer(rb"-?[0-9.]+(e-?[0-9]+)?", data))
            if nums and kind != "ply_binary":
                m = nums[draw(st.integers(0, len(nums) - 1))]
                data = data[:m.start()] + draw(st.sampled_from(MESH_TOKENS[:8] + [b"0", b"1000"])) + data[m.end():]
        elif op == "truncate":
            data = data[:i]
        elif op == "repeat":
            data = data + data[i:i + 200] * draw(st.integers(1, 50))
    return ("ply" if kind.startswith("ply") else kind), data


# -- running one ---------------------------------------------------------------------

_KINDS = [  # the first pattern a message matches names its kind
    ("TOML syntax", r"TOML syntax error|not UTF-8"),
    ("nesting", r"nested"),
    ("unknown key", r"unknown key|unknown output|unknown setting|not a parameter"),
    ("type", r"must be (a number|an integer|a string|true or false|a table|a list|an array|a file name)|expected a"),
    ("float32 range", r"float32|in magnitude"),
    ("choice", r"must be one of"),
    ("object without shape", r"needs a mesh|mesh or a primitive, not both"),
    ("value range", r"must be|must not|must differ|every component|degrees in"),
    ("memory", r"of memory|triangles, more than|more than the limit"),
    ("file path", r"not found|is a directory|not a regular file|unsupported format"),
    ("world range", r"world space|projection has entries|same number in floating point"),
    ("mesh file", r"cannot read|has no faces|refers to a vertex|vertex \d+ is not finite|past the limit"),
    ("lighting model", r"lighting model|glsl"),
    ("nothing drawn", r"--strict"),
]


def kind_of(message: str) -> str:
    for kind, pattern in _KINDS:
        if re.search(pattern, message):
            return kind
    return "other message"


def run_case(folder: Path, scene: str, mesh: tuple[str, bytes] | None = None, extra=(),
             max_memory: str | None = "300M") -> tuple[str, str]:
    """Render one input in this process; (outcome class, detail). The class is "image", "exit 2: KIND" or
    something else, which is a failure: another exit status, an exception, a Python warning, more or other
    lines on stderr than one ``polyshade:`` line. ``max_memory`` bounds what one input may take (None:
    the machine's available memory)."""
    from polyshade.cli.main import main

    for p in folder.iterdir():
        if p.is_file():
            p.unlink()
    (folder / "s.toml").write_text(scene, encoding="utf-8", errors="surrogatepass")
    valid = valid_mesh("obj")
    for name in ("m.obj", "m.off", "m.ply"):
        (folder / name).write_bytes(valid if name == "m.obj" else valid_mesh(name[2:] if name != "m.ply" else "ply_ascii"))
    if mesh is not None:
        (folder / f"m.{mesh[0]}").write_bytes(mesh[1])
    out = folder / "o.png"
    err, outs = io.StringIO(), io.StringIO()
    argv = ["render", str(folder / "s.toml"), "-o", str(out), "--raw", str(folder / "o.npy"), "--quiet",
            *(("--max-memory", max_memory) if max_memory else ()), *extra]
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stderr(err), \
            contextlib.redirect_stdout(outs):
        warnings.simplefilter("always")
        try:
            rc = main(argv)
        except BaseException as e:  # noqa: BLE001 (any exception is an outcome to report)
            return f"exception {type(e).__name__}", f"{e}"[:300]
    if caught:
        w = caught[0]
        return f"python warning {w.category.__name__}", f"{Path(w.filename).name}:{w.lineno}: {w.message}"[:300]
    lines = [line for line in err.getvalue().splitlines()]
    if rc == 0:
        if not out.is_file():
            return "exit 0 without an image", err.getvalue()[:300]
        if any(not line.startswith("polyshade: ") for line in lines):
            return "image with stray stderr", err.getvalue()[:300]
        import numpy as np

        raw = np.load(folder / "o.npy")
        if not np.isfinite(raw).all():
            return "image with non-finite --raw", f"{int((~np.isfinite(raw)).sum())} values"
        return "image", ""
    if rc == 2:
        if len(lines) != 1 or not lines[0].startswith("polyshade: "):
            return "exit 2 not one line", err.getvalue()[:300]
        return f"exit 2: {kind_of(lines[0])}", lines[0][:300]
    return f"exit {rc}", err.getvalue()[:300]
