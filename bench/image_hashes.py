"""Hash every image of the repository's scenes in every configuration.

    python bench/image_hashes.py            # compare with bench/image_hashes.json
    python bench/image_hashes.py --write    # (re)write bench/image_hashes.json

Every scene of scenes/ in every mode, precision, interpolation, raster path
and backend (the graphics backend has one raster path, its own, so it is
hashed once per mode, precision and interpolation), plus the specialized and
the general pipeline of the compute backend: the SHA-256 of the float32
colours and of the visibility (triangle ids). The committed table is the
proof that a rebuild of the code changed no image, bit for bit, on the Mesa
it was made with (the hashes are only comparable on the same Mesa version).
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import sys
from pathlib import Path

import numpy as np

import polyshade

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / "bench" / "image_hashes.json"


def configurations():
    modes, precisions, interps = ("flat", "gouraud", "phong"), ("fp16", "fp32", "fp64"), ("perspective", "screen")
    for mode, prec, interp in itertools.product(modes, precisions, interps):
        for raster in ("barycentric", "scanline"):
            yield dict(mode=mode, precision=prec, interpolation=interp, raster=raster, backend="compute")
        yield dict(mode=mode, precision=prec, interpolation=interp, raster="barycentric", backend="compute",
                   specialize=False)
        yield dict(mode=mode, precision=prec, interpolation=interp, raster="barycentric", backend="graphics")


def key(scene: str, cfg: dict) -> str:
    return scene + " " + " ".join(str(v) if k != "specialize" else "general" for k, v in cfg.items())


def digest(frame) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(frame.color, np.float32).tobytes())
    h.update(np.ascontiguousarray(frame.visibility, np.int64).tobytes())
    return h.hexdigest()


def compute() -> dict:
    out = {}
    scenes = sorted((ROOT / "scenes").glob("*.toml"))
    with polyshade.Renderer() as r:
        for path in scenes:
            scene = polyshade.Scene.load(path)
            for cfg in configurations():
                try:
                    out[key(path.stem, cfg)] = digest(r.render(scene, **cfg))
                except Exception as e:  # a configuration that fails is recorded as its error
                    out[key(path.stem, cfg)] = f"error {type(e).__name__}: {e}"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the table instead of comparing with it")
    args = ap.parse_args(argv)
    hashes = compute()
    if args.write:
        from polyshade.files import publish

        publish(TABLE, json.dumps({"mesa": _mesa(), "hashes": hashes}, indent=1, sort_keys=True) + "\n", force=True)
        print(f"{len(hashes)} image hashes written to {TABLE.relative_to(ROOT)}")
        return 0
    table = json.loads(TABLE.read_text())
    want = table["hashes"]
    same = sum(hashes.get(k) == v for k, v in want.items())
    # a configuration the table records as an error and that renders now was a bug, since fixed
    fixed = sorted(k for k, v in want.items() if v.startswith("error") and not hashes.get(k, "error").startswith("error"))
    differ = sorted(k for k, v in want.items() if hashes.get(k) != v and k not in fixed)
    missing = sorted(set(hashes) - set(want))
    print(f"{same} of {len(want)} images bit-identical to the table ({table['mesa']}; now {_mesa()})")
    for k in fixed:
        print(f"  failed then, renders now: {k} (was {want[k]})")
    for k in differ:
        print(f"  differs: {k}")
    for k in missing:
        print(f"  new: {k}")
    return 0 if not differ else 1


def _mesa() -> str:
    with polyshade.Renderer() as r:
        return f"{r.device_name}, driver {r.ctx.info.driver}"


if __name__ == "__main__":
    sys.exit(main())
