"""Counts of the Vulkan objects polyshade has made and not yet destroyed, process-wide.

Every Vulkan handle polyshade makes is made through ``Context.vk``, which is
the ``vulkan`` binding seen through :class:`CountingVk`: its ``vkCreate*`` and
``vkAllocate*`` functions add to a count per kind of object, its
``vkDestroy*`` and ``vkFree*`` functions take from it. ``live()`` is what
``polyshade soak`` watches for leaks; a closed Renderer leaves every count
where it found it.
"""

from __future__ import annotations

import threading
from collections import Counter

_lock = threading.Lock()
_created: Counter = Counter()
_destroyed: Counter = Counter()

# the binding's function name without its verb -> the kind of object counted
_KINDS = {"ComputePipelines": "Pipeline", "GraphicsPipelines": "Pipeline", "CommandBuffers": "CommandBuffer",
          "DescriptorSets": "DescriptorSet", "Memory": "DeviceMemory"}
_MAKE = ("vkCreate", "vkAllocate")
_FREE = ("vkDestroy", "vkFree")
# made but never destroyed one by one: descriptor sets go with their pool
_NOT_COUNTED = {"vkAllocateDescriptorSets", "vkCreateDebugUtilsMessengerEXT"}


def _kind(name: str, verbs) -> str | None:
    for verb in verbs:
        if name.startswith(verb):
            rest = name[len(verb):]
            return _KINDS.get(rest, rest)
    return None


def live() -> dict:
    """Objects made and not destroyed, by kind (only kinds with a nonzero count)."""
    with _lock:
        kinds = set(_created) | set(_destroyed)
        return {k: _created[k] - _destroyed[k] for k in sorted(kinds) if _created[k] != _destroyed[k]}


def totals() -> tuple[int, int]:
    """(objects made, objects destroyed) since the process started."""
    with _lock:
        return sum(_created.values()), sum(_destroyed.values())


def _count(counter: Counter, kind: str, n: int) -> None:
    with _lock:
        counter[kind] += n


class CountingVk:
    """The ``vulkan`` module, with its make and destroy functions counted; every other name passes through.

    A name is looked up once and then kept on the instance, so a later use
    costs a plain attribute read, as on the module.
    """

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        value = getattr(self._module, name)
        if callable(value) and name not in _NOT_COUNTED:
            make, free = _kind(name, _MAKE), _kind(name, _FREE)
            if make is not None:
                value = _made(value, make)
            elif free is not None:
                value = _freed(value, free, name)
        self.__dict__[name] = value
        return value


def _made(fn, kind):
    def made(*args, **kwargs):
        out = fn(*args, **kwargs)
        _count(_created, kind, len(out) if isinstance(out, list) else 1)
        return out

    made.__name__ = fn.__name__
    return made


def _freed(fn, kind, name):
    # vkFreeCommandBuffers(device, pool, count, buffers); vkDestroyX(parent, handle, allocator)
    many = name == "vkFreeCommandBuffers"
    handle = 0 if kind in ("Instance", "Device") else 1  # vkDestroyInstance(instance, allocator)

    def freed(*args, **kwargs):
        out = fn(*args, **kwargs)
        if many:
            _count(_destroyed, kind, int(args[2]))
        elif len(args) > handle and args[handle] is not None:
            _count(_destroyed, kind, 1)
        return out

    freed.__name__ = fn.__name__
    return freed
