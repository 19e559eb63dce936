"""Buffers and storage images, each with its own memory, mapped once.

lavapipe exposes a single memory type that is host-visible, coherent and
cached, so every buffer is mapped at creation and stays mapped: numpy reads
and writes it in place (``buffer.array(dtype)``) with no staging copy.
"""

from __future__ import annotations

import resource
from pathlib import Path

import numpy as np

from polyshade.errors import LimitError

STORAGE = "storage"
UNIFORM = "uniform"
INDIRECT = "indirect"
TEXEL = "texel"  # texel buffer, storage or uniform (GLSL imageBuffer / textureBuffer)


def mapping_is_file(address: int, maps: str | None = None) -> bool:
    """Whether the mapping that holds ``address`` (in /proc/self/maps, or the text ``maps``) is a file's.

    A memory file (memfd) or a file on disk has its path there; anonymous
    memory has none, or a name in brackets, or /dev/zero for shared anonymous
    memory, none of which a file size limit applies to.
    """
    if maps is None:
        try:
            maps = Path("/proc/self/maps").read_text()
        except OSError:
            return False
    for line in maps.splitlines():
        parts = line.split(None, 5)
        if not parts or "-" not in parts[0]:
            continue
        lo, hi = (int(x, 16) for x in parts[0].split("-"))
        if lo <= address < hi:
            path = parts[5].strip() if len(parts) > 5 else ""
            return bool(path) and not path.startswith("[") and not path.startswith("/dev/zero")
    return False


def check_file_size_limit(ctx, size: int, name: str) -> None:
    """Refuse an allocation of ``size`` bytes that the file size limit (``ulimit -f``) would cut short.

    Where device memory is a file, an allocation past the limit is made and
    mapped, but the file stays shorter, and the first touch of its memory
    kills the process with SIGBUS. Checked only where a limit is set."""
    soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if soft == resource.RLIM_INFINITY or size <= soft or not ctx.memory_in_files:
        return
    raise LimitError(f"{name or 'device memory'}: {size} bytes of device memory, over the file size limit of {soft} "
                     f"bytes (ulimit -f): this driver keeps device memory in files; raise the limit "
                     f"(ulimit -f unlimited)")


class Buffer:
    """A host-visible, persistently mapped VkBuffer of ``size`` bytes."""

    def __init__(self, ctx, size: int, usage: tuple = (STORAGE,), name: str = ""):
        vk = ctx.vk
        self.ctx, self.name = ctx, name
        self.size = max(16, int(size))  # zero-sized buffers are invalid in Vulkan
        flags = vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT
        for u in usage:
            flags |= {
                STORAGE: vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                UNIFORM: vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                INDIRECT: vk.VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                TEXEL: vk.VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT | vk.VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT
                | vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
            }[u]
        self.handle = vk.vkCreateBuffer(
            ctx.device,
            vk.VkBufferCreateInfo(size=self.size, usage=flags, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE),
            None,
        )
        req = vk.vkGetBufferMemoryRequirements(ctx.device, self.handle)
        want = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
        try:
            check_file_size_limit(ctx, int(req.size), name)
        except LimitError:
            vk.vkDestroyBuffer(ctx.device, self.handle, None)
            raise
        self.memory = vk.vkAllocateMemory(
            ctx.device,
            vk.VkMemoryAllocateInfo(allocationSize=req.size, memoryTypeIndex=ctx.memory_type(req.memoryTypeBits, want)),
            None,
        )
        vk.vkBindBufferMemory(ctx.device, self.handle, self.memory, 0)
        # explicit size: the binding's VK_WHOLE_SIZE overflows
        self._mapped = vk.vkMapMemory(ctx.device, self.memory, 0, self.size, 0)
        self._bytes = np.frombuffer(self._mapped, dtype=np.uint8, count=self.size)
        self._views: dict = {}
        self.texel_format = None  # set by texel_view(); used by descriptor writes

    def texel_view(self, fmt: int):
        """A VkBufferView of the whole buffer as texels of Vulkan format ``fmt``."""
        vk = self.ctx.vk
        if fmt not in self._views:
            self._views[fmt] = vk.vkCreateBufferView(
                self.ctx.device, vk.VkBufferViewCreateInfo(buffer=self.handle, format=fmt, offset=0, range=self.size), None
            )
        self.texel_format = fmt
        return self._views[fmt]

    def array(self, dtype, count: int | None = None, offset: int = 0) -> np.ndarray:
        """A numpy view (no copy) of the mapped memory as ``count`` items of ``dtype``."""
        dtype = np.dtype(dtype)
        if count is None:
            count = (self.size - offset) // dtype.itemsize
        return self._bytes[offset : offset + count * dtype.itemsize].view(dtype)

    def write(self, data: np.ndarray, offset: int = 0):
        raw = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        if offset + raw.size > self.size:
            raise ValueError(f"{self.name}: writing {raw.size} bytes at {offset} overflows {self.size}")
        self._bytes[offset : offset + raw.size] = raw

    def descriptor(self):
        return self.ctx.vk.VkDescriptorBufferInfo(buffer=self.handle, offset=0, range=self.size)

    def destroy(self):
        if self.handle is None:
            return
        vk, dev = self.ctx.vk, self.ctx.device
        self._bytes = None
        for view in self._views.values():
            vk.vkDestroyBufferView(dev, view, None)
        self._views = {}
        vk.vkUnmapMemory(dev, self.memory)
        vk.vkDestroyBuffer(dev, self.handle, None)
        vk.vkFreeMemory(dev, self.memory, None)
        self.handle = None


class Image:
    """A 2D image with its own memory (optimal tiling unless ``linear``), one view."""

    def __init__(self, ctx, width: int, height: int, fmt, usage, aspect=None, name: str = "", linear: bool = False):
        vk = ctx.vk
        self.ctx, self.name, self.width, self.height, self.format = ctx, name, int(width), int(height), fmt
        aspect = vk.VK_IMAGE_ASPECT_COLOR_BIT if aspect is None else aspect
        info = vk.VkImageCreateInfo(
            imageType=vk.VK_IMAGE_TYPE_2D,
            format=fmt,
            extent=vk.VkExtent3D(width=self.width, height=self.height, depth=1),
            mipLevels=1,
            arrayLayers=1,
            samples=vk.VK_SAMPLE_COUNT_1_BIT,
            tiling=vk.VK_IMAGE_TILING_LINEAR if linear else vk.VK_IMAGE_TILING_OPTIMAL,
            usage=usage,
            sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
            initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
        )
        self.handle = vk.vkCreateImage(ctx.device, info, None)
        req = vk.vkGetImageMemoryRequirements(ctx.device, self.handle)
        self.byte_size = int(req.size)
        try:
            check_file_size_limit(ctx, self.byte_size, name)
        except LimitError:
            vk.vkDestroyImage(ctx.device, self.handle, None)
            raise
        self.memory = vk.vkAllocateMemory(
            ctx.device,
            vk.VkMemoryAllocateInfo(allocationSize=req.size, memoryTypeIndex=ctx.memory_type(req.memoryTypeBits, 0)),
            None,
        )
        vk.vkBindImageMemory(ctx.device, self.handle, self.memory, 0)
        self.range = vk.VkImageSubresourceRange(
            aspectMask=aspect, baseMipLevel=0, levelCount=1, baseArrayLayer=0, layerCount=1
        )
        self.view = vk.vkCreateImageView(
            ctx.device,
            vk.VkImageViewCreateInfo(
                image=self.handle, viewType=vk.VK_IMAGE_VIEW_TYPE_2D, format=fmt, subresourceRange=self.range
            ),
            None,
        )

    def destroy(self):
        if self.handle is None:
            return
        vk, dev = self.ctx.vk, self.ctx.device
        vk.vkDestroyImageView(dev, self.view, None)
        vk.vkDestroyImage(dev, self.handle, None)
        vk.vkFreeMemory(dev, self.memory, None)
        self.handle = None


class StorageImage(Image):
    """A 2D RGBA32F storage image in the GENERAL layout, written by compute shaders."""

    def __init__(self, ctx, width: int, height: int, name: str = "", linear: bool = False):
        vk = ctx.vk
        super().__init__(ctx, width, height, vk.VK_FORMAT_R32G32B32A32_SFLOAT,
                         vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT, name=name, linear=linear)
        self.byte_size = self.width * self.height * 16  # the pixels; the plan reports these

    def descriptor(self):
        vk = self.ctx.vk
        return vk.VkDescriptorImageInfo(imageView=self.view, imageLayout=vk.VK_IMAGE_LAYOUT_GENERAL)
