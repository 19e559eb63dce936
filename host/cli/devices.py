"""``polyshade devices``: the Vulkan devices and what their shaders support."""

from __future__ import annotations


def add_parser(sub):
    sub.add_parser("devices", help="list the Vulkan devices")


def run(_args) -> int:
    from polyshade.gpu.context import list_devices

    for d in list_devices():
        feats = ", ".join(n for n, ok in (("fp64", d.float64), ("fp16", d.float16), ("int64 atomics", d.int64_atomics)) if ok)
        print(f"{d.index}: {d.name} [{d.type}, Vulkan {d.api_version}] {feats}")
    return 0
